// SPDX-License-Identifier: MIT
// The GPU evaluator's public API and the orchestration of its parts (docs/gpu.md, "How a GPU frame
// runs", maps the files): assets are packed (asset_packing) and uploaded (device_arrays); a frame
// is planned (frame_plan), its buffers grown and descriptor sets written (pipelines), recorded and
// submitted (recording), then read back here.
#include "vkskin/gpu/evaluator.hpp"

#include "gpu/asset_packing.hpp"
#include "gpu/culling.hpp"
#include "gpu/device_arrays.hpp"
#include "gpu/frame_plan.hpp"
#include "gpu/pipelines.hpp"
#include "gpu/recording.hpp"
#include "gpu/status.hpp"
#include "vkskin/vk/error.hpp"

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <new>

namespace vkskin::gpu {

struct Evaluator::Impl final : ArraySink {
  vk::Context& ctx;
  EvaluatorOptions opt;
  PlanLimits limits;
  uint64_t max_alloc = 0;

  PackedAssets assets;  // validated assets and their packed host arrays
  AssetArrays arrays;   // the device copies of those arrays
  FrameBuffers frames;
  Descriptors descriptors;
  Pipelines pipelines;
  Recorder recorder{ctx, opt, descriptors, pipelines, frames};
  FramePlan plan;  // of the last frame
  uint32_t frame_instances = 0;  // of the last successful frame
  bool frame_ok = false;
  uint32_t recorded_instances = 0;  // a record_frame waiting for finish_recorded_frame (0: none)
  // A resident batch (prepare_resident): its plan and tables stay in place until evaluate().
  bool resident = false;
  FrameOptions resident_options;
  uint32_t resident_instances = 0, resident_layers = 0;
  size_t resident_morph_weights = 0;  // the size of prepare_resident's FrameOptions::morph_weights
  std::vector<uint32_t> resident_layer_first;  // per instance: its entries in resident_layer_index
  std::vector<uint32_t> resident_layer_index;  // per stack layer: the GpuLayer record it landed in
  // Culled frames (docs/gpu.md, "Culling and LOD"): the cull kernel, created on the first culled frame,
  // with every mesh's joint spheres; whether the last frame culled.
  FrameCuller cull;
  bool frame_culled = false;
  // IK (SPEC 13) of the last frame: per instance its first GpuIk record and request count;
  // scratch marking a request's subtree (0 outside, 1 below start, 2 below mid).
  std::vector<uint32_t> ik_record_first, ik_record_count;
  std::vector<uint8_t> ik_inside;

  // Sizes, checks and writes the IK tables of a batch (after write_tables), growing the buffers
  // and creating ik.comp on first use; sets plan.ik_slots.
  Status write_ik(std::span<const Instance> in, std::span<const IkRequest> ik, std::span<const IkDrive> drives = {}) {
    if (!drives.empty() && drives.size() != ik.size()) return fail(StatusCode::BadIk);
    plan.ik_slots = 0;
    ik_record_first.assign(in.size(), 0);
    ik_record_count.assign(in.size(), 0);
    uint64_t records = 0, words = 2 * uint64_t(in.size());
    for (uint32_t i = 0; i < in.size(); ++i) {
      const Instance& x = in[i];
      if (x.ik_count == 0) continue;
      if (uint64_t(x.ik_first) + x.ik_count > ik.size()) return fail_ik(i, x.ik_first);
      const SkeletonRec& rec = assets.skeleton_recs[x.skeleton.value];
      const Skeleton& sk = assets.skeletons[x.skeleton.value];
      for (uint32_t k = 0; k < x.ik_count; ++k) {
        const IkRequest& given = ik[x.ik_first + k];
        const size_t n_joints = sk.joint_count();
        const bool in_range = given.type == IkType::Aim ? given.joint < n_joints
                                                        : given.start < n_joints && given.mid < n_joints && given.end < n_joints;
        const IkRequest mapped = map_request(given, rec.old_to_new);
        if (!in_range || !ik_request_valid(mapped, sk)) {
          return fail_ik(i, x.ik_first + k);
        }
        const uint32_t n = mark_subtree(sk, mapped);
        if (uint64_t(n) + kLoopOverhead > kLoopBudget) return fail(StatusCode::LoopLimit, i);
        words += n;
      }
      ik_record_first[i] = uint32_t(records);
      ik_record_count[i] = x.ik_count;
      records += x.ik_count;
      plan.ik_slots = std::max(plan.ik_slots, x.ik_count);
      // ik.comp's step dispatch loops over an instance's requests.
      if (uint64_t(x.ik_count) + kLoopOverhead > kLoopBudget) return fail(StatusCode::LoopLimit, i);
    }
    if (records == 0) return {};
    plan_ik_slots(in, ik, drives);
    // ik.comp's work lists after the subtrees: per pass, slot and kind a 4-word header, then per
    // slot and kind one entry per instance of the batch (a pass's from its first instance on).
    const uint64_t work_lists = 2ull * plan.ik_slots;
    plan.ik_work_header = uint32_t(words);
    plan.ik_work_entries = plan.ik_work_header + 4 * uint32_t(plan.passes.size() * work_lists);
    words += 4 * uint64_t(plan.passes.size()) * work_lists + work_lists * in.size();
    if (records > UINT32_MAX / 2 || words > UINT32_MAX / 2) return fail(StatusCode::BatchTooLarge);
    if (records * (sizeof(GpuIk) / 16) > limits.max_texel_elements) return fail(StatusCode::BatchTooLarge);
    // ik.comp reads the instance records through texels too (instance_texels).
    if (uint64_t(in.size()) * (sizeof(GpuInstance) / 16) > limits.max_texel_elements) return fail(StatusCode::BatchTooLarge);
    try {
      const VkPipeline created = pipelines.create_ik_pipeline();
      if (created != VK_NULL_HANDLE && opt.warm_pipelines) {
        const VkPipeline all[3] = {created, pipelines.p_ik_step.get(), pipelines.p_ik_aim.get()};
        recorder.warm_up(all);
      }
      if (records > frames.cap_ik || words > frames.cap_ik_list) {
        frames.create_ik_buffers(ctx, uint32_t(std::max<uint64_t>(records, std::min<uint64_t>(2ull * frames.cap_ik, limits.max_texel_elements / 8))),
                                 uint32_t(std::max<uint64_t>(words, 2ull * frames.cap_ik_list)));
        write_all_sets();
      }
    } catch (const VulkanError& e) {
      return from_vk(e.result());
    } catch (const std::bad_alloc&) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    GpuIk* out = frames.iks();
    uint32_t* lists = frames.ik_lists();
    uint32_t cursor = 2 * uint32_t(in.size());
    uint32_t pass = 0;
    for (uint32_t i = 0; i < in.size(); ++i) {
      while (pass + 1 < plan.passes.size() && i >= plan.passes[pass].first + plan.passes[pass].count) ++pass;
      const uint8_t* modes = plan.ik_slot_modes.data() + size_t(pass) * plan.ik_slots;
      const Instance& x = in[i];
      // The step dispatch visits the records up to the last one that is not solved directly.
      uint32_t step_count = 0;
      const Skeleton& sk = assets.skeletons[x.skeleton.value];
      for (uint32_t k = 0; k < x.ik_count; ++k) {
        const IkRequest r = map_request(ik[x.ik_first + k], assets.skeleton_recs[x.skeleton.value].old_to_new);
        GpuIk& g = out[ik_record_first[i] + k];
        g = {};
        const bool aim = r.type == IkType::Aim;
        g.type = (aim ? kIkAim : 0u) | (r.has_mid_axis ? kIkHasMidAxis : 0u) |
                 (!aim && r.keep_end_rotation ? kIkKeepEnd : 0u);
        g.start = aim ? r.joint : r.start;
        g.mid = aim ? r.joint : r.mid;
        g.end = aim ? r.joint : r.end;
        g.target = glm::vec4(glm::vec3(r.target), float(r.weight));
        // pole and up are directions: normalized in double, so a tiny or huge one (validated
        // non-zero and finite) does not underflow or overflow the kernel's float32 cross products.
        g.pole = glm::vec4(glm::vec3(glm::normalize(r.pole)), 0.0f);
        g.axis = glm::vec4(glm::vec3(aim ? r.forward : r.mid_axis), aim ? 0.0f : float(r.soften));
        g.up = glm::vec4(glm::vec3(glm::normalize(r.up)), 0.0f);
        g.offset = glm::vec4(glm::vec3(r.offset), 0.0f);
        g.twist = glm::vec4(float(std::sin(0.5 * r.twist)), float(std::cos(0.5 * r.twist)), r.twist != 0.0 ? 1.0f : 0.0f, 0.0f);
        if (aim && r.max_angle < 3.141592653589793) {
          g.type |= kIkLimit;
          g.pole.w = float(std::cos(0.5 * r.max_angle));
          g.offset.w = float(std::sin(0.5 * r.max_angle));
        }
        const IkDrive drive = drives.empty() ? IkDrive{} : drives[x.ik_first + k];
        if (drive.kind == IkDrive::Kind::FootLock && !aim) {
          g.type |= kIkFootLock;
          g.up = glm::vec4(drive.plant_y, drive.fall, drive.reach, 0.0f);
          g.pole = glm::vec4(0.0f);  // the state: unlocked end, flags (the solve computes the pole)
          g.twist.w = drive.follow ? 1.0f : 0.0f;  // IK_FOOT_LOCK: twist.w = follow
        } else if (drive.kind == IkDrive::Kind::TargetInstance && aim && drive.target_instance < in.size()) {
          g.type |= kIkTargetInstance;
          g.pad = drive.target_instance;
        }
        if ((modes[k] & (kIkSlotDirectTwoBone | kIkSlotDirectAim)) != 0) {
          g.type |= kIkDirect;
        } else {
          step_count = k + 1;
        }
        g.list_base = cursor;
        mark_subtree(sk, r);
        const uint32_t top = g.start;
        for (uint32_t j = top; j < sk.joint_count(); ++j) {
          if (ik_inside[j] == 0) continue;
          const uint32_t tag = j == top ? 1u : (!aim && j == r.mid) ? 2u : ik_inside[j] == 3 ? 4u : ik_inside[j] == 2 ? 0u : 3u;
          lists[cursor++] = j | (tag << kIkTagShift);
        }
        g.list_count = cursor - g.list_base;
      }
      lists[2 * i] = ik_record_first[i];
      lists[2 * i + 1] = step_count;
    }
    return {};
  }

