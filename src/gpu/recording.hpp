// Command recording and submission of a GPU frame: the planned passes' dispatches (in loop-budget
// blocks) with their barriers and timestamps, submit and wait, pipeline warm-up, GPU timings.
#pragma once

#include "gpu/device_arrays.hpp"
#include "gpu/evaluator.hpp"
#include "gpu/frame_plan.hpp"
#include "gpu/pipelines.hpp"
#include "vk/commands.hpp"

#include <span>

namespace vkskin::gpu {

class Recorder {
 public:
  Recorder(vk::Context& ctx, const EvaluatorOptions& opt, const Descriptors& descriptors, const Pipelines& pipelines,
           const FrameBuffers& frames)
      : ctx(ctx), opt(opt), descriptors(descriptors), pipelines(pipelines), frames(frames) {}

  void create();  // the command buffer, its fence and the timestamp queries
  // `before_pose`: a resident batch's stage, recorded first with a barrier after it.
  VkResult record(const FramePlan& plan, const FrameOptions& fo, const FrameStage* before_pose = nullptr);
  // Submits the recorded command buffer and waits; marks the device lost on loss or timeout.
  Status submit_and_wait();
  // Runs pipelines once on empty work so that lavapipe's JIT happens now, not in a frame.
  void warm_up(std::span<const VkPipeline> pipelines);
  void read_timings(FrameTimings& t) const;

 private:
  static constexpr uint32_t kQueries = 5;  // top, pose, skinning matrices, skin, end; 4: after the pre-stage
  vk::Context& ctx;
  const EvaluatorOptions& opt;
  const Descriptors& descriptors;
  const Pipelines& pipelines;
  const FrameBuffers& frames;
  vk::CommandSlot commands;
  vk::UniqueQueryPool queries;

  void compute_barrier() const;
  void push(uint32_t first, uint32_t count, uint32_t group_base, uint32_t group_count, uint32_t block_first = 0,
            uint32_t block_count = UINT32_MAX) const;
  void bind(VkPipeline pipeline, uint32_t set) const;
  void timestamp(uint32_t query, VkPipelineStageFlagBits stage) const;
};

}  // namespace vkskin::gpu
