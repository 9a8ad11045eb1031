#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Configures and builds vkskin (Release) into build/. Extra arguments go to cmake's configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
# ccache (when installed) keys paths relative to the checkout, so every clone and worktree,
# and the add_subdirectory consumer build of scripts/test_package.sh, share its entries.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
bash scripts/setup.sh
# ccache, where installed, makes rebuilds and extra worktrees cheap; the build does not need it.
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "$@" > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" >> build.log 2>&1 || { tail -n 60 build.log; exit 1; }
