// Importers: glTF 2.0 (.gltf / .glb, via tinygltf for the containers) and BVH motion capture.
//
// An Asset is everything the evaluators need from one file:
//  - skeleton: glTF: EVERY node of the file (joints and non-joint nodes alike, nodes outside the
//    default scene included), so animated or static non-joint ancestors and skins that share
//    joints come out right. BVH: every ROOT/JOINT (End Sites excluded). The skeleton has been
//    through validate_skeleton(), so it is in parent-first order; joint_of_node maps the file's
//    node index (glTF) or joint index in file order (BVH) to the skeleton joint index.
//  - clips: validated against the skeleton (validate_clip), joint order = skeleton order.
//    glTF: one per animation, in file order. BVH: exactly one (LINEAR, key k at k * Frame Time).
//  - meshes: one SkinnedMesh per skinned primitive in SPEC section 4 order (nodes with both mesh
//    and skin by node index, then that mesh's primitives in order). skin_joints are skeleton joint
//    indices (already remapped). Influences: 4 slots per JOINTS_n/WEIGHTS_n set, weights
//    dequantized and renormalized by validate_mesh (with one warning per primitive).
//  - primitives: parallel to meshes, says where each came from in the file.
//  - warnings: text without the "warning: " prefix, each naming the file and the item.
//
// Errors: every function throws vkskin::Error whose item starts with the file's base name, so
// what() reads "<file>: <item>: <problem>" (SPEC section 8). Malformed input never crashes:
// containers, accessors, indices, node graphs and keys are all checked before use, allocations
// are bounded by the real size of the file (and of the external buffers it references).
//
// Conventions decided here (documented once):
//  - glTF rest transforms: TRS nodes as stored (rotation normalized); `matrix` nodes decomposed
//    into T * R * S (negative determinant: the X scale takes the sign). A matrix with shear that
//    TRS cannot represent gives a warning, a non-affine matrix an error.
//  - Rotation keys are normalized on import (SPEC section 3); for CUBICSPLINE only the values,
//    not the tangents.
//  - Animation channels on "weights" (morph targets) give a warning and are dropped. Meshes with
//    morph targets are skinned without them, with a warning.
//  - Two channels on the same node and path: the later one wins, with a warning.
//  - External URIs (buffers) resolve relative to the .gltf's folder only: absolute paths, URI
//    schemes other than data:, and paths that leave the folder (.., symlinks) are errors. Images
//    are never loaded or decoded.
//  - BVH: joint local = T(OFFSET + position channels) * R(c1) * R(c2) * R(c3), degrees, file
//    channel order. Joint names are the file's; joint names need not be unique.
#pragma once

#include "model/clip.hpp"
#include "model/mesh.hpp"
#include "model/skeleton.hpp"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace vkskin::io {

// Where a skinned primitive comes from (glTF). mesh_index indexes Asset::meshes.
struct SkinnedPrimitive {
  int node = -1;
  int mesh = -1;
  int primitive = -1;
  int skin = -1;
  size_t mesh_index = 0;
};

enum class SourceFormat { Gltf, Bvh };

struct Asset {
  std::string file_name;  // base name, e.g. "CesiumMan.glb"
  SourceFormat format = SourceFormat::Gltf;
  Skeleton skeleton;
  std::vector<int32_t> joint_of_node;  // file node (glTF) / file joint (BVH) -> skeleton joint
  std::vector<Clip> clips;
  std::vector<SkinnedMesh> meshes;
  std::vector<SkinnedPrimitive> primitives;  // parallel to meshes
  std::vector<std::string> warnings;

  // Skeleton joint count in file order is joint_of_node.size().
  size_t node_count() const { return joint_of_node.size(); }
};

// .gltf (JSON, external or data: buffers) or .glb (binary container).
Asset load_gltf(const std::filesystem::path& path);
// BVH motion capture (HIERARCHY + MOTION).
Asset load_bvh(const std::filesystem::path& path);
// By extension (case-insensitive): .gltf / .glb / .bvh; anything else is an error.
Asset load_model(const std::filesystem::path& path);

// In-memory variants (used by the fuzzer and the tests). file_name is used in messages only;
// base_dir is where external URIs of a .gltf resolve (empty: external URIs are refused).
Asset load_gltf_memory(const uint8_t* data, size_t size, const std::string& file_name,
                       const std::filesystem::path& base_dir, bool binary);
Asset load_bvh_memory(const char* data, size_t size, const std::string& file_name);

}  // namespace vkskin::io
