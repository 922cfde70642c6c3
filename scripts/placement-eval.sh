#!/usr/bin/env bash
# Joints placed in a mesh without any, against the truth (issue 13).
# mrfixit and snoutx10k share one 75-joint rig on different bodies: each is
# written as OBJ posed through its rig (`mimic convert --pose`: T-pose 0,
# A-pose 45,8, arms down 80), also turned to stand along +x and -z
# (`--out-up`), and the other character's joints are placed in it (`mimic
# joints`). Printed per case: the up axis found, the mean and largest distance of the body joints
# (fingers aside) to the rig's own joints posed the same way, % of height.
# Then snoutx10k's clips retargeted (`mimic retarget`, the default skinned
# method) onto the three upright mrfixit OBJs with the placed joints and with
# the true ones, and mrfixit driven by the same clips onto the snoutx10k
# OBJs: the mean and largest per-vertex distance between the two
# results (% of height), which bounds how far apart their errors can be, and
# each one's mean distance to the exact answer (the target's rig baked by
# the same clip, `mimic bake`) with their difference in points.
# Usage: scripts/placement-eval.sh [--supports] [--clips N|all] (default 3)
set -eu
cd "$(dirname "$0")/.."
dir=.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
snout=$dir/snoutx10k.iqm
mrfixit=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}/IQM/mrfixit.iqm
opts=() clips=3
while [ $# -gt 0 ]; do
  case "$1" in
    --supports) opts+=(--supports) ;;
    --clips) clips=$2; shift ;;
    *) echo "usage: $0 [--supports] [--clips N|all]" >&2; exit 1 ;;
  esac
  shift
done
tmp=$(mktemp -d /tmp/mimic-place-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
mimic=build/mimic

echo "| target | pose | up | placed from | up found | mean % | max % |"
echo "|---|---|---|---|---|---|---|"
for tgt in mrfixit snout; do
  if [ $tgt = mrfixit ]; then rig=$mrfixit; other=$snout; from=snoutx10k; else rig=$snout; other=$mrfixit; from=mrfixit; fi
  for pose in 0 45,8 80; do
    base=$tmp/$tgt-${pose/,/_}
    for up in z x -z; do
      obj=$base.$up.obj truth=$base.$up.true.json
      $mimic convert "$rig" "$obj" --pose "$pose" --out-up "$up" --quiet
      $mimic convert "$rig" "$truth" --pose "$pose" --out-up "$up" --quiet
      $mimic joints "$other" "$obj" -o "$base.$up.placed.json" --quiet "${opts[@]}"
      python3 - "$tgt" "$pose" "$up" "$from" "$obj" "$truth" "$base.$up.placed.json" <<'PY'
import json, math, sys
tgt, pose, up, frm, obj, truth, placed = sys.argv[1:8]
ax = {"z": 2, "x": 0, "-z": 2}[up]
vs = [float(l.split()[1 + ax]) for l in open(obj) if l.startswith("v ")]
h = max(vs) - min(vs)
T = {j["name"]: j["position"] for j in json.load(open(truth))["joints"]}
P = json.load(open(placed))
d = [math.dist(j["position"], T[j["name"]]) / h for j in P["joints"]
     if "inger" not in j["name"] and "humb" not in j["name"]]
print("| %s | %s | %s | %s | %s | %.2f | %.2f |" % (tgt, pose, up, frm, P["up"], 100 * sum(d) / len(d), 100 * max(d)))
PY
    done
  done
done

all=("$dir"/*.md5anim.iqm)
[ "$clips" = all ] || all=("${all[@]:0:$clips}")
echo
echo "| target | clip | target pose | frames | placed vs true joints: mean % | max % | error, placed joints % | error, true joints % | difference, points |"
echo "|---|---|---|---|---|---|---|---|---|"
for tgt in mrfixit snout; do
 if [ $tgt = mrfixit ]; then rig=$mrfixit; other=$snout; else rig=$snout; other=$mrfixit; fi
 for pose in 0 45,8 80; do
  base=$tmp/$tgt-${pose/,/_}
  for clip in "${all[@]}"; do
    name=$(basename "$clip" .md5anim.iqm)
    $mimic retarget "$other" "$base.z.obj" --anim "$clip" -o "$tmp/placed.pc2" --quiet \
      --target-joints "$base.z.placed.json" 2>/dev/null || continue  # 1-frame clips
    $mimic retarget "$other" "$base.z.obj" --anim "$clip" -o "$tmp/true.pc2" --quiet \
      --target-joints "$base.z.true.json"
    $mimic bake "$rig" --anim "$clip" -o "$tmp/exact.pc2" --quiet
    python3 - "$tgt" "$name" "$pose" "$base.z.obj" "$tmp/placed.pc2" "$tmp/true.pc2" "$tmp/exact.pc2" <<'PY'
import math, struct, sys
tgt, name, pose, obj, a, b, x = sys.argv[1:8]
zs = [float(l.split()[3]) for l in open(obj) if l.startswith("v ")]
h = max(zs) - min(zs)
def pc2(p):
    d = open(p, "rb").read()
    n, f = struct.unpack_from("<i", d, 16)[0], struct.unpack_from("<i", d, 28)[0]
    return n, f, struct.unpack_from("<%df" % (3 * n * f), d, 32)
n, f, A = pc2(a)
nb, fb, B = pc2(b)
nx, fx, X = pc2(x)
assert n == nb == nx and f == fb == fx, "vertex caches differ in size"
def d(P, Q):
    return [math.dist(P[3 * i:3 * i + 3], Q[3 * i:3 * i + 3]) / h for i in range(n * f)]
dist, ea, eb = d(A, B), d(A, X), d(B, X)
mean = lambda v: 100 * sum(v) / len(v)
print("| %s | %s | %s | %d | %.3f | %.2f | %.3f | %.3f | %+.3f |" % (tgt, name, pose, f, mean(dist), 100 * max(dist),
      mean(ea), mean(eb), mean(ea) - mean(eb)))
PY
  done
 done
done
