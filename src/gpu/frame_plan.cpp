// SPDX-License-Identifier: MIT
#include "gpu/frame_plan.hpp"

#include "vkskin/cpu/reference.hpp"

#include <algorithm>
#include <cmath>
#include <bit>
#include <cstring>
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

// The morph weights an instance of a mesh with targets uses: its range of fo.morph_weights, or
// the mesh's defaults; null when the range lies outside the span.
const float* instance_morph_weights(const PackedAssets& assets, const Instance& inst, const FrameOptions& fo) {
  const uint32_t targets = assets.mesh_recs[inst.mesh.value].morph_targets;
  if (inst.morph_first == kDefaultMorphWeights) return assets.meshes[inst.mesh.value].morph_weights.data();
  if (inst.morph_first > fo.morph_weights.size() || targets > fo.morph_weights.size() - inst.morph_first) return nullptr;
  return fo.morph_weights.data() + inst.morph_first;
}
PlanStatus fail_layer(StatusCode code, uint32_t instance, uint32_t layer) { return {code, instance, false, layer}; }

// One layer of instance i's stack against the assets (SPEC 9's errors).
PlanStatus check_layer(const PackedAssets& assets, const Layer& l, uint32_t skeleton, uint32_t i, uint32_t index) {
  if (l.clip.value >= assets.clips.size()) return fail_layer(StatusCode::UnknownClip, i, index);
  if (assets.clip_recs[l.clip.value].skeleton != skeleton) return fail_layer(StatusCode::AssetMismatch, i, index);
  if (l.mode != LayerMode::Normal && l.mode != LayerMode::Additive) return fail_layer(StatusCode::BadLayer, i, index);
  if (l.wrap != WrapMode::Clamp && l.wrap != WrapMode::Loop) return fail_layer(StatusCode::BadLayer, i, index);
  // Checked as packed: the layer records hold float time, speed and weight.
  const float weight = float(l.weight), time = float(l.time), speed = float(l.speed);
  if (!std::isfinite(weight) || weight < 0.0f || weight > 1.0f) return fail_layer(StatusCode::BadLayer, i, index);
  if (!std::isfinite(time) || !std::isfinite(speed) || !std::isfinite(time * speed)) {
    return fail_layer(StatusCode::NonFiniteTime, i, index);
  }
  if (l.mask != kNoMask) {
    if (l.mask.value >= assets.mask_recs.size()) return fail_layer(StatusCode::UnknownMask, i, index);
    if (assets.mask_recs[l.mask.value].skeleton != skeleton) return fail_layer(StatusCode::AssetMismatch, i, index);
  }
  if (l.reference != kNoReference) {
    if (l.mode != LayerMode::Additive) return fail_layer(StatusCode::BadLayer, i, index);
    if (l.reference.value >= assets.reference_recs.size()) return fail_layer(StatusCode::UnknownReference, i, index);
    if (assets.clip_recs[assets.reference_recs[l.reference.value].clip].skeleton != skeleton) {
      return fail_layer(StatusCode::AssetMismatch, i, index);
    }
  }
  return {};
}

GpuLayer layer_record(const PackedAssets& assets, const Layer& l) {
  const ClipRec& c = assets.clip_recs[l.clip.value];
  GpuLayer r{};
  r.track_base = c.track_base;
  r.flags = (c.flags & kInstanceDenseClip ? kLayerDenseClip : 0u) | (l.mode == LayerMode::Additive ? kLayerAdditive : 0u);
  r.time = clip_local_time(float(l.time), float(l.speed), l.wrap, c.duration);
  r.weight = float(l.weight);
  r.mask_base = l.mask == kNoMask ? kLayerNoMask : assets.mask_recs[l.mask.value].base;
  r.ref_base = l.reference == kNoReference ? c.ref_base : assets.reference_recs[l.reference.value].base;
  return r;
}

uint32_t single_clip_flags(const ClipRec& c) { return c.flags | (c.dense_linear ? kInstanceDenseLinear : 0u); }

}  // namespace

