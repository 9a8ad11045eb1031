// SPDX-License-Identifier: MIT
#include "vkskin/cpu/reference.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/cpu/joint_worlds.hpp"

#include "vkskin/math/quat.hpp"
#include "vkskin/math/rotation.hpp"
#include "vkskin/model/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

namespace vkskin::cpu {
namespace {

constexpr double kFloatMax = std::numeric_limits<float>::max();

glm::dvec3 to_double(const glm::vec3& v) { return glm::dvec3(v); }
glm::dquat to_double(const glm::quat& q) { return glm::dquat(double(q.w), double(q.x), double(q.y), double(q.z)); }

glm::dvec4 as_vec4(const glm::dquat& q) { return {q.x, q.y, q.z, q.w}; }

std::string num(double x) { return std::to_string(x); }

bool finite(double x) { return std::isfinite(x); }
bool finite(const glm::dvec3& v) { return finite(v.x) && finite(v.y) && finite(v.z); }
bool finite(const glm::dquat& q) { return finite(q.x) && finite(q.y) && finite(q.z) && finite(q.w); }
bool finite(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!finite(m[c][r])) return false;
    }
  }
  return true;
}

// Representable as float32 (outputs are stored and compared as float32; SPEC section 3).
inline bool fits_float(double x) { return std::abs(x) <= kFloatMax; }
bool fits_float(const glm::dvec3& v) { return fits_float(v.x) && fits_float(v.y) && fits_float(v.z); }
bool fits_float(const glm::dmat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!fits_float(m[c][r])) return false;
    }
  }
  return true;
}

// Index of the key at or before t, clamped to a segment start so that a bad track cannot read
// outside its arrays.
size_t segment_start(const KeyArray<float>& times, double t) {
  const auto after = std::upper_bound(times.begin(), times.end(), t, [](double x, float key) { return x < key; });
  const size_t k = after == times.begin() ? 0 : size_t(after - times.begin()) - 1;
  return std::min(k, times.size() - 2);
}

glm::dquat unit(const glm::dquat& q) { return q / std::sqrt(quat_dot(q, q)); }

template <class T>
void check_track(const Track<T>& track, double t) {
  if (!std::isfinite(t)) throw Error("track", "sample time " + num(t) + " is not finite");
  if (track.times.empty()) throw Error("track", "has no keys");
  const size_t per_key = track.interpolation == Interpolation::CubicSpline ? 3 : 1;
  if (track.values.size() != track.times.size() * per_key) {
    throw Error("track", std::to_string(track.values.size()) + " values for " + std::to_string(track.times.size()) +
                             " keys (" + interpolation_name(track.interpolation) + " needs " +
                             std::to_string(per_key) + " per key)");
  }
  if (track.interpolation != Interpolation::Step && track.interpolation != Interpolation::Linear &&
      track.interpolation != Interpolation::CubicSpline) {
    throw Error("track", "unknown interpolation " + std::to_string(int(track.interpolation)));
  }
}

// glTF sampling of one track; Lerp is lerp for vectors and shortest-arc slerp for rotations.
template <class Stored, class Value, class Lerp, class Finish>
Value sample(const Track<Stored>& track, double t, Lerp lerp, Finish finish) {
  check_track(track, t);
  const bool cubic = track.interpolation == Interpolation::CubicSpline;
  auto value = [&](size_t key) { return to_double(track.values[cubic ? 3 * key + 1 : key]); };
  const size_t last = track.key_count() - 1;
  if (!std::isfinite(track.times.front()) || !std::isfinite(track.times[last])) {
    throw Error("track", "key time is not finite");
  }
  if (t <= track.times.front()) return value(0);
  if (t >= track.times[last]) return value(last);
  const size_t k = segment_start(track.times, t);
  const double t0 = track.times[k];
  const double dt = double(track.times[k + 1]) - t0;
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw Error("track: key " + std::to_string(k + 1), "time is not after the previous key's");
  }
  const double u = std::clamp((t - t0) / dt, 0.0, 1.0);
  switch (track.interpolation) {
    case Interpolation::Step: return value(k);
    case Interpolation::Linear: return lerp(value(k), value(k + 1), u);
    case Interpolation::CubicSpline: {
      // glTF 2.0 Appendix C: out-tangent of key k and in-tangent of key k+1, scaled by the interval.
      const auto m0 = to_double(track.values[3 * k + 2]);
      const auto m1 = to_double(track.values[3 * (k + 1)]);
      return finish(value(k), m0, value(k + 1), m1, dt, u);
    }
  }
  return value(k);
}

