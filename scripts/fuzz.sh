#!/bin/sh
# SPDX-License-Identifier: MIT
# Builds a libFuzzer target with clang (ASan + UBSan) and runs it for N seconds.
#   scripts/fuzz.sh [SECONDS=60] [JOBS=1] [TARGET=import|scene|merge]
# TARGET scene fuzzes the scene parser (SPEC 10) with data/scenes and the oracle scene as seeds,
# its corpus in build-fuzz/corpus-scene; TARGET merge fuzzes merge's shard files (SPEC 11), seeded
# with genuine shards the target writes itself, corpus in build-fuzz/corpus-merge; the rest of this
# comment is about the importer target.
# Seeds: tests/io/corpus (hand-made valid and malformed files, strict_* among them: offsets near
# 2^32/2^64, zero lengths, aliased buffers, huge counts, meshopt/Draco extension JSON) and the
# small sample models; fuzz/gltf.dict holds the glTF property names. The growing corpus is kept in
# build-fuzz/corpus. Crashes land in build-fuzz/artifacts/; copy each
# one into tests/io/corpus/crashers/ (the tests load every file there) and fix it.
# SRC may point at another source tree (default: the repository this script is in).
set -eu
SECONDS_TO_RUN=${1:-60}
JOBS=${2:-1}
TARGET=${3:-import}
case "$TARGET" in import|scene|merge) ;; *) echo "error: fuzz.sh: TARGET: '$TARGET' is not import, scene or merge" >&2; exit 1 ;; esac
ROOT=$(cd "$(dirname "$0")/.." && pwd)
SRC=${SRC:-$ROOT}
BUILD=${BUILD:-$ROOT/build-fuzz}
CLANG=${CLANG:-clang++-14}
command -v "$CLANG" >/dev/null 2>&1 || CLANG=clang++
cmake -S "$SRC" -B "$BUILD" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER="$CLANG" \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined,fuzzer-no-link -fno-omit-frame-pointer" \
  -DVKSKIN_FUZZ=ON -DVKSKIN_GPU=OFF -DVKSKIN_TESTS=OFF -DVKSKIN_BENCH=OFF >/dev/null
cmake --build "$BUILD" -j"$(nproc)" --target "vkskin_fuzz_$TARGET"
if [ "$TARGET" = scene ]; then
  mkdir -p "$BUILD/corpus-scene" "$BUILD/seeds-scene" "$BUILD/artifacts"
  cp "$ROOT"/data/scenes/*.json "$ROOT"/data/oracle/scenes/*.json "$BUILD/seeds-scene/"
  cd "$BUILD"
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
    "$BUILD/fuzz/vkskin_fuzz_scene" "$BUILD/corpus-scene" "$BUILD/seeds-scene" -max_len=16384 -rss_limit_mb=4096 \
    -timeout=20 -max_total_time="$SECONDS_TO_RUN" -artifact_prefix="$BUILD/artifacts/scene-" -print_final_stats=1
  exit $?
fi
if [ "$TARGET" = merge ]; then
  mkdir -p "$BUILD/corpus-merge" "$BUILD/seeds-merge" "$BUILD/artifacts"
  VKSKIN_FUZZ_WRITE_SEEDS="$BUILD/seeds-merge" "$BUILD/fuzz/vkskin_fuzz_merge"
  cd "$BUILD"
  PARALLEL=""
  [ "$JOBS" -gt 1 ] && PARALLEL="-jobs=$JOBS -workers=$JOBS"
  # shellcheck disable=SC2086
  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
    "$BUILD/fuzz/vkskin_fuzz_merge" "$BUILD/corpus-merge" "$BUILD/seeds-merge" -max_len=65536 -dict="$ROOT/fuzz/gltf.dict" \
    -rss_limit_mb=2048 -timeout=10 -max_total_time="$SECONDS_TO_RUN" $PARALLEL -artifact_prefix="$BUILD/artifacts/merge-" \
    -print_final_stats=1
  exit $?
fi
mkdir -p "$BUILD/corpus" "$BUILD/seeds" "$BUILD/artifacts"
for f in "$ROOT"/tests/io/corpus/*.gl* "$ROOT"/tests/io/corpus/*.bvh "$ROOT"/data/models/*.gl*; do
  [ -f "$f" ] && [ "$(wc -c <"$f")" -le 65536 ] && cp "$f" "$BUILD/seeds/"
done
head -c 60000 "$ROOT/data/models/test_freebvh.bvh" >"$BUILD/seeds/test_freebvh_head.bvh"
cp "$ROOT"/tests/io/corpus/crashers/* "$BUILD/seeds/" 2>/dev/null || true
PARALLEL=""
[ "$JOBS" -gt 1 ] && PARALLEL="-jobs=$JOBS -workers=$JOBS"
cd "$BUILD"  # libFuzzer writes fuzz-N.log files into the working directory with -jobs
# shellcheck disable=SC2086
UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
  "$BUILD/fuzz/vkskin_fuzz_import" "$BUILD/corpus" "$BUILD/seeds" -max_len=65536 -dict="$ROOT/fuzz/gltf.dict" -rss_limit_mb=2048 -timeout=10 \
  -max_total_time="$SECONDS_TO_RUN" $PARALLEL -artifact_prefix="$BUILD/artifacts/" -print_final_stats=1
