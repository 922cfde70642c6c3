#!/usr/bin/env bash
# Cross-character accuracy over every snoutx10k clip of 2 frames or more:
# SOURCE's clip retargeted onto TARGET (the same rig, another body), against
# TARGET skinned by the same clip. Prints a markdown table per clip: mean and
# largest per-vertex distance to that reference (% of height), the jerk ratio
# and the bone-length deviation (%), for mimic (the options given) and for
# skinning with transferred weights (rigged sources only), then the means.
# The jerk ratio is the result's over the source's and, in brackets, over the
# exact answer's (jerk_ratio_reference: the exact answer's own ratio to the
# source is not 1). MIMIC_METHODS=mimic leaves the skinning baseline out.
# The re-* pairs are Red Eclipse's player characters, the male and female
# bodies on one rig, over their every clip of 2 frames or more: characters
# none of the defaults were tuned on (scripts/fetch-data.sh redeclipse).
# Usage: scripts/cross-clips.sh [snout-to-mrfixit|mrfixit-to-snout|re-male-to-female|re-female-to-male]
#          [--source-as rigged|sequence] [--target-as rigged|unrigged] [retarget options]
set -eu
cd "$(dirname "$0")/.."
dir=.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
snout=$dir/snoutx10k.iqm
mrfixit=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}/IQM/mrfixit.iqm
re=.cache/redeclipse/player
clips=("$dir"/*.md5anim.iqm)
case "${1:-snout-to-mrfixit}" in
  snout-to-mrfixit) src=$snout; tgt=$mrfixit ;;
  mrfixit-to-snout) src=$mrfixit; tgt=$snout ;;
  re-male-to-female|re-female-to-male)
    scripts/fetch-data.sh redeclipse
    male=$re/male/RE_Player_male.iqm; female=$re/female/RE_Player_female.iqm
    if [ "$1" = re-male-to-female ]; then src=$male; tgt=$female; else src=$female; tgt=$male; fi
    clips=("$re"/*.iqm) ;;
  *) echo "usage: $0 [snout-to-mrfixit|mrfixit-to-snout|re-male-to-female|re-female-to-male] [eval retarget options]" >&2
     exit 1 ;;
esac
[ $# -gt 0 ] && shift
tmp=$(mktemp -d /tmp/mimic-cross-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
echo "| clip | frames | mimic ref mean | mimic ref max | mimic jerk | mimic bone dev | lbs ref mean | lbs jerk |"
echo "|---|---|---|---|---|---|---|---|"
for clip in "${clips[@]}"; do
  name=$(basename "$(basename "$clip" .iqm)" .md5anim)
  # A clip of another rig (Red Eclipse's rocket clips add a joint) is left out.
  if ! build/mimic bake "$src" --anim "$clip" -o "$tmp/c.pc2" --quiet 2>"$tmp/bake.err"; then
    echo "cross-clips: $name left out: $(cat "$tmp/bake.err")" >&2
    continue
  fi
  frames=$(build/mimic info "$tmp/c.pc2" --json | sed -E 's/.*"frames":([0-9]+).*/\1/')
  [ "$frames" -ge 2 ] || continue
  build/mimic eval retarget "$src" "$tgt" --anim "$clip" --json --quiet --methods "${MIMIC_METHODS:-mimic,lbs}" "$@" \
    > "$tmp/$name.json"
  /usr/bin/env python3 - "$name" "$tmp/$name.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[2])); m = d["methods"]
f = lambda x: "%.2f" % (100 * x) if x is not None else "-"
g = lambda x: "%.3f" % x if x is not None else "-"
mi, lb = m["mimic"], m.get("lbs", {})
print("| %s | %d | %s | %s | %s (%s) | %s | %s | %s |" % (sys.argv[1], d["frames"], f(mi["reference_error"]),
      f(mi["reference_error_max"]), g(mi["jerk_ratio"]), g(mi.get("jerk_ratio_reference")), f(mi["bone_length_dev"]),
      f(lb.get("reference_error")), g(lb.get("jerk_ratio"))))
PY
done
/usr/bin/env python3 - "$tmp" <<'PY'
import glob, json, sys
rows = [json.load(open(p))["methods"] for p in sorted(glob.glob(sys.argv[1] + "/*.json"))]
mi = [r["mimic"] for r in rows]
mean = lambda k: sum(x[k] for x in mi) / len(mi)
# Jerk needs 4 frames: clips shorter have none.
jk = [x for x in mi if x.get("jerk_ratio") is not None]
jmean = sum(x["jerk_ratio"] for x in jk) / len(jk) if jk else float("nan")
print("\nmimic over %d clips: reference error mean %.3f%% (clips %.3f-%.3f), max %.2f%%; jerk ratio mean %.3f, "
      "max %.3f; over the exact answer's: max %.3f (%d clips of 4 frames or more)"
      % (len(mi), 100 * mean("reference_error"), 100 * min(x["reference_error"] for x in mi),
         100 * max(x["reference_error"] for x in mi), 100 * max(x["reference_error_max"] for x in mi),
         jmean, max([x["jerk_ratio"] for x in jk] or [float("nan")]),
         max([x.get("jerk_ratio_reference") or 0 for x in jk] or [0]), len(jk)))
lb = [r["lbs"] for r in rows if "lbs" in r]
if lb:
    print("lbs over %d clips: reference error mean %.3f%%" % (len(lb), 100 * sum(x["reference_error"] for x in lb) / len(lb)))
PY