inline double max_abs(const glm::dmat3& m) {
  double a = 0.0;
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) a = std::max(a, std::abs(m[c][r]));
  }
  return a;
}

// cofactor(M) = det(M) * inverse(M)^T, defined for singular M too: column c is the cross product
// of the other two columns.
glm::dmat3 cofactor(const glm::dmat3& m) {
  return glm::dmat3(glm::cross(m[1], m[2]), glm::cross(m[2], m[0]), glm::cross(m[0], m[1]));
}

// SPEC section 3, with |J3| the largest absolute element.
inline bool singular(const glm::dmat3& j3) {
  const double a = max_abs(j3);
  return !(std::abs(glm::determinant(j3)) > 1e-12 * std::max(1.0, a * a * a));
}

}  // namespace

bool is_singular_joint(const glm::dmat3& j3) { return singular(j3); }

double wrap_time(double t, double duration, WrapMode wrap) {
  if (!std::isfinite(t)) throw Error("sample time", num(t) + " is not finite");
  if (!std::isfinite(duration) || duration < 0.0) throw Error("clip duration", num(duration) + " is not finite and >= 0");
  if (wrap == WrapMode::Loop && duration > 0.0) {
    const double local = t - duration * std::floor(t / duration);
    // Rounding can land exactly on duration for t just below a multiple of it.
    return local >= duration ? 0.0 : local;
  }
  return t;
}

glm::dvec3 sample_track(const Track<glm::vec3>& track, double t) {
  return sample<glm::vec3, glm::dvec3>(
      track, t, [](const glm::dvec3& a, const glm::dvec3& b, double u) { return a + (b - a) * u; },
      [](const glm::dvec3& p0, const glm::dvec3& m0, const glm::dvec3& p1, const glm::dvec3& m1, double dt,
         double u) { return hermite(p0, m0 * dt, p1, m1 * dt, u); });
}

glm::dquat sample_track(const Track<glm::quat>& track, double t) {
  const glm::dquat q = sample<glm::quat, glm::dquat>(
      track, t, [](const glm::dquat& a, const glm::dquat& b, double u) { return slerp_shortest(unit(a), unit(b), u); },
      [](const glm::dquat& p0, const glm::dquat& m0, const glm::dquat& p1, const glm::dquat& m1, double dt,
         double u) {
        // Cubic rotations interpolate the four components, then normalize (glTF 2.0 Appendix C).
        const glm::dvec4 q = hermite(as_vec4(p0), as_vec4(m0) * dt, as_vec4(p1), as_vec4(m1) * dt, u);
        // Tangents can cancel the keys; the key at or before t is the documented answer then.
        return glm::dot(q, q) > 0.0 && finite(glm::dot(q, q)) ? quat_from_vec4(q) : p0;
      });
  // Keys are float-rounded unit quaternions: renormalizing in double removes their length error.
  const double len = std::sqrt(quat_dot(q, q));
  if (!(len > 0.0) || !std::isfinite(len)) throw Error("track", "rotation key is a zero or non-finite quaternion");
  return q / len;
}

namespace {

void check_rest(const Skeleton& skeleton) {
  if (skeleton.rest.size() != skeleton.joint_count()) {
    throw Error("skeleton", std::to_string(skeleton.rest.size()) + " rest transforms for " +
                                std::to_string(skeleton.joint_count()) + " joints");
  }
}

// sample_clip's checks of the clip as a whole; returns the local time.
double check_clip(const Skeleton& skeleton, const Clip& clip, double t, WrapMode wrap) {
  if (clip.joints.size() != skeleton.joint_count()) {
    throw Error("clip " + quoted_name(clip.name), "has tracks for " + std::to_string(clip.joints.size()) +
                                                " joints, skeleton has " + std::to_string(skeleton.joint_count()));
  }
  return wrap_time(t, clip.duration, wrap);
}

struct JointLocal {
  glm::dvec3 translation;
  glm::dquat rotation;
  glm::dvec3 scale;
};

// Joint j's local pose: its rest values, then its tracks sampled at local_t (clip may be null).
JointLocal sample_joint(const Skeleton& skeleton, const Clip* clip, size_t j, double local_t) {
  const Transform& rest = skeleton.rest[j];
  JointLocal local{to_double(rest.translation), to_double(rest.rotation), to_double(rest.scale)};
  if (clip == nullptr) return local;
  const JointTracks& tracks = clip->joints[j];
  try {
    if (!tracks.translation.empty()) local.translation = sample_track(tracks.translation, local_t);
    if (!tracks.rotation.empty()) local.rotation = sample_track(tracks.rotation, local_t);
    if (!tracks.scale.empty()) local.scale = sample_track(tracks.scale, local_t);
  } catch (const Error& e) {
    throw Error("clip " + quoted_name(clip->name) + ": joint " + std::to_string(j) + ": " + e.item(), e.problem(), e.code());
  }
  return local;
}

void check_root(const glm::dmat4& root) {
  if (!finite(root) || !fits_float(root)) throw Error("root matrix", "is not finite or overflows float32");
}

void check_parent(const Skeleton& skeleton, size_t j) {
  const int32_t parent = skeleton.parents[j];
  if (parent < -1 || parent >= int32_t(j)) {
    throw Error("joint " + std::to_string(j), "parent index " + std::to_string(parent) +
                                                  " is not -1 or an earlier joint [0, " + std::to_string(j) + ")");
  }
}

}  // namespace

