// SPDX-License-Identifier: MIT
// SPEC 9 layered poses on the CPU reference, against values worked out by hand.
#include "vkskin/cpu/layers.hpp"
#include "vkskin/model/error.hpp"

#include <glm/gtc/quaternion.hpp>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace vkskin::cpu {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// 0 root, 1 spine (root), 2 head (spine), 3 hand (spine), 4 leg (root).
Skeleton test_skeleton() {
  Skeleton s;
  s.names = {"root", "spine", "head", "hand", "leg"};
  s.parents = {-1, 0, 1, 1, 0};
  s.rest.resize(5);
  for (Transform& r : s.rest) r.translation = glm::vec3(2, 0, 0);
  return s;
}

glm::quat about_z(double degrees) { return glm::angleAxis(float(degrees * kDeg), glm::vec3(0, 0, 1)); }

// A float key as the sampler returns it: normalized in double.
glm::dquat unit_d(const glm::quat& q) {
  const glm::dquat d(q);
  return d / std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z + d.w * d.w);
}

// Rotation angle about +z of a unit quaternion whose axis is z (signed, in degrees).
double z_angle(const glm::dquat& q) { return 2.0 * std::atan2(q.z, q.w) / kDeg; }

// A clip holding every joint at (t, r, s) from time 0 to 1 (two equal keys).
Clip constant_clip(const Skeleton& s, glm::vec3 t, glm::quat r, glm::vec3 scale, const std::string& name = "c") {
  Clip c;
  c.name = name;
  c.joints.resize(s.joint_count());
  for (JointTracks& j : c.joints) {
    j.translation.times = {0.0f, 1.0f};
    j.translation.values = {t, t};
    j.rotation.times = {0.0f, 1.0f};
    j.rotation.values = {r, r};
    j.scale.times = {0.0f, 1.0f};
    j.scale.values = {scale, scale};
  }
  c.duration = 1.0f;
  return c;
}

// A clip from (t0, r0, s0) at time 0 to (t1, r1, s1) at time 1, on every joint.
Clip ramp_clip(const Skeleton& s, glm::vec3 t0, glm::vec3 t1, glm::quat r0, glm::quat r1, glm::vec3 s0, glm::vec3 s1) {
  Clip c;
  c.name = "ramp";
  c.joints.resize(s.joint_count());
  for (JointTracks& j : c.joints) {
    j.translation.times = {0.0f, 1.0f};
    j.translation.values = {t0, t1};
    j.rotation.times = {0.0f, 1.0f};
    j.rotation.values = {r0, r1};
    j.scale.times = {0.0f, 1.0f};
    j.scale.values = {s0, s1};
  }
  c.duration = 1.0f;
  return c;
}

Layer normal(uint32_t clip, double weight, double time = 0.5) {
  Layer l;
  l.clip = ClipId(clip);
  l.weight = weight;
  l.time = time;
  return l;
}

Layer additive(uint32_t clip, double weight, double time) {
  Layer l = normal(clip, weight, time);
  l.mode = LayerMode::Additive;
  return l;
}

void expect_same_pose(const LocalPose& a, const LocalPose& b) {
  ASSERT_EQ(a.translation.size(), b.translation.size());
  for (size_t j = 0; j < a.translation.size(); ++j) {
    SCOPED_TRACE("joint " + std::to_string(j));
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(std::signbit(a.translation[j][c]), std::signbit(b.translation[j][c]));
      EXPECT_EQ(a.translation[j][c], b.translation[j][c]);
      EXPECT_EQ(a.scale[j][c], b.scale[j][c]);
    }
    EXPECT_EQ(a.rotation[j].x, b.rotation[j].x);
    EXPECT_EQ(a.rotation[j].y, b.rotation[j].y);
    EXPECT_EQ(a.rotation[j].z, b.rotation[j].z);
    EXPECT_EQ(a.rotation[j].w, b.rotation[j].w);
  }
}

struct Fixture {
  Skeleton skeleton = test_skeleton();
  std::vector<Clip> clips;
  std::vector<JointMask> masks;
  std::vector<LayerReference> references;  // LayerStack::references of every run
  LocalPose run(const std::vector<Layer>& layers) const {
    return sample_layer_stack(skeleton, clips, masks, {layers, references});
  }
  ReferenceId add_reference(uint32_t clip, double time) {
    references.push_back({ClipId(clip), time});
    return ReferenceId(uint32_t(references.size() - 1));
  }
};

