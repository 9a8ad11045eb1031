#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The main job: the W1 crowd (1024 instances of the built-in character) on the GPU path, with
# throughput and the GPU-vs-CPU check. Extra arguments go to `vkskin crowd`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
exec ./build/src/app/vkskin crowd "$@"
