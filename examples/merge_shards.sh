#!/bin/bash
# SPDX-License-Identifier: MIT
# Joins the shards of one bake (any order) into the file the unsharded bake writes, byte for
# byte: OUT (the shard folder) -> MERGED. Run once after every shard task has succeeded.
#SBATCH --job-name=vkskin-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=8G
set -euo pipefail

VKSKIN=${VKSKIN:-vkskin}
OUT=${OUT:-bake_shards}
MERGED=${MERGED:-baked.glb}

shopt -s nullglob
shards=("$OUT"/shard_*.glb)
if [ ${#shards[@]} -eq 0 ]; then
  echo "error: $OUT: no shard_*.glb to merge" >&2
  exit 1
fi
"$VKSKIN" merge "${shards[@]}" --out "$MERGED"