TEST(Layers, OneFullLayerIsTheSingleClipBitForBit) {
  Fixture f;
  // An animated clip with awkward values, so that any re-normalization or 1.0 * x would show.
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(-0.0f, 0.1f, -3.3f), glm::vec3(0.7f, -0.0f, 1e-7f), about_z(13),
                              glm::angleAxis(2.1f, glm::normalize(glm::vec3(1, 2, 3))), glm::vec3(0.3f),
                              glm::vec3(1.7f, 0.9f, 2.2f)));
  for (double t : {-1.0, 0.0, 0.123456789, 0.5, 0.77, 1.0, 3.0}) {
    SCOPED_TRACE("t=" + std::to_string(t));
    expect_same_pose(f.run({normal(0, 1.0, t)}), sample_clip(f.skeleton, &f.clips[0], t, WrapMode::Clamp));
    // Speed and wrap as an instance: wrap(time * speed).
    Layer l = normal(0, 1.0, t);
    l.speed = 2.5;
    l.wrap = WrapMode::Loop;
    expect_same_pose(f.run({l}), sample_clip(f.skeleton, &f.clips[0], t * 2.5, WrapMode::Loop));
    // A second layer of weight 0 adds nothing, bit for bit.
    expect_same_pose(f.run({normal(0, 1.0, t), normal(0, 0.0, 0.3)}),
                     sample_clip(f.skeleton, &f.clips[0], t, WrapMode::Clamp));
  }
}

TEST(Layers, TwoEqualLayersOverNinetyDegreesGiveFortyFive) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(0), glm::vec3(1)));
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(90), glm::vec3(1)));
  const LocalPose p = f.run({normal(0, 0.5), normal(1, 0.5)});
  EXPECT_NEAR(z_angle(p.rotation[0]), 45.0, 1e-5);  // float keys: sin/cos of 45 deg rounded to float
}

TEST(Layers, UnequalWeightsAreAnNlerpNotASlerp) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), glm::quat(1, 0, 0, 0), glm::vec3(1)));
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(90), glm::vec3(1)));
  const LocalPose p = f.run({normal(0, 0.25), normal(1, 0.75)});
  // The quaternions are 45 degrees apart (half the rotation angle): q0 = (0,0,0,1),
  // q1 = (0,0,sin 45,cos 45). normalize(0.25 q0 + 0.75 q1) has half-angle
  // atan2(0.75 sin 45, 0.25 + 0.75 cos 45); the rotation angle is twice that.
  const glm::dquat q1 = unit_d(about_z(90));  // the float key, as sampled
  const double nlerp = 2.0 * std::atan2(0.75 * q1.z, 0.25 + 0.75 * q1.w) / kDeg;
  const double closed_form = 2.0 * std::atan2(0.75 * std::sqrt(0.5), 0.25 + 0.75 * std::sqrt(0.5)) / kDeg;
  EXPECT_NEAR(nlerp, closed_form, 1e-5);
  EXPECT_NEAR(z_angle(p.rotation[0]), nlerp, 1e-12);
  EXPECT_NEAR(closed_form, 68.4, 0.05);  // 68.41 degrees ...
  EXPECT_GT(std::abs(z_angle(p.rotation[0]) - 67.5), 0.8);  // ... not slerp's 0.75 * 90 = 67.5
  EXPECT_NEAR(std::abs(p.rotation[0].w * p.rotation[0].w + p.rotation[0].z * p.rotation[0].z), 1.0, 1e-15);
}

TEST(Layers, RestJoinsWhenTheWeightsSumBelowOne) {
  Fixture f;
  f.skeleton.rest[0].scale = glm::vec3(1, 2, 1);
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(10, -5, 0), about_z(90), glm::vec3(3)));
  const LocalPose p = f.run({normal(0, 0.4)});
  // 0.4 * clip + 0.6 * rest (translation (2, 0, 0), identity, scale (1, 2, 1)).
  EXPECT_NEAR(p.translation[0].x, 0.4 * 10 + 0.6 * 2, 1e-12);
  EXPECT_NEAR(p.translation[0].y, 0.4 * -5, 1e-12);
  EXPECT_NEAR(p.scale[0].x, 0.4 * 3 + 0.6 * 1, 1e-12);
  EXPECT_NEAR(p.scale[0].y, 0.4 * 3 + 0.6 * 2, 1e-12);
  const glm::dquat q1 = unit_d(about_z(90));
  EXPECT_NEAR(z_angle(p.rotation[0]), 2.0 * std::atan2(0.4 * q1.z, 0.6 + 0.4 * q1.w) / kDeg, 1e-12);
  // No layer at all, or weight 0: the rest pose exactly.
  expect_same_pose(f.run({normal(0, 0.0)}), rest_pose(f.skeleton));
  expect_same_pose(f.run({}), rest_pose(f.skeleton));
}

