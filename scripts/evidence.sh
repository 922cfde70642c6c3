#!/usr/bin/env bash
# The Context Graph's evidence (issue 4, item 7): `mimic eval retarget --json
# --method harmonic` (the Context Graph is the harmonic method's) on real
# clips with self-contact or near contact, onto targets whose body differs
# from the source's, for mimic / lbs / no_context (and the default skinned
# method without and with --contact); writes the JSON
# reports to out/evidence/ and the tables to docs/evidence.md.
#   scripts/evidence.sh [extra options for every mimic eval retarget]
# e.g. scripts/evidence.sh --w-spatial 20 (then docs/evidence.md is left
# alone and the table goes to out/evidence/evidence.md). About 5 minutes on
# 2 cores.
set -eu
cd "$(dirname "$0")/.."
mimic=build/mimic
out=out/evidence
models=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}
sx=.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
snout=$sx/snoutx10k.iqm
mrfixit=$models/IQM/mrfixit.iqm
bcn=$models/X/BCN_Epileptic.X
doc=docs/evidence.md
[ $# -gt 0 ] && doc=$out/evidence.md
mkdir -p "$out"
rm -f "$out"/*.json

prop="--target-proportions legs=1.2,arms=0.85"
infl="--target-inflate 0.03"
n=0
run() {   # name label source target clip-label [options...]
    local name=$1 label=$2 src=$3 tgt=$4 clip=$5
    shift 5
    n=$((n + 1))
    echo "[$n] $label, $clip" >&2
    local f=$out/$(printf %02d $n)_$name.json
    $mimic eval retarget "$src" "$tgt" --json --quiet --method harmonic --methods mimic,no_context,lbs "$@" |
        jq -c --arg pair "$label" --arg clip "$clip" --arg cmd "mimic eval retarget $src $tgt $*" \
            '. + {pair: $pair, clip_label: $clip, command: $cmd}' >"$f"
    # The default (skinned) method without and with its contact response.
    $mimic eval retarget "$src" "$tgt" --json --quiet --methods mimic "$@" >"$f.plain"
    $mimic eval retarget "$src" "$tgt" --json --quiet --methods mimic --contact "$@" >"$f.contact"
    jq -c --slurpfile p "$f.plain" --slurpfile c "$f.contact" \
        '. + {skinned: {plain: $p[0].methods.mimic, contact: $c[0].methods.mimic}}' "$f" >"$f.all"
    mv "$f.all" "$f"
    rm "$f.plain" "$f.contact"
}

for c in punch taunt pain; do
    a="--anim $sx/$c.md5anim.iqm"
    run sx_mrfixit_$c "snoutx10k → mrfixit" "$snout" "$mrfixit" "$c" $a "$@"
    run mrfixit_sx_$c "mrfixit → snoutx10k" "$mrfixit" "$snout" "$c" $a "$@"
    run sx_sxinfl_$c "snoutx10k → snoutx10k inflated 3%" "$snout" "$snout" "$c" $a $infl "$@"
    run mrfixit_mrfixitinfl_$c "mrfixit → mrfixit inflated 3%" "$mrfixit" "$mrfixit" "$c" $a $infl "$@"
    run sx_sxprop_$c "snoutx10k → snoutx10k legs 1.2 arms 0.85" "$snout" "$snout" "$c" $a $prop "$@"
    run mrfixit_sxprop_$c "mrfixit → snoutx10k legs 1.2 arms 0.85" "$mrfixit" "$snout" "$c" $a $prop "$@"
done
run bcn_bcninfl "BCN_Epileptic → BCN_Epileptic inflated 3%" "$bcn" "$bcn" Epileptisch $infl "$@"
run bcn_bcnprop "BCN_Epileptic → BCN_Epileptic legs 1.2 arms 0.85" "$bcn" "$bcn" Epileptisch $prop "$@"

# The table: penetration in points of % beyond the target's rest pose.
jq -rs --arg opts "$*" -f /dev/stdin "$out"/*.json >"$doc.tmp" <<'JQ'
def pct: . * 1000 | round / 10;
def pen($r): ((.penetration_mean - $r) * 100 * 100 | round) / 100;
def f2: . * 100 | round / 100;
def ref: if .reference_error == null then "–" else (.reference_error * 10000 | round / 100 | tostring) end;
def bars($r):
  (.methods.mimic | pen($r)) as $m | (.methods.no_context | pen($r)) as $b |
  (.methods.lbs | pen($r)) as $a |
  (if $a > 0.5 then (if $m <= $a / 2 and $m < $b then "holds" else "FAILS" end) else "n/a" end) as $ab |
  (if $m - $b <= 0.1 then "holds" else "FAILS" end) as $cg |
  (if .methods.mimic.jerk_ratio <= 1.15 then "holds" else "FAILS" end) as $j |
  "\($ab) / \($cg) / \($j)";
"Written by `scripts/evidence.sh\(if $opts == "" then "" else " " + $opts end)` from `mimic eval retarget --json` (reports in",
"out/evidence/; definitions below and in src/eval/metrics.h, src/eval/variants.h).",
"Penetration: mean over the evaluated frames of the share of vertices inside",
"non-adjacent parts, in points of % beyond the target's own rest pose (negative: less",
"than the rest pose). F1: contact F1. ref: mean distance to the reference animation in",
"% of the height, where an exact one exists (– otherwise). Bars: (1) where lbs",
"penetrates > 0.5 points, mimic ≤ half of lbs and < no_context; (2) mimic ≤",
"no_context + 0.1 points; (3) jerk (the mean third difference of the vertices over",
"the source's, `jerk_ratio`) of mimic ≤ 1.15.\n",
"| source → target | clip | source pen % | target rest pen % | pen mimic | pen lbs | pen no_context | F1 mimic | F1 lbs | F1 no_context | ref mimic | ref lbs | ref no_context | jerk mimic | jerk lbs | jerk no_context | bars (1) / (2) / (3) |",
"|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
(.[] | .target.rest_penetration as $r |
 "| \(.pair) | \(.clip_label) | \(.source.penetration_mean * 100 * 100 | round / 100) | \($r * 100 * 100 | round / 100) | \(.methods.mimic | pen($r)) | \(.methods.lbs | pen($r)) | \(.methods.no_context | pen($r)) | \(.methods.mimic.contact_f1 | f2) | \(.methods.lbs.contact_f1 | f2) | \(.methods.no_context.contact_f1 | f2) | \(.methods.mimic | ref) | \(.methods.lbs | ref) | \(.methods.no_context | ref) | \(.methods.mimic.jerk_ratio | f2) | \(.methods.lbs.jerk_ratio | f2) | \(.methods.no_context.jerk_ratio | f2) | \(bars($r)) |"),
"",
"The default (skinned) method on the same rows, without (`default`) and with its",
"contact response (`--contact`, a harmonic correction field pushing limbs out, smoothed",
"over the clip): `mimic eval retarget --methods mimic [--contact]`. Bars as above for",
"`--contact`, with `default` in place of no_context.\n",
"| source → target | clip | pen default | pen --contact | pen lbs | ref default | ref --contact | jerk default | jerk --contact | bars (1) / (2) / (3) |",
"|---|---|---|---|---|---|---|---|---|---|",
(.[] | .target.rest_penetration as $r | (.skinned.contact | pen($r)) as $m | (.skinned.plain | pen($r)) as $b |
 (.methods.lbs | pen($r)) as $a |
 "| \(.pair) | \(.clip_label) | \($b) | \($m) | \($a) | \(.skinned.plain | ref) | \(.skinned.contact | ref) | \(.skinned.plain.jerk_ratio | f2) | \(.skinned.contact.jerk_ratio | f2) | \(if $a > 0.5 then (if $m <= $a / 2 and $m < $b then "holds" else "FAILS" end) else "n/a" end) / \(if $m - $b <= 0.1 then "holds" else "FAILS" end) / \(if .skinned.contact.jerk_ratio <= 1.15 then "holds" else "FAILS" end) |"),
"",
"Joints scaled by the re-proportioning (`--target-proportions`, by name tokens through",
"mimic_joint_parts; src/eval/variants.h):\n",
([.[] | select(.target.scaled_joints) | {key: (.pair | split(" → ")[1]), value: (.target.scaled_joints | join(", "))}] |
 unique_by(.key)[] | "- \(.key): \(.value)")
JQ
# The table replaces what lies between the markers of $doc (the notes around
# it are written by hand), or starts $doc.
if [ -f "$doc" ] && grep -q '^<!-- table -->' "$doc"; then
    awk -v t="$doc.tmp" '/^<!-- table -->/ { print; while ((getline l < t) > 0) print l; skip = 1; next }
        /^<!-- \/table -->/ { skip = 0 } !skip' "$doc" >"$doc.new"
    rm "$doc.tmp"
else
    { echo '<!-- table -->'; cat "$doc.tmp"; echo '<!-- /table -->'; } >"$doc.new"
    rm "$doc.tmp"
fi
mv "$doc.new" "$doc"
echo "wrote $doc" >&2
