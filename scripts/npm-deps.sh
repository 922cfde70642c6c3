#!/usr/bin/env bash
# Installs the Node packages of package-lock.json (glTF validator, three.js,
# playwright-core) into node_modules when it is missing or older than the
# lock file. Installs Debian's nodejs and npm first when there is no node.
set -eu
cd "$(dirname "$0")/.."
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  echo "mimic: installing Debian packages: nodejs npm" >&2
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get update -q >&2
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=600 install -y -q \
    --no-install-recommends nodejs npm >&2
fi
# npm ci rewrites node_modules/.package-lock.json, so its age tells when the
# last install ran.
stamp=node_modules/.package-lock.json
if [ -f "$stamp" ] && [ ! package-lock.json -nt "$stamp" ]; then exit 0; fi
npm ci --no-audit --no-fund >&2
