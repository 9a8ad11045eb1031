#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The whole test suite: build, every ctest test (GPU tests run on lavapipe with the Khronos
# validation layer, whose messages fail them), then the CPU tests again under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache (when installed) keys paths relative to the checkout, so every clone and worktree,
# and the add_subdirectory consumer build of scripts/test_package.sh, share its entries.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
bash scripts/build.sh
echo "== tests (Release, GPU tests on the Vulkan device with validation)"
ctest --test-dir build --output-on-failure -j2 --timeout 600
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
bash scripts/test_package.sh "${launcher[@]}"
echo "== CPU tests under AddressSanitizer + UndefinedBehaviorSanitizer"
cmake -S . -B build-asan "${launcher[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DVKSKIN_GPU=OFF -DVKSKIN_BENCH=OFF \
  -DVKSKIN_SANITIZE=ON > build-asan.log 2>&1 || { cat build-asan.log; exit 1; }
cmake --build build-asan -j"$(nproc)" >> build-asan.log 2>&1 || { tail -n 60 build-asan.log; exit 1; }
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j2 -L cpu --timeout 600
