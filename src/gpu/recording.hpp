// SPDX-License-Identifier: MIT
// Command recording and submission of a GPU frame: the planned passes' dispatches (in loop-budget
// blocks) with their barriers and timestamps, submit and wait, pipeline warm-up, GPU timings.
#pragma once

#include "gpu/culling.hpp"
#include "gpu/device_arrays.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "gpu/frame_plan.hpp"
#include "gpu/pipelines.hpp"
#include "vkskin/vk/commands.hpp"

#include <span>

namespace vkskin::gpu {

// A culled frame's cull (docs/gpu.md, "Culling and LOD"), recorded after the world matrices are final.
struct FrameCull {
  const Culler* culler = nullptr;
  const cpu::Frustum* frustum = nullptr;
};

class Recorder {
 public:
  Recorder(vk::Context& ctx, const EvaluatorOptions& opt, const Descriptors& descriptors, const Pipelines& pipelines,
           const FrameBuffers& frames)
      : ctx(ctx), opt(opt), descriptors(descriptors), pipelines(pipelines), frames(frames) {}

  void create();  // the command buffer, its fence and the timestamp queries
  // `before_pose`: a resident batch's stage, recorded first with a barrier after it.
  // `cull` (frames where frame_culls(fo)): skinning matrices and skin run indirect over the
  // visible entries of plan.segments.
  VkResult record(const FramePlan& plan, const FrameOptions& fo, const FrameStage* before_pose = nullptr,
                  const FrameCull* cull = nullptr);
  // The same frame into a caller's command buffer, already recording (Evaluator::record_frame):
  // no begin, end or submit; the outputs end with a barrier to compute and transfer reads.
  void record_into(VkCommandBuffer cmd, const FramePlan& plan, const FrameOptions& fo,
                   const FrameStage* before_pose = nullptr, const FrameCull* cull = nullptr);
  // Resets the frame's status words on the host: before every submit of a recorded frame.
  void reset_status() const;
  // Submits the recorded command buffer and waits; marks the device lost on loss or timeout.
  [[nodiscard]] Status submit_and_wait();
  // Runs pipelines once on empty work so that lavapipe's JIT happens now, not in a frame.
  void warm_up(std::span<const VkPipeline> pipelines);
  void read_timings(FrameTimings& t) const;

 private:
  // top, pose, skinning matrices, skin, end; 4: after the pre-stage; 5, 6: around the cull
  static constexpr uint32_t kQueries = 8;
  vk::Context& ctx;
  const EvaluatorOptions& opt;
  const Descriptors& descriptors;
  const Pipelines& pipelines;
  const FrameBuffers& frames;
  vk::CommandSlot commands;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;  // the buffer being recorded: commands.cmd or the caller's
  vk::UniqueQueryPool queries;
  bool culled_ = false;  // the recorded frame culls

  void compute_barrier() const;
  void push(uint32_t first, uint32_t count, uint32_t group_base, uint32_t group_count, uint32_t block_first = 0,
            uint32_t block_count = UINT32_MAX, uint32_t segment = kNoSegment) const;
  void push(const Push& p) const;
  // The skin stage's dispatches (first, then the redo), runs or a culled frame's segments.
  void record_skin(const FramePlan& plan, const FrameOptions& fo, const Culler* culler) const;
  void bind(VkPipeline pipeline, uint32_t set) const;
  void timestamp(uint32_t query, VkPipelineStageFlagBits stage) const;
  void indirect_barrier() const;
};

}  // namespace vkskin::gpu
