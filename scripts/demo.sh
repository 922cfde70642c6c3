#!/usr/bin/env bash
# make demo: retarget real clips, write the outputs, a contact sheet, an error
# heat map and a browser viewer, and print where they are.
set -eu
cd "$(dirname "$0")/.."
mimic=build/mimic
out=out/demo
models=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}
cube2=.cache/cube2/usr/share/games/cube2/packages/models
bcn=$models/X/BCN_Epileptic.X
mrfixit=$models/IQM/mrfixit.iqm
snout=$cube2/snoutx10k/snoutx10k.iqm
punch=$cube2/snoutx10k/punch.md5anim.iqm
mkdir -p "$out"

echo "== what the characters hold"
$mimic info "$bcn" | head -9
$mimic info "$mrfixit" | head -9

echo "== the paper's Table 1 on BCN_Epileptic, its harmonic method (target = source; % of height)"
$mimic eval self "$bcn" --method harmonic --quiet | tee "$out/bcn_self.txt"

echo "== BCN_Epileptic onto itself (bake, retarget, error heat map)"
$mimic bake "$bcn" -o "$out/bcn_source.pc2" --quiet
$mimic retarget "$bcn" "$bcn" -o "$out/bcn_self.pc2" --quiet
$mimic render --mesh "$bcn" --anim "$out/bcn_self.pc2" --reference "$out/bcn_source.pc2" \
  --color error --max 1% --sheet 6 --view front -o "$out/bcn_self_error.png" --quiet

echo "== BCN_Epileptic's clip onto the MakeHuman body (joints: data/human.joints.json)"
human=$models/Collada/human.zae
$mimic retarget "$bcn" "$human" --target-joints data/human.joints.json -o "$out/bcn_human.pc2" \
  --json --quiet > "$out/bcn_human.json"
$mimic retarget "$bcn" "$human" --target-joints data/human.joints.json -o "$out/bcn_human.glb" --quiet
$mimic render --mesh "$human" --anim "$out/bcn_human.pc2" --source-mesh "$bcn" \
  --source-anim "$out/bcn_source.pc2" --sheet 6 --view front -o "$out/bcn_human_sheet.png" --quiet
rm -rf "$out/viewer_human"
$mimic view --mesh "$human" --anim "$out/bcn_human.pc2" --source-mesh "$bcn" \
  --source-anim "$out/bcn_source.pc2" -o "$out/viewer_human" --quiet

echo "== snoutx10k's punch onto mrfixit (another body, the same rig)"
$mimic bake "$snout" --anim "$punch" -o "$out/punch_source.pc2" --quiet
$mimic retarget "$snout" "$mrfixit" --anim "$punch" -o "$out/punch_mrfixit.pc2" --json --quiet \
  > "$out/punch_mrfixit.json"
$mimic retarget "$snout" "$mrfixit" --anim "$punch" -o "$out/punch_mrfixit.glb" --quiet
$mimic render --mesh "$mrfixit" --anim "$out/punch_mrfixit.pc2" --source-mesh "$snout" \
  --source-anim "$out/punch_source.pc2" --sheet 6 --view side -o "$out/punch_sheet.png" --quiet
rm -rf "$out/viewer"
$mimic view --mesh "$mrfixit" --anim "$out/punch_mrfixit.pc2" --source-mesh "$snout" \
  --source-anim "$out/punch_source.pc2" -o "$out/viewer" --quiet

mean=$(awk '/Epileptisch/ {print $9}' "$out/bcn_self.txt")
ms=$(sed -E 's/.*"frame_ms":([0-9.]+).*/\1/' "$out/bcn_human.json")
echo
echo "wrote:"
for f in bcn_self.pc2 bcn_self_error.png bcn_human.pc2 bcn_human.glb bcn_human_sheet.png \
    viewer_human/index.html punch_mrfixit.pc2 punch_mrfixit.glb punch_sheet.png viewer/index.html; do
  echo "  $out/$f"
done
printf 'summary: BCN self-retarget mean error %s%% of height; onto the MakeHuman body (57,592 vertices) %.1f ms/frame\n' \
  "$mean" "$ms"