// world[j] = parent_world * local[j], with compose()'s checks of joint j.
glm::dmat4 compose_joint(const glm::dmat4& parent_world, size_t j, const glm::dvec3& translation, const glm::dquat& q,
                         const glm::dvec3& scale) {
  const auto joint = [j] { return "joint " + std::to_string(j); };  // built only for an error
  if (!finite(translation) || !finite(q) || !finite(scale)) throw Error(joint(), "local pose is not finite");
  const double q_len = std::sqrt(quat_dot(q, q));
  if (!(q_len > 0.0) || !std::isfinite(q_len)) throw Error(joint(), "rotation is a zero quaternion");
  const glm::dmat4 local = trs_matrix(translation, q / q_len, scale);
  const glm::dmat4 world = parent_world * local;
  if (!fits_float(world)) throw Error(joint(), "world matrix overflows float32");
  return world;
}

LocalPose rest_pose(const Skeleton& skeleton) {
  check_rest(skeleton);
  LocalPose pose;
  for (const Transform& rest : skeleton.rest) {
    pose.translation.push_back(to_double(rest.translation));
    pose.rotation.push_back(to_double(rest.rotation));
    pose.scale.push_back(to_double(rest.scale));
  }
  return pose;
}

LocalPose sample_clip(const Skeleton& skeleton, const Clip* clip, double t, WrapMode wrap) {
  if (!std::isfinite(t)) throw Error("sample time", num(t) + " is not finite");
  LocalPose pose = rest_pose(skeleton);
  if (clip == nullptr) return pose;
  const double local_t = check_clip(skeleton, *clip, t, wrap);
  for (size_t j = 0; j < clip->joints.size(); ++j) {
    const JointLocal local = sample_joint(skeleton, clip, j, local_t);
    pose.translation[j] = local.translation;
    pose.rotation[j] = local.rotation;
    pose.scale[j] = local.scale;
  }
  return pose;
}

std::vector<glm::dmat4> compose(const Skeleton& skeleton, const LocalPose& pose, const glm::dmat4& root) {
  const size_t n = skeleton.joint_count();
  if (pose.translation.size() != n || pose.rotation.size() != n || pose.scale.size() != n) {
    throw Error("pose", std::to_string(pose.translation.size()) + " translations, " +
                            std::to_string(pose.rotation.size()) + " rotations, " + std::to_string(pose.scale.size()) +
                            " scales for " + std::to_string(n) + " joints");
  }
  check_root(root);
  std::vector<glm::dmat4> world(n);
  for (size_t j = 0; j < n; ++j) {
    check_parent(skeleton, j);
    const int32_t parent = skeleton.parents[j];
    world[j] = compose_joint(parent < 0 ? root : world[parent], j, pose.translation[j], pose.rotation[j], pose.scale[j]);
  }
  return world;
}

