// SPDX-License-Identifier: MIT
#include "gpu/asset_packing.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/cpu/reference.hpp"
#include "gpu/records.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace vkskin::gpu {
namespace {

uint32_t ceil_log2(uint64_t n) {
  uint32_t b = 0;
  while ((uint64_t(1) << b) < n) ++b;
  return b;
}

glm::vec4 to_vec4(const glm::vec3& v) { return glm::vec4(v, 0.0f); }
glm::vec4 to_vec4(const glm::quat& q) { return glm::vec4(q.x, q.y, q.z, q.w); }

// Where `data` (n elements) already is in `arr`, or appends it; the table remembers it either way.
template <class T>
uint32_t store_once(std::vector<T>& arr, std::unordered_multimap<uint64_t, std::pair<uint32_t, uint32_t>>& known,
                    const T* data, size_t n) {
  const uint64_t h = content_hash(data, n * sizeof(T));
  const auto range = known.equal_range(h);
  for (auto it = range.first; it != range.second; ++it) {
    const auto [at, count] = it->second;
    if (count == n && at + n <= arr.size() && std::memcmp(arr.data() + at, data, n * sizeof(T)) == 0) return at;
  }
  const uint32_t at = uint32_t(arr.size());
  arr.insert(arr.end(), data, data + n);
  known.emplace(h, std::make_pair(at, uint32_t(n)));
  return at;
}

// True when some track's values equal an earlier track's: such clips are better stored with
// shared values (generic layout) than dense, which repeats them.
template <class T>
void note_values(const Track<T>& track, std::unordered_multimap<uint64_t, const void*>& seen, bool& repeated) {
  if (track.values.empty() || repeated) return;
  const size_t bytes = track.values.size() * sizeof(T);
  const uint64_t h = content_hash(track.values.data(), bytes);
  const auto range = seen.equal_range(h);
  for (auto it = range.first; it != range.second; ++it) {
    const auto* other = static_cast<const Track<T>*>(it->second);
    if (other->values.size() == track.values.size() && std::memcmp(other->values.data(), track.values.data(), bytes) == 0) {
      repeated = true;
      return;
    }
  }
  seen.emplace(h, &track);
}

}  // namespace

