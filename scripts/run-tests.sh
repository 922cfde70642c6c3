#!/usr/bin/env bash
# Runs every test program (build/tests/*, then build-asan/tests/* unless
# ASAN=0), then the interop and browser tests, and closes with the summed
# "N passed, N failed" line.
set -u
cd "$(dirname "$0")/.."
pass=0; fail=0
run() {  # run LABEL CMD...: parse its "N passed, N failed" line
  local label=$1; shift
  local out rc
  out=$("$@" 2>&1); rc=$?
  local line; line=$(printf '%s\n' "$out" | grep -E '[0-9]+ passed, [0-9]+ failed' | tail -n 1)
  if [ -z "$line" ]; then
    printf '%s\n' "$out" | tail -n 30
    echo "$label: crashed or printed no result (exit $rc)"; fail=$((fail + 1)); return
  fi
  local p f; p=$(grep -oE '[0-9]+ passed' <<<"$line" | grep -oE '[0-9]+'); f=$(sed -E 's/.*passed, ([0-9]+) failed.*/\1/' <<<"$line")
  if [ "$rc" -ne 0 ] && [ "$f" -eq 0 ]; then f=1; fi
  [ "$f" -ne 0 ] && printf '%s\n' "$out" | grep -v -E '^ok ' | tail -n 40
  echo "$label ${line#*: }"
  pass=$((pass + p)); fail=$((fail + f))
}
for t in build/tests/test_*; do [ -x "$t" ] && run "$(basename "$t")" "$t"; done
if [ "${ASAN:-1}" != 0 ]; then
  export ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
  for t in build-asan/tests/test_*; do [ -x "$t" ] && MIMIC_ASAN=1 run "asan/$(basename "$t")" "$t"; done
fi
if [ "${INTEROP:-1}" != 0 ] && [ -x tests/interop/run.sh ]; then run interop tests/interop/run.sh; fi
if [ "${BROWSER:-1}" != 0 ] && [ -x tests/browser/run.sh ]; then run browser tests/browser/run.sh; fi
echo
echo "$pass passed, $fail failed"
[ "$fail" -eq 0 ]
