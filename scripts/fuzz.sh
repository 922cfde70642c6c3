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
  # assimp (not ours, not instrumented) leaks and crashes on some malformed
  # files (its hangs end in mimic_read_assimp's child, src/io/assimp_guard.c,
  # after 1 s of CPU time): its harness runs in a forked worker that goes on
  # past a finding (each one is kept in crashes/ to be sorted out), without
  # leak checks (mimic's readers are leak-checked by the replay under ASan).
  # Its inputs get 30 s of wall time: a bounded hang is 1 s of the child's
  # CPU time, which a niced process on a busy machine gets slowly.
  extra="-detect_leaks=1"
  [ "$t" = assimp ] && extra="-detect_leaks=0 -fork=1 -ignore_timeouts=1 -ignore_crashes=1 -ignore_ooms=1 -timeout=30"
  # Inputs grow up to 4 KiB (the seeds are smaller); 10 s per input is a hang.
  nice -n 19 "$bin" -max_total_time="$secs" ${FUZZ_RUNS:+-runs=$FUZZ_RUNS} -max_len=4096 \
    -timeout=10 $extra -print_final_stats=1 \
    -artifact_prefix="build-fuzz/crashes/$t/" ${FUZZ_ARGS:-} \
    "build-fuzz/corpus/$t" "fuzz/corpus/$t" >"build-fuzz/$t.log" 2>&1
  rc=$?
  # A worker killed by a hang or a crash leaves its input file behind.
  rm -f /dev/shm/mimic-fuzz-*-"$t".*
  # Fork mode prints no final stats: its last status line has the count.
  last=$(grep -E '^#[0-9]+' "build-fuzz/$t.log" | tail -n 1)
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')
  [ -n "$execs" ] || execs=$(grep -oE '^#[0-9]+' <<<"$last" | tr -d '#')
  eps=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "build-fuzz/$t.log" | grep -o '[0-9]*$')
  [ -n "$eps" ] || eps=$(grep -oE 'exec/s:? [0-9]+' <<<"$last" | grep -oE '[0-9]+$')
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' <<<"$last")
  found=$(find "build-fuzz/crashes/$t" -type f | wc -l)
  echo "fuzz $t: ${execs:-?} executions, ${eps:-?} exec/s, ${cov:-?}, $found findings in build-fuzz/crashes/$t, exit $rc"
  # assimp's findings are its own faults so far (fuzz/upstream/assimp/): they
  # are listed, sorted out by hand, and do not fail the run.
  if [ "$t" = assimp ]; then
    [ "$found" -ne 0 ] && echo "fuzz assimp: see build-fuzz/crashes/assimp/ (reproduce: $bin FILE)"
  elif [ "$rc" -ne 0 ] || [ "$found" -ne 0 ]; then
    grep -E 'ERROR|SUMMARY|broke its contract|Test unit written' "build-fuzz/$t.log" | head -n 5
    status=1
  fi
done
exit $status
