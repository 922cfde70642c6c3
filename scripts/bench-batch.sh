#!/usr/bin/env bash
# mimic batch's wall time on the 20-clip library of make test-slurm
# (snoutx10k's first 20 clips onto an unrigged OBJ + joints copy of
# mrfixit): --jobs 1 and 2, each with an empty cache (cold) and again with
# the cache filled (--force: every job rerun, the weights read). One
# "bench batch" line per run.
set -eu
cd "$(dirname "$0")/.."
mimic=$PWD/build/mimic
clips=$PWD/.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
T=$(mktemp -d /tmp/mimic-bench-batch-XXXXXX)
trap 'rm -rf "$T"' EXIT
"$mimic" convert /usr/share/assimp/models/IQM/mrfixit.iqm "$T/mrfixit.obj"
"$mimic" convert /usr/share/assimp/models/IQM/mrfixit.iqm "$T/mrfixit.joints.json"
{ echo "source,anim,target,target_joints,output"
  ls "$clips"/*.md5anim.iqm | head -n 20 | while read -r f; do
    echo "$clips/snoutx10k.iqm,$f,mrfixit.obj,mrfixit.joints.json,out/$(basename "$f" .md5anim.iqm).pc2"
  done; } > "$T/lib.csv"
for jobs in 1 2; do
  rm -rf "$T/cache" "$T/out"
  for cache in cold hit; do
    t0=$(date +%s.%N)
    "$mimic" batch "$T/lib.csv" --jobs "$jobs" --cache "$T/cache" --force --json --quiet > "$T/run.json"
    t1=$(date +%s.%N)
    python3 - "$T/run.json" "$jobs" "$cache" "$t0" "$t1" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
calib = sum(r.get("calib_s", 0) for r in d["results"])
print("bench batch jobs=%s cache=%s clips=%d frames=%d calibrations=%d cache_hits=%d cache_misses=%d calib_s=%.3f wall_s=%.2f"
      % (sys.argv[2], sys.argv[3], d["done"], d["frames"], d["calibrations"], d["cache_hits"],
         d["cache_misses"], calib, float(sys.argv[5]) - float(sys.argv[4])))
PY
  done
done