  // plan.ik_slot_modes: per pass and slot, direct where every instance of the pass has a request
  // of one kind in the slot and none is a foot lock (its work is known on the host), else the
  // step's work lists of the kinds there.
  void plan_ik_slots(std::span<const Instance> in, std::span<const IkRequest> ik, std::span<const IkDrive> drives) {
    plan.ik_slot_modes.assign(plan.passes.size() * size_t(plan.ik_slots), 0);
    for (size_t p = 0; p < plan.passes.size(); ++p) {
      const Pass& pass = plan.passes[p];
      for (uint32_t r = 0; r < plan.ik_slots; ++r) {
        bool every = pass.count > 0, lock = false;
        uint8_t kinds = 0;
        for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
          if (in[i].ik_count <= r) {
            every = false;
            continue;
          }
          const uint32_t q = in[i].ik_first + r;
          const bool aim = ik[q].type == IkType::Aim;
          kinds |= aim ? kIkSlotAimList : kIkSlotTwoBoneList;
          lock = lock || (!aim && !drives.empty() && drives[q].kind == IkDrive::Kind::FootLock);
        }
        const bool direct = every && !lock && (kinds == kIkSlotAimList || kinds == kIkSlotTwoBoneList);
        plan.ik_slot_modes[p * plan.ik_slots + r] = direct ? uint8_t(kinds << 2) : kinds;
      }
    }
  }

  // ik_inside: 1 for the joints below the request's top joint (itself included), 2 below mid
  // (two_bone), 3 the end and below when it keeps its rotation.
  uint32_t mark_subtree(const Skeleton& sk, const IkRequest& r) {
    const uint32_t top = r.type == IkType::Aim ? r.joint : r.start;
    ik_inside.assign(sk.joint_count(), 0);
    uint32_t n = 0;
    for (uint32_t j = top; j < sk.joint_count(); ++j) {
      const int32_t p = sk.parents[j];
      if (j != top && (p < 0 || ik_inside[size_t(p)] == 0)) continue;
      const bool two_bone = r.type == IkType::TwoBone;
      if (two_bone && r.keep_end_rotation && (j == r.end || (j != top && ik_inside[size_t(p)] == 3))) {
        ik_inside[j] = 3;  // the end keeps its world rotation: it and its subtree move by translation
      } else {
        ik_inside[j] = (two_bone && (j == r.mid || (j != top && ik_inside[size_t(p)] == 2))) ? 2 : 1;
      }
      ++n;
    }
    return n;
  }

