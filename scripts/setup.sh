#!/usr/bin/env bash
# Installs everything Atoll needs to build and test, idempotently:
# Debian packages (compiler side and the X/GL client libraries bpy needs headless)
# and a project virtual environment (.venv) with bpy, numpy<2 and pytest, and the packaging
# tools (scikit-build-core, build, auditwheel and a patchelf new enough for it: docs/install.md).
set -euo pipefail
cd "$(dirname "$0")/.."

DEBIAN_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopenvdb-dev libboost-iostreams-dev libopenexr-dev libembree-dev libglm-dev libtbb-dev
  pybind11-dev nlohmann-json3-dev libcli11-dev libgtest-dev libbenchmark-dev libpng-dev zlib1g-dev
  python3-venv patchelf zip
  clang libclang-rt-14-dev llvm clang-format
  libx11-6 libxrender1 libxxf86vm1 libxfixes3 libxi6 libxkbcommon0 libsm6 libice6 libgl1 libegl1 libgomp1
)

missing=()
for p in "${DEBIAN_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "atoll setup: installing Debian packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

VENV="${ATOLL_VENV:-.venv}"
BPY_SPEC="${ATOLL_BPY:-bpy==4.5.*}"
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
stamp="$VENV/.atoll-requirements"
PACKAGING=("scikit-build-core>=0.11,<2" "build>=1.2,<2" "auditwheel>=6.2,<7" "patchelf>=0.17.2,<0.18")
# Checks of the test command: the scene schema, the typed stubs of _atoll, the Python style.
CHECKS=("jsonschema>=4.17,<5" "pybind11-stubgen>=2.5,<3" "ruff>=0.8,<0.9")
want="$BPY_SPEC numpy<2 pytest ${CHECKS[*]} ${PACKAGING[*]}"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q "$BPY_SPEC" "numpy<2" pytest "${CHECKS[@]}" "${PACKAGING[@]}"
  echo "$want" > "$stamp"
fi