TEST(Layers, WeightsAboveOneAreDividedByTheirSum) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(4, 0, 0), about_z(0), glm::vec3(1)));
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(8, 0, 0), about_z(0), glm::vec3(3)));
  LocalPose p = f.run({normal(0, 1.0), normal(1, 1.0)});
  EXPECT_NEAR(p.translation[0].x, 6.0, 1e-12);
  EXPECT_NEAR(p.scale[0].z, 2.0, 1e-12);
  p = f.run({normal(0, 0.8), normal(1, 0.6)});  // W = 1.4, no rest term
  EXPECT_NEAR(p.translation[0].x, (0.8 * 4 + 0.6 * 8) / 1.4, 1e-12);
  EXPECT_NEAR(p.scale[0].x, (0.8 * 1 + 0.6 * 3) / 1.4, 1e-12);
}

TEST(Layers, MaskCutsASubtreeAndADeeperEntryOverrides) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(1, 0, 0), about_z(0), glm::vec3(1)));
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(5, 0, 0), about_z(0), glm::vec3(1)));
  f.masks.push_back(build_joint_mask(f.skeleton, {{"spine", 1.0f}, {"head", 0.25f}}));
  Layer masked = normal(1, 1.0);
  masked.mask = MaskId(0);
  const LocalPose p = f.run({normal(0, 1.0), masked});
  const LocalPose base = sample_clip(f.skeleton, &f.clips[0], 0.5, WrapMode::Clamp);
  // root and leg: the mask gives 0, the first layer alone, bit for bit.
  EXPECT_EQ(p.translation[0], base.translation[0]);
  EXPECT_EQ(p.translation[4], base.translation[4]);
  // spine and hand (spine's subtree): W = 2, halves.
  EXPECT_NEAR(p.translation[1].x, 3.0, 1e-12);
  EXPECT_NEAR(p.translation[3].x, 3.0, 1e-12);
  // head: its own entry, W = 1.25: (1 * 1 + 0.25 * 5) / 1.25.
  EXPECT_NEAR(p.translation[2].x, (1.0 + 0.25 * 5) / 1.25, 1e-12);

  // A masked layer alone: the rest pose exactly outside the subtree (W = 0), the layer inside.
  const LocalPose alone = f.run({masked});
  const LocalPose rest = rest_pose(f.skeleton);
  EXPECT_EQ(alone.translation[0], rest.translation[0]);
  EXPECT_EQ(alone.translation[4], rest.translation[4]);
  EXPECT_EQ(alone.translation[1], glm::dvec3(5, 0, 0));
  EXPECT_NEAR(alone.translation[2].x, 0.25 * 5 + 0.75 * 2, 1e-12);  // head: rest fills 0.75
}

TEST(Layers, AdditiveAgainstItsOwnReferenceAtTheReferenceTimeIsTheBasePose) {
  Fixture f;
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(1, 2, 3), glm::vec3(-1, 0.5f, 7), about_z(10), about_z(80),
                              glm::vec3(1), glm::vec3(2, 0.5f, 1)));
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(0.3f, 0, 0), glm::vec3(4, 4, 4),
                              glm::angleAxis(0.4f, glm::normalize(glm::vec3(1, 1, 0))), about_z(170),
                              glm::vec3(0.7f, 1, 2), glm::vec3(3)));
  const LocalPose base = sample_clip(f.skeleton, &f.clips[0], 0.37, WrapMode::Clamp);
  // Default reference: its own clip at its first key time (0).
  expect_same_pose(f.run({normal(0, 1.0, 0.37), additive(1, 1.0, 0.0)}), base);
  // An explicit reference {clip 1, 0.6}, the layer at 0.6.
  Layer a = additive(1, 0.8, 0.6);
  a.reference = f.add_reference(1, 0.6);
  expect_same_pose(f.run({normal(0, 1.0, 0.37), a}), base);
  // The same with the additive layer listed first: normal layers blend first.
  expect_same_pose(f.run({a, normal(0, 1.0, 0.37)}), base);
}

