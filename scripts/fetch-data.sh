#!/usr/bin/env bash
# Fetches package data used by tests, the demo and the benchmark into .cache/
# (git-ignored): cube2-data is downloaded (not installed) and unpacked.
# `scripts/fetch-data.sh redeclipse` also fetches Red Eclipse's player
# characters (redeclipse-data, an 862 MB download, of which the 62 IQM files
# of actors/player are kept: the male and female bodies on one rig and
# their clips) for scripts/cross-clips.sh; nothing else needs them.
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

if [ "${1:-}" = redeclipse ] && [ ! -f "$cache/redeclipse/player/male/RE_Player_male.iqm" ]; then
  mkdir -p "$cache"
  echo "mimic: fetching redeclipse-data's player characters into $cache/redeclipse/ (once)" >&2
  (cd "$cache" && rm -f redeclipse-data_*.deb && apt-get download redeclipse-data >&2) || {
    apt-get update -q >&2 && (cd "$cache" && apt-get download redeclipse-data >&2); }
  rm -rf "$cache/redeclipse.tmp" && mkdir -p "$cache/redeclipse.tmp"
  dpkg-deb --fsys-tarfile "$cache"/redeclipse-data_*.deb |
    tar -x -C "$cache/redeclipse.tmp" --wildcards './usr/share/games/redeclipse/data/actors/player/*.iqm'
  rm -rf "$cache/redeclipse" && mkdir -p "$cache/redeclipse"
  mv "$cache/redeclipse.tmp/usr/share/games/redeclipse/data/actors/player" "$cache/redeclipse/player"
  rm -rf "$cache/redeclipse.tmp" "$cache"/redeclipse-data_*.deb
fi
