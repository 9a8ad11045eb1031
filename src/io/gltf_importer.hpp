// SPDX-License-Identifier: MIT
// The glTF importer proper (internal): builds an Asset from the lean document, the loaded
// buffers and the checked accessors. gltf.cpp: nodes, skins, meshes, validation; gltf_clips.cpp:
// animations.
#pragma once

#include "vkskin/io/asset.hpp"
#include "io/detail.hpp"
#include "io/gltf_accessors.hpp"
#include "io/gltf_doc.hpp"

#include <map>
#include <sstream>
#include <tuple>

namespace vkskin::io::gltf {

// Limits against amplification (every clip has a slot per node; skinned vertices are validated
// and evaluated per distinct primitive). Far above the sample models (RecursiveSkeletons: 3360
// vertices, 924 nodes).
inline constexpr uint64_t kMaxClipJoints = uint64_t(1) << 21;
inline constexpr uint64_t kMaxSkinnedSlots = uint64_t(1) << 26;  // vertices x influence slots, all primitives

// What a file may make the importer hold beyond its own bytes (SPEC 8: 16 x bytes read + 64 MiB
// in all): decoded meshes and per-node clip slots each get 8 x the bytes + 24 MiB.
inline uint64_t derived_budget(uint64_t total_bytes) { return 8 * total_bytes + (uint64_t(24) << 20); }

inline std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

inline const std::vector<int> kAllInts{kByte, kUByte, kShort, kUShort};
inline const std::vector<int> kSignedInts{kByte, kShort};
class Importer {
 public:
  Importer(const Document& doc, Accessors& acc, std::string file) : d_(doc), acc_(acc), file_(std::move(file)) {}

  Asset run(Document&& names_source);

 private:
  [[noreturn]] void fail(const std::string& item, const std::string& problem,
                         ErrorCode code = ErrorCode::Format) const {
    throw Error(detail::at(file_, item), problem, code);
  }
  void warn(const std::string& item, const std::string& problem) {
    asset_.warnings.push_back(detail::at(file_, item) + ": " + problem);
  }

  void check_extensions();
  void check_references() const;
  void build_nodes();
  void build_skins();
  void build_meshes();
  // skin_index -1: a morph-only primitive (targets, no skin), bound to its node as its one joint.
  void build_primitive(int node_index, int mesh_index, int prim_index, int skin_index);
  void build_morph_targets(const PrimitiveDoc& prim, const std::string& item, int node_index, int mesh_index,
                           SkinnedMesh& mesh);
  const std::vector<float>* node_weights(int node_index) const;
  void build_clips();
  Clip build_clip(size_t index);

  enum class PathKind { Vec3, Rotation, Weights };
  struct CachedSampler {
    Track<glm::vec3> vec3;
    Track<glm::quat> quat;
    Track<float> scalar;
  };
  const std::vector<float>& sampler_times(int64_t input, const std::string& sitem);
  // weight_count: values per key of a weights sampler (PathKind::Weights).
  const CachedSampler& sampler_values(const SamplerDoc& smp, PathKind kind, const std::string& sitem,
                                      const std::string& path, size_t weight_count = 1);

  const Document& d_;
  Accessors& acc_;
  std::string file_;
  uint64_t skinned_slots_ = 0;
  Asset asset_;
  std::vector<std::vector<int32_t>> skin_nodes_;      // per skin: joint node indices
  std::vector<std::vector<glm::mat4>> skin_inverse_;  // per skin
  // (mesh, primitive, skin, node) -> Asset::meshes; node -1 unless the primitive has morph targets
  // (its weights are the node's).
  std::map<std::tuple<int, int, int, int>, size_t> mesh_of_;
  std::map<int64_t, std::vector<float>> times_;
  std::map<std::tuple<int64_t, int64_t, int, int, size_t>, CachedSampler> samplers_;
};

}  // namespace vkskin::io::gltf
