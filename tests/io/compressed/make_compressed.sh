#!/bin/sh
# SPDX-License-Identifier: MIT
# Regenerates the compressed test models in this folder from data/models with Debian's tools:
# gltfpack 0.18 (package gltfpack: EXT_meshopt_compression, KHR_mesh_quantization) and
# draco_transcoder 1.5.5 (package draco: KHR_draco_mesh_compression). Textures are stripped first
# (they are not geometry and would make up most of the bytes); everything else is the sample
# model as published. Run from anywhere; overwrites the .glb files here.
set -eu
HERE=$(cd "$(dirname "$0")" && pwd)
MODELS=$HERE/../../../data/models
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

# GLB without images/textures/samplers and the material slots that name them. Unreferenced
# buffer views are left in place: both tools rebuild the binary chunk and drop them.
strip_textures() {
  /usr/bin/python3 - "$1" "$2" <<'PY'
import json, struct, sys
data = open(sys.argv[1], 'rb').read()
magic, version, _ = struct.unpack_from('<4sII', data, 0)
assert magic == b'glTF' and version == 2
json_len, json_type = struct.unpack_from('<II', data, 12)
assert json_type == 0x4E4F534A
doc = json.loads(data[20:20 + json_len])
rest = data[20 + json_len:]
for key in ('images', 'textures', 'samplers'):
    doc.pop(key, None)
for m in doc.get('materials', []):
    for k in ('normalTexture', 'occlusionTexture', 'emissiveTexture'):
        m.pop(k, None)
    pbr = m.get('pbrMetallicRoughness', {})
    for k in ('baseColorTexture', 'metallicRoughnessTexture'):
        pbr.pop(k, None)
text = json.dumps(doc, separators=(',', ':')).encode()
text += b' ' * (-len(text) % 4)
out = struct.pack('<II', len(text), 0x4E4F534A) + text + rest
open(sys.argv[2], 'wb').write(struct.pack('<4sII', b'glTF', 2, 12 + len(out)) + out)
PY
}

# -kn -km keep named nodes and materials; -ar 16 quantizes rotation keys to 16 bits instead of
# 12 so the end-to-end comparison is dominated by the geometry's quantization. gltfpack still
# resamples animations at 30 Hz (its "-af 0" collapses Fox's clips to a handful of keys).
PACK="gltfpack -kn -km -ar 16"

for name in RiggedFigure CesiumMan Fox; do
  strip_textures "$MODELS/$name.glb" "$TMP/$name.glb"
done
cp "$MODELS/SimpleSkin.gltf" "$TMP/SimpleSkin.gltf"

# meshopt on quantized data (positions 14-bit integers, normals 8-bit, OCTAHEDRAL/QUATERNION filters with -cc)
$PACK -i "$TMP/RiggedFigure.glb" -o "$HERE/RiggedFigure_meshopt.glb" -c
$PACK -i "$TMP/RiggedFigure.glb" -o "$HERE/RiggedFigure_meshopt_cc.glb" -cc
$PACK -i "$TMP/CesiumMan.glb" -o "$HERE/CesiumMan_meshopt_cc.glb" -cc
$PACK -i "$TMP/Fox.glb" -o "$HERE/Fox_meshopt.glb" -c
# meshopt on float data (no KHR_mesh_quantization): decoded values equal the original's exactly
$PACK -i "$TMP/RiggedFigure.glb" -o "$HERE/RiggedFigure_meshopt_noq.glb" -c -noq
$PACK -i "$TMP/SimpleSkin.gltf" -o "$HERE/SimpleSkin_meshopt_noq.glb" -c -noq
# morph targets (SPEC 14): quantized deltas and weights in meshopt views (draco_transcoder refuses targets)
$PACK -i "$MODELS/AnimatedMorphCube.glb" -o "$HERE/AnimatedMorphCube_meshopt.glb" -c

# Draco with the transcoder's default quantization (positions 11 bits, normals 8, weights 8)
for name in RiggedFigure CesiumMan Fox; do
  draco_transcoder -i "$TMP/$name.glb" -o "$HERE/${name}_draco.glb" >/dev/null
done
draco_transcoder -i "$TMP/SimpleSkin.gltf" -o "$HERE/SimpleSkin_draco.glb" >/dev/null

ls -l "$HERE"/*.glb
