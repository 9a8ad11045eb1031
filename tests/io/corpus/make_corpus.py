#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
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

# --- strict importer (strict_test.cpp): offsets near 2^32 / 2^64, zero lengths, aliasing, huge
# counts, non-integer / negative / huge indices, conflicting properties, extensions -------------
S = "strict_"
def emb(**kw):
    return embedded(**kw)
def case(name, mutate):
    d = emb(); mutate(d); write_gltf(S + name + ".gltf", d)
def setk(path, value):
    def f(d):
        o = d
        for p in path[:-1]:
            o = o[p]
        o[path[-1]] = value
    return f
P64, P32 = 2 ** 64, 2 ** 32
case("acc_offset_2p64", setk(["accessors", 0, "byteOffset"], P64 - 8))
case("acc_offset_2p32", setk(["accessors", 0, "byteOffset"], P32))
case("acc_offset_past_view", setk(["accessors", 0, "byteOffset"], 40))
case("acc_count_2p62", setk(["accessors", 0, "count"], 2 ** 62))
case("acc_count_2p64m1", setk(["accessors", 0, "count"], P64 - 1))
case("ibm_offset_2p64", setk(["accessors", 3, "byteOffset"], P64 - 64))
case("ibm_offset_2p32", setk(["accessors", 3, "byteOffset"], P32 - 64))
case("input_offset_2p64", setk(["accessors", 4, "byteOffset"], P64 - 4))
case("output_offset_2p32", setk(["accessors", 5, "byteOffset"], P32 - 16))
case("view_offset_2p64", setk(["bufferViews", 3, "byteOffset"], P64 - 16))
case("view_offset_2p32", setk(["bufferViews", 4, "byteOffset"], P32))
case("view_length_2p64", setk(["bufferViews", 3, "byteLength"], P64 - 1))
case("view_length_0", setk(["bufferViews", 0, "byteLength"], 0))
case("buffer_length_0", setk(["buffers", 0, "byteLength"], 0))
case("buffer_length_over_data", setk(["buffers", 0, "byteLength"], 1000))
case("offset_too_big", setk(["accessors", 0, "byteOffset"], P64))           # not a uint64
case("offset_negative", setk(["accessors", 0, "byteOffset"], -4))
case("count_float", setk(["accessors", 0, "count"], 3.0))
def huge_ibm(d):
    del d["accessors"][3]["bufferView"]; d["accessors"][3]["count"] = 16 << 20
case("ibm_count_huge", huge_ibm)
def ibm_count(d):
    d["accessors"][3]["count"] = 16 << 20
case("ibm_count_huge_view", ibm_count)
case("input_count_huge", setk(["accessors", 4, "count"], 1 << 40))
case("mesh_float", setk(["nodes", 0, "mesh"], 0.5))
case("mesh_one_point_zero", setk(["nodes", 0, "mesh"], 0.0))
case("skin_negative", setk(["nodes", 0, "skin"], -7))
case("child_2p32", setk(["nodes", 1, "children"], [P32 + 2]))
case("child_float", setk(["nodes", 1, "children"], [2.0]))
case("child_string", setk(["nodes", 1, "children"], ["2"]))
case("joint_2p32", setk(["skins", 0, "joints"], [1, P32 + 2]))
case("attribute_2p32", setk(["meshes", 0, "primitives", 0, "attributes", "POSITION"], P32))
case("sampler_float", setk(["animations", 0, "channels", 0, "sampler"], 0.0))
case("target_node_negative", setk(["animations", 0, "channels", 0, "target", "node"], -1))
case("input_2p32", setk(["animations", 0, "samplers", 0, "input"], P32 + 4))
case("ibm_float", setk(["skins", 0, "inverseBindMatrices"], 3.5))
case("view_buffer_negative", setk(["bufferViews", 2, "buffer"], -1))
case("matrix_and_trs", setk(["nodes", 2, "matrix"], [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1, 0, 1]))
case("nodes_not_array", setk(["nodes"], {"a": 1}))
case("node_not_object", setk(["nodes", 2], 5))
case("name_object", setk(["nodes", 2, "name"], {"x": 1}))
case("children_nested", setk(["nodes", 1, "children"], [[2]]))
case("normalized_float", setk(["accessors", 0, "normalized"], True))
case("unknown_required_ext", lambda d: d.update({"extensionsUsed": ["EXT_fancy_skinning"],
                                                 "extensionsRequired": ["EXT_fancy_skinning"]}))
