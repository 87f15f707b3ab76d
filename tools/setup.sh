#!/usr/bin/env bash
# Set up the playground on a fresh machine: EGL + Mesa (system), a virtual environment, the package.
#   bash tools/setup.sh          # the package and its runtime dependencies
#   bash tools/setup.sh --test   # ... plus the test extras (pytest, pyrender)
# Safe to re-run: it only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

extras=""
[ "${1:-}" = "--test" ] && extras="[test]"

# System libraries: the EGL loader and Mesa's EGL + software rasteriser (llvmpipe); bubblewrap,
# the sandbox the checker runs student code in.
pkgs="libegl1 libegl-mesa0 libgl1-mesa-dri bubblewrap"
if command -v dpkg-query >/dev/null 2>&1; then
    missing=""
    for p in $pkgs; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing="$missing $p"
    done
    if [ -n "$missing" ]; then
        echo "setup: installing system packages:$missing"
        if [ "$(id -u)" = 0 ]; then sudo=""; else sudo="sudo"; fi
        $sudo apt-get update -qq
        DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends $missing
    fi
else
    echo "setup: not a Debian-like system; make sure EGL and Mesa (or a GPU driver with EGL) are installed"
fi

py="${PYTHON:-python3}"
"$py" - <<'PY' || { echo "setup: Python 3.10 to 3.13 is required (set PYTHON=...)"; exit 1; }
import sys
sys.exit(0 if (3, 10) <= sys.version_info[:2] <= (3, 13) else 1)
PY
[ -x .venv/bin/python ] || "$py" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check -e ".${extras}"
echo "setup: ready ($(.venv/bin/python --version), .venv)"
