// SPDX-License-Identifier: MIT
#include "app/crowd_check.hpp"

#include "vkskin/model/error.hpp"

#include <cmath>
#include <string>

namespace vkskin::app {
namespace {

// A non-finite float in the file would be a wrong result passed on silently: it is an error
// naming the item, as in the JSON writers.
void require_finite_vertex(const glm::vec3& v, const std::string& file, size_t character, size_t vertex, const char* what) {
  if (std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z)) return;
  throw Error(file + ": --out: instance " + std::to_string(character) + " vertex " + std::to_string(vertex),
              std::string(what) + " is not finite");
}

}  // namespace

std::string vertex_bytes(const std::vector<CharacterVertices>& frame, const std::string& file) {
  // Layout (little-endian): "VKSKVTX1", u32 characters, u32 vertices per character, u32 has_normals,
  // u32 reserved, then float32 [character][vertex] position xyz (+ normal xyz when has_normals).
  std::string bytes = "VKSKVTX1";
  const uint32_t vertices = frame.empty() ? 0u : uint32_t(frame[0].positions.size());
  const uint32_t has_normals = !frame.empty() && !frame[0].normals.empty();
  auto put = [&bytes](const void* p, size_t n) { bytes.append(static_cast<const char*>(p), n); };
  const uint32_t header[4] = {uint32_t(frame.size()), vertices, has_normals, 0};
  put(header, sizeof header);
  for (size_t k = 0; k < frame.size(); ++k) {
    const CharacterVertices& c = frame[k];
    for (size_t v = 0; v < c.positions.size(); ++v) {
      require_finite_vertex(c.positions[v], file, k, v, "position");
      put(&c.positions[v], 12);
      if (!has_normals) continue;
      require_finite_vertex(c.normals[v], file, k, v, "normal");
      put(&c.normals[v], 12);
    }
  }
  return bytes;
}

ConformanceReport check_crowd(const gpu::Evaluator& evaluator, const io::Asset& asset, std::optional<size_t> clip,
                              std::span<const gpu::Instance> instances, size_t instances_per_character,
                              uint32_t count, bool dual_quaternion, const CharacterPose& layered_pose,
                              const CharacterMorph& layered_morph) {
  ConformanceReport report;
  const size_t characters = instances.size() / instances_per_character;
  count = uint32_t(std::min<size_t>(count, characters));
  for (uint32_t k = 0; k < count; ++k) {
    const size_t character = count == 1 ? 0 : k * (characters - 1) / (count - 1);
    const uint32_t first = uint32_t(character * instances_per_character);
    const gpu::Instance& instance = instances[first];
    const AssetPose gpu_pose = read_gpu_pose(evaluator, asset, first);
    // The GPU sampled the float time it was given; the reference takes the same value.
    const MorphWeights morph = layered_morph ? layered_morph(character) : MorphWeights{};
    const AssetPose cpu_pose =
        layered_pose ? evaluate_cpu_pose(asset, layered_pose(character), dual_quaternion, glm::dmat4(instance.world),
                                         layered_morph ? &morph : nullptr)
                     : evaluate_cpu(asset, clip, double(instance.time), dual_quaternion, glm::dmat4(instance.world));
    compare_pose(asset, gpu_pose, cpu_pose, "instance " + std::to_string(character), report);
  }
  return report;
}

void append_vertices(CharacterVertices& character, const cpu::SkinnedVertices& vertices) {
  for (const glm::dvec3& p : vertices.positions) character.positions.emplace_back(p);
  for (const glm::dvec3& n : vertices.normals) character.normals.emplace_back(n);
}

std::vector<CharacterVertices> read_crowd_vertices(const gpu::Evaluator& evaluator, uint32_t characters,
                                                   size_t instances_per_character) {
  std::vector<CharacterVertices> out(characters);
  for (uint32_t c = 0; c < characters; ++c) {
    for (size_t m = 0; m < instances_per_character; ++m) {
      const gpu::SkinnedOutput v = evaluator.skinned_vertices(uint32_t(c * instances_per_character + m));
      out[c].positions.insert(out[c].positions.end(), v.positions.begin(), v.positions.end());
      out[c].normals.insert(out[c].normals.end(), v.normals.begin(), v.normals.end());
    }
  }
  return out;
}

}  // namespace vkskin::app