JointWorlds::JointWorlds(const Skeleton& skeleton, const Clip* clip, double t, WrapMode wrap,
                         const std::vector<bool>& keep, const glm::dmat4& root)
    : skeleton_(&skeleton), clip_(clip), root_(root) {
  // sample_clip's checks, in its order: the time, the rest transforms, the clip, every track.
  if (!std::isfinite(t)) throw Error("sample time", num(t) + " is not finite");
  check_rest(skeleton);
  const size_t n = skeleton.joint_count();
  if (clip != nullptr) {
    local_t_ = check_clip(skeleton, *clip, t, wrap);
    for (size_t j = 0; j < n; ++j) sample_joint(skeleton, clip, j, local_t_);
  }
  // compose's checks, in its order (its pose-size check cannot fail here).
  check_root(root);
  slot_.assign(n, kNotKept);
  size_t kept = 0;
  for (size_t j = 0; j < n; ++j) {
    check_parent(skeleton, j);
    const int32_t parent = skeleton.parents[j];
    if (parent >= 0 && slot_[size_t(parent)] == kNotKept) slot_[size_t(parent)] = uint32_t(kept++);
    if (j < keep.size() && keep[j] && slot_[j] == kNotKept) slot_[j] = uint32_t(kept++);
  }
  if (kept >= kNotKept) throw Error("skeleton", "too many joints");
  kept_.resize(kept);
  for (size_t j = 0; j < n; ++j) {
    const int32_t parent = skeleton.parents[j];
    const JointLocal local = sample_joint(skeleton, clip, j, local_t_);
    const glm::dmat4 world = compose_joint(parent < 0 ? root : kept_[slot_[size_t(parent)]], j, local.translation,
                                           local.rotation, local.scale);
    if (slot_[j] != kNotKept) kept_[slot_[j]] = world;
  }
}

glm::dmat4 JointWorlds::world(size_t joint) const {
  if (joint >= slot_.size()) {
    throw Error("joint " + std::to_string(joint), "out of range [0, " + std::to_string(slot_.size()) + ")");
  }
  if (slot_[joint] != kNotKept) return kept_[slot_[joint]];
  const int32_t parent = skeleton_->parents[joint];
  const JointLocal local = sample_joint(*skeleton_, clip_, joint, local_t_);
  return compose_joint(parent < 0 ? root_ : kept_[slot_[size_t(parent)]], joint, local.translation, local.rotation,
                       local.scale);
}

namespace {

// world(j) for j in [0, joint_count).
template <class World>
std::vector<glm::dmat4> skinning_matrices_of(const SkinnedMesh& mesh, size_t joint_count, const World& world_of) {
  const auto item = [&mesh] { return "mesh " + quoted_name(mesh.name); };
  if (!mesh.inverse_bind.empty() && mesh.inverse_bind.size() != mesh.skin_joints.size()) {
    throw Error(item(), std::to_string(mesh.inverse_bind.size()) + " inverse bind matrices for " +
                          std::to_string(mesh.skin_joints.size()) + " skin joints");
  }
  std::vector<glm::dmat4> joint_matrices(mesh.skin_joints.size());
  for (size_t k = 0; k < mesh.skin_joints.size(); ++k) {
    const auto joint = [&] { return item() + ": skin joint " + std::to_string(k); };
    const int32_t j = mesh.skin_joints[k];
    if (j < 0 || size_t(j) >= joint_count) {
      throw Error(joint(), "skeleton joint " + std::to_string(j) + " out of range [0, " + std::to_string(joint_count) +
                             ")");
    }
    const glm::dmat4 inverse_bind = mesh.inverse_bind.empty() ? glm::dmat4(1.0) : glm::dmat4(mesh.inverse_bind[k]);
    if (!finite(inverse_bind)) throw Error(joint(), "inverse bind matrix is not finite");
    const glm::dmat4 world = world_of(size_t(j));
    if (!finite(world)) throw Error(joint(), "world matrix of skeleton joint " + std::to_string(j) + " is not finite");
    joint_matrices[k] = world * inverse_bind;
    if (!fits_float(joint_matrices[k])) throw Error(joint(), "skinning matrix overflows float32");
  }
  return joint_matrices;
}

}  // namespace

std::vector<glm::dmat4> skinning_matrices(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& world) {
  return skinning_matrices_of(mesh, world.size(), [&world](size_t j) { return world[j]; });
}

std::vector<glm::dmat4> skinning_matrices(const SkinnedMesh& mesh, const JointWorlds& world) {
  return skinning_matrices_of(mesh, world.size(), [&world](size_t j) { return world.world(j); });
}

