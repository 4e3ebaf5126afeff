#!/usr/bin/env bash
# Set up everything the project needs on a fresh Debian machine; safe to run twice.
# - Debian packages for headless rendering (EGL through Mesa, OSMesa) when missing
# - a virtual environment in .venv with the project installed (editable) with its testbed and dev extras
set -euo pipefail
cd "$(dirname "$0")/.."

need=()
for pkg in libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if ((${#need[@]})); then
  echo "setup: installing Debian packages: ${need[*]}"
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

PY=${PYTHON:-python3.11}
command -v "$PY" >/dev/null || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
stamp=.venv/.installed-$(sha1sum pyproject.toml | cut -c1-12)
if [ ! -f "$stamp" ]; then
  echo "setup: installing the project into .venv"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -e ".[testbed,dev]"
  rm -f .venv/.installed-* && touch "$stamp"
fi
