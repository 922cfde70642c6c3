#!/usr/bin/env bash
# Runs every test program (build/tests/*, then build-asan/tests/* unless
# ASAN=0), the export check, then the interop and browser tests, and closes
# with the summed "N passed, N failed, N skipped" line.
#
# A skipped test (a "SKIP test: why" line, or a program that exits 77) is
# printed and counted, and fails the run: `make test` installs every tool and
# data set first, so a skip there means a test that CI must run did not.
# The one skip accepted is a test's own "under ASan" skip (tests/check.h
# ASAN_SKIP: too slow at -O1, and the plain build runs it in full).
# MIMIC_ALLOW_SKIP=1 accepts every skip (a partial setup), still counted.
# Finding no test program fails too.
set -u
cd "$(dirname "$0")/.."
pass=0; fail=0; skip=0; skip_asan=0
run() {  # run LABEL CMD...: parse its "N passed, N failed[, N skipped]" line
  local label=$1; shift
  local out rc
  out=$("$@" 2>&1); rc=$?
  local skips; skips=$(printf '%s\n' "$out" | grep -E '^SKIP ')
  local s=0 sa=0
  if [ -n "$skips" ]; then
    printf '%s\n' "$skips" | sed "s|^|$label: |"
    sa=$(grep -c ': under ASan: ' <<<"$skips"); s=$(($(wc -l <<<"$skips") - sa))
  fi
  local line; line=$(printf '%s\n' "$out" | grep -E '[0-9]+ passed, [0-9]+ failed' | tail -n 1)
  if [ -z "$line" ] && [ "$rc" -eq 77 ] && [ -n "$skips" ]; then
    echo "$label: skipped"; skip=$((skip + s)); skip_asan=$((skip_asan + sa)); return
  fi
  if [ -z "$line" ]; then
    printf '%s\n' "$out" | tail -n 30
    echo "$label: crashed or printed no result (exit $rc)"; fail=$((fail + 1)); return
  fi
  local p f; p=$(grep -oE '[0-9]+ passed' <<<"$line" | grep -oE '[0-9]+'); f=$(sed -E 's/.*passed, ([0-9]+) failed.*/\1/' <<<"$line")
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ] && [ "$f" -eq 0 ]; then f=1; fi
  [ "$f" -ne 0 ] && printf '%s\n' "$out" | grep -v -E '^(ok|SKIP) ' | tail -n 40
  echo "$label ${line#*: }"
  pass=$((pass + p)); fail=$((fail + f)); skip=$((skip + s)); skip_asan=$((skip_asan + sa))
}
run_dir() {  # run_dir DIR PREFIX: every test program of DIR; none is a failure
  local found=0 t
  for t in "$1"/test_*; do
    [ -x "$t" ] || continue
    found=1; run "$2$(basename "$t")" "$t"
  done
  if [ "$found" -eq 0 ]; then echo "no test programs in $1/ (run make first)"; fail=$((fail + 1)); fi
}
run_dir build/tests ""
run exports scripts/check-exports.sh
run layers scripts/check-layers.sh
if [ "${ASAN:-1}" != 0 ]; then
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  MIMIC_ASAN=1 run_dir build-asan/tests asan/
fi
if [ "${INTEROP:-1}" != 0 ] && [ -x tests/interop/run.sh ]; then run interop tests/interop/run.sh; fi
if [ "${BROWSER:-1}" != 0 ] && [ -x tests/browser/run.sh ]; then run browser tests/browser/run.sh; fi
echo
echo "$pass passed, $fail failed, $((skip + skip_asan)) skipped ($skip_asan under ASan only)"
if [ "$skip" -gt 0 ] && [ "${MIMIC_ALLOW_SKIP:-0}" != 1 ]; then
  echo "$skip skipped tests must run (MIMIC_ALLOW_SKIP=1 accepts them)"; exit 1
fi
[ "$fail" -eq 0 ]
