#!/bin/bash
# SPDX-License-Identifier: MIT
# The container command of bake-job.yaml: shard JOB_COMPLETION_INDEX (set by Kubernetes in an
# Indexed Job) of SHARDS. VKSKIN, SCENE, OUT and FRAMES (optional, A:B) as in slurm_bake.sbatch.
set -euo pipefail

VKSKIN=${VKSKIN:-vkskin}
SCENE=${SCENE:-data/scenes/plaza.json}
OUT=${OUT:-/shards}
index=${JOB_COMPLETION_INDEX:?not running in an Indexed Job}
count=${SHARDS:?SHARDS must equal the completions of the Job}

mkdir -p "$OUT"
"$VKSKIN" bake "$SCENE" ${FRAMES:+--frames "$FRAMES"} --shard "$index/$count" --out "$OUT/shard_$index.glb"
