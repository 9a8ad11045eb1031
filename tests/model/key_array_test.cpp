// SPDX-License-Identifier: MIT
#include "vkskin/model/clip.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/skeleton.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

namespace vkskin {
namespace {

TEST(KeyArray, CopiesShareStorageAndWritesDetach) {
  KeyArray<float> a = {0.0f, 1.0f, 2.0f};
  const KeyArray<float> b = a;
  EXPECT_EQ(a.identity(), b.identity());
  EXPECT_TRUE(a.shares_storage_with(b));
  EXPECT_EQ(a.use_count(), 2);
  a[1] = 5.0f;  // detaches a; b keeps the old keys
  EXPECT_NE(a.identity(), b.identity());
  EXPECT_EQ(b[1], 1.0f);
  EXPECT_EQ(a[1], 5.0f);
  EXPECT_EQ(b.use_count(), 1);
  KeyArray<float> c = b;
  c.push_back(3.0f);
  EXPECT_EQ(b.size(), 3u);
  EXPECT_EQ(c.size(), 4u);
  EXPECT_EQ(c.back(), 3.0f);
  // A unique array is written in place.
  const void* before = c.identity();
  c[0] = -1.0f;
  EXPECT_EQ(c.identity(), before);
}

TEST(KeyArray, VectorLikeApi) {
  KeyArray<float> a;
  EXPECT_TRUE(a.empty());
  EXPECT_EQ(a.identity(), nullptr);
  EXPECT_EQ(a.begin(), a.end());
  a.resize(2);
  a.emplace_back(7.0f);
  EXPECT_EQ(a, (std::vector<float>{0.0f, 0.0f, 7.0f}));
  a.assign(2, 4.0f);
  EXPECT_EQ(a, (KeyArray<float>{4.0f, 4.0f}));
  a.pop_back();
  EXPECT_EQ(a.size(), 1u);
  std::vector<float> v = {1.0f, 2.0f};
  a = v;
  v[0] = 9.0f;  // a copied the vector
  EXPECT_EQ(a.front(), 1.0f);
  const std::vector<float>& view = a;  // no copy
  EXPECT_EQ(view.data(), a.data());
  const std::vector<float>* address = &a;  // code that took a std::vector's address still compiles
  EXPECT_EQ(address->size(), 2u);
  float sum = 0.0f;
  for (float t : a) sum += t;
  EXPECT_EQ(sum, 3.0f);
  a.clear();
  EXPECT_TRUE(a.empty());
  EXPECT_NE(a, (KeyArray<float>{1.0f}));
}

TEST(KeyArray, CopyingATrackIsConstantTimeAndIndependent) {
  Track<glm::vec3> t;
  t.times = std::vector<float>(100000, 0.0f);
  t.values = std::vector<glm::vec3>(100000, glm::vec3(1));
  std::vector<Track<glm::vec3>> copies(1200, t);  // 1,200 channels of one sampler: keys held once
  for (const auto& c : copies) {
    EXPECT_EQ(c.times.identity(), t.times.identity());
    EXPECT_EQ(c.values.identity(), t.values.identity());
  }
  copies[3].values[7] = glm::vec3(2);
  EXPECT_EQ(t.values[7], glm::vec3(1));
  EXPECT_EQ(copies[4].values[7], glm::vec3(1));
  EXPECT_EQ(copies[3].values[7], glm::vec3(2));
  EXPECT_EQ(copies[3].times.identity(), t.times.identity());  // only the written array detached
}

Skeleton chain(size_t n) {
  Skeleton s;
  for (size_t j = 0; j < n; ++j) s.parents.push_back(int32_t(j) - 1);
  s.rest.resize(n);
  return s;
}

TEST(KeyArray, ValidateClipKeepsSharedTracksShared) {
  Skeleton s = chain(50);
  validate_skeleton(s);
  Track<glm::quat> rotation;
  rotation.times = {0.0f, 1.0f, 2.0f};
  // Off unit length, as some files are: normalization must happen once for all 50 users.
  rotation.values = {glm::quat(1.0002f, 0, 0, 0), glm::quat(0, 0.9999f, 0, 0), glm::quat(0, 0, 0, 1)};
  Track<glm::vec3> translation;
  translation.times = rotation.times;
  translation.values = {glm::vec3(0), glm::vec3(1), glm::vec3(2)};
  Clip c;
  c.joints.resize(50);
  for (JointTracks& j : c.joints) {
    j.rotation = rotation;
    j.translation = translation;
  }
  validate_clip(c, s);
  const void* rot = c.joints[0].rotation.values.identity();
  EXPECT_NE(rot, rotation.values.identity());  // normalized: detached from the caller's copy
  EXPECT_EQ(rotation.values[0].w, 1.0002f);    // which is unchanged
  // Reading through a const reference: a non-const operator[] would detach joint 0's keys.
  EXPECT_FLOAT_EQ(std::as_const(c).joints[0].rotation.values[0].w, 1.0f);
  for (const JointTracks& j : c.joints) {
    EXPECT_EQ(j.rotation.values.identity(), rot);
    EXPECT_EQ(j.translation.values.identity(), translation.values.identity());  // nothing to change
    EXPECT_EQ(j.rotation.times.identity(), rotation.times.identity());
  }
  // Already normalized keys are not copied at all.
  Clip again = c;
  validate_clip(again, s);
  EXPECT_EQ(again.joints[17].rotation.values.identity(), rot);
}

TEST(KeyArray, ValidateClipStillRejectsBadSharedKeys) {
  Skeleton s = chain(3);
  validate_skeleton(s);
  Track<glm::vec3> bad;
  bad.times = {0.0f, 1.0f};
  bad.values = {glm::vec3(0), glm::vec3(NAN)};
  Clip c;
  c.joints.resize(3);
  c.joints[1].scale = bad;
  c.joints[2].translation = bad;
  EXPECT_THROW(validate_clip(c, s), Error);
}

}  // namespace
}  // namespace vkskin
