// SPDX-License-Identifier: MIT
#include "vkskin/model/error.hpp"
#include "vkskin/model/skeleton.hpp"

#include <gtest/gtest.h>

namespace vkskin {
namespace {

Skeleton chain(std::vector<int32_t> parents) {
  Skeleton s;
  s.parents = std::move(parents);
  for (size_t j = 0; j < s.parents.size(); ++j) {
    s.names.push_back(std::string(1, 'j').append(std::to_string(j)));
    Transform t;
    t.translation = glm::vec3(float(j), 0, 0);
    s.rest.push_back(t);
  }
  return s;
}

std::string error_of(Skeleton s) {
  try {
    validate_skeleton(s);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Skeleton, OrderedSkeletonIsUnchanged) {
  Skeleton s = chain({-1, 0, 1, 0, 3});
  const std::vector<int32_t> remap = validate_skeleton(s);
  EXPECT_EQ(remap, (std::vector<int32_t>{0, 1, 2, 3, 4}));
  EXPECT_EQ(s.parents, (std::vector<int32_t>{-1, 0, 1, 0, 3}));
  EXPECT_EQ(skeleton_depth(s), 3);
}

TEST(Skeleton, ChildrenBeforeParentsAreReorderedWithRemap) {
  // j0's parent is j2, j2's parent is j1 (the root): order must become j1, j2, j0.
  Skeleton s = chain({2, -1, 1});
  const std::vector<int32_t> remap = validate_skeleton(s);
  EXPECT_EQ(remap, (std::vector<int32_t>{2, 0, 1}));
  EXPECT_EQ(s.names, (std::vector<std::string>{"j1", "j2", "j0"}));
  EXPECT_EQ(s.parents, (std::vector<int32_t>{-1, 0, 1}));
  EXPECT_FLOAT_EQ(s.rest[2].translation.x, 0.0f);  // old j0 kept its rest transform
  EXPECT_FLOAT_EQ(s.rest[1].translation.x, 2.0f);
  for (size_t j = 0; j < s.joint_count(); ++j) EXPECT_LT(s.parents[j], int32_t(j));
}

TEST(Skeleton, SeveralRootsAreAllowed) {
  Skeleton s = chain({-1, -1, 1, 0});
  EXPECT_NO_THROW(validate_skeleton(s));
  EXPECT_EQ(skeleton_depth(s), 2);
}

TEST(Skeleton, RejectsEmpty) { EXPECT_NE(error_of(Skeleton{}).find("no joints"), std::string::npos); }

TEST(Skeleton, RejectsParentOutOfRange) {
  const std::string e = error_of(chain({-1, 0, 7}));
  EXPECT_NE(e.find("joint 2 'j2'"), std::string::npos) << e;
  EXPECT_NE(e.find("parent index 7 out of range"), std::string::npos) << e;
  EXPECT_NE(error_of(chain({-1, -2})).find("parent index -2"), std::string::npos);
}

TEST(Skeleton, RejectsCycles) {
  EXPECT_NE(error_of(chain({-1, 2, 3, 1})).find("cycle"), std::string::npos);
  EXPECT_NE(error_of(chain({0})).find("cycle"), std::string::npos);  // its own parent
}

TEST(Skeleton, RejectsMismatchedSizesAndBadRest) {
  Skeleton s = chain({-1, 0});
  s.rest.pop_back();
  EXPECT_NE(error_of(s).find("1 rest transforms for 2 joints"), std::string::npos);
  s = chain({-1, 0});
  s.rest[1].rotation = glm::quat(0, 0, 0, 0);
  EXPECT_NE(error_of(s).find("zero quaternion"), std::string::npos);
  s = chain({-1, 0});
  s.rest[0].translation.y = std::nanf("");
  EXPECT_NE(error_of(s).find("joint 0 'j0': rest transform is not finite"), std::string::npos);
}

TEST(Skeleton, NormalizesRestRotation) {
  Skeleton s = chain({-1});
  s.rest[0].rotation = glm::quat(2.0f, 0.0f, 0.0f, 0.0f);
  validate_skeleton(s);
  EXPECT_FLOAT_EQ(s.rest[0].rotation.w, 1.0f);
}

}  // namespace
}  // namespace vkskin
