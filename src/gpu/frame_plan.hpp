// SPDX-License-Identifier: MIT
// Host-side planning of a GPU frame from the batch and the device limits: validation of the
// instances, passes (storage-range splits), output placements, skinning chunks and their
// dispatch runs, loop-budget dispatch blocks, and the instance and chunk tables the shaders read.
// No Vulkan types: tests/gpu_plan runs it without a device.
#pragma once

#include "gpu/asset_packing.hpp"
#include "vkskin/gpu/batch.hpp"
#include "gpu/records.hpp"

#include <cstdint>
#include <span>
#include <vector>

namespace vkskin::gpu {

constexpr uint32_t kChunkInstances = 16;  // instances per skinning thread (LAVAPIPE.md: peak at 16)
constexpr uint32_t kMaxPasses = 64;
constexpr uint32_t kMaxGroups = 65535;  // guaranteed maxComputeWorkGroupCount per dimension

// What the device and the evaluator's options allow a frame.
struct PlanLimits {
  uint64_t max_range = 0;           // bytes one storage binding may cover (a multiple of align)
  uint64_t align = 256;             // storage offset alignment (at least 16)
  uint64_t max_texel_elements = 0;  // maxTexelBufferElements
  uint64_t heap_bytes = 0;          // device-local heap size
  uint32_t workgroup_size = 64;
  ComposeScheme compose = ComposeScheme::InstancePerLane;
  // Instances one skinning thread loops over in an unculled frame, 1..kChunkInstances (a culled
  // frame's rows always hold kChunkInstances: shaders' CHUNK_INSTANCES).
  uint32_t chunk_instances = kChunkInstances;
};

// A planning failure; out_of_host_memory tells OutOfDeviceMemory from a failed host allocation.
struct PlanStatus {
  StatusCode code = StatusCode::Ok;
  uint32_t instance = UINT32_MAX;
  bool out_of_host_memory = false;
  uint32_t layer = UINT32_MAX;  // index into the layer span, for layer errors
  bool ok() const { return code == StatusCode::Ok; }
};

// One skinning dispatch: consecutive chunks of one pass that use the same pipeline variant.
// flag_header, flag_base: its redo region in the pass's part of skin_flags (common.glsl), words.
struct SkinRun {
  uint32_t chunk_first, chunk_count, max_vertices, variant;
  uint32_t flag_header = 0, flag_base = 0;
};

struct Pass {
  uint32_t first = 0, count = 0;
  // The largest per-instance loop work of the pass, which sizes its dispatch blocks.
  uint32_t max_joints = 0, max_skin = 0, max_levels = 0, joint_cost = 0, level_cost = 0;
  // Layer stacks: the pass runs the layered pose kernel; layer_setup is the largest per-instance
  // loop work before the joint loop (one key search per layer).
  bool layered = false;
  uint32_t layer_setup = 0;
  uint64_t base[kFrameBufferCount] = {};
  uint64_t end[kFrameBufferCount] = {};
  uint32_t run_first = 0, run_count = 0;
  // The pass's part of the redo buffer (skin.comp): its runs' and segments' headers, then their
  // entries (a frame skins either the runs or the segments, so these share the space). Bytes.
  uint64_t flag_offset = 0, flag_bytes = 0;
  uint32_t flag_header_bytes = 0;  // the headers, zeroed at the start of each frame
};

struct Placement {
  uint64_t offset[kFrameBufferCount];  // bytes
  uint64_t size[kFrameBufferCount];    // bytes, aligned
  uint32_t skeleton, joints, vertices, out_stride;
  uint32_t attributes;  // of the mesh: bit 0 normals, bit 1 tangents
  bool skinned;
  uint32_t segment, rank;  // culled frames: the instance's cull segment (kNoSegment: none) and rank
  uint32_t mesh;           // the instance's mesh (kNoMesh when not skinned)
  // Skinned with morph targets: its mesh has targets and one of its weights is non-zero (an
  // instance whose weights are all 0 is skinned by the pipelines without MORPH).
  bool morphed;
};

// A culled frame's segment (docs/gpu.md, "Culling and LOD"): the skinned instances of one mesh in one
// pass, in chunk order from the chunk `chunk` (rank r at its places + r * step), at most
// kMaxCullSegment ranks.
struct CullSegmentPlan {
  uint32_t pass, chunk, list_base, count, vertex_count, variant;
  uint32_t flag_header = 0, flag_base = 0;  // as SkinRun's
};

// A cull segment's list_base is a multiple of this, so that its visible-rank mask (32 ranks per
// word, cull.comp) starts at a word.
constexpr uint32_t kCullListAlign = 32;
// Ranks of one cull segment at most: cull.comp's FINISH lane walks a segment's visible ranks in
// one loop (loop iterations <= ranks + ranks / 32, under gallivm's 65,535), and its rows stay
// within kMaxGroups.
constexpr uint32_t kMaxCullSegment = 32768;
// The rows of a culled segment's skin dispatch (cull.comp) at most: runs of up to kChunkInstances
// visible ranks within 64 consecutive ranks. Each row but the last starts at least 16 ranks
// before the next (16 distinct ranks, or ended by the 64-rank span), so ceil(ranks / 16).
uint32_t cull_segment_rows(uint32_t ranks);
// Entries of cull_order (and of the culler's visible-rank list) a batch of `instances` may need,
// padding included.
uint32_t cull_list_capacity(uint32_t instances);

// Whether a frame culls: culling asked, vertices skinned, linear blend (no GPU DQS bound).
bool frame_culls(const FrameOptions& fo);

uint64_t align_up(uint64_t v, uint64_t a);

// Work units of one dispatch for a kernel costing `unit_cost` loop iterations per unit.
uint32_t block_units(uint32_t unit_cost);
// A stack the planner runs as the single clip path: one normal layer of weight 1 without mask
// (SPEC 9: bit for bit today's single clip).
bool is_single_clip(const Layer& layer);
// Loop iterations of the layered sampler for one joint of a stack, and before the joint loop.
uint32_t layered_joint_cost(const PackedAssets& assets, std::span<const Layer> stack);
uint32_t layered_setup_cost(const PackedAssets& assets, std::span<const Layer> stack);
// The dispatch blocks of each kernel's loop: joints of the pose / sample kernel, joints of the
// two-pass compose kernel, levels of compose_levels, skin joints of skin_matrices.
uint32_t sample_block(ComposeScheme compose, const Pass& pass);
uint32_t compose_block();
uint32_t level_block(const Pass& pass);
uint32_t skin_matrix_block(SkinningMethod method);

// FramePlan::ik_slot_modes' bits.
constexpr uint8_t kIkSlotTwoBoneList = 1, kIkSlotAimList = 2, kIkSlotDirectTwoBone = 4, kIkSlotDirectAim = 8;

// A frame's plan; its scratch is sized by reserve (or on demand by plan), so that planning a batch
// no larger than before allocates nothing.
class FramePlan {
 public:
  std::vector<Placement> placements;  // per instance
  std::vector<Pass> passes;
  std::vector<SkinRun> runs;
  uint64_t totals[kFrameBufferCount] = {};  // bytes of each frame buffer the batch needs
  uint32_t layer_records = 0;  // GpuLayer records of the batch's layered instances
  uint64_t flag_bytes = 0;     // the redo buffer the batch needs (write_tables)
  uint32_t ik_slots = 0;  // IK (SPEC 13): the most requests of one instance; ik.comp solves slot after slot
  // Per pass and slot (pass * ik_slots + slot), how ik.comp solves the slot's requests:
  // kIkSlotTwoBoneList / kIkSlotAimList, indirect over the step's work list of that kind, or
  // kIkSlotDirectTwoBone / kIkSlotDirectAim, one dispatch over the pass where every instance has
  // a request of that kind there and none is a foot lock (no list, no step).
  std::vector<uint8_t> ik_slot_modes;
  // ik.comp's work lists in the IK list buffer (words): the headers (4 words per pass, slot and
  // kind) and the entries (one per batch instance, slot and kind).
  uint32_t ik_work_header = 0, ik_work_entries = 0;
  // Culled frames (write_tables): the segments, and per list_base + rank the instance.
  std::vector<CullSegmentPlan> segments;
  std::vector<uint32_t> cull_order;
  uint32_t cull_list_size = 0;  // entries of cull_order the last write_tables used, padding included
  // LOD (FrameOptions::lod): set by the caller when the previous frame's joints may be reused
  // (same layout, it succeeded); write_tables counts the instances whose pose it skipped.
  bool lod_reuse = false;
  uint32_t lod_skipped = 0;
  uint32_t chunk_instances = kChunkInstances;  // plan()'s PlanLimits::chunk_instances, for write_tables
  // Chunk-table texels of the morphed instances' weights, after the chunks: one window (the weights
  // of 4 consecutive ranks, docs/morph.md) per target and instance.
  uint64_t morph_texels = 0;
  // Resident batches (set by the caller before plan): every instance of a mesh with targets is
  // morphed whatever its weights, so that the weights can change between frames without a new
  // plan; write_tables then records per weight texel component (4 per texel) its index into
  // FrameOptions::morph_weights (morph_sources; UINT32_MAX for the mesh's defaults, which do not
  // change, and for the components past a cull segment's last rank).
  bool morph_every_target = false;
  std::vector<uint32_t> morph_sources;