namespace {

// The mesh's own inputs: array sizes.
void check_mesh_arrays(const SkinnedMesh& mesh) {
  const std::string item = "mesh " + quoted_name(mesh.name);
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  if (mesh.joint_indices.size() != n * slots || mesh.weights.size() != n * slots) {
    throw Error(item, "influence arrays hold " + std::to_string(mesh.joint_indices.size()) + " joints and " +
                          std::to_string(mesh.weights.size()) + " weights, expected " + std::to_string(n * slots));
  }
  if (!mesh.normals.empty() && mesh.normals.size() != n) {
    throw Error(item, std::to_string(mesh.normals.size()) + " normals for " + std::to_string(n) + " vertices");
  }
  if (!mesh.tangents.empty() && mesh.tangents.size() != n) {
    throw Error(item, std::to_string(mesh.tangents.size()) + " tangents for " + std::to_string(n) + " vertices");
  }
}

// What a frame brings: the joint matrices.
void check_joint_matrices(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  for (size_t k = 0; k < joint_matrices.size(); ++k) {
    if (!finite(joint_matrices[k]) || !fits_float(joint_matrices[k])) {
      throw Error("mesh " + quoted_name(mesh.name) + ": skin joint " + std::to_string(k),
                  "skinning matrix is not finite or overflows float32");
    }
  }
}

// The mesh's own inputs per vertex: joint indices below joint_count, weights, attributes.
// Returns 1 + the largest joint index.
size_t check_vertices(const SkinnedMesh& mesh, size_t joint_count) {
  const std::string item = "mesh " + quoted_name(mesh.name);
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  size_t needed = 0;
  for (size_t v = 0; v < n; ++v) {
    double sum = 0.0;
    const auto vertex = [&] { return item + ": vertex " + std::to_string(v); };
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      if (mesh.joint_indices[i] >= joint_count) {
        throw Error(vertex(), "joint index " + std::to_string(mesh.joint_indices[i]) + " out of range [0, " +
                                std::to_string(joint_count) + ")");
      }
      needed = std::max<size_t>(needed, size_t(mesh.joint_indices[i]) + 1);
      const float w = mesh.weights[i];
      if (!std::isfinite(w) || w < 0.0f) throw Error(vertex(), "weight " + num(w) + " is not finite and >= 0");
      sum += w;
    }
    if (!(sum > 0.0)) throw Error(vertex(), "all joint weights are zero");
    const auto bad = [&](const auto& x) { return !finite(glm::dvec3(x)); };
    if (bad(mesh.positions[v]) || (!mesh.normals.empty() && bad(mesh.normals[v])) ||
        (!mesh.tangents.empty() && bad(glm::dvec3(mesh.tangents[v])))) {
      throw Error(vertex(), "attribute is not finite");
    }
  }
  return needed;
}

// skin_*'s checks of a mesh and its joint matrices in one call, in this order.
void check_mesh(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  check_mesh_arrays(mesh);
  check_joint_matrices(mesh, joint_matrices);
  check_vertices(mesh, joint_matrices.size());
}

// A CheckedMesh's per-frame checks: the joint matrices, and enough of them for its indices (the
// vertex check names the first index out of range).
void check_frame(const SkinnedMesh& mesh, size_t joints_needed, const std::vector<glm::dmat4>& joint_matrices) {
  check_joint_matrices(mesh, joint_matrices);
  if (joint_matrices.size() < joints_needed) check_vertices(mesh, joint_matrices.size());
}

// The bind attributes skinning reads: the mesh's, or the morphed ones (SPEC 14).
struct BindSource {
  const SkinnedMesh& mesh;
  const MorphedVertices* morphed;
  BindSource(const SkinnedMesh& m, const MorphedVertices* mv) : mesh(m), morphed(mv) {
    const size_t n = m.vertex_count();
    if (mv && (mv->positions.size() != n || mv->normals.size() != m.normals.size() ||
               mv->tangents.size() != m.tangents.size())) {
      throw Error("mesh " + quoted_name(m.name), "morphed vertices do not match the mesh");
    }
  }
  glm::dvec3 position(size_t v) const { return morphed ? morphed->positions[v] : glm::dvec3(mesh.positions[v]); }
  glm::dvec3 normal(size_t v) const { return morphed ? morphed->normals[v] : glm::dvec3(mesh.normals[v]); }
  glm::dvec3 tangent(size_t v) const { return morphed ? morphed->tangents[v] : glm::dvec3(mesh.tangents[v]); }
};

[[noreturn, gnu::noinline, gnu::cold]] void position_overflows(const SkinnedMesh& mesh, size_t v) {
  throw Error("mesh " + quoted_name(mesh.name) + ": vertex " + std::to_string(v), "position overflows float32");
}

inline void check_position(const SkinnedMesh& mesh, size_t v, const glm::dvec3& p) {
  if (!fits_float(p)) position_overflows(mesh, v);
}

