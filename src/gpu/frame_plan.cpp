#include "gpu/frame_plan.hpp"

#include "cpu/reference.hpp"

#include <algorithm>
#include <cmath>
#include <new>

namespace vkskin::gpu {
namespace {

bool finite(const glm::mat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

PlanStatus fail(StatusCode code, uint32_t instance = UINT32_MAX) { return {code, instance, false}; }

}  // namespace

float clip_local_time(const Instance& instance, float duration) noexcept {
  const double t = cpu::wrap_time(double(instance.time) * double(instance.speed), double(duration), instance.wrap);
  float f = float(t);
  // Rounding to float may land on the duration itself, which the CPU reference would wrap to 0.
  if (instance.wrap == WrapMode::Loop && duration > 0.0f && f >= duration) f = std::nextafter(duration, 0.0f);
  return f;
}

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

uint32_t block_units(uint32_t unit_cost) { return std::max<uint32_t>(1, kLoopBudget / std::max<uint32_t>(1, unit_cost)); }

uint32_t sample_block(ComposeScheme compose, const Pass& pass) {
  const bool fused = compose == ComposeScheme::InstancePerLane;
  return block_units(fused ? kLoopOverhead + pass.joint_cost : pass.joint_cost);
}
uint32_t compose_block() { return block_units(kLoopOverhead); }
uint32_t level_block(const Pass& pass) { return block_units(pass.level_cost); }
uint32_t skin_matrix_block(SkinningMethod method) {
  return block_units(kLoopOverhead + (method == SkinningMethod::DualQuaternion ? kPolarIterations : 0));
}

void FramePlan::size_scratch(uint32_t instances) {
  placements.resize(instances);
  order.resize(instances);
  runs.reserve(instances + kMaxPasses);  // a run holds at least one chunk of at least one instance
}

PlanStatus FramePlan::plan(const PlanLimits& limits, const PackedAssets& assets, std::span<const Instance> in,
                           const FrameOptions& fo, uint64_t asset_bytes) {
  const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
  const uint64_t max_range = limits.max_range, align = limits.align;
  if (in.size() > placements.size()) {
    try {
      placements.resize(in.size());
      order.resize(in.size());
      runs.reserve(in.size() + kMaxPasses);
    } catch (const std::bad_alloc&) {
      return {StatusCode::OutOfDeviceMemory, UINT32_MAX, true};
    }
  }
  passes.clear();
  uint64_t cursor[kFrameBufferCount] = {};
  Pass pass;
  for (uint32_t i = 0; i < in.size(); ++i) {
    const Instance& inst = in[i];
    if (inst.skeleton >= assets.skeletons.size()) return fail(StatusCode::UnknownSkeleton, i);
    if (inst.clip != kNoClip) {
      if (inst.clip >= assets.clips.size()) return fail(StatusCode::UnknownClip, i);
      if (assets.clip_recs[inst.clip].skeleton != inst.skeleton) return fail(StatusCode::AssetMismatch, i);
    }
    if (inst.mesh != kNoMesh) {
      if (inst.mesh >= assets.meshes.size()) return fail(StatusCode::UnknownMesh, i);
      if (assets.mesh_recs[inst.mesh].skeleton != inst.skeleton) return fail(StatusCode::AssetMismatch, i);
    }
    if (!std::isfinite(inst.time) || !std::isfinite(inst.speed) || !std::isfinite(inst.time * inst.speed)) {
      return fail(StatusCode::NonFiniteTime, i);
    }
    if (!finite(inst.world)) return fail(StatusCode::NonFiniteTransform, i);
    if (inst.world[0][3] != 0.0f || inst.world[1][3] != 0.0f || inst.world[2][3] != 0.0f || inst.world[3][3] != 1.0f) {
      return fail(StatusCode::NonAffineTransform, i);
    }

    const SkeletonRec& sk = assets.skeleton_recs[inst.skeleton];
    const bool skinned = fo.skin_vertices && inst.mesh != kNoMesh;
    // A hierarchy level's joints are one loop of the workgroup scheme, which cannot be split.
    const uint64_t level_cost = kLoopOverhead + (uint64_t(sk.widest_level) + limits.workgroup_size - 1) / limits.workgroup_size;
    if (limits.compose == ComposeScheme::WorkgroupPerInstance && level_cost > kLoopBudget) {
      return fail(StatusCode::LoopLimit, i);
    }
    // The fused pose kernel keeps local poses in registers.
    const uint64_t locals = limits.compose == ComposeScheme::InstancePerLane ? 0 : align_up(48ull * sk.joint_count, align);
    uint64_t size[kFrameBufferCount] = {locals, align_up(64ull * sk.joint_count, align), 0, 0};
    Placement& p = placements[i];
    p.skeleton = inst.skeleton;
    p.joints = sk.joint_count;
    p.skinned = skinned;
    p.vertices = 0;
    p.out_stride = 0;
    p.attributes = 0;
    if (skinned) {
      const MeshRec& m = assets.mesh_recs[inst.mesh];
      size[kSkinmat] = align_up(16ull * kSkinmatTexels[method] * m.skin_count, align);
      size[kVertexOut] = align_up(16ull * m.out_stride * m.vertex_count, align);
      p.vertices = m.vertex_count;
      p.out_stride = m.out_stride * 16;
      p.attributes = m.attributes;
    }
    bool split = false;
    for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
      if (size[b] > max_range) return fail(StatusCode::BatchTooLarge, i);
      if (cursor[b] + size[b] - pass.base[b] > max_range) split = true;
    }
    if (split) {
      pass.count = i - pass.first;
      std::copy(cursor, cursor + kFrameBufferCount, pass.end);
      if (passes.size() + 1 >= kMaxPasses) return fail(StatusCode::BatchTooLarge, i);
      passes.push_back(pass);
      pass = Pass{};
      pass.first = i;
      std::copy(cursor, cursor + kFrameBufferCount, pass.base);
    }
    for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
      p.size[b] = size[b];
      p.offset[b] = cursor[b];
      cursor[b] += size[b];
    }
    pass.max_joints = std::max(pass.max_joints, sk.joint_count);
    if (skinned) pass.max_skin = std::max(pass.max_skin, assets.mesh_recs[inst.mesh].skin_count);
    pass.max_levels = std::max(pass.max_levels, sk.level_count);
    pass.joint_cost = std::max(pass.joint_cost, inst.clip == kNoClip ? kLoopOverhead : assets.clip_recs[inst.clip].joint_cost);
    pass.level_cost = std::max(pass.level_cost, uint32_t(level_cost));
  }
  pass.count = uint32_t(in.size()) - pass.first;
  std::copy(cursor, cursor + kFrameBufferCount, pass.end);
  passes.push_back(pass);
  std::copy(cursor, cursor + kFrameBufferCount, totals);
  // Memory first: a batch that cannot fit the device is reported as such, whatever else it exceeds.
  uint64_t frame_bytes = 0;
  for (uint32_t b = 0; b < kFrameBufferCount; ++b) frame_bytes += totals[b];
  if (asset_bytes + frame_bytes > limits.heap_bytes) return fail(StatusCode::OutOfDeviceMemory);
  for (uint32_t b = 0; b < 3; ++b) {
    if (totals[b] / 16 > limits.max_texel_elements) return fail(StatusCode::BatchTooLarge);
  }
  return {};
}

