#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Regenerates the pictures the README and docs/ show (docs/*.png) with `vkskin snapshot`. The bytes depend
# only on the input and the Vulkan driver (lavapipe here), so a rerun on the same platform leaves
# git clean.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
vkskin=./build/src/app/vkskin
mkdir -p docs
"$vkskin" snapshot data/models/Fox.glb --clip Run --time 0.30 --out docs/fox_run.png
"$vkskin" snapshot data/models/CesiumMan.glb --time 0.70 --size 640x720 --out docs/cesium_man.png
"$vkskin" snapshot data/scenes/plaza.json --frame 90 --out docs/plaza.png
echo "snapshots: docs/fox_run.png docs/cesium_man.png docs/plaza.png"