// A blended direction (normal or tangent) of SPEC section 3. `regular` sums the regular joints'
// terms; it counts as zero (absent or cancelled) when its length is <= 1e-12 * scale, scale being
// sum_i w_i |M_i| |d| over those terms (M_i the matrix applied to the bind direction d, max-abs
// norm). Then `fallback(B)` * d with B = sum_i w_i J3_i over all influences (cofactor(B) n for
// normals, B t for tangents), zero when shorter than 1e-12 * |B|^2 |n| (resp. |B| |t|); then the
// normalized bind direction; a zero bind direction stays zero.
// Out of line: the common path stays short enough to inline into the vertex loop.
template <class Blend>
[[gnu::noinline]] glm::dvec3 fallback_direction(const Blend& blend3, bool cofactor_rule, const glm::dvec3& bind) {
  const glm::dmat3 b = blend3();
  const double b_max = max_abs(b);
  const glm::dvec3 f = (cofactor_rule ? cofactor(b) : b) * bind;
  const double f_len = glm::length(f);
  const double b_len = glm::length(bind);
  if (f_len > 1e-12 * (cofactor_rule ? b_max * b_max : b_max) * b_len && f_len > 0.0) return f / f_len;
  return b_len > 0.0 ? bind / b_len : glm::dvec3(0.0);
}

template <class Blend>
[[gnu::always_inline]] inline glm::dvec3 finish_direction(const glm::dvec3& regular, double scale, const Blend& blend3,
                                                          bool cofactor_rule, const glm::dvec3& bind) {
  const double len = glm::length(regular);
  if (len > 1e-12 * scale && len > 0.0) return regular / len;
  return fallback_direction(blend3, cofactor_rule, bind);
}

// The 3x3 parts of the joint matrices with what the blends need of them.
struct JointParts {
  std::vector<glm::dmat3> j3;
  std::vector<glm::dmat3> normal;  // inverse(J3)^T = cofactor(J3) / det(J3); regular joints only
  std::vector<double> j3_max, normal_max;
  std::vector<char> regular;

  explicit JointParts(const std::vector<glm::dmat4>& joint_matrices) {
    const size_t n = joint_matrices.size();
    j3.resize(n), normal.resize(n), j3_max.resize(n), normal_max.resize(n), regular.resize(n);
    for (size_t k = 0; k < n; ++k) {
      j3[k] = glm::dmat3(joint_matrices[k]);
      j3_max[k] = max_abs(j3[k]);
      regular[k] = !singular(j3[k]);
      if (regular[k]) normal[k] = cofactor(j3[k]) / glm::determinant(j3[k]);
      normal_max[k] = max_abs(normal[k]);
    }
  }
};

// sum_i w_i J3_i over the vertex's influences, for the singular fallback.
glm::dmat3 blend_j3(const SkinnedMesh& mesh, const JointParts& parts, size_t v) {
  glm::dmat3 b(0.0);
  const size_t slots = mesh.influences_per_vertex;
  for (size_t i = v * slots; i < (v + 1) * slots; ++i) b += double(mesh.weights[i]) * parts.j3[mesh.joint_indices[i]];
  return b;
}

}  // namespace

CheckedMesh::CheckedMesh(const SkinnedMesh& mesh, Prechecked p) : mesh_(&mesh), frame_checked_(true) {
  if (!p.bind_lengths) return;
  normal_length_.reserve(mesh.normals.size());
  for (const glm::vec3& n : mesh.normals) normal_length_.push_back(glm::length(glm::dvec3(n)));
  tangent_length_.reserve(mesh.tangents.size());
  for (const glm::vec4& t : mesh.tangents) tangent_length_.push_back(glm::length(glm::dvec3(t)));
}

namespace {
const SkinnedMesh& with_arrays_checked(const SkinnedMesh& mesh) {
  check_mesh_arrays(mesh);
  return mesh;
}
}  // namespace

CheckedMesh::CheckedMesh(const SkinnedMesh& mesh) : CheckedMesh(with_arrays_checked(mesh), Prechecked{}) {
  joints_needed_ = check_vertices(mesh, SIZE_MAX);
  frame_checked_ = false;
}

SkinnedVertices skin_linear_blend(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  check_mesh(mesh, joint_matrices);
  return CheckedMesh(mesh, CheckedMesh::Prechecked{}).linear_blend(joint_matrices);
}

