#!/usr/bin/env bash
# src/ layers as README "How it works" orders them: a folder includes only
# folders before it (and itself). Prints "layers: N passed, N failed" for
# scripts/run-tests.sh; each include that reaches up a layer is named.
set -u
cd "$(dirname "$0")/.."
order=(util geometry io motion harmonic context rig synthesis eval render batch cli)
rank() { local i; for i in "${!order[@]}"; do [ "${order[$i]}" = "$1" ] && { echo "$i"; return; }; done; echo -1; }
pass=0; fail=0
for dir in src/*/; do
  d=$(basename "$dir"); rd=$(rank "$d")
  if [ "$rd" -lt 0 ]; then echo "FAIL src/$d is in no layer of the README's order"; fail=$((fail + 1)); continue; fi
  bad=""
  for f in "$dir"*.[ch]; do
    for inc in $(grep -oE '^#include "[a-z_]+/' "$f" | sed -E 's/.*"([a-z_]+)\//\1/' | sort -u); do
      ri=$(rank "$inc")
      [ "$ri" -gt "$rd" ] && bad="$bad $f→$inc"
    done
  done
  if [ -z "$bad" ]; then pass=$((pass + 1)); else fail=$((fail + 1)); echo "FAIL src/$d includes a later layer:$bad"; fi
done
echo "layers: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
