#!/usr/bin/env bash
# Automatic skin weights (mimic_auto_skin) against the artist's, over every
# snoutx10k clip (33, same rig as mrfixit) on both cube2 characters, plus
# mrfixit's own 'idle': linear blend skinning with each set of weights driven
# by the same clip, mean and max distance over frames and welded vertices, %
# of the height (`mimic eval skin`). Prints a markdown table, then the pooled
# rows. `scripts/autoskin-eval.sh redeclipse` does the same for Red Eclipse's
# player characters (male and female on one rig, their 59 clips on it; the
# rocket clips add a joint), characters no default was tuned on (fetched by
# scripts/fetch-data.sh redeclipse). Extra arguments go to `mimic eval skin`
# (e.g. --heat 3).
set -eu
cd "$(dirname "$0")/.."
dir=.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
snout=$dir/snoutx10k.iqm
mrfixit=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}/IQM/mrfixit.iqm
anims=()
if [ "${1:-}" = redeclipse ]; then
  shift
  scripts/fetch-data.sh redeclipse
  re=.cache/redeclipse/player
  mrfixit=$re/male/RE_Player_male.iqm; snout=$re/female/RE_Player_female.iqm
  for clip in "$re"/*.iqm; do case $clip in */rocket_*) ;; *) anims+=(--anim "$clip") ;; esac; done
else
  for clip in "$dir"/*.md5anim.iqm; do anims+=(--anim "$clip"); done
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
build/mimic eval skin "$mrfixit" "${anims[@]}" --json "$@" > "$out/mrfixit.json"
build/mimic eval skin "$snout" "${anims[@]}" --json "$@" > "$out/snout.json"
/usr/bin/env python3 - "$out/mrfixit.json" "$out/snout.json" "$(basename "$mrfixit" .iqm)" "$(basename "$snout" .iqm)" <<'PY'
import json, sys
m, s = (json.load(open(p)) for p in sys.argv[1:3])
a, b = sys.argv[3:5]
sc = {c["name"]: c for c in s["clips"]}
f = lambda x: "%.3f" % (100 * x)
print("| clip | frames | %s mean | %s max | %s mean | %s max |" % (a, a, b, b))
print("|---|---|---|---|---|---|")
for c in m["clips"]:
    o = sc.get(c["name"])
    print("| %s | %d | %s | %s | %s | %s |" % (c["name"], c["frames"], f(c["mean"]), f(c["max"]),
          f(o["mean"]) if o else "-", f(o["max"]) if o else "-"))
print("| all | | %s | %s | %s | %s |" % (f(m["mean"]), f(m["max"]), f(s["mean"]), f(s["max"])))
print("weights in %.3f s (%s, %d welded vertices), %.3f s (%s, %d)" %
      (m["skin_s"], a, m["vertices"], s["skin_s"], b, s["vertices"]))
PY
