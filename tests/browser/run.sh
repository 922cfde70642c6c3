#!/usr/bin/env bash
# Browser test of `mimic view` (tests/browser/browser_test.mjs): builds a view
# folder of an animated character, loads it in headless Chromium (from
# file:// and over --serve) and compares a frame's silhouette with
# `mimic render`. Needs /usr/bin/chromium (scripts/deps.sh test) and
# node_modules/playwright-core and node_modules/three (scripts/npm-deps.sh;
# `mimic view` joins three into the folder). MIMIC overrides the
# binary (default build/mimic). Last line: "browser: N passed, N failed".
set -u
cd "$(dirname "$0")/../.."
mimic=${MIMIC:-build/mimic}
model=${MIMIC_ASSIMP_MODELS:-/usr/share/assimp/models}
fail() { echo "browser: $*"; echo "browser: 0 passed, 1 failed"; exit 1; }
[ -x /usr/bin/chromium ] || fail "/usr/bin/chromium missing (scripts/deps.sh test installs it)"
[ -f node_modules/playwright-core/package.json ] || fail "node_modules/playwright-core missing (run scripts/npm-deps.sh)"
[ -x "$mimic" ] || fail "$mimic missing (run make)"
tmp=$(mktemp -d /tmp/mimic-browser-XXXXXX)
server=""
cleanup() { [ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
md2=$model/MD2
# Faerie (source, left) and Sydney (target, right), all frames of both.
args=(--source-mesh "$md2/faerie.md2" --source-anim "$md2/faerie.md2"
      --mesh "$md2/sydney.md2" --anim "$md2/sydney.md2" --size 200x240)
frame=37
"$mimic" view "${args[@]}" --quiet -o "$tmp/view" || fail "mimic view failed"
"$mimic" render "${args[@]}" --view front --frame $frame --quiet -o "$tmp/frame.png" || fail "mimic render failed"
"$mimic" view "${args[@]}" --quiet -o "$tmp/served" --serve --port 0 >"$tmp/serve.log" 2>&1 &
server=$!
url=""
for _ in $(seq 50); do
  url=$(grep -o 'http://127\.0\.0\.1:[0-9]*/' "$tmp/serve.log" | head -n 1)
  [ -n "$url" ] && break
  sleep 0.1
done
[ -n "$url" ] || { cat "$tmp/serve.log"; fail "mimic view --serve printed no URL"; }
# Sydney turned to stand along -x (up detected from the mesh) against Sydney
# upright: the page's cameras turn with the up direction.
"$mimic" convert "$md2/sydney.md2" "$tmp/upright.obj" || fail "mimic convert failed"
"$mimic" convert "$md2/sydney.md2" "$tmp/turned.obj" --out-up -x || fail "mimic convert --out-up -x failed"
"$mimic" render --mesh "$tmp/upright.obj" --size 200x240 --view front --quiet -o "$tmp/upright.png" || fail "mimic render failed"
"$mimic" view --mesh "$tmp/turned.obj" --size 200x240 --quiet -o "$tmp/turned" || fail "mimic view failed"
node tests/browser/browser_test.mjs "$tmp/view" "$tmp/frame.png" $frame "$url" "$tmp/turned" "$tmp/upright.png"
