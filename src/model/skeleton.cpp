// SPDX-License-Identifier: MIT
#include "vkskin/model/skeleton.hpp"
#include "vkskin/model/text.hpp"

#include "vkskin/model/error.hpp"

#include "vkskin/math/quat.hpp"

#include <cmath>
#include <string>

namespace vkskin {
namespace {

std::string joint_item(const Skeleton& s, size_t j) {
  std::string item = "joint " + std::to_string(j);
  if (j < s.names.size() && !s.names[j].empty()) item += " " + quoted_name(s.names[j]);
  return item;
}

bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

std::vector<int32_t> validate_skeleton(Skeleton& s) {
  const size_t n = s.parents.size();
  if (n == 0) throw Error("skeleton", "has no joints");
  if (n > size_t(INT32_MAX)) throw Error("skeleton", "too many joints");
  if (s.names.empty()) s.names.resize(n);
  if (s.names.size() != n) {
    throw Error("skeleton", std::to_string(s.names.size()) + " names for " + std::to_string(n) + " joints");
  }
  if (s.rest.size() != n) {
    throw Error("skeleton", std::to_string(s.rest.size()) + " rest transforms for " + std::to_string(n) + " joints");
  }
  for (size_t j = 0; j < n; ++j) {
    const int32_t p = s.parents[j];
    if (p < -1 || p >= int32_t(n)) {
      throw Error(joint_item(s, j), "parent index " + std::to_string(p) + " out of range [-1, " +
                                        std::to_string(n - 1) + "]");
    }
    Transform& rest = s.rest[j];
    const glm::quat& q = rest.rotation;
    const double q_len = std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w);
    if (!finite(rest.translation) || !finite(rest.scale) || !std::isfinite(q_len)) {
      throw Error(joint_item(s, j), "rest transform is not finite");
    }
    if (q_len < 1e-6) throw Error(joint_item(s, j), "rest rotation is a zero quaternion");
    rest.rotation = quat_normalize_rounded(q);
  }

  // Emit each joint after its parent; an already ordered skeleton comes out unchanged.
  enum : uint8_t { kTodo, kVisiting, kDone };
  std::vector<uint8_t> state(n, kTodo);
  std::vector<int32_t> order;  // new index -> old index
  order.reserve(n);
  std::vector<int32_t> chain;
  for (size_t start = 0; start < n; ++start) {
    // Walk up to the first emitted ancestor, then emit the chain top-down.
    chain.clear();
    int32_t j = int32_t(start);
    while (j >= 0 && state[j] != kDone) {
      if (state[j] == kVisiting) throw Error(joint_item(s, size_t(j)), "is its own ancestor (cycle in parents)");
      state[j] = kVisiting;
      chain.push_back(j);
      j = s.parents[j];
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      state[*it] = kDone;
      order.push_back(*it);
    }
  }

  std::vector<int32_t> old_to_new(n);
  for (size_t k = 0; k < n; ++k) old_to_new[order[k]] = int32_t(k);
  bool identity = true;
  for (size_t k = 0; k < n; ++k) identity = identity && order[k] == int32_t(k);
  if (!identity) {
    Skeleton sorted;
    sorted.names.resize(n);
    sorted.parents.resize(n);
    sorted.rest.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const int32_t old = order[k];
      sorted.names[k] = std::move(s.names[old]);
      sorted.parents[k] = s.parents[old] < 0 ? -1 : old_to_new[s.parents[old]];
      sorted.rest[k] = s.rest[old];
    }
    s = std::move(sorted);
  }
  return old_to_new;
}

int skeleton_depth(const Skeleton& s) {
  std::vector<int> depth(s.joint_count(), 1);
  int deepest = 0;
  for (size_t j = 0; j < s.joint_count(); ++j) {
    if (s.parents[j] >= 0) depth[j] = depth[s.parents[j]] + 1;
    deepest = std::max(deepest, depth[j]);
  }
  return deepest;
}

}  // namespace vkskin