float clip_local_time(float time, float speed, WrapMode wrap, float duration) noexcept {
  const double t = cpu::wrap_time(double(time) * double(speed), double(duration), wrap);
  float f = float(t);
  // Rounding to float may land on the duration itself, which the CPU reference would wrap to 0.
  if (wrap == WrapMode::Loop && duration > 0.0f && f >= duration) f = std::nextafter(duration, 0.0f);
  return f;
}

float clip_local_time(const Instance& instance, float duration) noexcept {
  return clip_local_time(instance.time, instance.speed, instance.wrap, duration);
}

bool is_single_clip(const Layer& layer) {
  return layer.mode == LayerMode::Normal && float(layer.weight) == 1.0f && layer.mask == kNoMask;
}

// Per joint: the two layer loops (normal, additive), each sampled layer's clip cost (key searches
// of a generic clip, slerps) and an additive layer's slerp from identity.
uint32_t layered_joint_cost(const PackedAssets& assets, std::span<const Layer> stack) {
  uint32_t cost = kLoopOverhead + 2 * uint32_t(stack.size());
  for (const Layer& l : stack) {
    cost += assets.clip_recs[l.clip.value].joint_cost + (l.mode == LayerMode::Additive ? kSlerpIterations : 0u);
  }
  return cost;
}

// Before the joint loop: the loop over the layers and one key search per layer.
uint32_t layered_setup_cost(const PackedAssets& assets, std::span<const Layer> stack) {
  uint32_t cost = kLoopOverhead + uint32_t(stack.size());
  for (const Layer& l : stack) cost += assets.clip_recs[l.clip.value].joint_cost;
  return cost;
}

uint32_t cull_segment_rows(uint32_t ranks) {
  return (ranks + kChunkInstances - 1) / kChunkInstances;
}

uint32_t cull_list_capacity(uint32_t instances) {
  // A segment per chunk at most, each padded to kCullListAlign (segments <= instances + kMaxPasses).
  return instances + (kCullListAlign - 1) * (instances + kMaxPasses);
}

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

uint32_t lod_period(const LodOptions& lod, const glm::mat4& world) noexcept {
  const float d = glm::length(glm::vec3(world[3]) - lod.eye);
  return d > lod.distance_4 ? 4u : d > lod.distance_2 ? 2u : 1u;
}

bool lod_updates(const LodOptions& lod, uint32_t instance, const glm::mat4& world) noexcept {
  return !lod.enabled || (lod.frame + instance) % lod_period(lod, world) == 0;
}

bool frame_culls(const FrameOptions& fo) {
  return fo.cull && fo.skin_vertices && fo.skinning == SkinningMethod::LinearBlend;
}

uint32_t block_units(uint32_t unit_cost) { return std::max<uint32_t>(1, kLoopBudget / std::max<uint32_t>(1, unit_cost)); }

uint32_t sample_block(ComposeScheme compose, const Pass& pass) {
  const bool fused = compose == ComposeScheme::InstancePerLane;
  const uint32_t unit = fused ? kLoopOverhead + pass.joint_cost : pass.joint_cost;
  // A layered pass spends layer_setup iterations before its joint loop, in every dispatch.
  const uint32_t budget = kLoopBudget - std::min(pass.layer_setup, kLoopBudget / 2);
  return std::max<uint32_t>(1, budget / std::max<uint32_t>(1, unit));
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
  segments.reserve(instances + kMaxPasses);
  cull_order.resize(cull_list_capacity(instances));
}

