// SPDX-License-Identifier: MIT
// Shared fixtures and random asset generators for the GPU tests.
#pragma once

#include "vkskin/gpu/conformance.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/w1.hpp"
#include "vkskin/vk/context.hpp"

#include <glm/gtc/matrix_transform.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <memory>
#include <numeric>
#include <random>

namespace vkskin::test {

// lavapipe's maxStorageBufferRange; tests that split batches across bindings force it through
// EvaluatorOptions::max_binding_bytes, since other devices allow far larger bindings.
constexpr uint64_t kBinding128MiB = uint64_t(128) << 20;

inline vk::ContextOptions validated_options() {
  vk::ContextOptions o;
  o.validation = vk::Validation::Required;
  o.on_message = [](vk::MessageSeverity, std::string_view text) {
    std::fprintf(stderr, "validation: %.*s\n", int(text.size()), text.data());
  };
  return o;
}

// A context with the validation layer on; any validation message fails the test.
class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override { ctx = std::make_unique<vk::Context>(validated_options()); }
  void TearDown() override {
    evaluator.reset();
    ASSERT_TRUE(ctx->validation_enabled());
    EXPECT_EQ(ctx->validation_message_count(), 0u) << ctx->last_validation_message();
    ctx.reset();
  }
  gpu::Evaluator& make_evaluator(gpu::EvaluatorOptions o = {}) {
    evaluator = std::make_unique<gpu::Evaluator>(*ctx, o);
    return *evaluator;
  }
  std::unique_ptr<vk::Context> ctx;
  std::unique_ptr<gpu::Evaluator> evaluator;
};

inline void expect_pass(const gpu::ConformanceReport& r) {
  std::printf("%s", r.format().c_str());
  EXPECT_TRUE(r.pass()) << r.format();
}

class Random {
 public:
  explicit Random(uint32_t seed) : engine_(seed) {}
  double uniform() { return double(engine_() >> 8) * (1.0 / 16777216.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  uint32_t index(uint32_t n) { return uint32_t(uniform() * n) % n; }
  bool chance(double p) { return uniform() < p; }
  glm::vec3 vec3(double lo, double hi) { return glm::vec3(uniform(lo, hi), uniform(lo, hi), uniform(lo, hi)); }
  glm::vec3 unit() {
    for (;;) {
      glm::dvec3 v(uniform(-1, 1), uniform(-1, 1), uniform(-1, 1));
      const double l = glm::length(v);
      if (l > 0.1 && l <= 1.0) return glm::vec3(v / l);
    }
  }
  glm::quat rotation(double max_angle = 3.14159) { return glm::angleAxis(float(uniform(-max_angle, max_angle)), unit()); }

 private:
  std::mt19937 engine_;
};

// A forest of `joints` joints with `roots` roots whose deepest chain has `depth` joints.
// shuffle: store joints in a random order (children before parents) to exercise the reorder.
// The W1 crowd of SPEC 5: `count` instances on the grid at frame `frame` of the time rule.
inline std::vector<gpu::Instance> w1_crowd(SkeletonId skeleton, ClipId clip, MeshId mesh, size_t count, size_t frame,
                                           double duration) {
  std::vector<gpu::Instance> out(count);
  for (size_t i = 0; i < count; ++i) {
    out[i] = {skeleton, clip, mesh, float(w1_instance_time(i, frame, duration)), 1.0f, WrapMode::Loop,
              w1_instance_world(i, count)};
  }
  return out;
}

inline Skeleton random_skeleton(Random& rng, uint32_t joints, uint32_t depth, uint32_t roots, bool shuffle = false) {
  roots = std::max(1u, std::min(roots, joints));
  depth = std::max(1u, std::min(depth, joints - roots + 1));
  if (depth == 1) roots = joints;  // a forest of depth 1 is all roots
  std::vector<int32_t> parents(joints), level(joints);
  for (uint32_t j = 0; j < roots; ++j) parents[j] = -1, level[j] = 1;
  uint32_t j = roots;
  for (uint32_t d = 1; d < depth; ++d, ++j) parents[j] = int32_t(d == 1 ? 0 : j - 1), level[j] = int32_t(d + 1);
  for (; j < joints; ++j) {
    int32_t p;
    do p = int32_t(rng.index(j));
    while (uint32_t(level[p]) >= depth);
    parents[j] = p;
    level[j] = level[p] + 1;
  }
  std::vector<int32_t> perm(joints);
  std::iota(perm.begin(), perm.end(), 0);
  if (shuffle) std::shuffle(perm.begin(), perm.end(), std::mt19937(joints));
  // perm[new_position] = original joint
  std::vector<int32_t> position(joints);
  for (uint32_t k = 0; k < joints; ++k) position[perm[k]] = int32_t(k);
  Skeleton s;
  for (uint32_t k = 0; k < joints; ++k) {
    const int32_t orig = perm[k];
    s.names.push_back("j" + std::to_string(orig));
    s.parents.push_back(parents[orig] < 0 ? -1 : position[parents[orig]]);
    Transform t;
    t.translation = rng.vec3(-0.2, 0.2);
    t.rotation = rng.rotation();
    t.scale = rng.vec3(0.97, 1.03);
    s.rest.push_back(t);
  }
  return s;
}

struct ClipShape {
  uint32_t max_keys = 12;
  double track_probability = 0.75;
  bool uniform_keys = false;
};

template <class T, class Make>
Track<T> random_track(Random& rng, Interpolation interp, uint32_t keys, bool uniform, Make make) {
  Track<T> tr;
  tr.interpolation = interp;
  double t = rng.uniform(0.0, 0.4);
  const double step = rng.uniform(0.05, 0.3);
  for (uint32_t k = 0; k < keys; ++k) {
    tr.times.push_back(float(t));
    t += uniform ? step : rng.uniform(0.02, 0.5);
  }
  T prev{};
  for (uint32_t k = 0; k < keys; ++k) {
    const T v = make(k, prev);
    prev = v;
    if (interp == Interpolation::CubicSpline) {
      tr.values.push_back(make(99, v) * 0.3f);  // in-tangent
      tr.values.push_back(v);
      tr.values.push_back(make(99, v) * 0.3f);  // out-tangent
    } else {
      tr.values.push_back(v);
    }
  }
  return tr;
}

inline Clip random_clip(Random& rng, const Skeleton& s, const ClipShape& shape = {}) {
  Clip c;
  c.name = "random";
  c.joints.resize(s.joint_count());
  auto interp = [&] { return Interpolation(rng.index(3)); };
  auto keys = [&] { return 1 + rng.index(shape.max_keys); };
  for (JointTracks& jt : c.joints) {
    if (rng.chance(shape.track_probability)) {
      jt.translation = random_track<glm::vec3>(rng, interp(), keys(), shape.uniform_keys,
                                               [&](uint32_t, glm::vec3) { return rng.vec3(-0.3, 0.3); });
    }
    if (rng.chance(shape.track_probability)) {
      jt.rotation = random_track<glm::quat>(rng, interp(), keys(), shape.uniform_keys, [&](uint32_t k, glm::quat prev) {
        if (k == 99) return glm::quat(float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)), float(rng.uniform(-1, 1)),
                                      float(rng.uniform(-1, 1)));
        // Near-antipodal neighbours: the next key is almost -prev (the same rotation), so only
        // the shorter-arc rule keeps the interpolation from spinning the long way.
        if (k > 0 && rng.chance(0.3)) return glm::normalize(-prev * rng.rotation(0.05));
        return rng.rotation();
      });
    }
    if (rng.chance(shape.track_probability)) {
      jt.scale = random_track<glm::vec3>(rng, interp(), keys(), shape.uniform_keys,
                                         [&](uint32_t k, glm::vec3) { return k == 99 ? rng.vec3(-0.1, 0.1) : rng.vec3(0.97, 1.03); });
    }
  }
  return c;
}