// Skinning chunks (a pass's skinned instances grouped by mesh, 16 at most) and their dispatch
// runs, then the instance records. Within a pass, skinned instances' skinmat and vertex outputs
// are re-placed in chunk order, so that a chunk's instances lie at a constant stride: the
// skinning kernel then computes their places instead of reading them per lane.
void FramePlan::write_tables(const PackedAssets& assets, std::span<const Instance> in, const FrameOptions& fo,
                             GpuInstance* records, GpuChunk* chunks) {
  uint32_t chunk_count = 0;
  runs.clear();
  for (Pass& pass : passes) {
    pass.run_first = uint32_t(runs.size());
    if (fo.skin_vertices) {
      // Counting sort of the pass's skinned instances by mesh.
      std::fill(mesh_cursor.begin(), mesh_cursor.end(), 0u);
      for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
        if (placements[i].skinned) ++mesh_cursor[in[i].mesh];
      }
      uint32_t sum = 0;
      for (uint32_t& c : mesh_cursor) {
        const uint32_t n = c;
        c = sum;
        sum += n;
      }
      for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
        if (placements[i].skinned) order[mesh_cursor[in[i].mesh]++] = i;
      }
      uint64_t skinmat_at = pass.base[kSkinmat], vertex_at = pass.base[kVertexOut];
      for (uint32_t k = 0; k < sum;) {
        const uint32_t mesh = in[order[k]].mesh;
        const MeshRec& m = assets.mesh_recs[mesh];
        const uint64_t skinmat_size = placements[order[k]].size[kSkinmat];
        const uint64_t vertex_size = placements[order[k]].size[kVertexOut];
        GpuChunk& c = chunks[chunk_count];
        c = GpuChunk{};
        c.vertex_base = m.vertex_base;
        c.vertex_count = m.vertex_count;
        c.influence_base = m.influence_base;
        c.influence_groups = m.influence_groups;
        c.skinmat_r = uint32_t(skinmat_at / 16);
        c.skinmat_step = uint32_t(skinmat_size / 16);
        c.vertex_w = uint32_t((vertex_at - pass.base[kVertexOut]) / 16);
        c.vertex_step = uint32_t(vertex_size / 16);
        while (k < sum && c.count < kChunkInstances && in[order[k]].mesh == mesh) {
          Placement& p = placements[order[k]];
          p.offset[kSkinmat] = skinmat_at;
          p.offset[kVertexOut] = vertex_at;
          skinmat_at += skinmat_size;
          vertex_at += vertex_size;
          ++c.count;
          ++k;
        }
        if (runs.size() > pass.run_first && runs.back().variant == m.variant && runs.back().chunk_count < kMaxGroups) {
          SkinRun& run = runs.back();
          ++run.chunk_count;
          run.max_vertices = std::max(run.max_vertices, m.vertex_count);
        } else {
          runs.push_back({chunk_count, 1, m.vertex_count, m.variant});
        }
        ++chunk_count;
      }
    }
    pass.run_count = uint32_t(runs.size()) - pass.run_first;
    for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
      const Instance& inst = in[i];
      const Placement& p = placements[i];
      const SkeletonRec& sk = assets.skeleton_recs[inst.skeleton];
      GpuInstance r{};
      r.joint_base = sk.joint_base;
      r.joint_count = sk.joint_count;
      r.track_base = inst.clip == kNoClip ? sk.rest_track_base : assets.clip_recs[inst.clip].track_base;
      r.level_base = sk.level_base;
      r.local_w = uint32_t((p.offset[kLocals] - pass.base[kLocals]) / 16);
      r.world_w = uint32_t((p.offset[kWorld] - pass.base[kWorld]) / 16);
      r.local_r = uint32_t(p.offset[kLocals] / 16);
      r.world_r = uint32_t(p.offset[kWorld] / 16);
      if (p.skinned) {
        const MeshRec& m = assets.mesh_recs[inst.mesh];
        r.skin_base = m.skin_base;
        r.skin_count = m.skin_count;
        r.skinmat_w = uint32_t((p.offset[kSkinmat] - pass.base[kSkinmat]) / 16);
        r.skinmat_r = uint32_t(p.offset[kSkinmat] / 16);
      }
      r.time = inst.clip == kNoClip ? 0.0f : clip_local_time(inst, assets.clip_recs[inst.clip].duration);
      r.flags = inst.clip == kNoClip ? 0u : assets.clip_recs[inst.clip].flags;
      r.world = inst.world;
      records[i] = r;
    }
  }
}

}  // namespace vkskin::gpu
