// SPDX-License-Identifier: MIT
// Importers: glTF 2.0 (.gltf / .glb; own strict JSON and GLB layer on nlohmann-json) and BVH
// motion capture.
//
// An Asset is everything the evaluators need from one file:
//  - skeleton: glTF: EVERY node of the file (joints and non-joint nodes alike, nodes outside the
//    default scene included), so animated or static non-joint ancestors and skins that share
//    joints come out right. BVH: every ROOT/JOINT (End Sites excluded). The skeleton has been
//    through validate_skeleton(), so it is in parent-first order; joint_of_node maps the file's
//    node index (glTF) or joint index in file order (BVH) to the skeleton joint index.
//  - clips: validated against the skeleton (validate_clip), joint order = skeleton order.
//    glTF: one per animation, in file order. BVH: exactly one (LINEAR, key k at k * Frame Time).
//  - primitives: one entry per skinned primitive in SPEC section 4 order (nodes with both mesh
//    and skin by node index, then that mesh's primitives in order), then the morph-only ones
//    (SPEC 14: skin -1); mesh_index says which entry of `meshes` holds its data.
//  - meshes: one SkinnedMesh per distinct (mesh, primitive, skin). Nodes that use the same mesh
//    with the same skin give identical results (SPEC 3 ignores the skinned node's transform), so
//    their primitives entries share one mesh_index: meshes.size() <= primitives.size(), and each
//    mesh is decoded and validated once. skin_joints are skeleton joint indices (already
//    remapped). Influences: 4 slots per JOINTS_n/WEIGHTS_n set, weights dequantized (unorm8 /255,
//    unorm16 /65535) and renormalized by validate_mesh (with one warning per primitives entry).
//  - warnings: text without the "warning: " prefix, each naming the file and the item.
//
// Errors: every function throws vkskin::Error whose item starts with the file's base name, so
// what() reads "<file>: <item>: <problem>" (SPEC section 8), with file text escaped by
// printable(). Malformed input never crashes: containers, accessors, indices, node graphs and
// keys are all checked before use, allocations are bounded by the real size of the file (and of
// the external buffers it references).
//
// glTF strictness and cost (SPEC section 8):
//  - Every index is a JSON integer in 0..2^31-1 and every byteOffset/byteLength/count an integer
//    in 0..2^64-1; 1.0, 0.5, -7, 2^32+1, strings are errors (never truncated or dropped). Wrong
//    types, out-of-range indices, duplicate keys, `matrix` together with TRS, zero byteLength
//    buffers/views are errors. Unknown properties, extras and unused extensions are allowed and
//    skipped while parsing (never stored); nesting deeper than 64 levels is an error.
//  - Byte ranges (accessor byteOffset + (count-1) * stride + element size, bufferView
//    byteOffset + byteLength, GLB chunks, data sizes) are overflow-checked and checked before
//    anything is allocated. A buffer without data, a GLB's second uri-less buffer, a data: URI
//    that is not base64 are errors; images are never read (a broken image URI is harmless).
//  - Each distinct external file and the GLB BIN chunk are held once however many buffers name
//    them ('+' in a URI is a literal plus; only %XX is decoded). Each sampler's keys are decoded
//    once and assigned to every channel (and animation) that uses them.
//  - Limits: any single file (the .gltf/.glb/.bvh or a .bin) at most 256 MiB
//    (detail::kMaxFileBytes); all distinct bytes read for one glTF, decoded compressed data
//    included, at most 1 GiB (detail::kMaxTotalBytes); a compressed view or primitive may decode
//    to at most 64 x its compressed size + 64 MiB.
//
// glTF extensionsRequired (an entry not listed here refuses the file by name, glTF 2.0 rule):
//  - implemented: KHR_mesh_quantization (POSITION byte/ubyte/short/ushort normalized or not,
//    NORMAL byte/short normalized, TANGENT byte/short normalized), EXT_meshopt_compression and
//    KHR_meshopt_compression (bufferViews decoded through io/gltf_compression.hpp; a fallback
//    buffer may have no uri), KHR_draco_mesh_compression (the primitive's attributes come from
//    the bitstream; the accessors give count, type and normalization, counts must agree).
//  - accepted with a warning, since vkskin never renders: extensions that only change
//    appearance: KHR_materials_*, KHR_texture_*, EXT_texture_*, MSFT_texture_*, KHR_lights_*,
//    EXT_lights_*.
//  - refused: everything else (KHR_animation_pointer, EXT_mesh_gpu_instancing, ...), since it may
//    change geometry or animation in ways vkskin would silently get wrong.
//
// Conventions decided here (documented once):
//  - glTF rest transforms: TRS nodes as stored (rotation normalized); `matrix` nodes decomposed
//    into T * R * S (negative determinant: the X scale takes the sign). A matrix with shear that
//    TRS cannot represent gives a warning, a non-affine matrix an error.
//  - Rotation keys are normalized on import (SPEC section 3); for CUBICSPLINE only the values,
//    not the tangents.
//  - Morph targets (SPEC 14, docs/morph.md): POSITION / NORMAL / TANGENT deltas (float or
//    KHR_mesh_quantization integers, dense or sparse, through the same decoders), stored sparsely
//    per target (SkinnedMesh::morph_targets); other target attributes give one warning. Default
//    weights: the node's, else the mesh's, else 0. `weights` channels (LINEAR / STEP /
//    CUBICSPLINE) go into JointTracks::weights of the node; on a node without targets they give
//    a warning and are dropped. A morphed primitive gets its own mesh per node (its weights are
//    the node's). A primitive with targets on a node without skin is listed after the skinned
//    ones, in node order, with skin -1: its mesh has one influence, the node itself (identity
//    inverse bind), so both backends place it by the node's world.
//  - Two channels on the same node and path: the later one wins, with a warning.
//  - External URIs (buffers) resolve relative to the .gltf's folder only: absolute paths, URI
//    schemes other than data:, and paths that leave the folder (.., symlinks) are errors. Images
//    are never loaded or decoded.
//  - BVH: joint local = T(OFFSET + position channels) * R(c1) * R(c2) * R(c3), degrees, file
//    channel order. Joint names are the file's; joint names need not be unique.
#pragma once