PlanStatus FramePlan::plan(const PlanLimits& limits, const PackedAssets& assets, std::span<const Instance> in,
                           std::span<const Layer> layers, const FrameOptions& fo, uint64_t asset_bytes) {
  const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
  const uint64_t max_range = limits.max_range, align = limits.align;
  chunk_instances = std::clamp<uint32_t>(limits.chunk_instances, 1, kChunkInstances);
  if (in.size() > placements.size()) {
    try {
      placements.resize(in.size());
      order.resize(in.size());
      runs.reserve(in.size() + kMaxPasses);
      segments.reserve(in.size() + kMaxPasses);
      cull_order.resize(cull_list_capacity(uint32_t(in.size())));
    } catch (const std::bad_alloc&) {
      return {StatusCode::OutOfDeviceMemory, UINT32_MAX, true};
    }
  }
  passes.clear();
  layer_records = 0;
  morph_texels = 0;
  this->align = align;
  uint64_t cursor[kFrameBufferCount] = {};
  Pass pass;
  for (uint32_t i = 0; i < in.size(); ++i) {
    const Instance& inst = in[i];
    if (inst.skeleton.value >= assets.skeletons.size()) return fail(StatusCode::UnknownSkeleton, i);
    if (inst.layer_count > kMaxInstanceLayers || inst.layer_first > layers.size() ||
        inst.layer_count > layers.size() - inst.layer_first) {
      return fail_layer(StatusCode::BadLayer, i, inst.layer_first);
    }
    const std::span<const Layer> stack = layers.subspan(inst.layer_first, inst.layer_count);
    for (uint32_t k = 0; k < stack.size(); ++k) {
      const PlanStatus s = check_layer(assets, stack[k], inst.skeleton.value, i, inst.layer_first + k);
      if (!s.ok()) return s;
    }
    // A stack of one normal, full, unmasked layer runs as that single clip.
    const bool layered = !stack.empty() && !(stack.size() == 1 && is_single_clip(stack[0]));
    const bool single_layer = stack.size() == 1 && !layered;
    const ClipId clip = single_layer ? stack[0].clip : inst.clip;
    if (stack.empty() && inst.clip != kNoClip) {
      if (inst.clip.value >= assets.clips.size()) return fail(StatusCode::UnknownClip, i);
      if (assets.clip_recs[inst.clip.value].skeleton != inst.skeleton.value) return fail(StatusCode::AssetMismatch, i);
    }
    if (inst.mesh != kNoMesh) {
      if (inst.mesh.value >= assets.meshes.size()) return fail(StatusCode::UnknownMesh, i);
      if (assets.mesh_recs[inst.mesh.value].skeleton != inst.skeleton.value) return fail(StatusCode::AssetMismatch, i);
    }
    if (stack.empty() &&
        (!std::isfinite(inst.time) || !std::isfinite(inst.speed) || !std::isfinite(inst.time * inst.speed))) {
      return fail(StatusCode::NonFiniteTime, i);
    }
    if (!finite(inst.world)) return fail(StatusCode::NonFiniteTransform, i);
    if (inst.world[0][3] != 0.0f || inst.world[1][3] != 0.0f || inst.world[2][3] != 0.0f || inst.world[3][3] != 1.0f) {
      return fail(StatusCode::NonAffineTransform, i);
    }

    const SkeletonRec& sk = assets.skeleton_recs[inst.skeleton.value];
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
    p.skeleton = inst.skeleton.value;
    p.joints = sk.joint_count;
    p.skinned = skinned;
    p.vertices = 0;
    p.out_stride = 0;
    p.attributes = 0;
    p.segment = kNoSegment;
    p.rank = 0;
    p.mesh = skinned ? inst.mesh.value : kNoMesh.value;
    p.morphed = false;
    if (skinned) {
      const MeshRec& m = assets.mesh_recs[inst.mesh.value];
      if (m.morph_targets != 0) {
        const float* w = instance_morph_weights(assets, inst, fo);
        if (w == nullptr) return fail(StatusCode::BadMorphWeights, i);
        p.morphed = morph_every_target;
        for (uint32_t k = 0; k < m.morph_targets; ++k) {
          if (!std::isfinite(w[k])) return fail(StatusCode::BadMorphWeights, i);
          p.morphed = p.morphed || w[k] != 0.0f;
        }
        if (p.morphed) morph_texels += m.morph_targets;
      }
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
    if (skinned) pass.max_skin = std::max(pass.max_skin, assets.mesh_recs[inst.mesh.value].skin_count);
    pass.max_levels = std::max(pass.max_levels, sk.level_count);
    if (layered) {
      layer_records += uint32_t(stack.size());
      pass.layered = true;
      pass.joint_cost = std::max(pass.joint_cost, layered_joint_cost(assets, stack));
      pass.layer_setup = std::max(pass.layer_setup, layered_setup_cost(assets, stack));
    } else {
      pass.joint_cost = std::max(pass.joint_cost, clip == kNoClip ? kLoopOverhead : assets.clip_recs[clip.value].joint_cost);
    }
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
  // The chunk table: at most one chunk (3 texels) per instance, then the morph weights.
  if (3ull * in.size() + morph_texels > std::min<uint64_t>(limits.max_texel_elements, UINT32_MAX / 2)) {
    return fail(StatusCode::BatchTooLarge);
  }
  return {};
}

// Skinning chunks (a pass's skinned instances grouped by mesh, 16 at most) and their dispatch
// runs, then the instance records. Within a pass, skinned instances' skinmat and vertex outputs
// are re-placed in chunk order, so that a chunk's instances lie at a constant stride: the
// skinning kernel then computes their places instead of reading them per lane.
void FramePlan::write_tables(const PackedAssets& assets, std::span<const Instance> in, std::span<const Layer> layers,
                             const FrameOptions& fo, GpuInstance* records, GpuChunk* chunks, GpuLayer* layer_records,
                             glm::uvec4* morph_weights, uint32_t morph_texel_base) {
  uint32_t chunk_count = 0;
  uint32_t morph_cursor = 0;  // texels of morph_weights written
  // Resident batches only, once per batch: per weight (texel component) its source, UINT32_MAX
  // for the defaults and for the components past a cull segment's last rank.
  if (morph_every_target) morph_sources.assign(size_t(kMorphWindow) * morph_texels, UINT32_MAX);
  // Skinned instances are sorted by mesh and, within it, unmorphed before morphed (Placement::morphed).
  const auto sort_key = [&](uint32_t i) { return 2 * in[i].mesh.value + (placements[i].morphed ? 1u : 0u); };
  uint32_t layer_cursor = 0;
  runs.clear();
  segments.clear();
  lod_skipped = 0;
  // Cull segments whenever vertices are skinned (cheap): a resident batch may turn culling on later.
  const bool cull = fo.skin_vertices;
  uint32_t listed = 0;  // entries of cull_order so far
  flag_bytes = 0;
  for (Pass& pass : passes) {
    pass.run_first = uint32_t(runs.size());
    const size_t segment_first = segments.size();
    if (fo.skin_vertices) {
      // Counting sort of the pass's skinned instances by mesh.
      std::fill(mesh_cursor.begin(), mesh_cursor.end(), 0u);
      for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
        if (placements[i].skinned) ++mesh_cursor[sort_key(i)];
      }
      uint32_t sum = 0;
      for (uint32_t& c : mesh_cursor) {
        const uint32_t n = c;
        c = sum;
        sum += n;
      }
      for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
        if (placements[i].skinned) order[mesh_cursor[sort_key(i)]++] = i;
      }
      uint64_t skinmat_at = pass.base[kSkinmat], vertex_at = pass.base[kVertexOut];
      for (uint32_t k = 0; k < sum;) {
        const uint32_t mesh = in[order[k]].mesh.value;
        const uint32_t key = sort_key(order[k]);
        const bool morphed = placements[order[k]].morphed;
        const MeshRec& m = assets.mesh_recs[mesh];
        const uint32_t variant = m.variant + (morphed ? kMorphVariant : 0u);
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
        if (morphed) {
          c.morph_weights = morph_texel_base + morph_cursor;
          c.morph_targets = m.morph_targets;
        }
        // A culled frame's segment starts at a chunk: a new pass or mesh, or a full segment.
        if (cull && (segments.empty() || segments.back().pass != uint32_t(&pass - passes.data()) ||
                     in[cull_order[segments.back().list_base]].mesh.value != mesh || segments.back().variant != variant ||
                     segments.back().count + chunk_instances > kMaxCullSegment)) {
          listed = uint32_t(align_up(listed, kCullListAlign));
          segments.push_back({uint32_t(&pass - passes.data()), chunk_count, listed, 0, m.vertex_count, variant});
          c.list_base = listed;
        }
        while (k < sum && c.count < chunk_instances && sort_key(order[k]) == key) {
          Placement& p = placements[order[k]];
          if (morphed) {
            // Rank r's window of target t, texel c.morph_weights + r * targets + t, holds the
            // weights of ranks r..r+3 of the cull segment (its chunks' instances are consecutive
            // ranks; 0 past its end): this rank's weight goes to component 0 of its own window
            // and to component i of the windows of the i earlier ranks (i <= 3) of its segment.
            const float* w = instance_morph_weights(assets, in[order[k]], fo);
            const uint32_t earlier = cull ? std::min(kMorphWindow - 1, segments.back().count) : 0u;
            const uint32_t first = in[order[k]].morph_first;
            for (uint32_t t = 0; t < m.morph_targets; ++t) {
              const uint32_t own = morph_cursor + t;
              const uint32_t bits = std::bit_cast<uint32_t>(w[t]);
              morph_weights[own] = glm::uvec4(bits, 0u, 0u, 0u);
              for (uint32_t i = 1; i <= earlier; ++i) morph_weights[own - i * m.morph_targets][i] = bits;
              if (morph_every_target) {
                const uint32_t source = first == kDefaultMorphWeights ? UINT32_MAX : first + t;
                for (uint32_t i = 0; i <= earlier; ++i) morph_sources[kMorphWindow * (own - i * m.morph_targets) + i] = source;
              }
            }
            morph_cursor += m.morph_targets;
          }
          if (cull) {
            CullSegmentPlan& seg = segments.back();
            p.segment = uint32_t(segments.size() - 1);
            p.rank = seg.count++;
            cull_order[listed++] = order[k];
          }
          p.offset[kSkinmat] = skinmat_at;
          p.offset[kVertexOut] = vertex_at;
          skinmat_at += skinmat_size;
          vertex_at += vertex_size;
          ++c.count;
          ++k;
        }
        if (runs.size() > pass.run_first && runs.back().variant == variant && runs.back().chunk_count < kMaxGroups) {
          SkinRun& run = runs.back();
          ++run.chunk_count;
          run.max_vertices = std::max(run.max_vertices, m.vertex_count);
        } else {
          runs.push_back({chunk_count, 1, m.vertex_count, variant});
        }
        ++chunk_count;
      }
    }
    pass.run_count = uint32_t(runs.size()) - pass.run_first;
    // Redo regions: each dispatch appends at most one entry per vertex and row, a row being a
    // chunk of a run, or a row of visible ranks of a segment (cull_segment_rows).
    const uint32_t headers = (pass.run_count + uint32_t(segments.size() - segment_first)) * kFlagHeaderWords;
    uint64_t run_words = headers, segment_words = headers;
    uint32_t header = 0;
    for (uint32_t r = pass.run_first; r < pass.run_first + pass.run_count; ++r, header += kFlagHeaderWords) {
      SkinRun& run = runs[r];
      run.flag_header = header;
      run.flag_base = uint32_t(run_words);
      for (uint32_t c = run.chunk_first; c < run.chunk_first + run.chunk_count; ++c) {
        run_words += uint64_t(kFlagEntryWords) * chunks[c].vertex_count;
      }
    }
    for (size_t s = segment_first; s < segments.size(); ++s, header += kFlagHeaderWords) {
      CullSegmentPlan& seg = segments[s];
      seg.flag_header = header;
      seg.flag_base = uint32_t(segment_words);
      const uint64_t rows = cull_segment_rows(seg.count);
      segment_words += uint64_t(kFlagEntryWords) * rows * seg.vertex_count;
    }
    pass.flag_header_bytes = 4 * headers;
    pass.flag_offset = flag_bytes;
    pass.flag_bytes = 4 * std::max(run_words, segment_words);
    flag_bytes = align_up(flag_bytes + pass.flag_bytes, align);
    for (uint32_t i = pass.first; i < pass.first + pass.count; ++i) {
      const Instance& inst = in[i];
      const Placement& p = placements[i];
      const SkeletonRec& sk = assets.skeleton_recs[inst.skeleton.value];
      GpuInstance r{};
      r.joint_base = sk.joint_base;
      r.joint_count = sk.joint_count;
      r.track_base = sk.rest_track_base;
      r.level_base = sk.level_base;
      r.local_w = uint32_t((p.offset[kLocals] - pass.base[kLocals]) / 16);
      r.world_w = uint32_t((p.offset[kWorld] - pass.base[kWorld]) / 16);
      r.local_r = uint32_t(p.offset[kLocals] / 16);
      r.world_r = uint32_t(p.offset[kWorld] / 16);
      if (p.skinned) {
        const MeshRec& m = assets.mesh_recs[inst.mesh.value];
        r.skin_base = m.skin_base;
        r.skin_count = m.skin_count;
        r.skinmat_w = uint32_t((p.offset[kSkinmat] - pass.base[kSkinmat]) / 16);
        r.skinmat_r = uint32_t(p.offset[kSkinmat] / 16);
      }
      if (inst.layer_count == 1 && is_single_clip(layers[inst.layer_first])) {
        const Layer& l = layers[inst.layer_first];
        const ClipRec& c = assets.clip_recs[l.clip.value];
        r.track_base = c.track_base;
        r.time = clip_local_time(float(l.time), float(l.speed), l.wrap, c.duration);
        r.flags = single_clip_flags(c);
      } else if (inst.layer_count > 0) {
        // Normal layers first, then the additive ones, each in stack order: the blend is the same
        // (normal layers all combine before any additive applies) and the kernel loops over each
        // kind alone, sampling no layer twice.
        r.track_base = sk.rest_track_base;
        r.layer_base = layer_cursor;
        r.layer_count = inst.layer_count;
        uint32_t normal = 0;
        bool dense = true, linear = true;
        for (int pass_kind = 0; pass_kind < 2; ++pass_kind) {
          for (uint32_t k = inst.layer_first; k < inst.layer_first + inst.layer_count; ++k) {
            const Layer& l = layers[k];
            if ((l.mode == LayerMode::Additive) != (pass_kind == 1)) continue;
            layer_records[layer_cursor++] = layer_record(assets, l);
            normal += pass_kind == 0 ? 1 : 0;
            dense = dense && (assets.clip_recs[l.clip.value].flags & kInstanceDenseClip) != 0;
            linear = linear && assets.clip_recs[l.clip.value].dense_linear;
          }
        }
        r.flags = (dense ? kInstanceLayersDense : 0u) | (dense && linear ? kInstanceLayersLinear : 0u) |
                  (normal << kInstanceNormalShift);
      } else {
        if (inst.clip != kNoClip) r.track_base = assets.clip_recs[inst.clip.value].track_base;
        r.time = inst.clip == kNoClip ? 0.0f : clip_local_time(inst, assets.clip_recs[inst.clip.value].duration);
        r.flags = inst.clip == kNoClip ? 0u : single_clip_flags(assets.clip_recs[inst.clip.value]);
      }
      r.world = inst.world;
      // LOD: a joint count of 0 makes the pose kernels skip the instance; its joints stay.
      if (lod_reuse && !lod_updates(fo.lod, i, inst.world)) {
        r.joint_count = 0;
        ++lod_skipped;
      }
      records[i] = r;
    }
  }
  cull_list_size = listed;
}

}  // namespace vkskin::gpu