  static IkRequest map_request(IkRequest r, const std::vector<int32_t>& old_to_new) {
    const auto map = [&old_to_new](uint32_t j) { return j < old_to_new.size() ? uint32_t(old_to_new[j]) : j; };
    r.start = map(r.start);
    r.mid = map(r.mid);
    r.end = map(r.end);
    r.joint = map(r.joint);
    return r;
  }

  static Status fail_ik(uint32_t instance, uint32_t request) {
    Status s = fail(StatusCode::BadIk, instance);
    s.layer = request;
    return s;
  }

  // Where write_tables put each stack layer (frame_plan.cpp: a layered instance has its own
  // records from GpuInstance::layer_base, normal layers first, then the additive ones, each kind in
  // stack order); UINT32_MAX for an instance run as a single clip.
  void index_resident_layers(std::span<const Instance> in, std::span<const Layer> layers) {
    resident_layer_first.assign(in.size() + 1, 0);
    resident_layer_index.clear();
    const GpuInstance* records = frames.records();
    for (size_t i = 0; i < in.size(); ++i) {
      resident_layer_first[i] = uint32_t(resident_layer_index.size());
      const std::span<const Layer> stack = layers.subspan(in[i].layer_first, in[i].layer_count);
      const bool layered = records[i].layer_count > 0;
      uint32_t normals = 0;
      for (const Layer& l : stack) normals += l.mode == LayerMode::Additive ? 0 : 1;
      uint32_t normal = 0, additive = 0;
      for (const Layer& l : stack) {
        const uint32_t offset = l.mode == LayerMode::Additive ? normals + additive++ : normal++;
        resident_layer_index.push_back(layered ? records[i].layer_base + offset : UINT32_MAX);
      }
    }
    resident_layer_first[in.size()] = uint32_t(resident_layer_index.size());
  }

  Impl(vk::Context& c, const EvaluatorOptions& o) : ctx(c), opt(o) {}

  // ArraySink: asset appends are uploaded at once; a failed one re-uploads everything next time.
  void sync(const HostArrays& host) override { arrays.sync(ctx, host, limits.max_texel_elements); }
  void rollback() override {
    arrays.forget_uploaded();
    write_all_sets();
  }

  CullViews cull_views() const {
    const Culler* c = cull.culler();
    if (c == nullptr) return {};
    return {c->list_view(), c->segment_view(), c->order_view()};
  }
  void write_all_sets() { descriptors.write_all_sets(ctx.device(), arrays, frames, cull_views()); }

  // An asset upload: refused on a lost device, then the descriptor sets see the grown arrays.
  template <class Add>
  uint32_t add_asset(Add add) {
    if (ctx.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST, "device lost");
    const uint32_t id = add();
    write_all_sets();
    return id;
  }

  // The cull of a planned, culled frame: culler tables from the plan's placements and segments.
  Status prepare_cull(uint32_t count) {
    bool changed = false;
    Status failed{};
    try {
      changed = cull.prepare(ctx, assets, plan, count, frames.frame[kWorld].get(), frames.frame[kWorld].size(), opt.workgroup_size);
    } catch (const VulkanError& e) {
      failed = from_vk(e.result());
    } catch (const std::bad_alloc&) {
      failed = fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    } catch (const Error&) {
      failed = fail(StatusCode::BatchTooLarge);  // a world buffer beyond the texel limit, a table beyond a binding
    }
    // A prepare that threw may have replaced the culler's buffers first: the sets must not keep
    // their destroyed views for the next (unculled) frame.
    if (changed || !failed.ok()) {
      write_all_sets();  // resets the pass ranges too
      descriptors.write_pass_sets(ctx.device(), frames, plan.passes);
    }
    return failed;
  }

  // After the fence: skinned (visible) instances and their vertices.
  void count_visible(FrameTimings& t, uint32_t instances) const {
    const uint32_t* flags = frame_culled ? cull.culler()->visible_flags() : nullptr;
    t.visible_instances = 0;
    t.vertices = 0;
    for (uint32_t i = 0; i < instances; ++i) {
      const Placement& p = plan.placements[i];
      if (!p.skinned || (flags != nullptr && flags[i] == 0)) continue;
      ++t.visible_instances;
      t.vertices += p.vertices;
    }
  }

  void create_table_buffers(uint32_t instances, uint64_t morph_texels = 0) {
    frames.create_table_buffers(ctx, instances, morph_texels);
    plan.size_scratch(instances);
  }

  // Creates (and warms) the skinning pipelines of a mesh layout: the linear blend ones now, the
  // others (dual quaternion, culled) when a frame first needs them (ensure_frame_pipelines).
  // A mesh with morph targets gets both its layout's pipelines and their MORPH variants.
  void ensure_skin_pipelines(uint32_t variant, bool morph) {
    std::vector<VkPipeline> created;
    for (uint32_t v : {variant, variant + kMorphVariant}) {
      if (v != variant && !morph) continue;
      for (SkinKind kind : {kSkinLinear, kRedoLinear}) {
        if (VkPipeline p = pipelines.create_skin_pipeline(kind, v)) created.push_back(p);
      }
    }
    if (opt.warm_pipelines && !created.empty()) recorder.warm_up(created);
  }

  // The skinning pipelines a frame with these options runs, for every mesh layout added so far.
  Status ensure_frame_pipelines(const FrameOptions& fo) {
    if (!fo.skin_vertices) return {};
    const bool dual = fo.skinning == SkinningMethod::DualQuaternion;
    if (!dual && !frame_culls(fo)) return {};
    try {
      std::vector<VkPipeline> created;
      for (uint32_t v = 0; v < kSkinVariants; ++v) {
        if (!pipelines.has_skin_layout(v)) continue;
        for (SkinKind kind : {kSkinDual, kRedoDual, kSkinLinearCulled}) {
          if ((kind == kSkinLinearCulled) == dual) continue;
          if (VkPipeline p = pipelines.create_skin_pipeline(kind, v)) created.push_back(p);
        }
      }
      if (opt.warm_pipelines && !created.empty()) recorder.warm_up(created);
    } catch (const VulkanError& e) {
      return from_vk(e.result());
    } catch (const std::bad_alloc&) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    return {};
  }

  Status plan_frame(std::span<const Instance> in, std::span<const Layer> layers, const FrameOptions& fo) {
    const PlanStatus s = plan.plan(limits, assets, in, layers, fo, arrays.bytes());
    if (s.ok()) return {};
    VkResult r = VK_SUCCESS;
    if (s.code == StatusCode::OutOfDeviceMemory) {
      r = s.out_of_host_memory ? VK_ERROR_OUT_OF_HOST_MEMORY : VK_ERROR_OUT_OF_DEVICE_MEMORY;
    }
    Status out = fail(s.code, s.instance, r);
    out.layer = s.layer;
    return out;
  }