#include "vkskin/model/clip.hpp"
#include "vkskin/model/mesh.hpp"
#include "vkskin/model/skeleton.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vkskin::io {

/// Where a skinned primitive comes from (glTF). mesh_index indexes Asset::meshes.
struct SkinnedPrimitive {
  int node = -1;
  int mesh = -1;
  int primitive = -1;
  int skin = -1;
  size_t mesh_index = 0;
};

enum class SourceFormat { Gltf, Bvh };

/// A file that loading an asset read (the model file, a .gltf's external buffers) or that the
/// model refers to without reading it (a .gltf's external images): its device and inode, taken
/// after it was opened, so that no command's --out can replace an input (SPEC 8).
struct SourceFile {
  std::string path;  ///< as resolved, for messages
  uint64_t device = 0, inode = 0;
};
/// The identity of an existing file (symlinks followed); nullopt when it cannot be inspected.
std::optional<SourceFile> identify_file(const std::filesystem::path& path);

struct Asset {
  std::string file_name;  ///< base name, e.g. "CesiumMan.glb"
  SourceFormat format = SourceFormat::Gltf;
  Skeleton skeleton;
  std::vector<int32_t> joint_of_node;  ///< file node (glTF) / file joint (BVH) -> skeleton joint
  std::vector<Clip> clips;
  std::vector<SkinnedMesh> meshes;
  std::vector<SkinnedPrimitive> primitives;  ///< parallel to meshes
  std::vector<std::string> warnings;
  std::vector<SourceFile> sources;  ///< every file the asset came from (load_gltf, load_bvh)

  /// Skeleton joint count in file order is joint_of_node.size().
  size_t node_count() const { return joint_of_node.size(); }
};

/// .gltf (JSON, external or data: buffers) or .glb (binary container).
Asset load_gltf(const std::filesystem::path& path);
/// BVH motion capture (HIERARCHY + MOTION).
Asset load_bvh(const std::filesystem::path& path);
/// By extension (case-insensitive): .gltf / .glb / .bvh; anything else is an error.
Asset load_model(const std::filesystem::path& path);

/// In-memory variants (used by the fuzzer and the tests). file_name is used in messages only;
/// base_dir is where external URIs of a .gltf resolve (empty: external URIs are refused).
Asset load_gltf_memory(const uint8_t* data, size_t size, const std::string& file_name,
                       const std::filesystem::path& base_dir, bool binary);
Asset load_bvh_memory(const char* data, size_t size, const std::string& file_name);

}  // namespace vkskin::io
