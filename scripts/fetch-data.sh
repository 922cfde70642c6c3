#!/usr/bin/env bash
# Fetches package data used by tests, the demo and the benchmark into .cache/
# (git-ignored): cube2-data is downloaded (not installed) and unpacked.
set -eu
cd "$(dirname "$0")/.."
cache=.cache
models=$cache/cube2/usr/share/games/cube2/packages/models
if [ ! -f "$models/snoutx10k/snoutx10k.iqm" ]; then
  mkdir -p "$cache"
  echo "mimic: fetching cube2-data into $cache/ (once)" >&2
  (cd "$cache" && rm -f cube2-data_*.deb && apt-get download cube2-data >&2) || {
    apt-get update -q >&2 && (cd "$cache" && apt-get download cube2-data >&2); }
  rm -rf "$cache/cube2.tmp" && mkdir -p "$cache/cube2.tmp"
  dpkg-deb -x "$cache"/cube2-data_*.deb "$cache/cube2.tmp"
  keep="$cache/cube2.tmp/usr/share/games/cube2/packages/models"
  # Keep only the two characters the project uses; the rest is 900 MB of maps.
  mkdir -p "$cache/cube2.keep/usr/share/games/cube2/packages/models"
  for m in snoutx10k mrfixit; do [ -d "$keep/$m" ] && cp -r "$keep/$m" "$cache/cube2.keep/usr/share/games/cube2/packages/models/"; done
  rm -rf "$cache/cube2" "$cache/cube2.tmp" "$cache"/cube2-data_*.deb
  mv "$cache/cube2.keep" "$cache/cube2"
fi