  // The first layered batch: the layered pose pipeline and room for the layer records.
  Status ensure_layers(uint32_t layer_count) {
    bool layered = false;
    for (const Pass& p : plan.passes) layered = layered || p.layered;
    try {
      if (layered) {
        const VkPipeline created = pipelines.create_layered_pipeline();
        if (created != VK_NULL_HANDLE && opt.warm_pipelines) {
          const VkPipeline one[1] = {created};
          recorder.warm_up(one);
        }
      }
      if (layer_count > frames.cap_layers) {
        frames.create_layer_buffer(ctx, std::max(layer_count, 2 * frames.cap_layers));
        write_all_sets();
      }
    } catch (const VulkanError& e) {
      return from_vk(e.result());
    } catch (const std::bad_alloc&) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    return {};
  }

  // The redo buffer the written tables need (FramePlan::flag_bytes); a pass's part is one binding.
  Status ensure_plan_flags() {
    for (const Pass& p : plan.passes) {
      if (p.flag_bytes > limits.max_range) return fail(StatusCode::BatchTooLarge);
    }
    return ensure_flags(plan.flag_bytes);
  }

  // Grows the redo buffer to at least `bytes`.
  Status ensure_flags(uint64_t bytes) {
    if (bytes <= frames.cap_flag_bytes) return {};
    if (arrays.bytes() + frames.bytes() - frames.cap_flag_bytes + bytes > ctx.device_local_heap_size()) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Status status;
    try {
      frames.create_flag_buffer(ctx, std::max(bytes, 2 * frames.cap_flag_bytes));
    } catch (const VulkanError& e) {
      status = from_vk(e.result());
    } catch (const std::bad_alloc&) {
      status = fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    try {
      if (!frames.flag_buffer) frames.create_flag_buffer(ctx, 16);
      write_all_sets();
    } catch (...) {
      ctx.mark_device_lost();
    }
    return status;
  }

  // Grows the frame buffers (allocation happens only here).
  Status ensure_capacity(uint32_t instances, const uint64_t totals[kFrameBufferCount], uint64_t morph_texels = 0) {
    const bool grow_tables = instances > frames.cap_instances || morph_texels > frames.cap_morph_texels;
    bool grow = grow_tables;
    uint64_t need = arrays.bytes() + uint64_t(std::max(instances, frames.cap_instances)) * (sizeof(GpuInstance) + sizeof(GpuChunk)) +
                    16 * std::max(morph_texels, frames.cap_morph_texels);
    for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
      grow = grow || totals[b] > frames.cap_bytes[b];
      need += std::max(totals[b], frames.cap_bytes[b]);
      if (totals[b] > max_alloc) return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    if (!grow) return {};
    // Checked up front: some drivers (lavapipe) would overcommit host memory instead of failing.
    if (need > ctx.device_local_heap_size()) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Status status;
    try {
      if (grow_tables) {
        create_table_buffers(std::max(instances, frames.cap_instances),
                             std::max(morph_texels, morph_texels > frames.cap_morph_texels ? 2 * frames.cap_morph_texels : frames.cap_morph_texels));
      }
      for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
        if (totals[b] > frames.cap_bytes[b]) {
          if (b == kWorld && cull.culler() != nullptr) {
            vkQueueWaitIdle(ctx.queue());
            cull.culler()->forget_world();
          }
          frames.create_frame_buffer(ctx, b, totals[b]);
        }
      }
    } catch (const VulkanError& e) {
      status = from_vk(e.result());
    } catch (const std::bad_alloc&) {
      status = fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    if (!status.ok()) {
      // Leave valid (small) buffers behind so that the descriptor sets stay complete.
      try {
        if (!frames.instance_buffer || !frames.chunk_buffer) create_table_buffers(1);
        for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
          if (!frames.frame[b]) frames.create_frame_buffer(ctx, b, 16);
        }
        write_all_sets();
      } catch (...) {
        ctx.mark_device_lost();
      }
      return status;
    }
    write_all_sets();
    return {};
  }
};

Evaluator::Evaluator(vk::Context& ctx, EvaluatorOptions options) : ctx_(ctx), impl_(std::make_unique<Impl>(ctx, options)) {
  Impl& m = *impl_;
  if (options.workgroup_size == 0 || options.workgroup_size > ctx.properties().limits.maxComputeWorkGroupSize[0] ||
      options.workgroup_size > ctx.properties().limits.maxComputeWorkGroupInvocations) {
    throw Error("EvaluatorOptions", "workgroup_size " + std::to_string(options.workgroup_size) + " unsupported", ErrorCode::Unsupported);
  }
  if (options.chunk_instances == 0 || options.chunk_instances > kChunkInstances) {
    throw Error("EvaluatorOptions", "chunk_instances " + std::to_string(options.chunk_instances) + " is not in 1.." +
                                        std::to_string(kChunkInstances));
  }
  const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
  PlanLimits& pl = m.limits;
  pl.align = std::max<uint64_t>(16, limits.minStorageBufferOffsetAlignment);
  pl.max_range = limits.maxStorageBufferRange;
  if (options.max_binding_bytes != 0) pl.max_range = std::min<uint64_t>(pl.max_range, options.max_binding_bytes);
  pl.max_range = pl.max_range / pl.align * pl.align;
  if (pl.max_range < pl.align) throw Error("EvaluatorOptions", "max_binding_bytes below the storage offset alignment");
  pl.max_texel_elements = limits.maxTexelBufferElements;
  pl.heap_bytes = ctx.device_local_heap_size();
  pl.workgroup_size = options.workgroup_size;
  pl.compose = options.compose;
  pl.chunk_instances = options.chunk_instances;
  VkPhysicalDeviceMaintenance3Properties m3{};
  m3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 p2{};
  p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  p2.pNext = &m3;
  vkGetPhysicalDeviceProperties2(ctx.physical_device(), &p2);
  m.max_alloc = m3.maxMemoryAllocationSize;
  if (ctx.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST);

  m.descriptors.create(ctx.device(), pl.max_range);
  // 32-byte world stores where this device has shaderInt64 and the context enabled it (a device
  // the caller created may not have: it keeps the 16-byte stores).
  VkPhysicalDeviceFeatures features{};
  vkGetPhysicalDeviceFeatures(ctx.physical_device(), &features);
  const bool packed = ctx.owns_handles() && features.shaderInt64 == VK_TRUE;
  m.pipelines.create(ctx.device(), m.descriptors.layout.pipeline_layout.get(), options.workgroup_size, options.compose, packed);
  m.recorder.create();
  m.sync(m.assets.arrays);
  m.create_table_buffers(1);
  m.frames.create_layer_buffer(ctx, 1);
  m.frames.create_ik_buffers(ctx, 1, 2);
  m.frames.create_status(ctx);
  m.frames.create_flag_buffer(ctx, 16);
  for (uint32_t b = 0; b < kFrameBufferCount; ++b) m.frames.create_frame_buffer(ctx, b, 16);
  m.write_all_sets();
  if (options.warm_pipelines) m.recorder.warm_up(m.pipelines.frame_pipelines());
}

