#!/usr/bin/env bash
# Blender interop: builds tests/interop/gen_fixtures.c against build/libmimic.a,
# writes a real baked clip (mrfixit.iqm) as OBJ + PC2 + MDD + GLB, and has
# Debian's Blender import and play them (blender_check.py); then the bake
# conformance of FBX, GLB and Collada (conformance.sh); then rigged GLBs of
# automatic skin weights, posed in Blender (skin_check.py). The last line is
# "interop: N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
pass=0; fail=0
finish() { echo "interop: $pass passed, $fail failed"; [ "$fail" -eq 0 ]; exit; }
if ! command -v blender >/dev/null; then
  scripts/deps.sh interop || true
fi
if ! command -v blender >/dev/null; then
  echo "blender is not installed (scripts/deps.sh interop installs it)"; fail=1; finish
fi
tmp=$(mktemp -d /tmp/mimic-interop-XXXXXX)
[ -n "${MIMIC_INTEROP_KEEP:-}" ] && echo "fixtures kept in $tmp" || trap 'rm -rf "$tmp"' EXIT
# Built by `make` (the Makefile's test targets build it first).
if [ ! -f build/libmimic.a ]; then
  echo "FAIL build/libmimic.a is missing: run make first"; fail=1; finish
fi
# The link line of the Makefile (LDLIBS), for a program outside src/.
if ! cc -std=c11 -O2 -Wall -Wextra -Werror -Wno-missing-field-initializers -Iinclude tests/interop/gen_fixtures.c build/libmimic.a \
        $(pkg-config --libs assimp libcjson libpng lapacke openblas) -lembree3 -lcholmod -lmeshoptimizer -lm -pthread \
        -o "$tmp/gen_fixtures"; then
  echo "FAIL cannot build tests/interop/gen_fixtures"; fail=1; finish
fi
if ! "$tmp/gen_fixtures" "$tmp" "${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}/IQM/mrfixit.iqm"; then
  echo "FAIL gen_fixtures"; fail=1; finish
fi
out=$(timeout 600 blender -b --factory-startup --python-exit-code 1 \
        -P tests/interop/blender_check.py -- "$tmp" 2>&1); rc=$?
printf '%s\n' "$out" | grep -E '^(ok  |FAIL) '
line=$(printf '%s\n' "$out" | grep -E '^blender: [0-9]+ passed, [0-9]+ failed$' | tail -n 1)
if [ -z "$line" ]; then
  printf '%s\n' "$out" | tail -n 30
  echo "FAIL blender crashed or printed no result (exit $rc)"; fail=$((fail + 1)); finish
fi
pass=$(sed -E 's/^blender: ([0-9]+) passed.*/\1/' <<<"$line")
fail=$(sed -E 's/.*passed, ([0-9]+) failed$/\1/' <<<"$line")
if [ "$rc" -ne 0 ] && [ "$fail" -eq 0 ]; then fail=1; fi
# Bake conformance: mimic bake against Blender's playback of FBX, GLB, Collada.
mkdir -p "$tmp/conformance"
out=$(tests/interop/conformance.sh "$tmp/conformance" 2>&1)
printf '%s\n' "$out" | grep -E '^(ok  |FAIL) '
line=$(printf '%s\n' "$out" | grep -E '^conformance: [0-9]+ passed, [0-9]+ failed$' | tail -n 1)
if [ -z "$line" ]; then
  printf '%s\n' "$out" | tail -n 30; echo "FAIL conformance printed no result"; fail=$((fail + 1))
else
  pass=$((pass + $(sed -E 's/^conformance: ([0-9]+) passed.*/\1/' <<<"$line")))
  fail=$((fail + $(sed -E 's/.*passed, ([0-9]+) failed$/\1/' <<<"$line")))
fi
# Rigged GLBs of mimic_auto_skin (skin_check.py): mrfixit re-skinned, and the
# MakeHuman body on its joints file (y-up, 57,592 vertices).
if ! cc -std=c11 -O2 -Wall -Wextra -Werror -Wno-missing-field-initializers -Iinclude tests/interop/gen_skin_fixture.c build/libmimic.a \
        $(pkg-config --libs assimp libcjson libpng lapacke openblas) -lembree3 -lcholmod -lmeshoptimizer -lm -pthread \
        -o "$tmp/gen_skin_fixture"; then
  echo "FAIL cannot build tests/interop/gen_skin_fixture"; fail=$((fail + 1)); finish
fi
models=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}
for fx in "mrfixit $models/IQM/mrfixit.iqm" "human $models/Collada/human.zae data/human.joints.json"; do
  set -- $fx
  mkdir -p "$tmp/$1"
  if ! "$tmp/gen_skin_fixture" "$tmp/$1" "${@:2}"; then
    echo "FAIL gen_skin_fixture $1"; fail=$((fail + 1)); continue
  fi
  out=$(timeout 600 blender -b --factory-startup --python-exit-code 1 \
          -P tests/interop/skin_check.py -- "$tmp/$1" 2>&1); rc=$?
  printf '%s\n' "$out" | grep -E '^(ok  |FAIL) ' | sed "s/^\(ok  \|FAIL\) /&skin $1: /"
  line=$(printf '%s\n' "$out" | grep -E '^blender: [0-9]+ passed, [0-9]+ failed$' | tail -n 1)
  if [ -z "$line" ]; then
    printf '%s\n' "$out" | tail -n 30
    echo "FAIL blender crashed on the $1 skin check (exit $rc)"; fail=$((fail + 1)); continue
  fi
  p=$(sed -E 's/^blender: ([0-9]+) passed.*/\1/' <<<"$line")
  f=$(sed -E 's/.*passed, ([0-9]+) failed$/\1/' <<<"$line")
  [ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
  pass=$((pass + p)); fail=$((fail + f))
done
finish
