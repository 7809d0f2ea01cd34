#!/bin/sh
# Installs the Debian bookworm packages stereocal needs, when they are missing.
# Idempotent: when every package is present it only runs dpkg-query (well under a second).
set -eu
PKGS="build-essential cmake ninja-build pkg-config
libopencv-dev libopencv-contrib-dev libceres-dev libeigen3-dev
libmrcal-dev mrcal python3-mrcal mrgingham libapriltag-dev
libgeographiclib-dev geographiclib-tools libyaml-cpp-dev nlohmann-json3-dev libcli11-dev catch2
python3-numpy python3-matplotlib python3-venv"
# The browser test needs Chromium; STEREOCAL_NO_BROWSER=1 skips it (e.g. on a build-only box).
if [ "${STEREOCAL_NO_BROWSER:-0}" != "1" ]; then PKGS="$PKGS chromium"; fi

missing=""
for p in $PKGS; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing="$missing $p"
  fi
done
if [ -z "$missing" ]; then
  echo "setup: all packages present"
  exit 0
fi
echo "setup: installing:$missing"
SUDO=""
if [ "$(id -u)" != "0" ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "setup: missing packages and not root (no sudo): $missing" >&2; exit 2; fi
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
# shellcheck disable=SC2086
$SUDO apt-get install -y -qq --no-install-recommends $missing
