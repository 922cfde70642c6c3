#!/usr/bin/env bash
# Installs the Debian packages mimic needs that are missing, and says which.
# Usage: scripts/deps.sh build|test|interop|demo|fuzz|slurm. The Makefile and .ci/run
# both call it. Needs root (or sudo) only when something is missing.
set -eu
profile=${1:-build}
build="gcc make pkg-config libassimp-dev liblapacke-dev libopenblas-dev libcjson-dev libpng-dev libembree-dev libsuitesparse-dev nettle-dev libmeshoptimizer-dev"
data="assimp-testmodels dpkg-dev"
interop="blender python3-numpy"
browser="chromium nodejs npm"
# clang-14 brings the libFuzzer runtime (libclang-rt-14-dev) with it.
fuzz="clang clang-14 libclang-rt-14-dev"
# make test-slurm: a single-node Slurm started locally (slurmctld, slurmd, munge).
slurm="slurmctld slurmd slurm-client munge"
case "$profile" in
  build) want="$build" ;;
  demo) want="$build $data" ;;
  interop) want="$build $data $interop" ;;
  test) want="$build $data $interop $browser" ;;
  fuzz) want="$build $fuzz" ;;
  slurm) want="$build $data $slurm" ;;
  *) echo "deps.sh: unknown profile '$profile'" >&2; exit 1 ;;
esac
missing=""
for p in $want; do
  # node may come from elsewhere; only install Debian's when there is none.
  if [ "$p" = nodejs ] && command -v node >/dev/null; then continue; fi
  if [ "$p" = npm ] && command -v npm >/dev/null; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
echo "mimic: installing Debian packages:$missing" >&2
sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
$sudo apt-get update -q >&2
# --no-install-recommends keeps Blender and Chromium from pulling in desktops.
$sudo env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -q \
  --no-install-recommends $missing >&2
