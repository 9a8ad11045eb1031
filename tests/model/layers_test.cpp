// SPDX-License-Identifier: MIT
// SPEC 9 joint masks: subtree entries, deeper overrides, errors.
#include "vkskin/model/error.hpp"
#include "vkskin/model/layers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace vkskin {
namespace {

// 0 hips, 1 spine (hips), 2 neck (spine), 3 head (neck), 4 arm (spine), 5 hand (arm), 6 leg (hips).
Skeleton skeleton() {
  Skeleton s;
  s.names = {"hips", "spine", "neck", "head", "arm", "hand", "leg"};
  s.parents = {-1, 0, 1, 2, 1, 4, 0};
  s.rest.resize(7);
  return s;
}

TEST(JointMask, AnEntryCoversItsSubtreeAndNothingElse) {
  const JointMask m = build_joint_mask(skeleton(), {{"spine", 1.0f}});
  EXPECT_EQ(m.weights, (std::vector<float>{0, 1, 1, 1, 1, 1, 0}));
  EXPECT_EQ(m.skeleton, skeleton_fingerprint(skeleton()));
}

TEST(JointMask, ADeeperEntryOverridesForItsOwnSubtree) {
  // Listed deeper-first: the order of entries does not matter, depth does.
  const JointMask m = build_joint_mask(skeleton(), {{"arm", 0.25f}, {"spine", 0.5f}, {"hand", 1.0f}, {"leg", 0.0f}});
  EXPECT_EQ(m.weights, (std::vector<float>{0, 0.5f, 0.5f, 0.5f, 0.25f, 1.0f, 0}));
  EXPECT_EQ(build_joint_mask(skeleton(), {}).weights, std::vector<float>(7, 0.0f));
  EXPECT_EQ(build_joint_mask(skeleton(), {{"hips", 1.0f}, {"neck", 0.0f}}).weights,
            (std::vector<float>{1, 1, 0, 0, 1, 1, 1}));
}

TEST(JointMask, BadEntriesAreErrors) {
  const Skeleton s = skeleton();
  auto expect_error = [&](const std::vector<MaskEntry>& entries, const std::string& text) {
    SCOPED_TRACE(text);
    try {
      build_joint_mask(s, entries);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  expect_error({{"tail", 1.0f}}, "mask entry 'tail': no joint has that name");
  expect_error({{"", 1.0f}}, "empty joint name");
  expect_error({{"arm", 1.0f}, {"arm", 0.5f}}, "named by two entries");
  for (float w : {-0.25f, 1.5f, std::nanf(""), std::numeric_limits<float>::infinity()}) {
    expect_error({{"arm", w}}, "mask entry 'arm': weight");
  }
  Skeleton twins = s;
  twins.names[6] = "arm";
  try {
    build_joint_mask(twins, {{"arm", 1.0f}});
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
  }
}

TEST(JointMask, FingerprintsTellSkeletonsApart) {
  Skeleton renamed = skeleton();
  renamed.names[3] = "skull";
  Skeleton reparented = skeleton();
  reparented.parents[6] = 1;
  EXPECT_NE(skeleton_fingerprint(skeleton()), skeleton_fingerprint(renamed));
  EXPECT_NE(skeleton_fingerprint(skeleton()), skeleton_fingerprint(reparented));
  Skeleton moved = skeleton();
  moved.rest[2].translation = glm::vec3(1, 2, 3);  // rest transforms are not part of the identity
  EXPECT_EQ(skeleton_fingerprint(skeleton()), skeleton_fingerprint(moved));
}

}  // namespace
}  // namespace vkskin
