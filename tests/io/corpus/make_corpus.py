#!/usr/bin/env python3
"""Writes the hand-made glTF/GLB regression files of tests/io/corpus (run from any folder).

base: 2 joints (node 1 root, node 2 child at +1 y), skinned node 0 with a 3-vertex triangle,
one animation rotating node 2. Each variant breaks one thing; malformed_test.cpp expects the
error message (file name + item) for each.
"""
import base64, copy, json, math, os, struct

HERE = os.path.dirname(os.path.abspath(__file__))

def build_bin(times=(0.0, 1.0, 2.0), joints=((0, 0, 0, 0), (1, 0, 0, 0), (0, 1, 0, 0))):
    b = bytearray()
    b += struct.pack('<9f', 0, 0, 0, 1, 0, 0, 0, 2, 0)                     # 0: POSITION 36 B
    b += bytes(v for j in joints for v in j)                                # 36: JOINTS_0 12 B
    b += struct.pack('<12f', 1, 0, 0, 0, 1, 0, 0, 0, 0.5, 0.5, 0, 0)        # 48: WEIGHTS_0 48 B
    ib = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    ib2 = list(ib); ib2[13] = -1.0
    b += struct.pack('<32f', *ib, *ib2)                                     # 96: IBM 128 B
    b += struct.pack('<3f', *times)                                         # 224: times 12 B
    s = math.sqrt(0.5)
    b += struct.pack('<12f', 0, 0, 0, 1, 0, 0, s, s, 0, 0, 1, 0)            # 236: rotations 48 B
    return bytes(b)                                                         # 284 B

def base_doc(uri):
    return {
        "asset": {"version": "2.0"},
        "scene": 0, "scenes": [{"nodes": [0, 1]}],
        "nodes": [{"mesh": 0, "skin": 0}, {"children": [2], "name": "root"},
                  {"translation": [0, 1, 0], "name": "tip"}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "JOINTS_0": 1, "WEIGHTS_0": 2}}]}],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": 3}],
        "animations": [{"name": "bend", "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}],
                        "samplers": [{"input": 4, "output": 5, "interpolation": "LINEAR"}]}],
        "buffers": [{"byteLength": 284, "uri": uri}] if uri is not None else [{"byteLength": 284}],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                        {"buffer": 0, "byteOffset": 36, "byteLength": 12},
                        {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                        {"buffer": 0, "byteOffset": 96, "byteLength": 128},
                        {"buffer": 0, "byteOffset": 224, "byteLength": 12},
                        {"buffer": 0, "byteOffset": 236, "byteLength": 48}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 2, 0]},
                      {"bufferView": 1, "componentType": 5121, "count": 3, "type": "VEC4"},
                      {"bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC4"},
                      {"bufferView": 3, "componentType": 5126, "count": 2, "type": "MAT4"},
                      {"bufferView": 4, "componentType": 5126, "count": 3, "type": "SCALAR",
                       "min": [0], "max": [2]},
                      {"bufferView": 5, "componentType": 5126, "count": 3, "type": "VEC4"}],
    }

def data_uri(b):
    return "data:application/octet-stream;base64," + base64.b64encode(b).decode()

def write_gltf(name, doc):
    with open(os.path.join(HERE, name), 'w') as f:
        json.dump(doc, f, indent=1)

def glb_bytes(doc, b):
    js = json.dumps(doc).encode()
    js += b' ' * ((4 - len(js) % 4) % 4)
    bb = b + b'\0' * ((4 - len(b) % 4) % 4)
    body = struct.pack('<II', len(js), 0x4E4F534A) + js + struct.pack('<II', len(bb), 0x004E4942) + bb
    return b'glTF' + struct.pack('<II', 2, 12 + len(body)) + body

def write(name, data):
    with open(os.path.join(HERE, name), 'wb') as f:
        f.write(data)

BIN = build_bin()

def embedded(**kw):
    return base_doc(data_uri(build_bin(**kw)))

# --- valid ---------------------------------------------------------------------------------------
write("good.bin", BIN)
write_gltf("good.gltf", base_doc("good.bin"))
write_gltf("data_uri.gltf", base_doc(data_uri(BIN)))
write("good.glb", glb_bytes(base_doc(None), BIN))
d = base_doc(data_uri(BIN))
d["animations"][0]["channels"].append({"sampler": 0, "target": {"node": 0, "path": "weights"}})
write_gltf("morph_weights.gltf", d)
d = base_doc(data_uri(BIN)); d["images"] = [{"uri": "texture.png"}]; d["textures"] = [{"source": 0}]
write_gltf("with_image.gltf", d)

