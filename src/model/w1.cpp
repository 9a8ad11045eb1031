// SPDX-License-Identifier: MIT
#include "vkskin/model/w1.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

namespace vkskin {
namespace {

// std::mt19937's sequence is fixed by the standard; the distributions are not, so map it here.
class Random {
 public:
  explicit Random(uint32_t seed) : engine_(seed) {}
  double uniform() { return double(engine_() >> 8) * (1.0 / 16777216.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  uint32_t index(uint32_t count) { return uint32_t(uniform() * count) % count; }
  glm::vec3 unit_vector() {
    for (;;) {
      glm::dvec3 v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      const double len = glm::length(v);
      if (len > 0.1 && len <= 1.0) return glm::vec3(v / len);
    }
  }

 private:
  std::mt19937 engine_;
};

constexpr double kPi = 3.14159265358979323846;
constexpr int kJointCount = 64;
constexpr int kKeyCount = 61;
constexpr double kKeyRate = 30.0;
constexpr int kVertexCount = 5000;

void add_joint(Skeleton& s, const char* name, int parent, glm::vec3 offset) {
  s.names.emplace_back(name);
  s.parents.push_back(parent);
  Transform t;
  t.translation = offset;
  s.rest.push_back(t);
}

// One arm (clavicle, upper arm, lower arm, hand, 5 fingers x 3) on side +1 (left) or -1 (right).
void add_arm(Skeleton& s, const char* suffix, float side) {
  const std::string sfx = suffix;
  const int clavicle = int(s.parents.size());
  add_joint(s, ("clavicle" + sfx).c_str(), 4, {side * 0.05f, 0.08f, 0.0f});
  add_joint(s, ("upperarm" + sfx).c_str(), clavicle, {side * 0.15f, 0.0f, 0.0f});
  add_joint(s, ("lowerarm" + sfx).c_str(), clavicle + 1, {side * 0.28f, 0.0f, 0.0f});
  add_joint(s, ("hand" + sfx).c_str(), clavicle + 2, {side * 0.25f, 0.0f, 0.0f});
  const int hand = clavicle + 3;
  const std::array<const char*, 5> fingers = {"thumb", "index", "middle", "ring", "pinky"};
  for (int f = 0; f < 5; ++f) {
    const int first = int(s.parents.size());
    for (int k = 0; k < 3; ++k) {
      const std::string name = std::string(fingers[f]) + "_0" + std::to_string(k + 1) + sfx;
      const glm::vec3 offset = k == 0 ? glm::vec3(side * 0.08f, 0.0f, 0.04f - 0.02f * f) : glm::vec3(side * 0.03f, 0, 0);
      add_joint(s, name.c_str(), k == 0 ? hand : first + k - 1, offset);
    }
  }
}

void add_leg(Skeleton& s, const char* suffix, float side) {
  const std::string sfx = suffix;
  const int thigh = int(s.parents.size());
  add_joint(s, ("thigh" + sfx).c_str(), 0, {side * 0.1f, -0.05f, 0.0f});
  add_joint(s, ("calf" + sfx).c_str(), thigh, {0.0f, -0.45f, 0.0f});
  add_joint(s, ("foot" + sfx).c_str(), thigh + 1, {0.0f, -0.42f, 0.0f});
  add_joint(s, ("toe" + sfx).c_str(), thigh + 2, {0.0f, -0.05f, 0.12f});
}

// The joint layout of SPEC section 5, in its index order.
Skeleton make_w1_skeleton() {
  Skeleton s;
  add_joint(s, "hips", -1, {0.0f, 1.0f, 0.0f});
  for (int i = 0; i < 4; ++i) add_joint(s, ("spine" + std::to_string(i)).c_str(), i, {0.0f, 0.12f, 0.0f});
  add_joint(s, "neck", 4, {0.0f, 0.1f, 0.0f});
  add_joint(s, "head", 5, {0.0f, 0.1f, 0.0f});
  add_joint(s, "jaw", 6, {0.0f, -0.03f, 0.05f});
  add_joint(s, "eye_l", 6, {0.03f, 0.06f, 0.07f});
  add_joint(s, "eye_r", 6, {-0.03f, 0.06f, 0.07f});
  add_arm(s, "_l", 1.0f);   // 10..28
  add_arm(s, "_r", -1.0f);  // 29..47
  add_leg(s, "_l", 1.0f);   // 48..51
  add_leg(s, "_r", -1.0f);  // 52..55
  add_joint(s, "upperarm_twist_l", 11, {0.14f, 0.0f, 0.0f});
  add_joint(s, "lowerarm_twist_l", 12, {0.12f, 0.0f, 0.0f});
  add_joint(s, "upperarm_twist_r", 30, {-0.14f, 0.0f, 0.0f});
  add_joint(s, "lowerarm_twist_r", 31, {-0.12f, 0.0f, 0.0f});
  add_joint(s, "thigh_twist_l", 48, {0.0f, -0.22f, 0.0f});
  add_joint(s, "calf_twist_l", 49, {0.0f, -0.2f, 0.0f});
  add_joint(s, "thigh_twist_r", 52, {0.0f, -0.22f, 0.0f});
  add_joint(s, "calf_twist_r", 53, {0.0f, -0.2f, 0.0f});
  return s;
}

}  // namespace

Character make_w1_character() {
  Character c;
  c.skeleton = make_w1_skeleton();
  Random random(0x5EED0001u);

  // Clip: every joint gets T, R and S tracks of 61 uniform keys driven by one sine per joint.
  c.clip.name = "w1_wave";
  c.clip.joints.resize(kJointCount);
  for (int j = 0; j < kJointCount; ++j) {
    const glm::vec3 axis = random.unit_vector();
    const double frequency = random.uniform(0.5, 2.0);
    const double phase = random.uniform(0.0, 2.0 * kPi);
    JointTracks& tracks = c.clip.joints[j];
    for (int k = 0; k < kKeyCount; ++k) {
      const double t = k / kKeyRate;
      const double wave = std::sin(2.0 * kPi * frequency * t + phase);
      tracks.rotation.times.push_back(float(t));
      tracks.rotation.values.push_back(glm::angleAxis(float(0.5 * wave), axis));
      tracks.translation.times.push_back(float(t));
      tracks.translation.values.push_back(c.skeleton.rest[j].translation + glm::vec3(float(0.01 * wave)));
      tracks.scale.times.push_back(float(t));
      tracks.scale.values.push_back(glm::vec3(float(1.0 + 0.05 * wave)));
    }
  }
  c.clip.duration = float((kKeyCount - 1) / kKeyRate);

  // Bind pose = rest pose; vertices cluster around their main joint.
  std::vector<glm::mat4> bind_world(kJointCount);
  for (int j = 0; j < kJointCount; ++j) {
    const glm::mat4 local = glm::translate(glm::mat4(1.0f), c.skeleton.rest[j].translation);
    const int p = c.skeleton.parents[j];
    bind_world[j] = p < 0 ? local : bind_world[p] * local;
  }
  SkinnedMesh& m = c.mesh;
  m.name = "w1_body";
  m.influences_per_vertex = 4;
  for (int j = 0; j < kJointCount; ++j) {
    m.skin_joints.push_back(j);
    m.inverse_bind.push_back(glm::inverse(bind_world[j]));
  }
  for (int v = 0; v < kVertexCount; ++v) {
    const uint32_t main_joint = random.index(kJointCount);
    const glm::vec3 center(bind_world[main_joint][3]);
    m.positions.push_back(center + glm::vec3(random.uniform(-0.05, 0.05), random.uniform(-0.05, 0.05),
                                             random.uniform(-0.05, 0.05)));
    m.normals.push_back(random.unit_vector());
    const int parent = c.skeleton.parents[main_joint];
    std::array<uint32_t, 4> joints = {main_joint, parent < 0 ? 1u : uint32_t(parent), 0, 0};
    for (int slot = 2; slot < 4; ++slot) {
      uint32_t candidate;
      do {
        candidate = random.index(kJointCount);
      } while (std::find(joints.begin(), joints.begin() + slot, candidate) != joints.begin() + slot);
      joints[slot] = candidate;
    }
    std::array<double, 4> w = {random.uniform(0.4, 1.0), random.uniform(0.1, 0.5), random.uniform(0.05, 0.25),
                               random.uniform(0.05, 0.25)};
    const double sum = w[0] + w[1] + w[2] + w[3];
    for (int slot = 0; slot < 4; ++slot) {
      m.joint_indices.push_back(joints[slot]);
      m.weights.push_back(float(w[slot] / sum));
    }
  }
  return c;
}

double w1_instance_time(size_t instance, size_t frame, double duration) {
  return std::fmod(0.37 * double(instance) + double(frame) / 60.0, duration);
}

glm::mat4 w1_instance_world(size_t instance, size_t instance_count) {
  const size_t side = std::max<size_t>(1, size_t(std::ceil(std::sqrt(double(instance_count)))));
  const float x = 2.0f * float(instance % side);
  const float z = 2.0f * float(instance / side);
  return glm::translate(glm::mat4(1.0f), glm::vec3(x, 0.0f, z));
}

}  // namespace vkskin
