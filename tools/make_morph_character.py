#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Derives data/models/CesiumManMorph.glb, a skinned AND morphed character (SPEC 14), from
data/models/CesiumMan.glb (CC BY 4.0, (c) 2017 Cesium; see data/models/SOURCES.md).

What changes: the texture, image, material and sampler are dropped (the file stays small); the
mesh gets four morph targets and default weights, and the walk animation a LINEAR `weights`
channel on the mesh's node at the clip's own key times. Skin, skeleton and walk are untouched.

  0 head_swell   sparse, float POSITION + NORMAL deltas, the head's vertices (z > 1.40)
  1 breathe      dense, float POSITION deltas, every vertex (a Gaussian band round the chest)
  2 squash       dense, normalized signed short POSITION deltas (KHR_mesh_quantization)
  3 hands_big    sparse, normalized signed short POSITION deltas, the hands' vertices (|y| > 0.47)

Usage: /usr/bin/python3 tools/make_morph_character.py [SOURCE.glb] [OUT.glb]
The output is a function of the source bytes alone (no time stamps, fixed number formatting).
"""
import json
import math
import struct
import sys

import numpy as np

FLOAT, SHORT, USHORT, UINT = 5126, 5122, 5123, 5125
ARRAY_BUFFER = 34962


def read_glb(path):
    data = open(path, "rb").read()
    magic, version, _ = struct.unpack_from("<III", data, 0)
    assert magic == 0x46546C67 and version == 2, "not a glTF 2.0 binary"
    json_len, json_type = struct.unpack_from("<II", data, 12)
    assert json_type == 0x4E4F534A
    doc = json.loads(data[20:20 + json_len])
    bin_at = 20 + json_len
    bin_len, bin_type = struct.unpack_from("<II", data, bin_at)
    assert bin_type == 0x004E4942
    return doc, bytearray(data[bin_at + 8:bin_at + 8 + bin_len])


def read_accessor(doc, binary, index):
    a = doc["accessors"][index]
    assert a["componentType"] == FLOAT and "sparse" not in a
    view = doc["bufferViews"][a["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[a["type"]]
    stride = view.get("byteStride", 4 * width)
    start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
    rows = [struct.unpack_from("<%df" % width, binary, start + i * stride) for i in range(a["count"])]
    return np.array(rows, dtype=np.float64)


class Writer:
    """Appends buffer views and accessors to the document, 4-byte aligned."""

    def __init__(self, doc, binary):
        self.doc, self.bin = doc, binary

    def view(self, payload, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(payload)}
        if target:
            v["target"] = target
        self.bin += payload
        self.doc["bufferViews"].append(v)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, a):
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1


def quantize(deltas):
    """Normalized signed short (KHR_mesh_quantization): value / 32767, |value| <= 1."""
    assert np.abs(deltas).max() <= 1.0
    return np.round(deltas * 32767.0).astype("<i2")


def min_max(values):
    return [float(x) for x in values.min(axis=0)], [float(x) for x in values.max(axis=0)]


def dense_float(w, deltas):
    lo, hi = min_max(deltas.astype(np.float32))
    return w.accessor({"bufferView": w.view(deltas.astype("<f4").tobytes(), ARRAY_BUFFER), "componentType": FLOAT,
                       "count": len(deltas), "type": "VEC3", "min": lo, "max": hi})


def dense_short(w, deltas):
    q = quantize(deltas)
    # Rows padded to 8 bytes: a vertex attribute's stride is a multiple of 4 (glTF 2.0).
    rows = np.zeros((len(q), 4), dtype="<i2")
    rows[:, :3] = q
    lo, hi = [int(x) for x in q.min(axis=0)], [int(x) for x in q.max(axis=0)]  # raw integers for a normalized accessor
    view = w.view(rows.tobytes(), ARRAY_BUFFER)
    w.doc["bufferViews"][view]["byteStride"] = 8
    return w.accessor({"bufferView": view, "componentType": SHORT, "normalized": True, "count": len(q),
                       "type": "VEC3", "min": lo, "max": hi})


def sparse(w, count, vertices, deltas, quantized):
    """A sparse accessor without a bufferView: zeros except at `vertices` (ascending)."""
    indices = w.view(np.asarray(vertices, dtype="<u4").tobytes())
    full = np.zeros((count, 3))
    if quantized:
        values = w.view(quantize(deltas).tobytes())
        full[vertices] = quantize(deltas)
        lo, hi = [int(x) for x in full.min(axis=0)], [int(x) for x in full.max(axis=0)]  # raw integers
    else:
        values = w.view(deltas.astype("<f4").tobytes())
        full[vertices] = deltas.astype(np.float32)
        lo, hi = min_max(full)
    a = {"componentType": SHORT if quantized else FLOAT, "count": count, "type": "VEC3", "min": lo, "max": hi,
         "sparse": {"count": len(vertices), "indices": {"bufferView": indices, "componentType": UINT},
                    "values": {"bufferView": values}}}
    if quantized:
        a["normalized"] = True
    return w.accessor(a)


def make(source, out):
    doc, binary = read_glb(source)
    # Drop the picture: the image is the last buffer view, so the binary is cut where it starts.
    image_view = doc["images"][0]["bufferView"]
    assert image_view == len(doc["bufferViews"]) - 1
    del binary[doc["bufferViews"][image_view]["byteOffset"]:]
    doc["bufferViews"].pop()
    for key in ("images", "textures", "samplers", "materials"):
        doc.pop(key, None)
    prim = doc["meshes"][0]["primitives"][0]
    prim.pop("material", None)

    p = read_accessor(doc, binary, prim["attributes"]["POSITION"])
    n = read_accessor(doc, binary, prim["attributes"]["NORMAL"])
    count = len(p)
    w = Writer(doc, binary)

    # 0: the head swells about its centre; normals tilt outwards with it. A ramp over 4 cm of
    # height keeps the neck continuous.
    head = np.nonzero(p[:, 2] > 1.40)[0]
    ramp = np.clip((p[head, 2] - 1.40) / 0.04, 0.0, 1.0)[:, None]
    centre = p[head].mean(axis=0)
    out_dir = p[head] - centre
    out_dir /= np.linalg.norm(out_dir, axis=1)[:, None]
    head_dp = 0.35 * (p[head] - centre) * ramp
    tilted = n[head] + 0.6 * ramp * out_dir
    head_dn = tilted / np.linalg.norm(tilted, axis=1)[:, None] - n[head]

    # 1: the chest breathes: a Gaussian band round z = 1.1 pushed forward (+x) and sideways.
    band = np.exp(-((p[:, 2] - 1.1) / 0.12) ** 2)[:, None]
    breathe = band * np.column_stack([0.06 + 0.3 * (p[:, 0] - 0.02), 0.12 * p[:, 1], np.zeros(count)])

    # 2: the body squashes by 8% in height and widens by 5%.
    squash = np.column_stack([0.05 * p[:, 0], 0.05 * p[:, 1], -0.08 * p[:, 2]])

    # 3: the hands grow by 60% about each hand's centre.
    hands = np.nonzero(np.abs(p[:, 1]) > 0.47)[0]
    hands_dp = np.zeros((len(hands), 3))
    for side in (-1.0, 1.0):
        k = np.nonzero(np.sign(p[hands, 1]) == side)[0]
        c = p[hands[k]].mean(axis=0)
        hands_dp[k] = 0.6 * (p[hands[k]] - c)

    targets = [
        {"POSITION": sparse(w, count, head, head_dp, False), "NORMAL": sparse(w, count, head, head_dn, False)},
        {"POSITION": dense_float(w, breathe)},
        {"POSITION": dense_short(w, squash)},
        {"POSITION": sparse(w, count, hands, hands_dp, True)},
    ]
    prim["targets"] = targets
    doc["meshes"][0]["weights"] = [0.0, 0.0, 0.0, 0.0]
    doc["meshes"][0]["extras"] = {"targetNames": ["head_swell", "breathe", "squash", "hands_big"]}

    # The walk's weights channel at its own key times: every weight moves, each its own way.
    anim = doc["animations"][0]
    times_accessor = anim["samplers"][0]["input"]
    times = read_accessor(doc, binary, times_accessor)[:, 0]
    duration = float(times.max())
    phase = 2.0 * math.pi * times / duration
    weights = np.column_stack([0.5 - 0.5 * np.cos(phase), 0.5 + 0.5 * np.sin(2.0 * phase),
                               0.4 * (0.5 - 0.5 * np.cos(phase + 1.0)), 0.5 + 0.5 * np.sin(phase)])
    output = w.accessor({"bufferView": w.view(weights.astype("<f4").tobytes()), "componentType": FLOAT,
                         "count": weights.size, "type": "SCALAR"})
    anim["samplers"].append({"input": times_accessor, "interpolation": "LINEAR", "output": output})
    mesh_node = next(i for i, node in enumerate(doc["nodes"]) if node.get("mesh") == 0)
    anim["channels"].append({"sampler": len(anim["samplers"]) - 1, "target": {"node": mesh_node, "path": "weights"}})

    doc["extensionsUsed"] = ["KHR_mesh_quantization"]
    doc["extensionsRequired"] = ["KHR_mesh_quantization"]
    doc["asset"] = {"version": "2.0", "generator": "vkskin tools/make_morph_character.py",
                    "copyright": "CesiumMan (c) 2017 Cesium, CC BY 4.0; morph targets added by the vkskin project"}
    doc["buffers"] = [{"byteLength": len(binary)}]
    while len(binary) % 4:
        binary.append(0)
    text = json.dumps(doc, separators=(",", ":"), sort_keys=True).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    with open(out, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(binary), 0x004E4942) + bytes(binary))
    print("%s: %d vertices, head_swell %d vertices, hands_big %d vertices, %d bytes" %
          (out, count, len(head), len(hands), total))


if __name__ == "__main__":
    make(sys.argv[1] if len(sys.argv) > 1 else "data/models/CesiumMan.glb",
         sys.argv[2] if len(sys.argv) > 2 else "data/models/CesiumManMorph.glb")
