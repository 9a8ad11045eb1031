// SPDX-License-Identifier: MIT
// The crowd command's GPU-vs-CPU check and its vertex output.
#pragma once

#include "vkskin/runtime/compare.hpp"
#include "vkskin/runtime/evaluate.hpp"
#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/evaluator.hpp"

#include <functional>
#include <optional>
#include <string>
#include <span>
#include <vector>

namespace vkskin::app {

// Checks `count` characters spread over the crowd (first and last included) of the last GPU
// frame against the CPU reference at the same times and root transforms; with `layered_pose`, the
// reference's local pose of a character is that function's (a layer stack's) instead of the clip's.
// `layered_morph` gives that stack's morph weights (SPEC 14); without it, the clip's or the defaults.
using CharacterPose = std::function<cpu::LocalPose(size_t character)>;
using CharacterMorph = std::function<MorphWeights(size_t character)>;
ConformanceReport check_crowd(const gpu::Evaluator& evaluator, const io::Asset& asset, std::optional<size_t> clip,
                              std::span<const gpu::Instance> instances, size_t instances_per_character,
                              uint32_t count, bool dual_quaternion, const CharacterPose& layered_pose = {},
                              const CharacterMorph& layered_morph = {});

// One character's skinned vertices, its primitives one after another.
struct CharacterVertices {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
};
void append_vertices(CharacterVertices& character, const cpu::SkinnedVertices& vertices);
// The `crowd --out` / `scene --out` file (docs/cli.md): "VKSKVTX1", u32 characters, u32 vertices per
// character, u32 has_normals, u32 reserved, then float32 [character][vertex] position xyz (+ normal
// xyz). A non-finite value is an error naming "<file>: --out: instance C vertex V".
std::string vertex_bytes(const std::vector<CharacterVertices>& frame, const std::string& file);
std::vector<CharacterVertices> read_crowd_vertices(const gpu::Evaluator& evaluator, uint32_t characters,
                                                   size_t instances_per_character);

}  // namespace vkskin::app