  FramePlan() { passes.reserve(kMaxPasses); }
  void size_scratch(uint32_t instances);  // scratch for batches of `instances`
  void set_mesh_count(size_t meshes) { mesh_cursor.resize(2 * meshes); }  // per mesh: unmorphed, morphed

  // Sweep 1: validates the batch and places every instance's outputs, splitting into passes so
  // that no storage binding exceeds limits.max_range. `asset_bytes`: device bytes the assets hold.
  // `layers`: the layer records instances refer to (Instance::layer_first / layer_count).
  PlanStatus plan(const PlanLimits& limits, const PackedAssets& assets, std::span<const Instance> in,
                  std::span<const Layer> layers, const FrameOptions& fo, uint64_t asset_bytes);
  PlanStatus plan(const PlanLimits& limits, const PackedAssets& assets, std::span<const Instance> in,
                  const FrameOptions& fo, uint64_t asset_bytes) {
    return plan(limits, assets, in, {}, fo, asset_bytes);
  }
  // Sweep 2: skinning chunks and runs, their redo regions, then the instance records (after a
  // successful plan);
  // `records` and `chunks` hold at least in.size() entries, `layer_records` this->layer_records:
  // each layered instance gets its own records, normal layers first. Morphed instances' weights go
  // to `morph_weights` (this->morph_texels texels), which is chunk-table texel `morph_texel_base`.
  void write_tables(const PackedAssets& assets, std::span<const Instance> in, std::span<const Layer> layers,
                    const FrameOptions& fo, GpuInstance* records, GpuChunk* chunks, GpuLayer* layer_records,
                    glm::uvec4* morph_weights = nullptr, uint32_t morph_texel_base = 0);
  void write_tables(const PackedAssets& assets, std::span<const Instance> in, const FrameOptions& fo,
                    GpuInstance* records, GpuChunk* chunks) {
    write_tables(assets, in, {}, fo, records, chunks, nullptr);
  }

 private:
  std::vector<uint32_t> order;
  std::vector<uint32_t> mesh_cursor;
  uint64_t align = 16;  // plan()'s storage offset alignment, for the passes' redo regions
};

}  // namespace vkskin::gpu
