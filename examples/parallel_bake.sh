#!/bin/bash
# SPDX-License-Identifier: MIT
# Bake a scene on one machine with GNU parallel: SHARDS shards (default: one per core), JOBS at
# a time, then merged into MERGED. VKSKIN, SCENE, OUT and FRAMES (optional, A:B) as in
# slurm_bake.sbatch.
set -euo pipefail

VKSKIN=${VKSKIN:-vkskin}
SCENE=${SCENE:-data/scenes/plaza.json}
OUT=${OUT:-bake_shards}
MERGED=${MERGED:-baked.glb}
SHARDS=${SHARDS:-$(nproc)}
JOBS=${JOBS:-$(nproc)}
export VKSKIN SCENE OUT SHARDS FRAMES

mkdir -p "$OUT"
# --halt now,fail=1: the first failed shard stops the rest, and the script fails.
seq 0 $((SHARDS - 1)) | parallel --will-cite --halt now,fail=1 -j "$JOBS" \
  '"$VKSKIN" bake "$SCENE" ${FRAMES:+--frames "$FRAMES"} --shard {}/"$SHARDS" --out "$OUT/shard_{}.glb"'
"$VKSKIN" merge "$OUT"/shard_*.glb --out "$MERGED"
