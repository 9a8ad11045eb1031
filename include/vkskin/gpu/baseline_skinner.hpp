// SPDX-License-Identifier: MIT
// The conventional GPU skinning kernel (shaders/baseline_skin.comp), kept as the yardstick that
// `vkskin bench` measures the production skin stage against (SPEC section 7,
// skin_speedup_vs_baseline). It skins one mesh for a batch of instances from skinning matrices the
// caller computed (e.g. with the CPU reference), so only the skin stage is timed.
//
// Errors: construction and set_palettes throw vkskin::Error / vkskin::VulkanError; so does run()
// (it is a benchmark helper, not a per-frame path).
#pragma once

#include "vkskin/model/mesh.hpp"
#include "vkskin/vk/buffer.hpp"
#include "vkskin/vk/commands.hpp"
#include "vkskin/vk/context.hpp"
#include "vkskin/vk/handles.hpp"
#include "vkskin/vk/pipeline.hpp"

#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::gpu {

struct BaselineVertices {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;  ///< empty when the mesh has none
};

class BaselineSkinner {
 public:
  /// The mesh must be valid (validate_mesh); a joint index outside skin_joints is an Error.
  /// max_binding_bytes: the output bytes one storage binding may cover; 0 = the device's
  /// maxStorageBufferRange. Lower values force the output split (tests, on any device).
  BaselineSkinner(vk::Context& ctx, const SkinnedMesh& mesh, uint64_t max_binding_bytes = 0);
  ~BaselineSkinner();
  BaselineSkinner(const BaselineSkinner&) = delete;
  BaselineSkinner& operator=(const BaselineSkinner&) = delete;

  /// Instance-major skinning matrices: instances x mesh.skin_joints.size(), each
  /// world(joint) * inverse_bind (SPEC section 3). Grows the buffers when needed and records the
  /// dispatches once; later run() calls replay them.
  void set_palettes(std::span<const glm::mat4> skin_matrices, uint32_t instances);

  /// Skins every instance once, waits, and returns the GPU timestamp time of the dispatches in ms
  /// (host wall time when the queue has no timestamps).
  double run();

  /// The last run's output for one instance (slow: a download).
  BaselineVertices readback(uint32_t instance) const;

  uint32_t instances() const { return instances_; }
  uint32_t bindings() const { return uint32_t(ranges_.size()); }  // output splits of the last batch
  uint64_t device_memory_bytes() const;

 private:
  struct Range {
    uint32_t first_instance = 0, instance_count = 0;
  };
  void create_pipeline();
  void grow(uint32_t instances);
  void write_descriptors();
  void record();

  vk::Context& ctx_;
  uint32_t vertex_count_ = 0, skin_joint_count_ = 0, influence_groups_ = 0;
  bool has_normals_ = false;
  uint64_t instance_stride_bytes_ = 0;  ///< output bytes per instance, aligned for binding offsets
  uint32_t instances_per_binding_ = 0;

  vk::Buffer positions_, normals_, influence_joints_, influence_weights_;
  vk::Buffer palettes_, output_;
  uint32_t capacity_ = 0, instances_ = 0;
  std::vector<Range> ranges_;

  vk::ComputeLayout layout_;
  vk::UniquePipeline pipeline_;
  vk::UniqueDescriptorPool descriptor_pool_;
  std::vector<VkDescriptorSet> sets_;
  vk::CommandSlot commands_;
  vk::UniqueQueryPool queries_;
};

}  // namespace vkskin::gpu