Evaluator::~Evaluator() {
  // Nothing is in flight between frames (evaluate waits), but a timed-out frame might be.
  if (!ctx_.device_lost()) vkQueueWaitIdle(ctx_.queue());
}

SkeletonId Evaluator::add_skeleton(const Skeleton& input) {
  Impl& m = *impl_;
  return SkeletonId(m.add_asset([&] { return m.assets.add_skeleton(input, m); }));
}

ClipId Evaluator::add_clip(SkeletonId skeleton, const Clip& input) {
  Impl& m = *impl_;
  return ClipId(m.add_asset([&] { return m.assets.add_clip(skeleton.value, input, m); }));
}

MeshId Evaluator::add_mesh(SkeletonId skeleton, const SkinnedMesh& input) {
  Impl& m = *impl_;
  return MeshId(m.add_asset([&] {
    PreparedMesh prepared = m.assets.prepare_mesh(skeleton.value, input);
    m.ensure_skin_pipelines(prepared.rec.variant, prepared.rec.morph_targets != 0);
    const uint32_t id = m.assets.add_mesh(std::move(prepared), m);
    m.plan.set_mesh_count(m.assets.meshes.size());
    return id;
  }));
}

MaskId Evaluator::add_mask(SkeletonId skeleton, const JointMask& mask) {
  Impl& m = *impl_;
  return MaskId(m.add_asset([&] { return m.assets.add_mask(skeleton.value, mask, m); }));
}

ReferenceId Evaluator::add_reference_pose(ClipId clip, double time) {
  Impl& m = *impl_;
  return ReferenceId(m.add_asset([&] { return m.assets.add_reference_pose(clip.value, time, m); }));
}

void Evaluator::reserve(uint32_t instances, uint64_t joints, uint64_t skin_joints, uint64_t vertices, bool tangents) {
  Impl& m = *impl_;
  const uint64_t slack = uint64_t(instances) * m.limits.align;  // per-instance alignment padding
  const uint64_t totals[kFrameBufferCount] = {48 * joints + slack, 64 * joints + slack,
                                              16ull * kSkinmatTexels[1] * skin_joints + slack,
                                              (tangents ? 48 : 32) * vertices + slack};
  Status s = m.ensure_capacity(std::max<uint32_t>(instances, 1), totals);
  if (s.ok()) {
    // The redo buffer: a header per run and segment (at most 2 per instance), an entry per vertex
    // and chunk row: vertices / 16 for full chunks, plus a partial row of each mesh (one pass).
    uint64_t rows_rounding = 0;
    for (const MeshRec& r : m.assets.mesh_recs) rows_rounding += r.vertex_count;
    s = m.ensure_flags(4 * (2ull * kFlagHeaderWords * std::max<uint32_t>(instances, 1) +
                            kFlagEntryWords * (vertices / kChunkInstances + rows_rounding)) +
                       kMaxPasses * m.limits.align);
  }
  if (!s.ok()) throw VulkanError("Evaluator::reserve", s.result == VK_SUCCESS ? VK_ERROR_OUT_OF_DEVICE_MEMORY : s.result, s.message());
}

Status Evaluator::evaluate(std::span<const Instance> instances, const FrameOptions& options) {
  return evaluate(instances, {}, options);
}

Status Evaluator::evaluate(std::span<const Instance> instances, std::span<const Layer> layers, const FrameOptions& options) {
  return evaluate(instances, layers, {}, options);
}

Status Evaluator::evaluate(std::span<const Instance> instances, std::span<const Layer> layers,
                           std::span<const IkRequest> ik, const FrameOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  Status s = begin_frame(instances, layers, ik, options);
  if (!s.ok()) return s;
  const FrameCull cull{m.cull.culler(), &options.frustum};
  const auto recording = std::chrono::steady_clock::now();
  const VkResult r = m.recorder.record(m.plan, options, nullptr, m.frame_culled ? &cull : nullptr);
  if (r != VK_SUCCESS) return from_vk(r);
  const auto submitting = std::chrono::steady_clock::now();
  s = m.recorder.submit_and_wait();
  if (!s.ok()) return s;
  s = end_frame(uint32_t(instances.size()));
  if (!s.ok()) return s;
  const auto done = std::chrono::steady_clock::now();
  const auto ms = [](auto from, auto to) { return std::chrono::duration<double, std::milli>(to - from).count(); };
  timings_.upload_ms = ms(start, recording);
  timings_.record_ms = ms(recording, submitting);
  timings_.submit_wait_ms = ms(submitting, done);
  timings_.wall_ms = ms(start, done);
  return {};
}

Status Evaluator::record_frame(VkCommandBuffer cmd, std::span<const Instance> instances, std::span<const Layer> layers,
                               std::span<const IkRequest> ik, const FrameOptions& options) {
  Impl& m = *impl_;
  m.recorded_instances = 0;
  if (cmd == VK_NULL_HANDLE) return fail(StatusCode::NullCommandBuffer);
  Status s = begin_frame(instances, layers, ik, options);
  if (!s.ok()) return s;
  const FrameCull cull{m.cull.culler(), &options.frustum};
  m.recorder.record_into(cmd, m.plan, options, nullptr, m.frame_culled ? &cull : nullptr);
  m.recorder.reset_status();
  m.recorded_instances = uint32_t(instances.size());
  return {};
}

Status Evaluator::finish_recorded_frame() {
  Impl& m = *impl_;
  if (m.recorded_instances == 0) return fail(StatusCode::NoRecordedFrame);
  const uint32_t count = m.recorded_instances;
  m.recorded_instances = 0;
  if (ctx_.device_lost()) return fail(StatusCode::DeviceLost, UINT32_MAX, VK_ERROR_DEVICE_LOST);
  timings_.upload_ms = timings_.record_ms = timings_.submit_wait_ms = timings_.wall_ms = 0.0;
  return end_frame(count);
}

