// SPDX-License-Identifier: MIT
#include "gpu/recording.hpp"

#include "gpu/status.hpp"
#include "vkskin/vk/error.hpp"

#include <algorithm>

namespace vkskin::gpu {

void Recorder::create() {
  commands = vk::make_command_slot(ctx, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
  queries = vk::make_timestamp_pool(ctx, kQueries);
}

Status Recorder::submit_and_wait() {
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &commands.cmd;
  VkFence f = commands.fence.get();
  reset_status();
  VkResult r = vkQueueSubmit(ctx.queue(), 1, &si, f);
  if (r != VK_SUCCESS) {
    if (r == VK_ERROR_DEVICE_LOST) ctx.mark_device_lost();
    return from_vk(r);
  }
  r = vk::wait_for_fence(ctx, f, opt.fence_timeout_ns);
  if (r == VK_TIMEOUT) return fail(StatusCode::Timeout, UINT32_MAX, r);
  if (r != VK_SUCCESS) return from_vk(r);
  r = vkResetFences(ctx.device(), 1, &f);
  return r == VK_SUCCESS ? Status{} : from_vk(r);
}

void Recorder::compute_barrier() const {
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb,
                       0, nullptr, 0, nullptr);
}

void Recorder::push(uint32_t first, uint32_t count, uint32_t group_base, uint32_t group_count, uint32_t block_first,
                    uint32_t block_count, uint32_t segment) const {
  Push p{first, count, group_base, group_count, block_first, block_count};
  p.segment = segment;
  push(p);
}

void Recorder::push(const Push& p) const {
  vkCmdPushConstants(cmd_, descriptors.layout.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(p), &p);
}

void Recorder::record_skin(const FramePlan& plan, const FrameOptions& fo, const Culler* culler) const {
  const std::vector<Pass>& passes = plan.passes;
  const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
  const uint32_t wg = opt.workgroup_size;
  // One dispatch per run (or segment) with its redo region; `redo` picks the pass.
  auto each_dispatch = [&](auto&& dispatch) {
    if (culler != nullptr) {
      for (uint32_t s = 0; s < plan.segments.size(); ++s) {
        const CullSegmentPlan& seg = plan.segments[s];
        if (seg.vertex_count == 0) continue;
        const Pass& pass = passes[seg.pass];
        Push p{pass.first, pass.count, seg.chunk, 0, 0, 0};
        p.segment = s;
        p.cull_rows = culler->row_texel_base();
        p.flag_header = seg.flag_header;
        p.flag_base = seg.flag_base;
        dispatch(p, seg.pass, seg.variant, [&] {
          vkCmdDispatchIndirect(cmd_, culler->segment_buffer(), s * Culler::kSegmentBytes + Culler::kSkinRecord);
        });
      }
      return;
    }
    for (uint32_t pi = 0; pi < passes.size(); ++pi) {
      const Pass& pass = passes[pi];
      for (uint32_t r = pass.run_first; r < pass.run_first + pass.run_count; ++r) {
        const SkinRun& run = plan.runs[r];
        if (run.max_vertices == 0) continue;
        Push p{pass.first, pass.count, run.chunk_first, run.chunk_count, 0, 0};
        p.flag_header = run.flag_header;
        p.flag_base = run.flag_base;
        dispatch(p, pi, run.variant, [&] { vkCmdDispatch(cmd_, (run.max_vertices + wg - 1) / wg, run.chunk_count, 1); });
      }
    }
  };
  const Pipelines& pl = pipelines;
  each_dispatch([&](Push& p, uint32_t pass, uint32_t variant, auto&& grid) {
    p.redo_all = fo.redo_all_vertices ? 1 : 0;
    bind(pl.skin_pipeline(method, culler != nullptr, variant), pass);
    push(p);
    grid();
  });
  // The redo dispatches read the regions' counts and indirect commands, and overwrite rows.
  indirect_barrier();
  const VkBuffer flags = frames.flag_buffer.get();
  each_dispatch([&](Push& p, uint32_t pass, uint32_t variant, auto&&) {
    bind(pl.redo_pipeline(method, variant), pass);
    push(p);
    vkCmdDispatchIndirect(cmd_, flags, passes[pass].flag_offset + 4ull * p.flag_header);
  });
}

// Compute writes before indirect dispatches that read their commands (and the data).
void Recorder::indirect_barrier() const {
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_INDIRECT_COMMAND_READ_BIT | VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr,
                       0, nullptr);
}

void Recorder::bind(VkPipeline pipeline, uint32_t set) const {
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, descriptors.layout.pipeline_layout.get(), 0, 1,
                          &descriptors.sets[set], 0, nullptr);
}

void Recorder::reset_status() const { frames.reset_status(); }

void Recorder::warm_up(std::span<const VkPipeline> list) {
  cmd_ = commands.cmd;
  vk_check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  vk_check(vkBeginCommandBuffer(cmd_, &bi), "vkBeginCommandBuffer");
  for (VkPipeline p : list) {
    bind(p, 0);
    push(0, 0, 0, 0);
    vkCmdDispatch(cmd_, 1, 1, 1);
  }
  vk_check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer");
  const Status s = submit_and_wait();
  if (!s.ok()) throw VulkanError("pipeline warm-up", s.result == VK_SUCCESS ? VK_ERROR_UNKNOWN : s.result);
}