uint64_t content_hash(const void* data, size_t bytes) {
  uint64_t h = 1469598103934665603ull ^ bytes;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

// Runs an add_*'s appends and uploads; if anything throws, the host arrays are truncated back
// (the device arrays may keep grown capacity, which is harmless), so that a failed add_* leaves
// the evaluator as it was.
template <class Append>
void PackedAssets::append_assets(Append append, ArraySink& sink) {
  size_t sizes[HostArrays::kCount];
  size_t n = 0;
  arrays.for_each([&](const auto& v) { sizes[n++] = v.size(); });
  try {
    append();
    sink.sync(arrays);
  } catch (...) {
    n = 0;
    arrays.for_each([&](auto& v) { v.resize(sizes[n++]); });
    sink.rollback();
    throw;
  }
}

// Appends one track's descriptor; its key times are stored once evaluator-wide (so that the
// sampler reuses one key search across tracks sharing them), its values too unless the clip is
// dense (values track after track, places computed in the shader). Near-uniform key times get
// the rate-based lookup (exactness is kept by the shader's one-step correction, valid while
// every key is within a quarter interval of the uniform grid).
template <class T>
void PackedAssets::pack_track(const Track<T>& track, bool dense) {
  HostArrays& m = arrays;
  const uint32_t n = uint32_t(track.times.size());
  const uint32_t times_at = store_once(m.times, known_times, track.times.data(), n);
  std::vector<glm::vec4>& values = m.values;
  uint32_t values_at = uint32_t(values.size());
  if (dense) {
    for (const T& v : track.values) values.push_back(to_vec4(v));
  } else if (!track.values.empty()) {
    thread_local std::vector<glm::vec4> packed;
    packed.clear();
    for (const T& v : track.values) packed.push_back(to_vec4(v));
    values_at = store_once(values, known_values, packed.data(), packed.size());
  }
  glm::uvec4 d(times_at, values_at, n, uint32_t(track.interpolation));
  glm::uvec4 p(0);
  if (n >= 3) {
    const double t0 = track.times.front();
    const double dt = (double(track.times.back()) - t0) / double(n - 1);
    bool uniform = dt > 0.0;
    for (uint32_t k = 0; uniform && k < n; ++k) uniform = std::abs(double(track.times[k]) - (t0 + k * dt)) <= 0.25 * dt;
    if (uniform) {
      d.w |= 0x100u;
      const float t0f = track.times.front();
      const float inv = float(1.0 / dt);
      std::memcpy(&p.x, &t0f, 4);
      std::memcpy(&p.y, &inv, 4);
    }
  }
  m.tracks.push_back(d);
  m.tracks.push_back(p);
}

uint32_t PackedAssets::add_skeleton(const Skeleton& input, ArraySink& sink) {
  HostArrays& m = arrays;
  Skeleton s = input;
  std::vector<int32_t> old_to_new = validate_skeleton(s);
  const uint32_t n = uint32_t(s.joint_count());
  SkeletonRec rec{uint32_t(m.parents.size()), n, uint32_t(m.tracks.size() / 2), uint32_t(m.levels.size()), 0, 0,
                  std::move(old_to_new), skeleton_fingerprint(input)};
  // Level lists for the level-barrier composition: joints grouped by depth.
  std::vector<int32_t> depth(n);
  int32_t levels = 0;
  for (uint32_t j = 0; j < n; ++j) {
    depth[j] = s.parents[j] < 0 ? 0 : depth[s.parents[j]] + 1;
    levels = std::max(levels, depth[j] + 1);
  }
  std::vector<int32_t> level_list;
  level_list.push_back(levels);
  std::vector<int32_t> starts(levels + 1, 0);
  for (uint32_t j = 0; j < n; ++j) ++starts[depth[j] + 1];
  for (int32_t l = 0; l < levels; ++l) {
    rec.widest_level = std::max(rec.widest_level, uint32_t(starts[l + 1]));
    starts[l + 1] += starts[l];
  }
  rec.level_count = uint32_t(levels);
  level_list.insert(level_list.end(), starts.begin(), starts.end());
  std::vector<int32_t> joints(n);
  std::vector<int32_t> fill(starts.begin(), starts.end() - 1);
  for (uint32_t j = 0; j < n; ++j) joints[fill[depth[j]]++] = int32_t(j);
  level_list.insert(level_list.end(), joints.begin(), joints.end());

  // Commit only once everything that can throw has been done.
  append_assets([&] {
    for (uint32_t j = 0; j < n; ++j) {
      m.parents.push_back(s.parents[j]);
      m.rest.push_back(to_vec4(s.rest[j].translation));
      m.rest.push_back(to_vec4(s.rest[j].rotation));
      m.rest.push_back(to_vec4(s.rest[j].scale));
    }
    m.levels.insert(m.levels.end(), level_list.begin(), level_list.end());
    m.tracks.resize(m.tracks.size() + 6ull * n, glm::uvec4(0));  // the rest clip: 3 empty tracks per joint
  }, sink);
  skeletons.push_back(std::move(s));
  skeleton_recs.push_back(std::move(rec));
  return uint32_t(skeletons.size() - 1);
}

uint32_t PackedAssets::add_clip(uint32_t skeleton, const Clip& input, ArraySink& sink) {
  if (skeleton >= skeletons.size()) throw Error("clip " + quoted_name(input.name), "unknown skeleton id " + std::to_string(skeleton));
  const Skeleton& s = skeletons[skeleton];
  Clip c = input;
  if (c.joints.size() != s.joint_count()) {
    throw Error("clip " + quoted_name(c.name), std::to_string(c.joints.size()) + " joint track sets for a skeleton of " +
                                             std::to_string(s.joint_count()) + " joints");
  }
  remap_clip(c, skeleton_recs[skeleton].old_to_new);
  validate_clip(c, s);
  // Dense (shaders/sampling.glsl): every track present with the first track's times and
  // interpolation, and no values repeated (a shared sampler is stored once instead).
  const Track<glm::vec3>& first = c.joints.front().translation;
  bool dense = !first.empty();
  for (const JointTracks& jt : c.joints) {
    auto same = [&](const auto& tr) { return tr.interpolation == first.interpolation && tr.times == first.times; };
    dense = dense && same(jt.translation) && same(jt.rotation) && same(jt.scale);
  }
  if (dense) {
    std::unordered_multimap<uint64_t, const void*> seen_vec3, seen_quat;
    bool repeated = false;
    for (const JointTracks& jt : c.joints) {
      note_values(jt.translation, seen_vec3, repeated);
      note_values(jt.rotation, seen_quat, repeated);
      note_values(jt.scale, seen_vec3, repeated);
    }
    dense = !repeated;
  }
  const uint32_t track_base = uint32_t(arrays.tracks.size() / 2);
  const uint32_t ref_base = uint32_t(arrays.reference_poses.size());
  append_assets([&] {
    for (const JointTracks& jt : c.joints) {
      pack_track(jt.translation, dense);
      pack_track(jt.rotation, dense);
      pack_track(jt.scale, dense);
    }
    // The default reference of an additive layer (SPEC 9: the clip at its first key time).
    append_reference_pose(s, c, first_key_time(c));
  }, sink);
  // Loop work per joint for kLoopBudget: the worst joint's key searches and slerps.
  auto track_cost = [](const auto& tr, bool rotation) {
    const size_t n = tr.times.size();
    return (n <= 1 ? 0u : ceil_log2(n) + 2u) + (rotation ? kSlerpIterations : 0u);
  };
  uint32_t worst = 0;
  for (const JointTracks& jt : c.joints) {
    worst = std::max(worst, track_cost(jt.translation, false) + track_cost(jt.rotation, true) + track_cost(jt.scale, false));
  }
  clip_recs.push_back({skeleton, track_base, c.duration, dense ? kInstanceDenseClip : 0u, kLoopOverhead + worst, ref_base,
                       dense && first.interpolation == Interpolation::Linear});
  clips.push_back(std::move(c));
  return uint32_t(clips.size() - 1);
}

void PackedAssets::append_reference_pose(const Skeleton& skeleton, const Clip& clip, double time) {
  const cpu::LocalPose pose = cpu::sample_clip(skeleton, &clip, time, WrapMode::Clamp);
  for (size_t j = 0; j < skeleton.joint_count(); ++j) {
    const glm::dquat& r = pose.rotation[j];
    arrays.reference_poses.push_back(glm::vec4(glm::vec3(pose.translation[j]), 0.0f));
    arrays.reference_poses.push_back(glm::vec4(float(r.x), float(r.y), float(r.z), float(r.w)));
    arrays.reference_poses.push_back(glm::vec4(glm::vec3(pose.scale[j]), 0.0f));
  }
}

uint32_t PackedAssets::add_mask(uint32_t skeleton, const JointMask& mask, ArraySink& sink) {
  if (skeleton >= skeletons.size()) throw Error("mask", "unknown skeleton id " + std::to_string(skeleton));
  const SkeletonRec& rec = skeleton_recs[skeleton];
  if (mask.skeleton != rec.fingerprint) throw Error("mask", "built for another skeleton");
  if (mask.weights.size() != rec.joint_count) {
    throw Error("mask", std::to_string(mask.weights.size()) + " weights for a skeleton of " +
                            std::to_string(rec.joint_count) + " joints");
  }
  JointMask stored{std::vector<float>(rec.joint_count), skeleton_fingerprint(skeletons[skeleton])};
  for (size_t j = 0; j < mask.weights.size(); ++j) {
    const float w = mask.weights[j];
    if (!std::isfinite(w) || w < 0.0f || w > 1.0f) throw Error("mask joint " + std::to_string(j), "weight outside [0, 1]");
    stored.weights[rec.old_to_new[j]] = w;
  }
  const uint32_t base = uint32_t(arrays.masks.size());
  append_assets([&] { arrays.masks.insert(arrays.masks.end(), stored.weights.begin(), stored.weights.end()); }, sink);
  masks.push_back(std::move(stored));
  mask_recs.push_back({skeleton, base});
  return uint32_t(masks.size() - 1);
}

uint32_t PackedAssets::add_reference_pose(uint32_t clip, double time, ArraySink& sink) {
  if (clip >= clips.size()) throw Error("reference pose", "unknown clip id " + std::to_string(clip));
  if (!std::isfinite(time)) throw Error("reference pose", "time is not finite");
  const uint32_t skeleton = clip_recs[clip].skeleton;
  const uint32_t base = uint32_t(arrays.reference_poses.size());
  append_assets([&] { append_reference_pose(skeletons[skeleton], clips[clip], time); }, sink);
  reference_recs.push_back({clip, base, time});
  return uint32_t(reference_recs.size() - 1);
}

namespace {

// The skinning kernel's limits on a mesh's targets (docs/morph.md): entries per vertex (its loop
// runs once per instance of a chunk, within gallivm's silent iteration limit), and entry and
// target indices exact in the float texels that carry them.
void check_morph_limits(const SkinnedMesh& mesh, MeshRec& rec) {
  const size_t targets = mesh.morph_targets.size();
  if (targets == 0) return;
  const std::string item = "mesh " + quoted_name(mesh.name);
  constexpr uint64_t kExactFloat = uint64_t(1) << 24;
  if (targets >= kExactFloat) throw Error(item, std::to_string(targets) + " morph targets; the GPU path supports fewer than 2^24", ErrorCode::Limit);
  std::vector<uint32_t> per_vertex(mesh.vertex_count(), 0);
  uint64_t entries = 0;
  for (const MorphTarget& t : mesh.morph_targets) {
    for (uint32_t v : t.vertices) ++per_vertex[v];
    entries += t.vertices.size();
  }
  for (size_t v = 0; v < per_vertex.size(); ++v) {
    if (per_vertex[v] > kMaxMorphEntries) {
      throw Error(item + ": vertex " + std::to_string(v),
                  "moved by " + std::to_string(per_vertex[v]) + " morph targets; the GPU path supports " +
                      std::to_string(kMaxMorphEntries) + " per vertex (use --backend cpu)",
                  ErrorCode::Limit);
    }
  }
  if (entries >= kExactFloat) {
    throw Error(item, std::to_string(entries) + " (target, vertex) morph entries; the GPU path supports fewer than 2^24",
                ErrorCode::Limit);
  }
  rec.morph_targets = uint32_t(targets);
  rec.morph_entries = uint32_t(entries);
}

// A mesh's morph targets by vertex (morph.glsl's layout): one header texel per vertex, then per
// vertex its entries in target order, `stride` texels each.
void append_morph_targets(const SkinnedMesh& mesh, uint32_t stride, std::vector<glm::vec4>& out) {
  const size_t n = mesh.vertex_count();
  std::vector<uint32_t> first(n + 1, 0);
  for (const MorphTarget& t : mesh.morph_targets) {
    for (uint32_t v : t.vertices) ++first[v + 1];
  }
  for (size_t v = 0; v < n; ++v) first[v + 1] += first[v];
  for (size_t v = 0; v < n; ++v) out.push_back(glm::vec4(float(first[v]), float(first[v + 1] - first[v]), 0.0f, 0.0f));
  const size_t entry_base = out.size();
  out.resize(entry_base + size_t(first[n]) * stride, glm::vec4(0.0f));
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  std::vector<uint32_t> fill(first.begin(), first.end() - 1);
  // Targets in ascending order, so each vertex's entries are too.
  for (size_t k = 0; k < mesh.morph_targets.size(); ++k) {
    const MorphTarget& t = mesh.morph_targets[k];
    for (size_t e = 0; e < t.vertices.size(); ++e) {
      glm::vec4* at = &out[entry_base + size_t(fill[t.vertices[e]]++) * stride];
      at[0] = glm::vec4(t.positions[e], float(k));
      if (normals && !t.normals.empty()) at[1] = glm::vec4(t.normals[e], 0.0f);
      if (tangents && !t.tangents.empty()) at[normals ? 2 : 1] = glm::vec4(t.tangents[e], 0.0f);
    }
  }
}

}  // namespace

PreparedMesh PackedAssets::prepare_mesh(uint32_t skeleton, const SkinnedMesh& input) const {
  if (skeleton >= skeletons.size()) throw Error("mesh " + quoted_name(input.name), "unknown skeleton id " + std::to_string(skeleton));
  const Skeleton& s = skeletons[skeleton];
  PreparedMesh out{input, MeshRec{}};
  SkinnedMesh& mesh = out.mesh;
  validate_mesh(mesh, s.joint_count());
  remap_mesh(mesh, skeleton_recs[skeleton].old_to_new);
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  MeshRec& rec = out.rec;
  rec.skeleton = skeleton;
  rec.vertex_count = uint32_t(mesh.vertex_count());
  rec.vertex_stride = 1 + normals + tangents;
  rec.attributes = (normals ? 1u : 0u) | (tangents ? 2u : 0u);
  rec.influence_groups = (mesh.influences_per_vertex + 3) / 4;
  rec.skin_count = uint32_t(mesh.skin_joints.size());
  rec.out_stride = rec.vertex_stride;
  if (rec.influence_groups > kMaxInfluenceGroups) {
    throw Error("mesh " + quoted_name(input.name), std::to_string(mesh.influences_per_vertex) + " influences per vertex; the GPU path supports " +
                                                 std::to_string(4 * kMaxInfluenceGroups), ErrorCode::Limit);
  }
  rec.variant = skin_variant(rec.influence_groups, rec.attributes);
  check_morph_limits(mesh, rec);
  return out;
}

uint32_t PackedAssets::add_mesh(PreparedMesh prepared, ArraySink& sink) {
  const SkinnedMesh& mesh = prepared.mesh;
  MeshRec& rec = prepared.rec;
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  auto& skin_joints = arrays.skin_joints;
  auto& inverse_binds = arrays.inverse_binds;
  auto& vertices = arrays.vertices;
  auto& influence_joints = arrays.influence_joints;
  auto& influence_weights = arrays.influence_weights;
  rec.skin_base = uint32_t(skin_joints.size());
  rec.vertex_base = uint32_t(vertices.size());
  rec.influence_base = uint32_t(influence_joints.size());
  append_assets([&] {
    for (size_t k = 0; k < mesh.skin_joints.size(); ++k) {
      skin_joints.push_back(uint32_t(mesh.skin_joints[k]));
      const glm::mat4 ib = k < mesh.inverse_bind.size() ? mesh.inverse_bind[k] : glm::mat4(1.0f);
      for (int c = 0; c < 4; ++c) inverse_binds.push_back(ib[c]);
    }
    const uint32_t slots = mesh.influences_per_vertex;
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      vertices.push_back(glm::vec4(mesh.positions[v], 1.0f));
      if (normals) vertices.push_back(glm::vec4(mesh.normals[v], 0.0f));
      if (tangents) vertices.push_back(mesh.tangents[v]);
      for (uint32_t g = 0; g < rec.influence_groups; ++g) {
        glm::uvec4 j(0);
        glm::vec4 w(0.0f);
        for (uint32_t s4 = 0; s4 < 4; ++s4) {
          const uint32_t slot = g * 4 + s4;
          if (slot >= slots) break;
          j[s4] = mesh.joint_indices[v * slots + slot];
          w[s4] = mesh.weights[v * slots + slot];
        }
        influence_joints.push_back(j);
        influence_weights.push_back(w);
      }
    }
    if (rec.morph_targets != 0) append_morph_targets(mesh, rec.vertex_stride, vertices);
  }, sink);
  mesh_recs.push_back(rec);
  meshes.push_back(std::move(prepared.mesh));
  return uint32_t(meshes.size() - 1);
}

}  // namespace vkskin::gpu
