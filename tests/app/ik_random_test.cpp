// SPDX-License-Identifier: MIT
// conform --ik random's generator (src/app/ik_random.cpp): every drawn request is one a float32
// solver fed a float32 pose can be held to SPEC 6 on, and the draws still cover reachable targets
// near |l1 - l2|, unreachable ones and aims.
#include "app/ik_random.hpp"

#include "vkskin/cpu/ik.hpp"
#include "vkskin/gpu/conformance.hpp"
#include "vkskin/model/w1.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace vkskin::app {
namespace {

io::Asset w1_asset() {
  Character w1 = make_w1_character();
  io::Asset asset;
  asset.file_name = "W1";
  asset.skeleton = std::move(w1.skeleton);
  asset.clips.push_back(std::move(w1.clip));
  asset.meshes.push_back(std::move(w1.mesh));
  return asset;
}

struct Drawn {
  size_t two_bone = 0, near_fold = 0, beyond = 0, aim = 0;
};

// The requests of seeds 1-12 at a few times of the W1 walk, each checked on the pose left by the
// ones before it (as conform applies them).
Drawn draw_and_check(const io::Asset& asset) {
  Drawn drawn;
  const Skeleton& sk = asset.skeleton;
  for (uint32_t seed = 1; seed <= 12; ++seed) {
    std::mt19937 rng(seed);
    for (double t : {0.0, 0.3, 0.7, 1.0}) {
      cpu::LocalPose pose = cpu::sample_clip(sk, &asset.clips[0], t * asset.clips[0].duration, WrapMode::Clamp);
      std::vector<glm::dmat4> world = cpu::compose(sk, pose);
      const std::vector<IkRequest> requests = random_ik_requests(asset, pose, world, rng);
      EXPECT_FALSE(requests.empty());
      const double tolerance = gpu::joint_tolerance(world);
      for (const IkRequest& r : requests) {
        // The CPU reference gets the float values the GPU gets.
        const IkRequest f = float_request(r);
        EXPECT_EQ(f.target, r.target);
        EXPECT_EQ(f.pole, r.pole);
        EXPECT_EQ(f.weight, r.weight);
        EXPECT_EQ(f.soften, r.soften);
        if (r.type == IkType::TwoBone) {
          ++drawn.two_bone;
          const glm::dvec3 s(world[r.start][3]);
          const double l1 = glm::length(glm::dvec3(world[r.mid][3]) - s);
          const double l2 = glm::length(glm::dvec3(world[r.end][3]) - glm::dvec3(world[r.mid][3]));
          const double d = glm::length(r.target - s);
          // The lever-arm bound (docs/ik.md): the chain's float offset e from the target (4 u times
          // the largest origin on the start's path, or the chain if longer) turns the start by
          // about e / d; W1's joints are unscaled, so that is the turn of its 3x3 elements, which
          // must stay within kIkConditionLimit of SPEC 6's 1e-5 (1 + largest |translation|).
          double path = 0.0;
          for (int32_t j = int32_t(r.start); j >= 0; j = sk.parents[size_t(j)]) {
            path = std::max(path, glm::length(glm::dvec3(world[size_t(j)][3])));
          }
          const double e = kPosePositionUlps * kUnitRoundoff * std::max(path, l1 + l2);
          EXPECT_GE(d, e / (kIkConditionLimit * tolerance)) << "seed " << seed << " t " << t << " start " << r.start;
          if (d - std::abs(l1 - l2) < 0.2 * (l1 + l2)) ++drawn.near_fold;
          if (d > 1.05 * (l1 + l2)) ++drawn.beyond;
        } else {
          ++drawn.aim;
        }
        EXPECT_LE(ik_condition(asset, world, r), kIkConditionLimit);
        cpu::apply_ik(sk, pose, world, std::span<const IkRequest>(&r, 1));
      }
    }
  }
  return drawn;
}

TEST(IkRandom, W1DrawsOnlyConditionedRequestsOfEveryKind) {
  const Drawn drawn = draw_and_check(w1_asset());
  EXPECT_GE(drawn.near_fold, 3u);
  EXPECT_GE(drawn.beyond, 3u);
  EXPECT_GE(drawn.aim, 3u);
  EXPECT_GE(drawn.two_bone, 20u);
}

// A 5 mm chain 1.5 m out with a target 4 mm from its start: a float32 pose's rounding of the
// start (~2.4e-7 m) turns the direction to the target by 6e-5 rad, 2.4x SPEC 6 there (W1's seed 6
// before this rule measured 2.45x). The same chain at the origin is rounded 300x finer.
TEST(IkRandom, ConditionOfATargetNearTheStartScalesWithTheDistanceFromTheOrigin) {
  const auto condition = [](glm::dvec3 at, double weight) {
    io::Asset asset;
    asset.skeleton.parents = {-1, 0, 1};
    asset.skeleton.names = {"a", "b", "c"};
    asset.skeleton.rest.resize(3);
    asset.skeleton.rest[0].translation = glm::vec3(at);
    asset.skeleton.rest[1].translation = glm::vec3(0.0f, 0.003f, 0.0f);
    asset.skeleton.rest[2].translation = glm::vec3(0.002f, 0.0f, 0.0f);
    const std::vector<glm::dmat4> world = cpu::compose(asset.skeleton, cpu::sample_clip(asset.skeleton, nullptr, 0.0, WrapMode::Clamp));
    IkRequest r;
    r.start = 0;
    r.mid = 1;
    r.end = 2;
    r.has_mid_axis = true;
    r.mid_axis = glm::dvec3(0.0, 0.0, 1.0);
    r.target = glm::dvec3(world[0][3]) + glm::dvec3(0.002, 0.003, 0.001);
    r.weight = weight;
    return ik_condition(asset, world, r);
  };
  EXPECT_GT(condition(glm::dvec3(1.5, 0.25, 0.0), 1.0), 2.0);
  EXPECT_LT(condition(glm::dvec3(0.0), 1.0), kIkConditionLimit);
  EXPECT_EQ(condition(glm::dvec3(1.5, 0.25, 0.0), 0.0), 0.0);  // weight 0: no correction
}

}  // namespace
}  // namespace vkskin::app