TEST(Layers, AdditiveHalfOfANinetyDegreeDelta) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(1, 0, 0), about_z(30), glm::vec3(1.5f)));
  // From identity / origin / scale 1 at t = 0 (the default reference) to 90 degrees, (0, 4, 0), 3 at t = 1.
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(0), glm::vec3(0, 4, 0), glm::quat(1, 0, 0, 0), about_z(90),
                              glm::vec3(1), glm::vec3(3)));
  const LocalPose p = f.run({normal(0, 1.0), additive(1, 0.5, 1.0)});
  EXPECT_NEAR(z_angle(p.rotation[0]), 30.0 + 45.0, 1e-5);  // r * slerp(identity, 90 deg, 0.5)
  EXPECT_NEAR(p.translation[0].x, 1.0, 1e-12);
  EXPECT_NEAR(p.translation[0].y, 0.5 * 4, 1e-12);
  EXPECT_NEAR(p.scale[0].x, 1.5 * (1 + 0.5 * (3.0 / 1.0 - 1)), 1e-12);  // 1.5 * 2
  // Delta given on the far hemisphere (-q): the shorter arc, still +45.
  f.clips[1].joints[0].rotation.values = {glm::quat(1, 0, 0, 0), -about_z(90)};
  EXPECT_NEAR(z_angle(f.run({normal(0, 1.0), additive(1, 0.5, 1.0)}).rotation[0]), 75.0, 1e-5);
}

TEST(Layers, AdditiveScaleWithAZeroReferenceComponentIsFactorOne) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(0), glm::vec3(3)));
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(0), glm::vec3(0), about_z(0), about_z(0), glm::vec3(0, 2, 1),
                              glm::vec3(5, 4, 1)));
  const LocalPose p = f.run({normal(0, 1.0), additive(1, 1.0, 1.0)});
  EXPECT_EQ(p.scale[0], glm::dvec3(3, 6, 3));  // x: reference 0 -> factor 1; y: 4 / 2
  for (size_t j = 0; j < p.scale.size(); ++j) {
    EXPECT_TRUE(std::isfinite(p.scale[j].x) && std::isfinite(p.scale[j].y) && std::isfinite(p.scale[j].z));
  }
}

TEST(Layers, SignsAlignToTheFirstTerm) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(30), glm::vec3(1)));
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), -about_z(30), glm::vec3(1)));  // same rotation, -q
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), -about_z(50), glm::vec3(1)));
  const glm::dquat q = unit_d(about_z(30));
  // q and -q: without alignment the sum would be zero; with it, q.
  LocalPose p = f.run({normal(0, 0.5), normal(1, 0.5)});
  EXPECT_NEAR(p.rotation[0].z, q.z, 1e-15);
  EXPECT_NEAR(p.rotation[0].w, q.w, 1e-15);
  // -q first: the result keeps the first term's sign (-q), the same rotation.
  p = f.run({normal(1, 0.5), normal(0, 0.5)});
  EXPECT_NEAR(p.rotation[0].z, -q.z, 1e-15);
  EXPECT_NEAR(p.rotation[0].w, -q.w, 1e-15);
  // 30 and (-q of) 50 degrees at 0.5 each: 40 degrees.
  p = f.run({normal(0, 0.5), normal(2, 0.5)});
  EXPECT_NEAR(z_angle(p.rotation[0]), 40.0, 1e-5);
  // A term with weight 0 does not decide the sign; the rest term comes last.
  p = f.run({normal(1, 0.0), normal(0, 0.5)});  // W = 0.5: 30 degrees and the rest (identity)
  EXPECT_NEAR(z_angle(p.rotation[0]), 2.0 * std::atan2(0.5 * q.z, 0.5 * q.w + 0.5) / kDeg, 1e-12);
  EXPECT_GT(p.rotation[0].w, 0.0);
}

