#!/bin/sh
# SPDX-License-Identifier: MIT
# SPEC 8 import cost: generates the inputs of tests/io/corpus/make_cost_inputs.py and prints, for
# `vkskin info` and `vkskin eval --backend cpu` of each, the file size, peak RSS, wall time and
# the first line of stderr.   bench/import_cost.sh [VKSKIN=build/src/app/vkskin] [DIR=/tmp/vkskin-cost]
set -eu
ROOT=$(cd "$(dirname "$0")/.." && pwd)
VKSKIN=${1:-$ROOT/build/src/app/vkskin}
DIR=${2:-/tmp/vkskin-cost}
[ -f "$DIR/nodes_1e6.gltf" ] || python3 "$ROOT/tests/io/corpus/make_cost_inputs.py" "$DIR"
printf '%-20s %-5s %10s %10s %8s  %s\n' file cmd bytes peak_MiB secs "stderr (first line)"
for f in glb_alias.glb ext_alias.gltf ibm_huge.gltf shared_sampler.glb extras.gltf shared_mesh.glb nodes_1e6.gltf whitespace.gltf; do
  [ -f "$DIR/$f" ] || continue
  for cmd in info eval; do
    if [ "$cmd" = info ]; then set -- info "$DIR/$f"; else set -- eval "$DIR/$f" --backend cpu --time 0.5; fi
    /usr/bin/time -f '%M %e' -o "$DIR/time.txt" timeout 120 "$VKSKIN" "$@" >/dev/null 2>"$DIR/err.txt" || true
    read -r kb secs <<EOT
$(tail -1 "$DIR/time.txt")
EOT
    printf '%-20s %-5s %10s %10s %8s  %s\n' "$f" "$cmd" "$(wc -c <"$DIR/$f")" "$((kb / 1024))" "$secs" \
      "$(grep -v '^Command' "$DIR/err.txt" | head -1 | cut -c1-110)"
  done
done
