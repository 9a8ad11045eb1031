// SPDX-License-Identifier: MIT
// Typed ids (model/ids.hpp): one type per asset kind, none converting to another or to and from
// an integer implicitly. The static_asserts are the test: the file does not compile when an id
// can be mixed up.
#include "vkskin/model/ids.hpp"
#include "vkskin/model/layers.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <type_traits>
#include <unordered_set>

namespace vkskin {
namespace {

template <class A, class B>
constexpr bool mixable = std::is_convertible_v<A, B> || std::is_constructible_v<B, A> || std::is_assignable_v<B&, A>;

static_assert(!mixable<ClipId, MeshId> && !mixable<MeshId, ClipId>);
static_assert(!mixable<ClipId, SkeletonId> && !mixable<SkeletonId, ClipId>);
static_assert(!mixable<MeshId, SkeletonId> && !mixable<MaskId, ClipId> && !mixable<ReferenceId, ClipId>);
static_assert(!mixable<MaskId, ReferenceId> && !mixable<ReferenceId, MaskId>);
// From an integer only explicitly, and never back to one implicitly.
static_assert(std::is_constructible_v<ClipId, uint32_t> && !std::is_convertible_v<uint32_t, ClipId>);
static_assert(!std::is_assignable_v<ClipId&, uint32_t> && !std::is_assignable_v<ClipId&, int>);
static_assert(!std::is_convertible_v<ClipId, uint32_t> && !std::is_convertible_v<ClipId, bool>);
// No cost: a uint32_t inside, copied as one.
static_assert(sizeof(ClipId) == sizeof(uint32_t) && std::is_trivially_copyable_v<ClipId>);
// The one Layer type takes ids of its own kind only.
static_assert(std::is_same_v<decltype(Layer::clip), ClipId> && std::is_same_v<decltype(Layer::mask), MaskId> &&
              std::is_same_v<decltype(Layer::reference), ReferenceId>);
static_assert(!std::is_assignable_v<MaskId&, ClipId> && !std::is_assignable_v<ReferenceId&, MaskId>);
// Sentinels of the right type, all the largest index.
static_assert(std::is_same_v<decltype(kNoClip), const ClipId> && std::is_same_v<decltype(kNoMesh), const MeshId> &&
              std::is_same_v<decltype(kNoMask), const MaskId> &&
              std::is_same_v<decltype(kNoReference), const ReferenceId>);
static_assert(kNoClip.value == UINT32_MAX && kNoMask.value == UINT32_MAX && ClipId{}.value == 0);

TEST(Ids, CompareOrderAndHashAsTheirValues) {
  EXPECT_EQ(ClipId(3), ClipId(3));
  EXPECT_NE(ClipId(3), ClipId(4));
  EXPECT_LT(ClipId(3), ClipId(4));
  EXPECT_NE(ClipId(4), kNoClip);
  std::map<MeshId, int> sorted = {{MeshId(9), 0}, {MeshId(2), 1}};
  EXPECT_EQ(sorted.begin()->first, MeshId(2));
  const std::unordered_set<MaskId> set = {MaskId(1), MaskId(1), MaskId(5)};
  EXPECT_EQ(set.size(), 2u);
  EXPECT_EQ(set.count(MaskId(5)), 1u);
  const Layer l;
  EXPECT_EQ(l.clip, ClipId(0));
  EXPECT_EQ(l.mask, kNoMask);
  EXPECT_EQ(l.reference, kNoReference);
}

}  // namespace
}  // namespace vkskin