// Everything of a frame before its commands: checks, plan, buffers, tables, descriptor sets.
Status Evaluator::begin_frame(std::span<const Instance> instances, std::span<const Layer> layers,
                              std::span<const IkRequest> ik, const FrameOptions& options) {
  Impl& m = *impl_;
  // LOD reuses the last frame's joints only when it succeeded with the same layout (checked below).
  const bool last_ok = m.frame_ok && !m.resident && m.frame_instances == instances.size();
  uint64_t last_totals[kFrameBufferCount];
  std::copy(m.plan.totals, m.plan.totals + kFrameBufferCount, last_totals);
  m.frame_ok = false;
  m.resident = false;
  m.plan.morph_every_target = false;
  if (ctx_.device_lost()) return fail(StatusCode::DeviceLost, UINT32_MAX, VK_ERROR_DEVICE_LOST);
  if (instances.empty()) return fail(StatusCode::EmptyBatch);
  if (instances.size() > UINT32_MAX / 2) return fail(StatusCode::BatchTooLarge);
  if (layers.size() > UINT32_MAX / 2) return fail(StatusCode::BatchTooLarge);
  Status s = m.plan_frame(instances, layers, options);
  if (!s.ok()) return s;
  s = m.ensure_capacity(uint32_t(instances.size()), m.plan.totals, m.plan.morph_texels);
  if (!s.ok()) return s;
  s = m.ensure_layers(m.plan.layer_records);
  if (!s.ok()) return s;
  s = m.ensure_frame_pipelines(options);
  if (!s.ok()) return s;
  m.plan.lod_reuse = options.lod.enabled && last_ok && std::equal(last_totals, last_totals + kFrameBufferCount, m.plan.totals);
  m.plan.write_tables(m.assets, instances, layers, options, m.frames.records(), m.frames.chunks(), m.frames.layers(),
                      m.frames.morph_weights(), m.frames.morph_texel_base());
  s = m.ensure_plan_flags();
  if (!s.ok()) return s;
  s = m.write_ik(instances, ik);
  if (!s.ok()) return s;
  m.descriptors.write_pass_sets(ctx_.device(), m.frames, m.plan.passes);
  m.frame_culled = frame_culls(options);
  if (m.frame_culled) {
    s = m.prepare_cull(uint32_t(instances.size()));
    if (!s.ok()) return s;
  }
  return {};
}

// Everything of a frame after its fence: the status words' checks, timings, the frame's outputs.
// A resident batch's joints and LOD counts were set once by prepare_resident.
Status Evaluator::end_frame(uint32_t instance_count) {
  Impl& m = *impl_;
  uint32_t blamed = UINT32_MAX;
  if (!m.frames.status_finite(blamed)) return fail(StatusCode::NonFiniteResult, blamed);
  m.recorder.read_timings(timings_);
  timings_.redone_rows = m.frames.status_redone();
  timings_.passes = uint32_t(m.plan.passes.size());
  timings_.instances = instance_count;
  if (!m.resident) {
    timings_.joints = 0;
    for (uint32_t i = 0; i < instance_count; ++i) timings_.joints += m.plan.placements[i].joints;
    timings_.lod_skipped = m.plan.lod_skipped;
  }
  m.count_visible(timings_, instance_count);
  m.frame_instances = instance_count;
  m.frame_ok = true;
  return {};
}

Status Evaluator::prepare_resident(std::span<const Instance> instances, std::span<const Layer> layers,
                                   const FrameOptions& options) {
  return prepare_resident(instances, layers, {}, {}, options);
}

Status Evaluator::prepare_resident(std::span<const Instance> instances, std::span<const Layer> layers,
                                   std::span<const IkRequest> ik, std::span<const IkDrive> drives,
                                   const FrameOptions& options) {
  Impl& m = *impl_;
  m.frame_ok = false;
  m.resident = false;
  if (ctx_.device_lost()) return fail(StatusCode::DeviceLost, UINT32_MAX, VK_ERROR_DEVICE_LOST);
  if (instances.empty()) return fail(StatusCode::EmptyBatch);
  if (instances.size() > UINT32_MAX / 2 || layers.size() > UINT32_MAX / 2) return fail(StatusCode::BatchTooLarge);
  m.plan.morph_every_target = true;  // set_resident_morph_weights may change any weight later
  Status s = m.plan_frame(instances, layers, options);
  if (!s.ok()) return s;
  s = m.ensure_capacity(uint32_t(instances.size()), m.plan.totals, m.plan.morph_texels);
  if (!s.ok()) return s;
  s = m.ensure_layers(m.plan.layer_records);
  if (!s.ok()) return s;
  s = m.ensure_frame_pipelines(options);
  if (!s.ok()) return s;
  m.plan.lod_reuse = false;  // a resident batch does not run LOD
  m.plan.write_tables(m.assets, instances, layers, options, m.frames.records(), m.frames.chunks(), m.frames.layers(),
                      m.frames.morph_weights(), m.frames.morph_texel_base());
  s = m.ensure_plan_flags();
  if (!s.ok()) return s;
  s = m.write_ik(instances, ik, drives);
  if (!s.ok()) return s;
  m.descriptors.write_pass_sets(ctx_.device(), m.frames, m.plan.passes);
  m.frame_culled = frame_culls(options);
  if (m.frame_culled) {
    s = m.prepare_cull(uint32_t(instances.size()));
    if (!s.ok()) return s;
  }
  timings_.lod_skipped = 0;
  try {
    m.index_resident_layers(instances, layers);
  } catch (const std::bad_alloc&) {
    return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
  }
  m.resident = true;
  m.resident_options = options;
  m.resident_instances = uint32_t(instances.size());
  m.resident_layers = m.plan.layer_records;
  m.resident_morph_weights = options.morph_weights.size();
  timings_.joints = 0;
  timings_.vertices = 0;
  for (size_t i = 0; i < instances.size(); ++i) {
    timings_.joints += m.plan.placements[i].joints;
    timings_.vertices += m.plan.placements[i].skinned ? m.plan.placements[i].vertices : 0;
  }
  return {};
}

