#include "cpu/reference.hpp"

#include "math/quat.hpp"
#include "math/rotation.hpp"

#include <algorithm>
#include <cmath>

namespace vkskin::cpu {
namespace {

glm::dvec3 to_double(const glm::vec3& v) { return glm::dvec3(v); }
glm::dquat to_double(const glm::quat& q) { return glm::dquat(double(q.w), double(q.x), double(q.y), double(q.z)); }

glm::dvec4 as_vec4(const glm::dquat& q) { return {q.x, q.y, q.z, q.w}; }

// Index of the key at or before t (t inside the track's range).
size_t segment_start(const std::vector<float>& times, double t) {
  const auto after = std::upper_bound(times.begin(), times.end(), t, [](double x, float key) { return x < key; });
  return size_t(after - times.begin()) - 1;
}

// glTF sampling of one track; Lerp is lerp for vectors and shortest-arc slerp for rotations.
template <class Stored, class Value, class Lerp, class Finish>
Value sample(const Track<Stored>& track, double t, Lerp lerp, Finish finish) {
  const bool cubic = track.interpolation == Interpolation::CubicSpline;
  auto value = [&](size_t key) { return to_double(track.values[cubic ? 3 * key + 1 : key]); };
  const size_t last = track.key_count() - 1;
  if (t <= track.times.front()) return value(0);
  if (t >= track.times[last]) return value(last);
  const size_t k = segment_start(track.times, t);
  const double t0 = track.times[k];
  const double dt = double(track.times[k + 1]) - t0;
  const double u = (t - t0) / dt;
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

}  // namespace

double wrap_time(double t, double duration, WrapMode wrap) {
  if (wrap == WrapMode::Loop && duration > 0.0) return t - duration * std::floor(t / duration);
  return t;
}

glm::dvec3 sample_track(const Track<glm::vec3>& track, double t) {
  return sample<glm::vec3, glm::dvec3>(
      track, t, [](const glm::dvec3& a, const glm::dvec3& b, double u) { return a + (b - a) * u; },
      [](const glm::dvec3& p0, const glm::dvec3& m0, const glm::dvec3& p1, const glm::dvec3& m1, double dt,
         double u) { return hermite(p0, m0 * dt, p1, m1 * dt, u); });
}

glm::dquat sample_track(const Track<glm::quat>& track, double t) {
  return sample<glm::quat, glm::dquat>(
      track, t, [](const glm::dquat& a, const glm::dquat& b, double u) { return slerp_shortest(a, b, u); },
      [](const glm::dquat& p0, const glm::dquat& m0, const glm::dquat& p1, const glm::dquat& m1, double dt,
         double u) {
        // Cubic rotations interpolate the four components, then normalize (glTF 2.0 Appendix C).
        const glm::dvec4 q = hermite(as_vec4(p0), as_vec4(m0) * dt, as_vec4(p1), as_vec4(m1) * dt, u);
        return glm::normalize(quat_from_vec4(q));
      });
}

LocalPose rest_pose(const Skeleton& skeleton) {
  LocalPose pose;
  for (const Transform& rest : skeleton.rest) {
    pose.translation.push_back(to_double(rest.translation));
    pose.rotation.push_back(to_double(rest.rotation));
    pose.scale.push_back(to_double(rest.scale));
  }
  return pose;
}

LocalPose sample_clip(const Skeleton& skeleton, const Clip* clip, double t, WrapMode wrap) {
  LocalPose pose = rest_pose(skeleton);
  if (clip == nullptr) return pose;
  const double local_t = wrap_time(t, clip->duration, wrap);
  for (size_t j = 0; j < clip->joints.size() && j < skeleton.joint_count(); ++j) {
    const JointTracks& tracks = clip->joints[j];
    if (!tracks.translation.empty()) pose.translation[j] = sample_track(tracks.translation, local_t);
    if (!tracks.rotation.empty()) pose.rotation[j] = sample_track(tracks.rotation, local_t);
    if (!tracks.scale.empty()) pose.scale[j] = sample_track(tracks.scale, local_t);
  }
  return pose;
}

std::vector<glm::dmat4> compose(const Skeleton& skeleton, const LocalPose& pose, const glm::dmat4& root) {
  std::vector<glm::dmat4> world(skeleton.joint_count());
  for (size_t j = 0; j < skeleton.joint_count(); ++j) {
    const glm::dmat4 local = trs_matrix(pose.translation[j], pose.rotation[j], pose.scale[j]);
    const int32_t parent = skeleton.parents[j];
    world[j] = (parent < 0 ? root : world[parent]) * local;
  }
  return world;
}

std::vector<glm::dmat4> skinning_matrices(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& world) {
  std::vector<glm::dmat4> joint_matrices(mesh.skin_joints.size());
  for (size_t k = 0; k < mesh.skin_joints.size(); ++k) {
    const glm::dmat4 inverse_bind = k < mesh.inverse_bind.size() ? glm::dmat4(mesh.inverse_bind[k]) : glm::dmat4(1.0);
    joint_matrices[k] = world[mesh.skin_joints[k]] * inverse_bind;
  }
  return joint_matrices;
}

SkinnedVertices skin_linear_blend(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  // SPEC section 3: each joint's normal matrix is inverse(J)^T of its 3x3; the blend is of those.
  std::vector<glm::dmat3> normal_matrices(joint_matrices.size());
  for (size_t k = 0; k < joint_matrices.size(); ++k) {
    normal_matrices[k] = glm::transpose(glm::inverse(glm::dmat3(joint_matrices[k])));
  }
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  SkinnedVertices out;
  out.positions.resize(n);
  if (!mesh.normals.empty()) out.normals.resize(n);
  if (!mesh.tangents.empty()) out.tangents.resize(n);
  for (size_t v = 0; v < n; ++v) {
    const glm::dvec4 p(glm::dvec3(mesh.positions[v]), 1.0);
    glm::dvec3 position(0.0), normal(0.0), tangent(0.0);
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      const double w = mesh.weights[i];
      if (w == 0.0) continue;
      const uint32_t joint = mesh.joint_indices[i];
      position += w * glm::dvec3(joint_matrices[joint] * p);
      if (!mesh.normals.empty()) normal += w * (normal_matrices[joint] * glm::dvec3(mesh.normals[v]));
      if (!mesh.tangents.empty()) tangent += w * (glm::dmat3(joint_matrices[joint]) * glm::dvec3(mesh.tangents[v]));
    }
    out.positions[v] = position;
    if (!mesh.normals.empty()) out.normals[v] = glm::normalize(normal);
    if (!mesh.tangents.empty()) out.tangents[v] = glm::normalize(tangent);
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

}  // namespace

SkinnedVertices skin_dual_quaternion(const SkinnedMesh& mesh, const std::vector<glm::dmat4>& joint_matrices) {
  // Split each joint matrix M = [R * S | t] by polar decomposition: the rigid part is blended as
  // dual quaternions, the stretch S linearly (Kavan, Collins, Zara, O'Sullivan 2007, section 4).
  const size_t joints = joint_matrices.size();
  std::vector<DualQuat> rigid(joints);
  std::vector<glm::dmat3> stretch(joints);
  for (size_t k = 0; k < joints; ++k) {
    const glm::dmat3 m3(joint_matrices[k]);
    const PolarDecomposition<double> polar = polar_decompose(m3);
    rigid[k] = dual_quat_from_rigid(matrix_to_quat(polar.rotation), glm::dvec3(joint_matrices[k][3]));
    stretch[k] = polar.stretch;
  }
  const size_t n = mesh.vertex_count();
  const size_t slots = mesh.influences_per_vertex;
  SkinnedVertices out;
  out.positions.resize(n);
  if (!mesh.normals.empty()) out.normals.resize(n);
  if (!mesh.tangents.empty()) out.tangents.resize(n);
  for (size_t v = 0; v < n; ++v) {
    DualQuat blend{glm::dquat(0, 0, 0, 0), glm::dquat(0, 0, 0, 0)};
    glm::dmat3 s(0.0);
    const glm::dquat* pivot = nullptr;
    for (size_t i = v * slots; i < (v + 1) * slots; ++i) {
      const double w = mesh.weights[i];
      if (w == 0.0) continue;
      const DualQuat& dq = rigid[mesh.joint_indices[i]];
      if (pivot == nullptr) pivot = &dq.real;
      // Blend in the pivot's hemisphere so that q and -q do not cancel.
      const double sign = glm::dot(*pivot, dq.real) < 0.0 ? -1.0 : 1.0;
      blend.real = blend.real + dq.real * (w * sign);
      blend.dual = blend.dual + dq.dual * (w * sign);
      s += w * stretch[mesh.joint_indices[i]];
    }
    const double norm = glm::length(blend.real);
    const glm::dquat real = blend.real / norm;
    const glm::dquat dual = blend.dual / norm;
    // Translation of a unit dual quaternion: t = 2 * dual * conj(real).
    const glm::dquat tq = dual * glm::conjugate(real) * 2.0;
    const glm::dvec3 translation(tq.x, tq.y, tq.z);
    const glm::dmat3 rotation = glm::mat3_cast(real);
    out.positions[v] = rotation * (s * glm::dvec3(mesh.positions[v])) + translation;
    if (!mesh.normals.empty()) {
      out.normals[v] = glm::normalize(rotation * (glm::transpose(glm::inverse(s)) * glm::dvec3(mesh.normals[v])));
    }
    if (!mesh.tangents.empty()) {
      out.tangents[v] = glm::normalize(rotation * (s * glm::dvec3(mesh.tangents[v])));
    }
  }
  return out;
}

}  // namespace vkskin::cpu
