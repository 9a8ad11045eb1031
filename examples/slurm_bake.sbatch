#!/bin/bash
# SPDX-License-Identifier: MIT
# Bake a scene as a Slurm array job: task I of the array bakes shard I of N (N = the array's size),
# then one dependent job merges the shards (examples/README.md):
#   jobid=$(sbatch --parsable examples/slurm_bake.sbatch)
#   sbatch --dependency=afterok:$jobid examples/merge_shards.sh
# Settings come from the environment (sbatch --export=...): VKSKIN (the executable), SCENE, OUT
# (the shard folder, shared by every node), FRAMES (optional, A:B).
#SBATCH --job-name=vkskin-bake
#SBATCH --array=0-7
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --output=vkskin-bake-%A_%a.log
set -euo pipefail

VKSKIN=${VKSKIN:-vkskin}
SCENE=${SCENE:-data/scenes/plaza.json}
OUT=${OUT:-bake_shards}
index=${SLURM_ARRAY_TASK_ID:?not running as a Slurm array task}
count=${SLURM_ARRAY_TASK_COUNT:?not running as a Slurm array task}

mkdir -p "$OUT"
"$VKSKIN" bake "$SCENE" ${FRAMES:+--frames "$FRAMES"} --shard "$index/$count" --out "$OUT/shard_$index.glb"