# --- malformed glTF ------------------------------------------------------------------------------
write_gltf("uri_escape.gltf", base_doc("../good.bin"))
write_gltf("uri_escape_nested.gltf", base_doc("sub/../../corpus/good.bin"))
write_gltf("uri_absolute.gltf", base_doc("/etc/passwd"))
write_gltf("uri_scheme.gltf", base_doc("http://example.com/good.bin"))
write_gltf("uri_missing.gltf", base_doc("missing.bin"))
g = glb_bytes(base_doc(None), BIN)
write("bad_magic.glb", b'glTX' + g[4:])
write("truncated.glb", g[:len(g) // 2])
t = bytearray(g); struct.pack_into('<I', t, 12, 100000); write("truncated_chunk.glb", bytes(t))
t = bytearray(g); js_len = struct.unpack_from('<I', t, 12)[0]
struct.pack_into('<I', t, 20 + js_len, 100000); write("truncated_bin_chunk.glb", bytes(t))
write("empty.glb", b'')
d = embedded(); d["accessors"][0]["count"] = 4; write_gltf("accessor_oob.gltf", d)
d = embedded(); d["bufferViews"][3]["byteLength"] = 400; write_gltf("bufferview_oob.gltf", d)
d = embedded(); d["accessors"][0]["componentType"] = 5124; write_gltf("bad_component.gltf", d)
d = embedded(); d["accessors"][2]["componentType"] = 7777; write_gltf("bad_component_code.gltf", d)
write_gltf("joint_oob.gltf", embedded(joints=((0, 0, 0, 0), (7, 0, 0, 0), (0, 1, 0, 0))))
d = embedded(); d["nodes"][2]["children"] = [1]; write_gltf("cycle.gltf", d)
d = embedded(); d["nodes"][1]["children"] = [2]; d["nodes"][2]["children"] = [2]; write_gltf("self_cycle.gltf", d)
write_gltf("nan_key.gltf", embedded(times=(0.0, float('nan'), 2.0)))
write_gltf("decreasing_times.gltf", embedded(times=(0.0, 1.0, 0.5)))
d = embedded(); d["skins"][0]["joints"] = [1, 9]; write_gltf("skin_joint_oob.gltf", d)
d = embedded(); d["animations"][0]["channels"][0]["target"]["node"] = 40; write_gltf("channel_node_oob.gltf", d)
d = embedded(); d["accessors"][5]["count"] = 2; write_gltf("output_count.gltf", d)
d = embedded(); d["nodes"][0]["mesh"] = 3; write_gltf("mesh_oob.gltf", d)
d = embedded(); d["accessors"][0]["bufferView"] = 17; write_gltf("bufferview_index_oob.gltf", d)
write("deep_json.gltf", b'{"asset":{"version":"2.0"},"extras":' + b'[' * 2000 + b']' * 2000 + b'}')
write("not_json.gltf", b'{"asset": {"version": "2.0"}, "nodes": [ {')

# --- BVH ---------------------------------------------------------------------------------------
TWO_JOINT = """HIERARCHY
ROOT Base
{
\tOFFSET 1.0 2.0 3.0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
\tJOINT Arm
\t{
\t\tOFFSET 0.0 10.0 0.0
\t\tCHANNELS 3 Xrotation Yrotation Zrotation
\t\tEnd Site
\t\t{
\t\t\tOFFSET 0.0 5.0 0.0
\t\t}
\t}
}
MOTION
Frames: 3
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
5 0 0 90 0 0 0 0 0
0 0 0 0 0 0 90 0 90
"""

def w(name, text):
    with open(os.path.join(HERE, name), 'w') as f:
        f.write(text)

good = TWO_JOINT
w('two_joint.bvh', good)
w('bvh_missing_brace.bvh', good.replace("\tJOINT Arm\n\t{", "\tJOINT Arm\n", 1))
w('bvh_bad_channel.bvh', good.replace("Xrotation Yrotation Zrotation", "Xrotation Wrotation Zrotation"))
w('bvh_channel_count.bvh', good.replace("CHANNELS 3", "CHANNELS 9"))
w('bvh_truncated_motion.bvh', good[:good.rfind('0 0 0 0 0 0 90')] + "0 0 0 0\n")
w('bvh_nan_value.bvh', good.replace("5 0 0 90", "5 nan 0 90"))
w('bvh_bad_number.bvh', good.replace("5 0 0 90", "5 0x 0 90"))
w('bvh_zero_frame_time.bvh', good.replace("Frame Time: 0.5", "Frame Time: 0"))
w('bvh_no_motion.bvh', good[:good.find('MOTION')])
w('bvh_not_bvh.bvh', "hello world\n")
w('bvh_huge_frames.bvh', good.replace("Frames: 3", "Frames: 99999999999"))
w('bvh_deep.bvh', "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n" + "JOINT j\n{\nOFFSET 0 0 0\n" * 1000 + "}\n" * 1001 +
  "MOTION\nFrames: 1\nFrame Time: 1\n\n")
