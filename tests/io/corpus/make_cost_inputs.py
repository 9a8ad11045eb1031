#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Writes the SPEC 8 cost inputs (bench/import_cost.sh measures them) into OUT_DIR.

Each file is small or valid but once cost far more memory or time than its size:
  glb_alias.glb       1.1 MB GLB, 2,500 buffers without uri (the BIN chunk aliased)
  ext_alias.gltf      2,500 buffers naming the same 1 MB external file (ext_alias.bin)
  ibm_huge.gltf       skin whose IBM accessor claims count 16M on a 128-byte view (17 MB .bin)
  shared_sampler.glb  valid, 1,200 channels sharing one 100k-key rotation sampler
  extras.gltf         valid, 20 MB of extras
  shared_mesh.glb     valid, one 200k-vertex skinned mesh used by 21 skinned nodes
  nodes_1e6.gltf      valid, 10^6 nodes
  whitespace.gltf     a valid file padded with whitespace to just under 1 GiB
usage: make_cost_inputs.py OUT_DIR [--no-whitespace]
"""
import base64, json, math, os, struct, sys

OUT = sys.argv[1]
os.makedirs(OUT, exist_ok=True)

def path(n):
    return os.path.join(OUT, n)

def glb(doc, b):
    js = json.dumps(doc, separators=(',', ':')).encode()
    js += b' ' * ((4 - len(js) % 4) % 4)
    bb = b + b'\0' * ((4 - len(b) % 4) % 4)
    body = struct.pack('<II', len(js), 0x4E4F534A) + js + struct.pack('<II', len(bb), 0x004E4942) + bb
    return b'glTF' + struct.pack('<II', 2, 12 + len(body)) + body

def write(n, data):
    with open(path(n), 'wb') as f:
        f.write(data if isinstance(data, bytes) else data.encode())

ASSET = {"version": "2.0"}

# 2,500 buffers aliasing the BIN chunk
b = bytes(1 << 20)
doc = {"asset": ASSET, "nodes": [{}], "buffers": [{"byteLength": len(b)} for _ in range(2500)],
       "bufferViews": [{"buffer": i, "byteLength": 16} for i in range(2500)]}
write("glb_alias.glb", glb(doc, b))

# 2,500 buffers naming one external file
write("ext_alias.bin", b)
doc = {"asset": ASSET, "nodes": [{}], "buffers": [{"byteLength": len(b), "uri": "ext_alias.bin"} for _ in range(2500)],
       "bufferViews": [{"buffer": i, "byteLength": 16} for i in range(2500)]}
write("ext_alias.gltf", json.dumps(doc))

# IBM accessor with a 16M count
doc = {"asset": ASSET, "nodes": [{"mesh": 0, "skin": 0}, {}],
       "skins": [{"joints": [1], "inverseBindMatrices": 0}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}}]}],
       "buffers": [{"byteLength": 17 << 20, "uri": "ibm_huge.bin"}],
       "bufferViews": [{"buffer": 0, "byteLength": 128}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": 16 << 20, "type": "MAT4"},
                     {"componentType": 5126, "count": 1, "type": "VEC3"},
                     {"componentType": 5121, "count": 1, "type": "VEC4"},
                     {"componentType": 5126, "count": 1, "type": "VEC4"}]}
write("ibm_huge.gltf", json.dumps(doc))
write("ibm_huge.bin", bytes(17 << 20))

# 1,200 channels sharing one sampler of 100k rotation keys
K, N = 100000, 1200
times = struct.pack('<%df' % K, *[k / 30.0 for k in range(K)])
rots = b''.join(struct.pack('<4f', 0, math.sin(k * 0.001), 0, math.cos(k * 0.001)) for k in range(K))
doc = {"asset": ASSET, "nodes": [{"children": list(range(1, N + 1))}] + [{} for _ in range(N)],
       "animations": [{"samplers": [{"input": 0, "output": 1}],
                       "channels": [{"sampler": 0, "target": {"node": i + 1, "path": "rotation"}} for i in range(N)]}],
       "buffers": [{"byteLength": len(times) + len(rots)}],
       "bufferViews": [{"buffer": 0, "byteLength": len(times)},
                       {"buffer": 0, "byteOffset": len(times), "byteLength": len(rots)}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": K, "type": "SCALAR"},
                     {"bufferView": 1, "componentType": 5126, "count": K, "type": "VEC4"}]}
write("shared_sampler.glb", glb(doc, times + rots))

# 20 MB of extras
doc = {"asset": ASSET, "nodes": [{"name": "n", "extras": {"blob": [{"k": i} for i in range(1200000)]}}]}
write("extras.gltf", json.dumps(doc))

# one 200k-vertex mesh, 21 skinned nodes
V = 200000
pos = struct.pack('<%df' % (3 * V), *[float(i % 1000) * 0.001 for i in range(3 * V)])
jnt = bytes(4 * V)
wts = struct.pack('<4f', 1, 0, 0, 0) * V
nrm = struct.pack('<3f', 0, 0, 1) * V
binb = pos + nrm + jnt + wts
o1, o2, o3 = len(pos), len(pos) + len(nrm), len(pos) + len(nrm) + len(jnt)
doc = {"asset": ASSET,
       "nodes": [{"children": [1]}, {"translation": [0, 1, 0]}] + [{"mesh": 0, "skin": 0} for _ in range(21)],
       "skins": [{"joints": [0, 1]}],
       "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "JOINTS_0": 2, "WEIGHTS_0": 3}}]}],
       "buffers": [{"byteLength": len(binb)}],
       "bufferViews": [{"buffer": 0, "byteLength": o1}, {"buffer": 0, "byteOffset": o1, "byteLength": o2 - o1},
                       {"buffer": 0, "byteOffset": o2, "byteLength": o3 - o2},
                       {"buffer": 0, "byteOffset": o3, "byteLength": len(wts)}],
       "accessors": [{"bufferView": 0, "componentType": 5126, "count": V, "type": "VEC3"},
                     {"bufferView": 1, "componentType": 5126, "count": V, "type": "VEC3"},
                     {"bufferView": 2, "componentType": 5121, "count": V, "type": "VEC4"},
                     {"bufferView": 3, "componentType": 5126, "count": V, "type": "VEC4"}]}
write("shared_mesh.glb", glb(doc, binb))

# 10^6 nodes
write("nodes_1e6.gltf", '{"asset":{"version":"2.0"},"nodes":[' + ','.join(['{}'] * 1000000) + ']}')

if '--no-whitespace' not in sys.argv:
    with open(path("whitespace.gltf"), 'wb') as f:
        head = b'{"asset":{"version":"2.0"},"nodes":[{}]}'
        f.write(head)
        for _ in range(1024):
            f.write(b' ' * (1 << 20))
        f.truncate((1 << 30) - 64)  # just under the old 1 GiB limit