void Recorder::timestamp(uint32_t query, VkPipelineStageFlagBits stage) const {
  if (queries) vkCmdWriteTimestamp(cmd_, stage, queries.get(), query);
}

VkResult Recorder::record(const FramePlan& plan, const FrameOptions& fo, const FrameStage* before_pose, const FrameCull* cull) {
  VkResult r = vkResetCommandBuffer(commands.cmd, 0);
  if (r != VK_SUCCESS) return r;
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  r = vkBeginCommandBuffer(commands.cmd, &bi);
  if (r != VK_SUCCESS) return r;
  record_into(commands.cmd, plan, fo, before_pose, cull);
  return vkEndCommandBuffer(commands.cmd);
}

void Recorder::record_into(VkCommandBuffer cmd, const FramePlan& plan, const FrameOptions& fo,
                           const FrameStage* before_pose, const FrameCull* cull) {
  cmd_ = cmd;
  const std::vector<Pass>& passes = plan.passes;
  const Pipelines& pl = pipelines;
  if (queries) vkCmdResetQueryPool(cmd_, queries.get(), 0, kQueries);
  const uint32_t wg = opt.workgroup_size;
  timestamp(0, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT);
  if (fo.skin_vertices || plan.ik_slots > 0) {
    // The redo regions' headers start empty (skin.comp's appends fill them), and so do ik.comp's
    // work lists.
    for (const Pass& pass : passes) {
      if (pass.flag_header_bytes != 0 && fo.skin_vertices) {
        vkCmdFillBuffer(cmd_, frames.flag_buffer.get(), pass.flag_offset, pass.flag_header_bytes, 0);
      }
    }
    if (plan.ik_slots > 0) {
      vkCmdFillBuffer(cmd_, frames.ik_list_buffer.get(), 4ull * plan.ik_work_header,
                      16ull * passes.size() * 2 * plan.ik_slots, 0);
    }
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0,
                         nullptr, 0, nullptr);
  }
  if (before_pose != nullptr) {
    before_pose->record(cmd_);
    compute_barrier();
  }
  timestamp(4, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  const bool fused = opt.compose == ComposeScheme::InstancePerLane;
  // Joint loops run in blocks, one dispatch each, so that no lane's loops reach the driver's
  // bound (kLoopBudget); a block after the first reads its parents' world matrices from the
  // previous one, hence the barrier between them. W1 and W2 need one block.
  for (uint32_t p = 0; p < passes.size(); ++p) {
    const Pass& pass = passes[p];
    const uint32_t block = sample_block(opt.compose, pass);
    bind(pass.layered ? pl.layered_pipeline() : fused ? pl.p_pose.get() : pl.p_sample.get(), p);
    for (uint32_t j = 0; j < pass.max_joints; j += block) {
      if (j > 0 && fused) compute_barrier();
      push(pass.first, pass.count, 0, 0, j, block);
      vkCmdDispatch(cmd_, (pass.count + wg - 1) / wg, 1, 1);
    }
  }
  compute_barrier();
  timestamp(1, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  for (uint32_t p = 0; p < passes.size() && !fused; ++p) {
    const Pass& pass = passes[p];
    if (opt.compose == ComposeScheme::InstancePerLaneTwoPass) {
      const uint32_t block = compose_block();
      bind(pl.p_compose.get(), p);
      for (uint32_t j = 0; j < pass.max_joints; j += block) {
        if (j > 0) compute_barrier();
        push(pass.first, pass.count, 0, 0, j, block);
        vkCmdDispatch(cmd_, (pass.count + wg - 1) / wg, 1, 1);
      }
    } else {
      const uint32_t block = level_block(pass);
      bind(pl.p_compose_levels.get(), p);
      for (uint32_t l = 0; l < pass.max_levels; l += block) {
        if (l > 0) compute_barrier();
        for (uint32_t g = 0; g < pass.count; g += kMaxGroups) {
          const uint32_t n = std::min(kMaxGroups, pass.count - g);
          push(pass.first, pass.count, g, n, l, block);
          vkCmdDispatch(cmd_, n, 1, 1);
        }
      }
    }
  }
  // IK (SPEC 13) after composition (shaders/ik.comp): the step dispatch (a lane per instance)
  // steps the foot locks and lists each slot's requests with work by kind, then per request slot,
  // in order, the solve dispatches of its kinds (FramePlan::ik_slot_modes): indirect over a list,
  // a lane per listed instance, or direct over the pass (the lane's loop is the request's subtree,
  // bounded by kLoopBudget on the host).
  timestamp(7, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  if (plan.ik_slots > 0) {
    const uint32_t batch = passes.empty() ? 0 : passes.back().first + passes.back().count;
    // List 2 r + kind (0 two_bone, 1 aim) of pass p.
    const auto header = [&](uint32_t p, uint32_t list) { return plan.ik_work_header + 4 * (p * 2 * plan.ik_slots + list); };
    const auto mode = [&](uint32_t p, uint32_t r) { return plan.ik_slot_modes[size_t(p) * plan.ik_slots + r]; };
    compute_barrier();
    for (uint32_t p = 0; p < passes.size(); ++p) {
      bool listed = false;
      for (uint32_t r = 0; r < plan.ik_slots; ++r) listed = listed || (mode(p, r) & (kIkSlotTwoBoneList | kIkSlotAimList)) != 0;
      if (!listed) continue;
      bind(pl.p_ik_step.get(), p);
      Push s{passes[p].first, passes[p].count, 0, 0, 0, batch};
      s.flag_header = header(p, 0);
      s.flag_base = plan.ik_work_entries;
      push(s);
      vkCmdDispatch(cmd_, (passes[p].count + wg - 1) / wg, 1, 1);
    }
    for (uint32_t r = 0; r < plan.ik_slots; ++r) {
      indirect_barrier();
      for (uint32_t p = 0; p < passes.size(); ++p) {
        for (uint32_t kind = 0; kind < 2; ++kind) {
          const uint8_t m = mode(p, r);
          const bool direct = (m & (kIkSlotDirectTwoBone << kind)) != 0;
          if (!direct && (m & (kIkSlotTwoBoneList << kind)) == 0) continue;
          bind(kind == 0 ? pl.p_ik.get() : pl.p_ik_aim.get(), p);
          // group_count 1: the direct dispatch (ik.comp).
          Push s{passes[p].first, passes[p].count, 0, direct ? 1u : 0u, r, 1};
          const uint32_t list = 2 * r + kind;
          s.flag_header = header(p, list);
          s.flag_base = plan.ik_work_entries + list * batch + passes[p].first;
          push(s);
          if (direct) {
            vkCmdDispatch(cmd_, (passes[p].count + wg - 1) / wg, 1, 1);
          } else {
            vkCmdDispatchIndirect(cmd_, frames.ik_list_buffer.get(), 4ull * header(p, list));
          }
        }
      }
    }
    compute_barrier();
  }
  const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
  const bool culled = cull != nullptr && cull->culler != nullptr && frame_culls(fo);
  const Culler* culler = culled ? cull->culler : nullptr;
  culled_ = culled;
  timestamp(5, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  if (culled) {
    compute_barrier();
    culler->record(cmd_, *cull->frustum);
  }
  timestamp(6, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  if (fo.skin_vertices && culled) {
    // Indirect over each segment's visible entries: the host never learns the count in the frame.
    compute_barrier();
    const uint32_t block = skin_matrix_block(fo.skinning);
    for (uint32_t s = 0; s < plan.segments.size(); ++s) {
      const CullSegmentPlan& seg = plan.segments[s];
      const Pass& pass = passes[seg.pass];
      bind(pl.p_skinmat[method].get(), seg.pass);
      for (uint32_t k = 0; k < pass.max_skin; k += block) {
        push(pass.first, pass.count, seg.chunk, 0, k, block, s);
        vkCmdDispatchIndirect(cmd_, culler->segment_buffer(), s * Culler::kSegmentBytes + Culler::kSkinMatrixRecord);
      }
    }
  } else if (fo.skin_vertices) {
    compute_barrier();
    for (uint32_t p = 0; p < passes.size(); ++p) {
      if (passes[p].run_count == 0) continue;
      // Skin joints are independent: blocks need no barrier between them.
      const uint32_t block = skin_matrix_block(fo.skinning);
      bind(pl.p_skinmat[method].get(), p);
      for (uint32_t k = 0; k < passes[p].max_skin; k += block) {
        push(passes[p].first, passes[p].count, 0, 0, k, block);
        vkCmdDispatch(cmd_, (passes[p].count + wg - 1) / wg, 1, 1);
      }
    }
  }
  compute_barrier();
  timestamp(2, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
  if (fo.skin_vertices) record_skin(plan, fo, culler);
  // Outputs become visible to host readback and to later transfers / shader reads.
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_SHADER_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       0, 1, &mb, 0, nullptr, 0, nullptr);
  timestamp(3, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
}

void Recorder::read_timings(FrameTimings& t) const {
  t.gpu_valid = false;
  if (!queries) return;
  uint64_t ts[kQueries] = {};
  if (vkGetQueryPoolResults(ctx.device(), queries.get(), 0, kQueries, sizeof(ts), ts, sizeof(uint64_t),
                            VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS) {
    return;
  }
  auto ms = [&](int a, int b) { return vk::timestamp_ms(ctx, ts[a], ts[b]); };
  t.pre_stage_ms = ms(0, 4);
  t.sample_ms = ms(4, 1);
  t.compose_ms = ms(1, 5) + ms(6, 2);
  t.pose_stage_ms = ms(4, 5);
  t.ik_ms = ms(7, 5);
  t.cull_ms = culled_ ? ms(5, 6) : 0.0;
  t.skin_ms = ms(2, 3);
  t.gpu_total_ms = ms(0, 3);
  t.gpu_valid = true;
}

}  // namespace vkskin::gpu