Status Evaluator::evaluate_resident(FrameStage* before_pose) {
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  m.frame_ok = false;
  if (ctx_.device_lost()) return fail(StatusCode::DeviceLost, UINT32_MAX, VK_ERROR_DEVICE_LOST);
  if (!m.resident) return fail(StatusCode::NoResidentBatch);
  m.frame_culled = frame_culls(m.resident_options);
  const FrameCull cull{m.cull.culler(), &m.resident_options.frustum};
  const VkResult r = m.recorder.record(m.plan, m.resident_options, before_pose, m.frame_culled ? &cull : nullptr);
  if (r != VK_SUCCESS) return from_vk(r);
  const auto submitting = std::chrono::steady_clock::now();
  Status s = m.recorder.submit_and_wait();
  if (!s.ok()) return s;
  if (before_pose != nullptr) before_pose->frame_done();
  s = end_frame(m.resident_instances);
  if (!s.ok()) return s;
  const auto done = std::chrono::steady_clock::now();
  const auto ms = [](auto from, auto to) { return std::chrono::duration<double, std::milli>(to - from).count(); };
  timings_.upload_ms = 0.0;
  timings_.record_ms = ms(start, submitting);
  timings_.submit_wait_ms = ms(submitting, done);
  timings_.wall_ms = ms(start, done);
  return {};
}

Status Evaluator::set_resident_culling(const cpu::Frustum* frustum) {
  Impl& m = *impl_;
  if (!m.resident) return fail(StatusCode::NoResidentBatch);
  m.frame_ok = false;
  m.resident_options.cull = frustum != nullptr;
  if (frustum != nullptr) m.resident_options.frustum = *frustum;
  // The plan's cull segments exist for every skinned batch; the culler's tables are written now.
  if (!frame_culls(m.resident_options)) return {};
  const Status s = m.ensure_frame_pipelines(m.resident_options);
  return s.ok() ? m.prepare_cull(m.resident_instances) : s;
  return {};
}

Status Evaluator::set_resident_morph_weights(std::span<const float> weights) {
  Impl& m = *impl_;
  if (!m.resident) return fail(StatusCode::NoResidentBatch);
  if (weights.size() != m.resident_morph_weights) return fail(StatusCode::BadMorphWeights);
  const std::vector<uint32_t>& sources = m.plan.morph_sources;
  // All checked before any is written: a refused call leaves the last weights in place.
  for (uint32_t src : sources) {
    if (src != UINT32_MAX && !std::isfinite(weights[src])) return fail(StatusCode::BadMorphWeights);
  }
  // Per weight texel component its source (write_tables' windows: each weight is in up to 4 texels).
  glm::uvec4* texels = m.frames.morph_weights();
  for (size_t k = 0; k < sources.size(); ++k) {
    if (sources[k] == UINT32_MAX) continue;
    texels[k / kMorphWindow][k % kMorphWindow] = std::bit_cast<uint32_t>(weights[sources[k]]);
  }
  return {};
}

uint32_t Evaluator::resident_layer_record(uint32_t instance, uint32_t layer) const {
  const Impl& m = *impl_;
  if (!m.resident || instance >= m.resident_instances) return UINT32_MAX;
  const uint32_t first = m.resident_layer_first[instance];
  if (layer >= m.resident_layer_first[instance + 1] - first) return UINT32_MAX;
  return m.resident_layer_index[first + layer];
}

ResidentTables Evaluator::resident_tables() const {
  const Impl& m = *impl_;
  if (!m.resident) return {};
  return {m.frames.instance_buffer.get(), uint64_t(m.resident_instances) * sizeof(GpuInstance),
          m.frames.layer_buffer.get(), uint64_t(m.resident_layers) * sizeof(GpuLayer), m.resident_instances,
          m.resident_layers};
}

OutputRange Evaluator::joint_world_range(uint32_t instance) const {
  const Impl& m = *impl_;
  // A recorded frame's ranges are known before it runs (the caller binds them in the same buffer).
  const bool recorded = instance < m.recorded_instances;
  if (!recorded && (!m.frame_ok || instance >= m.frame_instances)) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const Placement& p = m.plan.placements[instance];
  return {m.frames.frame[kWorld].get(), p.offset[kWorld], 64ull * p.joints, 64, p.joints};
}

OutputRange Evaluator::vertex_range(uint32_t instance) const {
  const Impl& m = *impl_;
  // A recorded frame's visibility is not known yet: a culled instance's range keeps old vertices.
  const bool recorded = instance < m.recorded_instances;
  if (!recorded && (!m.frame_ok || instance >= m.frame_instances)) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const Placement& p = m.plan.placements[instance];
  if (!p.skinned || (!recorded && culled(instance))) return {m.frames.frame[kVertexOut].get(), 0, 0, 0, 0};
  return {m.frames.frame[kVertexOut].get(), p.offset[kVertexOut], uint64_t(p.out_stride) * p.vertices, p.out_stride, p.vertices};
}

bool Evaluator::culled(uint32_t instance) const {
  const Impl& m = *impl_;
  if (!m.frame_ok || instance >= m.frame_instances) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  return m.frame_culled && m.plan.placements[instance].skinned && m.cull.culler()->visible_flags()[instance] == 0;
}

std::vector<glm::mat4> Evaluator::joint_world(uint32_t instance) const {
  const Impl& m = *impl_;
  // Readback needs a finished frame (a recorded one only after finish_recorded_frame).
  if (!m.frame_ok) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const OutputRange range = joint_world_range(instance);
  std::vector<glm::mat4> gpu(range.count);
  vk::download(ctx_, m.frames.frame[kWorld], range.offset, gpu.data(), range.size);
  const std::vector<int32_t>& old_to_new = m.assets.skeleton_recs[m.plan.placements[instance].skeleton].old_to_new;
  std::vector<glm::mat4> out(range.count);
  for (size_t j = 0; j < out.size(); ++j) out[j] = gpu[old_to_new[j]];
  return out;
}

void Evaluator::read_joints(std::span<const JointRef> refs, std::span<glm::mat4> out) const {
  const Impl& m = *impl_;
  if (!m.frame_ok) throw Error("read_joints", "no finished frame");
  if (out.size() != refs.size()) throw Error("read_joints", "output span of the wrong size");
  if (refs.empty()) return;
  uint64_t lo = UINT64_MAX, hi = 0;
  std::vector<uint64_t> at(refs.size());
  for (size_t k = 0; k < refs.size(); ++k) {
    const OutputRange range = joint_world_range(refs[k].instance);
    const std::vector<int32_t>& old_to_new = m.assets.skeleton_recs[m.plan.placements[refs[k].instance].skeleton].old_to_new;
    if (refs[k].joint >= old_to_new.size()) throw Error("joint " + std::to_string(refs[k].joint), "not in the skeleton");
    at[k] = range.offset + 64ull * uint64_t(old_to_new[refs[k].joint]);
    lo = std::min(lo, at[k]);
    hi = std::max(hi, at[k] + 64);
  }
  std::vector<glm::mat4> block((hi - lo) / 16 / 4 + 1);
  vk::download(ctx_, m.frames.frame[kWorld], lo, block.data(), hi - lo);
  const auto* bytes = reinterpret_cast<const unsigned char*>(block.data());
  for (size_t k = 0; k < refs.size(); ++k) std::memcpy(&out[k], bytes + (at[k] - lo), 64);
}

