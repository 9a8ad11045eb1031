#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Installs the Debian 12 packages vkskin needs (as root), only when some are missing.
set -euo pipefail
packages=(
  cmake g++ make pkg-config
  libglm-dev nlohmann-json3-dev libstb-dev libcli11-dev
  libvulkan-dev mesa-vulkan-drivers vulkan-validationlayers vulkan-tools glslang-tools spirv-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
  libdraco-dev libmeshoptimizer-dev draco gltfpack
  parallel  # examples/parallel_bake.sh (the bake tests run it)
  doxygen  # scripts/docs.sh (the API reference)
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module (python/, docs/python.md)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The Khronos glTF Validator (npm gltf-validator, pinned in tools/package.json + package-lock.json)
# into tools/node_modules, for the bake tests. Node.js and npm from Debian only when missing.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
if [ ! -f "$root/tools/node_modules/gltf-validator/package.json" ]; then
  if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "setup: installing nodejs npm"
    sudo_cmd=""
    [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
    $sudo_cmd apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends nodejs npm
  fi
  echo "setup: installing gltf-validator into tools/node_modules"
  (cd "$root/tools" && npm ci --no-audit --no-fund --loglevel=error)
fi
