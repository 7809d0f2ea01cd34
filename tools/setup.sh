#!/bin/sh
# Installs the Debian bookworm packages stereocal needs, when they are missing.
# Idempotent: when every package is present it only runs dpkg-query (well under a second).
set -eu
PKGS="build-essential cmake ninja-build pkg-config
libopencv-dev libopencv-contrib-dev libceres-dev libeigen3-dev
libmrcal-dev mrcal python3-mrcal mrgingham libapriltag-dev
libgeographiclib-dev geographiclib-tools libyaml-cpp-dev nlohmann-json3-dev libcli11-dev catch2
python3-numpy python3-matplotlib python3-yaml python3-venv python3-lz4 python3-jsonschema python3-scipy
clang-format clang-tidy
slurm-wlm munge"
# clang-format and clang-tidy are for `make lint` (tools/lint.sh), which CI runs after the tests.
# slurm-wlm and munge: the nightly test's single-node Slurm cluster (tests/nightly/with_slurm.sh
# starts its own daemons; the packages' services are not needed).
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
else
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
fi

# Python venvs from PyPI (pinned). STEREOCAL_NO_VENV=1 skips them (a box without PyPI access; the
# bag and nightly commands then say what to run). Each venv is rebuilt only when its requirements
# file changed (a stamp holds the file's checksum), so a second run costs milliseconds.
if [ "${STEREOCAL_NO_VENV:-0}" != "1" ]; then
  root="$(cd "$(dirname "$0")/.." && pwd)"
  make_venv() {  # make_venv DIR REQUIREMENTS SYSTEM_SITE(yes|no) [CONSTRAINTS]
    dir="$1"; req="$2"; site="$3"; cons="${4:-}"
    want="$(cat "$req" $cons | sha256sum | cut -d' ' -f1)"
    if [ -x "$dir/bin/python" ] && [ "$(cat "$dir/.stamp" 2>/dev/null)" = "$want" ]; then
      echo "setup: $(basename "$dir") up to date"; return 0
    fi
    echo "setup: making $(basename "$dir") from $req"
    rm -rf "$dir"
    if [ "$site" = yes ]; then /usr/bin/python3 -m venv --system-site-packages "$dir"
    else /usr/bin/python3 -m venv "$dir"; fi
    if [ -n "$cons" ]; then
      "$dir/bin/pip" install -q --disable-pip-version-check -r "$req" -c "$cons"
    else
      "$dir/bin/pip" install -q --disable-pip-version-check -r "$req"
    fi
    echo "$want" > "$dir/.stamp"
  }
  make_venv "$root/.venv" "$root/tools/requirements.txt" yes "$root/tools/constraints.txt"
  make_venv "$root/.venv-workflow" "$root/tools/requirements-workflow.txt" no
  # The guard that matters: .venv must still import Debian's numpy (and mrcal through it).
  "$root/.venv/bin/python" -c "import numpy, sys; sys.exit(0 if numpy.__version__.startswith('1.24') else 1)" \
    || { echo "setup: .venv has a numpy other than Debian's 1.24" >&2; exit 2; }
fi