case("animation_pointer_required", lambda d: d.update({"extensionsUsed": ["KHR_animation_pointer"],
                                                       "extensionsRequired": ["KHR_animation_pointer"]}))
case("bad_base64_buffer", setk(["buffers", 0, "uri"], "data:application/octet-stream;base64,AAAA@AAA"))
case("not_base64_buffer", setk(["buffers", 0, "uri"], "data:application/octet-stream,AAAA"))
def meshopt_bad_size(d):
    d["extensionsUsed"] = ["EXT_meshopt_compression"]
    d["bufferViews"][0]["extensions"] = {"EXT_meshopt_compression": {
        "buffer": 0, "byteOffset": 0, "byteLength": 36, "byteStride": 12, "count": 4, "mode": "ATTRIBUTES"}}
case("meshopt_count_mismatch", meshopt_bad_size)
def meshopt_huge(d):
    d["extensionsUsed"] = ["EXT_meshopt_compression"]
    d["bufferViews"][0]["byteLength"] = 12 * (1 << 30)
    d["bufferViews"][0]["buffer"] = 1
    d["buffers"].append({"byteLength": 12 * (1 << 30), "extensions": {"EXT_meshopt_compression": {"fallback": True}}})
    d["bufferViews"][0]["extensions"] = {"EXT_meshopt_compression": {
        "buffer": 0, "byteOffset": 0, "byteLength": 36, "byteStride": 12, "count": 1 << 30, "mode": "ATTRIBUTES"}}
case("meshopt_huge_count", meshopt_huge)
def meshopt_offset(d):
    meshopt_bad_size(d)
    d["bufferViews"][0]["extensions"]["EXT_meshopt_compression"].update({"count": 3, "byteOffset": P64 - 8})
case("meshopt_offset_2p64", meshopt_offset)
def meshopt_ok(d):
    # a valid compressed view on a fallback buffer: the stub decoder refuses it by name
    meshopt_bad_size(d)
    d["bufferViews"][0]["extensions"]["EXT_meshopt_compression"]["count"] = 3
    d["buffers"].append({"byteLength": 36, "extensions": {"EXT_meshopt_compression": {"fallback": True}}})
    d["bufferViews"][0]["buffer"] = 1
case("meshopt_view", meshopt_ok)
def meshopt_fallback_used(d):
    d["buffers"].append({"byteLength": 36, "extensions": {"EXT_meshopt_compression": {"fallback": True}}})
    d["bufferViews"][0]["buffer"] = 1
case("meshopt_fallback_read", meshopt_fallback_used)
def draco(d, count=3):
    d["extensionsUsed"] = ["KHR_draco_mesh_compression"]
    d["extensionsRequired"] = ["KHR_draco_mesh_compression"]
    p = d["meshes"][0]["primitives"][0]
    p["extensions"] = {"KHR_draco_mesh_compression": {"bufferView": 4, "attributes": {"POSITION": 0, "JOINTS_0": 1,
                                                                                    "WEIGHTS_0": 2}}}
    for a in (0, 1, 2):
        del d["accessors"][a]["bufferView"]
        d["accessors"][a]["count"] = count
case("draco_primitive", draco)
case("draco_huge_count", lambda d: draco(d, 1 << 21))
def dup_key():
    d = emb(); t = json.dumps(d)
    return t.replace('{"mesh": 0, "skin": 0}', '{"mesh": 0, "skin": 0, "mesh": 0}')