SkinnedVertices CheckedMesh::linear_blend(const std::vector<glm::dmat4>& joint_matrices,
                                          const MorphedVertices* morphed) const {
  const SkinnedMesh& mesh = *mesh_;
  if (!frame_checked_) check_frame(mesh, joints_needed_, joint_matrices);
  const BindSource bind(mesh, morphed);
  // SPEC section 3: each regular joint's normal matrix is inverse(J3)^T; singular joints (zero or
  // flat scale) move positions but add nothing to normals or tangents.
  const JointParts parts(joint_matrices);
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  SkinnedVertices out;
  out.positions.resize(n);
  if (normals) out.normals.resize(n);
  if (tangents) out.tangents.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec4 p(bind.position(v), 1.0);
    const glm::dvec3 bind_n = normals ? bind.normal(v) : glm::dvec3(0.0);
    const glm::dvec3 bind_t = tangents ? bind.tangent(v) : glm::dvec3(0.0);
    glm::dvec3 position(0.0), normal(0.0), tangent(0.0);
    double normal_scale = 0.0, tangent_scale = 0.0;
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      const double w = mesh.weights[i];
      if (w == 0.0) continue;
      const uint32_t joint = mesh.joint_indices[i];
      position += w * glm::dvec3(joint_matrices[joint] * p);
      if (!parts.regular[joint]) continue;
      if (normals) {
        normal += w * (parts.normal[joint] * bind_n);
        normal_scale += w * parts.normal_max[joint];
      }
      if (tangents) {
        tangent += w * (parts.j3[joint] * bind_t);
        tangent_scale += w * parts.j3_max[joint];
      }
    }
    check_position(mesh, v, position);
    out.positions[v] = position;
    const auto blend3 = [&] { return blend_j3(mesh, parts, v); };
    if (normals) out.normals[v] = finish_direction(normal, normal_scale * (morphed ? glm::length(bind_n) : normal_length_[v]), blend3, true, bind_n);
    if (tangents) {
      out.tangents[v] = finish_direction(tangent, tangent_scale * (morphed ? glm::length(bind_t) : tangent_length_[v]), blend3,
                                       false, bind_t);
    }
  }
  return out;
}

namespace {

// A unit dual quaternion real + eps * dual for a rotation r and translation t: dual = 0.5 * (t, 0) * r.
struct DualQuat {
  glm::dquat real;
  glm::dquat dual;
};

DualQuat dual_quat_from_rigid(const glm::dquat& r, const glm::dvec3& t) {
  return {r, glm::dquat(0.0, t.x, t.y, t.z) * r * 0.5};
}

// The stored sign of a joint's rotation (q and -q are one rotation): the first of w, x, y, z with
// |component| > kCanonicalSignComponent is made positive. It decides only hemisphere ties; the
// threshold keeps exact zeros (axis-aligned mirrors give w = 0) from deciding by rounding noise.
glm::dquat canonical_sign(const glm::dquat& q) {
  for (const double c : {q.w, q.x, q.y, q.z}) {
    if (std::abs(c) > kCanonicalSignComponent) return c < 0.0 ? -q : q;
  }
  return q;  // unreachable for a unit quaternion (one component is >= 0.5)
}

}  // namespace

SkinnedVertices skin_dual_quaternion(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  check_mesh(mesh, joint_matrices);
  return CheckedMesh(mesh, CheckedMesh::Prechecked{}).dual_quaternion(joint_matrices);
}