inline SkinnedMesh random_mesh(Random& rng, const Skeleton& s, uint32_t vertices, uint32_t influences,
                               bool normals = true, bool tangents = false) {
  SkinnedMesh m;
  m.name = "random";
  const uint32_t skin = std::max<uint32_t>(1, std::min<uint32_t>(uint32_t(s.joint_count()), 1 + rng.index(uint32_t(s.joint_count()))));
  std::vector<int32_t> all(s.joint_count());
  std::iota(all.begin(), all.end(), 0);
  std::shuffle(all.begin(), all.end(), std::mt19937(vertices + influences));
  m.skin_joints.assign(all.begin(), all.begin() + skin);
  for (uint32_t k = 0; k < skin; ++k) {
    const glm::mat4 bind = glm::translate(glm::mat4(1.0f), rng.vec3(-1, 1)) * glm::mat4_cast(rng.rotation());
    m.inverse_bind.push_back(glm::inverse(bind));
  }
  m.influences_per_vertex = influences;
  for (uint32_t v = 0; v < vertices; ++v) {
    m.positions.push_back(rng.vec3(-1, 1));
    if (normals) m.normals.push_back(rng.unit());
    if (tangents) m.tangents.push_back(glm::vec4(rng.unit(), rng.chance(0.5) ? 1.0f : -1.0f));
    std::vector<float> w(influences);
    float sum = 0.0f;
    for (uint32_t i = 0; i < influences; ++i) {
      w[i] = (i > 0 && rng.chance(0.2)) ? 0.0f : float(rng.uniform(0.05, 1.0));
      sum += w[i];
    }
    for (uint32_t i = 0; i < influences; ++i) {
      m.joint_indices.push_back(rng.index(skin));
      m.weights.push_back(w[i] / sum);
    }
  }
  return m;
}

}  // namespace vkskin::test