SkinnedOutput Evaluator::skinned_vertices(uint32_t instance) const {
  const Impl& m = *impl_;
  // Readback needs a finished frame (a recorded one only after finish_recorded_frame).
  if (!m.frame_ok) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const OutputRange range = vertex_range(instance);
  SkinnedOutput out;
  if (range.count == 0) return out;
  std::vector<glm::vec4> raw(range.size / 16);
  vk::download(ctx_, m.frames.frame[kVertexOut], range.offset, raw.data(), range.size);
  const uint32_t stride = range.stride / 16;
  const bool normals = (m.plan.placements[instance].attributes & 1u) != 0;
  const bool tangents = (m.plan.placements[instance].attributes & 2u) != 0;
  out.positions.resize(range.count);
  if (normals) out.normals.resize(range.count);
  if (tangents) out.tangents.resize(range.count);
  for (uint32_t v = 0; v < range.count; ++v) {
    out.positions[v] = glm::vec3(raw[v * stride]);
    if (normals) out.normals[v] = glm::vec3(raw[v * stride + 1]);
    if (tangents) out.tangents[v] = raw[v * stride + (normals ? 2 : 1)];
  }
  return out;
}

size_t Evaluator::skeleton_count() const { return impl_->assets.skeletons.size(); }
size_t Evaluator::clip_count() const { return impl_->assets.clips.size(); }
size_t Evaluator::mesh_count() const { return impl_->assets.meshes.size(); }

const Skeleton& Evaluator::skeleton(SkeletonId id) const {
  if (id.value >= impl_->assets.skeletons.size()) throw Error("skeleton " + std::to_string(id.value), "unknown id");
  return impl_->assets.skeletons[id.value];
}
const Clip& Evaluator::clip(ClipId id) const {
  if (id.value >= impl_->assets.clips.size()) throw Error("clip " + std::to_string(id.value), "unknown id");
  return impl_->assets.clips[id.value];
}
const SkinnedMesh& Evaluator::mesh(MeshId id) const {
  if (id.value >= impl_->assets.meshes.size()) throw Error("mesh " + std::to_string(id.value), "unknown id");
  return impl_->assets.meshes[id.value];
}
SkeletonId Evaluator::clip_skeleton(ClipId id) const {
  clip(id);
  return SkeletonId(impl_->assets.clip_recs[id.value].skeleton);
}
SkeletonId Evaluator::mesh_skeleton(MeshId id) const {
  mesh(id);
  return SkeletonId(impl_->assets.mesh_recs[id.value].skeleton);
}
size_t Evaluator::mask_count() const { return impl_->assets.masks.size(); }
const JointMask& Evaluator::mask(MaskId id) const {
  if (id.value >= impl_->assets.masks.size()) throw Error("mask " + std::to_string(id.value), "unknown id");
  return impl_->assets.masks[id.value];
}
SkeletonId Evaluator::mask_skeleton(MaskId id) const {
  mask(id);
  return SkeletonId(impl_->assets.mask_recs[id.value].skeleton);
}
size_t Evaluator::reference_count() const { return impl_->assets.reference_recs.size(); }
LayerReference Evaluator::reference(ReferenceId id) const {
  if (id.value >= impl_->assets.reference_recs.size()) throw Error("reference " + std::to_string(id.value), "unknown id");
  const ReferenceRec& r = impl_->assets.reference_recs[id.value];
  return {ClipId(r.clip), r.time};
}

FootLockState Evaluator::resident_foot_lock(uint32_t instance, uint32_t request) const {
  const Impl& m = *impl_;
  if (!m.resident || instance >= m.ik_record_count.size() || request >= m.ik_record_count[instance]) {
    throw Error("foot lock", "no such request in the resident batch");
  }
  const GpuIk& g = m.frames.iks()[m.ik_record_first[instance] + request];
  if ((g.type & kIkFootLock) == 0) throw Error("foot lock", "the request is not a foot lock");
  const uint32_t flags = uint32_t(g.pole.w);
  return {(flags & 1u) != 0, (flags & 2u) != 0, glm::vec3(g.target), g.target.w, glm::vec3(g.pole)};
}

void Evaluator::set_resident_foot_lock(uint32_t instance, uint32_t request, const FootLockState& state) {
  Impl& m = *impl_;
  if (!m.resident || instance >= m.ik_record_count.size() || request >= m.ik_record_count[instance]) {
    throw Error("foot lock", "no such request in the resident batch");
  }
  GpuIk& g = m.frames.iks()[m.ik_record_first[instance] + request];
  if ((g.type & kIkFootLock) == 0) throw Error("foot lock", "the request is not a foot lock");
  g.target = glm::vec4(state.target, state.weight);
  g.pole.w = float((state.locked ? 1u : 0u) | (state.planted ? 2u : 0u));
}

void Evaluator::set_resident_plant_height(uint32_t instance, uint32_t request, float plant_y) {
  Impl& m = *impl_;
  if (!m.resident || instance >= m.ik_record_count.size() || request >= m.ik_record_count[instance]) {
    throw Error("foot lock", "no such request in the resident batch");
  }
  m.frames.iks()[m.ik_record_first[instance] + request].up.x = plant_y;
}

Evaluator::IkOutcome Evaluator::ik_outcome(uint32_t instance, uint32_t request) const {
  const Impl& m = *impl_;
  if (!m.frame_ok || instance >= m.ik_record_count.size() || request >= m.ik_record_count[instance]) {
    throw Error("ik outcome", "no such request in the last frame");
  }
  const uint32_t r = m.frames.iks()[m.ik_record_first[instance] + request].result;
  return {(r & kIkReached) != 0, (r & kIkStraight) != 0};
}

const std::vector<int32_t>& Evaluator::joint_order(SkeletonId id) const {
  skeleton(id);
  return impl_->assets.skeleton_recs[id.value].old_to_new;
}

uint64_t Evaluator::device_memory_bytes() const { return impl_->arrays.bytes() + impl_->frames.bytes(); }
uint64_t Evaluator::asset_upload_bytes() const { return impl_->arrays.uploaded_bytes; }

}  // namespace vkskin::gpu
