#!/usr/bin/env bash
# libmimic.so exports exactly the functions include/mimic.h declares
# MIMIC_API (the library is built with -fvisibility=hidden): a declaration
# without MIMIC_API, or an internal function made visible, fails. Prints
# "exports: N passed, N failed" for scripts/run-tests.sh.
set -u
cd "$(dirname "$0")/.."
lib=${1:-build/libmimic.so}
pass=0; fail=0
if [ ! -f "$lib" ]; then
  echo "FAIL $lib is missing: run make first"; echo "exports: 0 passed, 1 failed"; exit 1
fi
declared=$(grep -E '^MIMIC_API ' include/mimic.h | grep -oE '\bmimic_[a-z0-9_]+ *\(' | tr -d ' (' | sort -u)
undecorated=$(grep -E '^[a-z][^#]*\bmimic_[a-z0-9_]+ *\(' include/mimic.h | grep -vE '^(MIMIC_API|typedef) ')
exported=$(nm -D --defined-only "$lib" | awk '{print $3}' | sort -u)
check() {  # check CONDITION-TEXT LIST: passes when LIST is empty
  if [ -z "$2" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL $1:"; printf '%s\n' "$2" | sed 's/^/  /'; fi
}
check "declared in include/mimic.h without MIMIC_API" "$undecorated"
check "declared but not exported by $lib" "$(comm -23 <(echo "$declared") <(echo "$exported"))"
check "exported by $lib but not declared" "$(comm -13 <(echo "$declared") <(echo "$exported"))"
echo "exported $(echo "$exported" | wc -l) symbols, $(echo "$declared" | wc -l) declared"
echo "exports: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
