#!/usr/bin/env bash
# Bake conformance against Blender 3.4 (run by tests/interop/run.sh):
#   tests/interop/conformance.sh TMPDIR
# Blender builds the test characters (conformance_build.py) and exports each
# to FBX, GLB and Collada; `mimic bake` and `mimic convert` turn each exported
# file, and the skinned test files of assimp-testmodels that Blender opens,
# into a PC2 and a rest OBJ; Blender then imports every file and compares its
# playback with them (conformance_check.py). The last line is
# "conformance: N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
tmp=$1
M=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}
B=(blender -b --factory-startup --python-exit-code 1)
mimic=${MIMIC:-build/mimic}
fail=0
if ! "${B[@]}" -P tests/interop/conformance_build.py -- "$tmp" >"$tmp/build.log" 2>&1; then
  tail -n 20 "$tmp/build.log"; echo "FAIL conformance_build.py"; fail=1
fi
# The skinned, animated files of assimp-testmodels (FBX, glTF2, Collada) that
# Blender 3.4 plays. Left out: Collada/library_animation_clips.dae (Blender's
# Collada importer merges its two clips into one action, so no clip of it
# plays alone) and Collada/box_nested_animation.dae (a Blender 2.7x export
# whose armature-object animation targets the bone node, Armature_Bone/
# transform: assimp and mimic apply it to the bone as the file says, Blender
# 3.4 plays it 0.71 H away). The others have no skin or no animation (FBX/
# spider.fbx: a 'skin' texture; glTF-Sample-Models: morph targets only).
models=(
  "$M/FBX/animation_with_skeleton.fbx"
  "$M/FBX/huesitos.fbx"
  "$M/glTF2/simple_skin/simple_skin.gltf"
)
list=$tmp/cases.txt
: >"$list"
for f in "$tmp"/*.fbx "$tmp"/*.glb "$tmp"/*.dae "${models[@]}"; do
  [ -f "$f" ] || continue
  b=$(basename "$f"); out=$tmp/out-$b
  mkdir -p "$out"
  if ! "$mimic" bake "$f" --out-up z --quiet -o "$out/anim.pc2" ||
     ! "$mimic" convert "$f" "$out/rest.obj" --out-up z; then
    echo "FAIL $b: mimic cannot bake it"; fail=$((fail + 1)); continue
  fi
  printf '%s\t%s\t%s\n' "$b" "$f" "$out" >>"$list"
done
out=$(timeout 600 "${B[@]}" -P tests/interop/conformance_check.py -- "$list" 2>&1); rc=$?
printf '%s\n' "$out" | grep -E '^(ok  |FAIL) '
line=$(printf '%s\n' "$out" | grep -E '^conformance: [0-9]+ passed, [0-9]+ failed$' | tail -n 1)
if [ -z "$line" ]; then
  printf '%s\n' "$out" | tail -n 30
  echo "conformance: 0 passed, $((fail + 1)) failed"; exit 1
fi
p=$(sed -E 's/^conformance: ([0-9]+) passed.*/\1/' <<<"$line")
f=$(sed -E 's/.*passed, ([0-9]+) failed$/\1/' <<<"$line")
[ "$rc" -ne 0 ] && [ "$f" -eq 0 ] && f=1
echo "conformance: $p passed, $((f + fail)) failed"
[ $((f + fail)) -eq 0 ]
