#!/usr/bin/env bash
# Runs the libFuzzer harnesses built by `make fuzz-build`, one at a time at
# the lowest priority, each for FUZZ_SECONDS (default 60) from its seeds in
# fuzz/corpus/NAME/. New inputs go to build-fuzz/corpus/NAME/ (the seeds in
# the repository stay as they are), crashes to build-fuzz/crashes/NAME/, the
# log to build-fuzz/NAME.log. Usage: scripts/fuzz.sh NAME... (default: all).
# FUZZ_RUNS caps the executions of each; FUZZ_ARGS adds libFuzzer flags.
set -u
cd "$(dirname "$0")/.."
secs=${FUZZ_SECONDS:-60}
targets=${*:-$(ls fuzz/fuzz_*.c | sed 's|fuzz/fuzz_\(.*\)\.c|\1|')}
status=0
for t in $targets; do
  bin=build-fuzz/fuzz_$t
  [ -x "$bin" ] || { echo "fuzz.sh: $bin is missing (make fuzz-build)" >&2; exit 1; }
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/crashes/$t"
  # assimp's own importers leak on some malformed files; mimic's readers are
  # leak-checked by the replay under ASan in `make test`.
  leaks=1; [ "$t" = assimp ] && leaks=0
  # Inputs grow up to 4 KiB (the seeds are smaller); 10 s per input is a hang.
  nice -n 19 "$bin" -max_total_time="$secs" ${FUZZ_RUNS:+-runs=$FUZZ_RUNS} -max_len=4096 \
    -timeout=10 -detect_leaks=$leaks -print_final_stats=1 \
    -artifact_prefix="build-fuzz/crashes/$t/" ${FUZZ_ARGS:-} \
    "build-fuzz/corpus/$t" "fuzz/corpus/$t" >"build-fuzz/$t.log" 2>&1
  rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')
  eps=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')
  cov=$(grep -E '^#[0-9]+' "build-fuzz/$t.log" | tail -n 1 | grep -o 'cov: [0-9]* ft: [0-9]*')
  echo "fuzz $t: ${execs:-?} executions, ${eps:-?} exec/s, ${cov:-?}, exit $rc"
  if [ "$rc" -ne 0 ]; then
    grep -E 'ERROR|SUMMARY|broke its contract|Test unit written' "build-fuzz/$t.log" | head -n 5
    status=1
  fi
done
exit $status