TEST(Layers, BadInputIsAnError) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(0), glm::vec3(1)));
  f.masks.push_back(build_joint_mask(f.skeleton, {{"spine", 1.0f}}));
  Skeleton other = f.skeleton;
  other.names[4] = "tail";
  f.masks.push_back(build_joint_mask(other, {{"spine", 1.0f}}));  // mask 1: another skeleton
  Skeleton bigger = test_skeleton();
  bigger.names.push_back("extra");
  bigger.parents.push_back(0);
  bigger.rest.emplace_back();
  f.clips.push_back(constant_clip(bigger, glm::vec3(0), about_z(0), glm::vec3(1)));  // clip 1: another skeleton

  auto expect_error = [&](const std::vector<Layer>& layers, const std::string& text) {
    SCOPED_TRACE(text);
    try {
      f.run(layers);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_error(std::vector<Layer>(9, normal(0, 0.1)), "9 layers; at most 8");
  EXPECT_NO_THROW(f.run(std::vector<Layer>(8, normal(0, 0.1))));
  for (double w : {-0.1, -0.0 - 1e-300, 1.0000001, 2.0, std::nan(""), std::numeric_limits<double>::infinity(),
                   -std::numeric_limits<double>::infinity()}) {
    expect_error({normal(0, 1.0), normal(0, w)}, "layer 1: weight");
  }
  expect_error({normal(7, 1.0)}, "layer 0: clip 7: no such clip");
  expect_error({normal(1, 1.0)}, "layer 0: clip 1: is of another skeleton");
  Layer masked = normal(0, 1.0);
  masked.mask = MaskId(1);
  expect_error({masked}, "layer 0: mask 1: is of another skeleton");
  masked.mask = MaskId(5);
  expect_error({masked}, "layer 0: mask 5: no such mask");
  Layer a = additive(0, 1.0, 0.0);
  a.reference = f.add_reference(1, 0.0);
  expect_error({normal(0, 1.0), a}, "layer 1: reference clip 1: is of another skeleton");
  a.reference = f.add_reference(0, std::nan(""));
  expect_error({normal(0, 1.0), a}, "layer 1: reference time");
  a.reference = ReferenceId(7);
  expect_error({normal(0, 1.0), a}, "layer 1: reference 7: no such reference (there are 2)");
  Layer n = normal(0, 1.0);
  n.reference = f.add_reference(0, 0.0);
  expect_error({n}, "only an additive layer has a reference");
  Layer t = normal(0, 1.0, std::numeric_limits<double>::infinity());
  expect_error({t}, "layer 0: time");
  t = normal(0, 1.0, 1e300);
  t.speed = 1e300;
  expect_error({t}, "time * speed");
  // A hand-made mask with a weight out of range.
  f.masks[0].weights[2] = 1.5f;
  masked.mask = MaskId(0);
  expect_error({masked}, "layer 0: mask 0: joint 2: weight 1.5");
  // An unknown mask joint name, a bad entry weight.
  EXPECT_THROW(build_joint_mask(f.skeleton, {{"tail", 1.0f}}), Error);
  EXPECT_THROW(build_joint_mask(f.skeleton, {{"head", -0.5f}}), Error);
}

// The additive scale 3e38 * 3e76 is finite in double; the world matrices it makes do not fit
// float32, which compose reports as an error (SPEC 3), so no command prints it.
TEST(Layers, AnAdditiveThatOverflowsIsAnErrorNotAResult) {
  Fixture f;
  f.clips.push_back(constant_clip(f.skeleton, glm::vec3(0), about_z(0), glm::vec3(3e38f)));
  f.clips.push_back(ramp_clip(f.skeleton, glm::vec3(0), glm::vec3(0), about_z(0), about_z(0), glm::vec3(1e-38f),
                              glm::vec3(3e38f)));
  try {
    compose(f.skeleton, f.run({normal(0, 1.0), additive(1, 1.0, 1.0)}));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    SUCCEED() << e.what();
  }
  // Beyond double: 1e300 reference ratio on a 1e300 scale is infinite, an error of the layer blend.
  f.skeleton.rest[0].scale = glm::vec3(1.0f);
  Clip huge = constant_clip(f.skeleton, glm::vec3(0), about_z(0), glm::vec3(3e38f));
  f.clips[0] = huge;
  f.clips[1] = ramp_clip(f.skeleton, glm::vec3(0), glm::vec3(0), about_z(0), about_z(0), glm::vec3(1e-45f),
                         glm::vec3(3e38f));
  std::vector<Layer> layers = {normal(0, 1.0)};
  for (int k = 0; k < 7; ++k) layers.push_back(additive(1, 1.0, 1.0));  // (3e38 / 1e-45)^7 overflows double
  try {
    f.run(layers);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("the layered pose is not finite"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace vkskin::cpu