SkinnedVertices CheckedMesh::dual_quaternion(const std::vector<glm::dmat4>& joint_matrices,
                                             const MorphedVertices* morphed) const {
  const SkinnedMesh& mesh = *mesh_;
  if (!frame_checked_) check_frame(mesh, joints_needed_, joint_matrices);
  const BindSource bind(mesh, morphed);
  // Split each joint matrix M = [R * S | t] by polar decomposition: the rigid part is blended as
  // dual quaternions, the stretch S linearly (Kavan, Collins, Zara, O'Sullivan 2007, section 4).
  // polar_decompose makes R proper for mirrored joints ((-Q)(-S), SPEC section 3) and falls back to
  // its SVD path where Newton fails. A joint that is singular by SPEC 3's test takes the nearest
  // proper rotation (nearest_rotation_decompose; its determinant counts as zero, so no mirror
  // rule), the same test and choice as shaders/quat.glsl. R * S = M holds for every joint.
  const size_t joints = joint_matrices.size();
  const JointParts parts(joint_matrices);
  std::vector<DualQuat> rigid(joints);
  std::vector<glm::dmat3> stretch(joints);
  for (size_t k = 0; k < joints; ++k) {
    const PolarDecomposition<double> polar =
        parts.regular[k] ? polar_decompose(parts.j3[k]) : nearest_rotation_decompose(parts.j3[k]);
    rigid[k] = dual_quat_from_rigid(canonical_sign(matrix_to_quat(polar.rotation)), glm::dvec3(joint_matrices[k][3]));
    stretch[k] = polar.stretch;
  }
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  SkinnedVertices out;
  out.positions.resize(n);
  if (normals) out.normals.resize(n);
  if (tangents) out.tangents.resize(n);
  for (size_t v = 0; v < n; ++v) {
    // Blend in the hemisphere of the first influence with non-zero weight. `regular_only` skips the
    // singular joints: the blend for normals and tangents (SPEC section 3).
    const auto blend = [&](bool regular_only, glm::dquat& real, glm::dquat& dual, glm::dmat3& s) {
      real = dual = glm::dquat(0, 0, 0, 0);
      s = glm::dmat3(0.0);
      const glm::dquat* pivot = nullptr;
      bool skipped = false;
      for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
        const double w = mesh.weights[i];
        if (w == 0.0) continue;
        const uint32_t joint = mesh.joint_indices[i];
        if (!parts.regular[joint]) {
          skipped = true;
          if (regular_only) continue;
        }
        const DualQuat& dq = rigid[joint];
        if (pivot == nullptr) pivot = &dq.real;
        // So that q and -q do not cancel. A tie (|dot| <= kHemisphereTie: rotations 180 degrees
        // apart, as (-Q) of joints mirrored along different axes are) keeps the canonical sign,
        // so that float and double agree (reference.hpp).
        const double sign = glm::dot(*pivot, dq.real) < -kHemisphereTie ? -1.0 : 1.0;
        real = real + dq.real * (w * sign);
        dual = dual + dq.dual * (w * sign);
        s += w * stretch[joint];
      }
      return std::make_pair(pivot != nullptr, skipped);
    };
    glm::dquat real, dual;
    glm::dmat3 s;
    const bool any_singular = blend(false, real, dual, s).second;
    // The pivot rule keeps every term within 90 degrees (and kHemisphereTie) of the pivot, so the
    // norm is >= its weight - kHemisphereTie.
    const double norm = glm::length(real);
    real = real / norm;
    dual = dual / norm;
    // Translation of a unit dual quaternion: t = 2 * dual * conj(real).
    const glm::dquat tq = dual * glm::conjugate(real) * 2.0;
    const glm::dmat3 rotation = glm::mat3_cast(real);
    const glm::dvec3 position = rotation * (s * bind.position(v)) + glm::dvec3(tq.x, tq.y, tq.z);
    check_position(mesh, v, position);
    out.positions[v] = position;
    if (!normals && !tangents) continue;

    // The regular influences' blended 3x3 part M_n = R_n S_n; its normal matrix if it is regular.
    glm::dmat3 m_n = rotation * s;
    bool has_regular = true;
    if (any_singular) {
      glm::dquat regular_real, regular_dual;
      glm::dmat3 regular_s;
      has_regular = blend(true, regular_real, regular_dual, regular_s).first;
      if (has_regular) m_n = glm::mat3_cast(regular_real / glm::length(regular_real)) * regular_s;
    }
    has_regular = has_regular && !singular(m_n);
    const auto blend3 = [&] { return blend_j3(mesh, parts, v); };
    if (normals) {
      const glm::dvec3 bind_n = bind.normal(v);
      const glm::dvec3 normal = has_regular ? cofactor(m_n) / glm::determinant(m_n) * bind_n : glm::dvec3(0.0);
      out.normals[v] = finish_direction(normal, 0.0, blend3, true, bind_n);
    }
    if (tangents) {
      const glm::dvec3 bind_t = bind.tangent(v);
      const glm::dvec3 tangent = has_regular ? m_n * bind_t : glm::dvec3(0.0);
      out.tangents[v] = finish_direction(tangent, 0.0, blend3, false, bind_t);
    }
  }
  return out;
}


SkinnedVertices skin_morphed(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices,
                             std::span<const double> weights, bool dual_quaternion) {
  std::optional<MorphedVertices> morphed;
  if (any_morph_weight(weights)) morphed = morph_vertices(mesh, weights);
  const MorphedVertices* m = morphed ? &*morphed : nullptr;
  check_mesh(mesh, joint_matrices);
  const CheckedMesh checked(mesh, CheckedMesh::Prechecked{.bind_lengths = m == nullptr});
  return dual_quaternion ? checked.dual_quaternion(joint_matrices, m) : checked.linear_blend(joint_matrices, m);
}

}  // namespace vkskin::cpu
