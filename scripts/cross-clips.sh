#!/usr/bin/env bash
# Cross-character accuracy over every snoutx10k clip of 2 frames or more:
# SOURCE's clip retargeted onto TARGET (the same rig, another body), against
# TARGET skinned by the same clip. Prints a markdown table of the mean
# per-vertex distance to that reference and the bone-length deviation, % (of
# height / of length), for mimic and for skinning with transferred weights.
# Usage: scripts/cross-clips.sh [snout-to-mrfixit|mrfixit-to-snout]
set -eu
cd "$(dirname "$0")/.."
dir=.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
snout=$dir/snoutx10k.iqm
mrfixit=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}/IQM/mrfixit.iqm
case "${1:-snout-to-mrfixit}" in
  snout-to-mrfixit) src=$snout; tgt=$mrfixit ;;
  mrfixit-to-snout) src=$mrfixit; tgt=$snout ;;
  *) echo "usage: $0 [snout-to-mrfixit|mrfixit-to-snout]" >&2; exit 1 ;;
esac
echo "| clip | frames | mimic reference error | mimic bone dev | lbs reference error | lbs bone dev |"
echo "|---|---|---|---|---|---|"
for clip in "$dir"/*.md5anim.iqm; do
  name=$(basename "$clip" .md5anim.iqm)
  frames=$(build/mimic bake "$src" --anim "$clip" -o /tmp/mimic-cross-$$.pc2 --quiet && \
           build/mimic info /tmp/mimic-cross-$$.pc2 --json | sed -E 's/.*"frames":([0-9]+).*/\1/')
  [ "$frames" -ge 2 ] || continue
  build/mimic eval retarget "$src" "$tgt" --anim "$clip" --json --quiet | /usr/bin/env python3 -c '
import json, sys
d = json.load(sys.stdin); m = d["methods"]
f = lambda x: "%.2f" % (100 * x) if x is not None else "-"
print("| %s | %d | %s | %s | %s | %s |" % (sys.argv[1], d["frames"], f(m["mimic"]["reference_error"]),
      f(m["mimic"]["bone_length_dev"]), f(m["lbs"]["reference_error"]), f(m["lbs"]["bone_length_dev"])))' "$name"
done
rm -f /tmp/mimic-cross-$$.pc2