write(S + "duplicate_key.gltf", dup_key().encode())
write(S + "duplicate_top_key.gltf", json.dumps(emb()).replace('"nodes": [{"mesh"', '"nodes": [], "nodes": [{"mesh"', 1).encode())
d = base_doc(None); d["buffers"].append({"byteLength": 284})
write(S + "glb_second_buffer_no_uri.glb", glb_bytes(d, BIN))
g = bytearray(glb_bytes(base_doc(None), BIN)); struct.pack_into('<I', g, 12, 0xFFFFFFFC)
write(S + "glb_chunk_2p32.glb", bytes(g))
g = bytearray(glb_bytes(base_doc(None), BIN)); js_len = struct.unpack_from('<I', g, 12)[0]
struct.pack_into('<I', g, 20 + js_len, 0xFFFFFFF0); write(S + "glb_bin_chunk_2p32.glb", bytes(g))
d = base_doc(None); d["buffers"][0]["byteLength"] = 300
write(S + "glb_buffer_over_bin.glb", glb_bytes(d, BIN))
write(S + "glb_buffer_0_uri.glb", glb_bytes(base_doc("missing.bin"), BIN))

# valid files the strict importer must accept
write("a+b.bin", BIN)
write_gltf(S + "ok_plus_uri.gltf", base_doc("a+b.bin"))
write_gltf(S + "ok_percent_uri.gltf", base_doc("a%2Bb.bin"))
d = emb(); d["images"] = [{"uri": "data:image/png;base64,@@not base64@@"}]; write_gltf(S + "ok_bad_image.gltf", d)
d = emb(); d["extensionsUsed"] = d["extensionsRequired"] = ["KHR_materials_variants", "KHR_mesh_quantization"]
write_gltf(S + "ok_material_ext.gltf", d)
d = emb(); d["nodes"][2]["extras"] = {"big": list(range(1000))}; d["nodes"][2]["futureProperty"] = {"x": [[1]]}
d["extensions"] = {"EXT_unknown": {"a": [1, 2]}}; d["accessors"][0]["extras"] = "x"
write_gltf(S + "ok_unknown_properties.gltf", d)
d = emb(); d["buffers"] = [dict(d["buffers"][0]) for _ in range(50)]
d["bufferViews"] = [dict(v, buffer=i % 50) for i, v in enumerate(d["bufferViews"])]
write_gltf(S + "ok_aliased_data_buffers.gltf", d)
d = base_doc("good.bin"); d["buffers"] = [{"byteLength": 284, "uri": u} for u in ("good.bin", "./good.bin", "sub/../good.bin")]
d["bufferViews"] = [dict(v, buffer=i % 3) for i, v in enumerate(d["bufferViews"])]
write_gltf(S + "ok_aliased_files.gltf", d)
case("scene_oob", setk(["scene"], 3))
case("scene_node_oob", setk(["scenes", 0, "nodes"], [0, 7]))
def unskinned_bad_indices(d):
    d["meshes"].append({"primitives": [{"attributes": {"POSITION": 0}, "indices": 99}]})
case("unused_mesh_indices_oob", unskinned_bad_indices)
# GLB variants of the compressed-geometry cases (fuzz seeds for the binary container too)
for name, mutate in (("meshopt_view", meshopt_ok), ("draco_primitive", draco)):
    d = base_doc(None); mutate(d)
    write(S + name + ".glb", glb_bytes(d, BIN))
def many_sets(d):
    a = d["meshes"][0]["primitives"][0]["attributes"]
    for i in range(1, 1100):
        a["JOINTS_%d" % i] = 1
        a["WEIGHTS_%d" % i] = 2
case("many_influence_sets", many_sets)
case("joints_leading_zero", lambda d: d["meshes"][0]["primitives"][0]["attributes"].update({"JOINTS_00": 1}))
