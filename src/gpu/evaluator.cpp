#include "gpu/evaluator.hpp"

#include "cpu/reference.hpp"
#include "shaders/embedded.hpp"
#include "vk/handles.hpp"
#include "vk/commands.hpp"
#include "vk/pipeline.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <map>
#include <new>
#include <unordered_map>

namespace vkskin::gpu {
namespace {

constexpr uint32_t kChunkInstances = 16;  // instances per skinning thread (LAVAPIPE.md: peak at 16)
constexpr uint32_t kMaxPasses = 64;
// Texels per skin joint in skinmat (SKINMAT_TEXELS_LB / _DQ of shaders/common.glsl).
constexpr uint32_t kSkinmatTexels[2] = {3, 5};
constexpr uint32_t kMaxInfluenceGroups = 64;  // skin.comp's bound on texels of 4 slots per vertex
constexpr uint32_t kStaticGroupVariants = 4;  // 1..4 texels (up to 16 slots) get unrolled pipelines
constexpr uint32_t kMaxGroups = 65535;  // guaranteed maxComputeWorkGroupCount per dimension
constexpr uint32_t kQueries = 4;
constexpr uint32_t kInstanceDenseClip = 1;  // INSTANCE_DENSE_CLIP of shaders/common.glsl

// Bindings of shaders/common.glsl.
enum Binding : uint32_t {
  kInstances, kParents, kRest, kTracks, kTimes, kValues, kLocalsOut, kLocalsIn, kWorldOut, kWorldIn,
  kSkinJoints, kInverseBinds, kSkinmatOut, kSkinmatIn, kVertices, kInfluenceJoints, kInfluenceWeights,
  kVerticesOut, kChunks, kLevels, kFrameStatus, kBindingCount
};

// Mirror InstanceRec (std430) and the chunk table layout of shaders/common.glsl.
struct alignas(16) GpuInstance {
  uint32_t joint_base, joint_count, track_base, level_base;
  uint32_t local_w, world_w, local_r, world_r;
  uint32_t skin_base, skin_count, skinmat_w, skinmat_r;
  uint32_t pad0, pad1;
  float time;
  uint32_t flags;
  glm::mat4 world;
};
static_assert(sizeof(GpuInstance) == 128);

struct GpuChunk {
  uint32_t vertex_base, vertex_count, influence_base, influence_groups;
  uint32_t skinmat_r, skinmat_step, vertex_w, vertex_step;
  uint32_t count, pad[3];
};
static_assert(sizeof(GpuChunk) == 48);

struct Push {
  uint32_t first_instance, instance_count, group_base, group_count;
  uint32_t block_first, block_count;  // loop work of one dispatch (common.glsl)
};

// The FrameStatus block of shaders/common.glsl.
struct GpuFrameStatus {
  uint32_t flags, instance, pad[2];
};

// Loop iterations per unit of work, counted generously against kLoopBudget (every loop the
// kernel runs for the unit, plus kLoopOverhead for loops the compiler may add): a key search
// over n keys runs ceil(log2 n) + 1 times, slerp's 8-term series (if not unrolled) 8 times,
// polar_decompose's Newton iteration at most 20 times.
constexpr uint32_t kLoopOverhead = 8;
constexpr uint32_t kSlerpIterations = 9;
constexpr uint32_t kPolarIterations = 21;

uint32_t ceil_log2(uint64_t n) {
  uint32_t b = 0;
  while ((uint64_t(1) << b) < n) ++b;
  return b;
}

// Work units of one dispatch for a kernel costing `unit_cost` iterations per unit.
uint32_t block_units(uint32_t unit_cost) { return std::max<uint32_t>(1, kLoopBudget / std::max<uint32_t>(1, unit_cost)); }

// The four per-instance frame buffers written through storage bindings.
enum FrameBuffer : uint32_t { kLocals, kWorld, kSkinmat, kVertexOut, kFrameBufferCount };

struct SkeletonRec {
  uint32_t joint_base, joint_count, rest_track_base, level_base;
  uint32_t level_count, widest_level;  // hierarchy levels and the most joints on one
  std::vector<int32_t> old_to_new;
};
struct ClipRec {
  uint32_t skeleton, track_base;
  float duration;
  uint32_t flags;  // GpuInstance::flags for instances of this clip
  uint32_t joint_cost;  // loop iterations the sampler may spend on one joint (key searches, slerp)
};
struct MeshRec {
  uint32_t skeleton, vertex_base, vertex_count, vertex_stride, attributes;
  uint32_t influence_base, influence_groups, skin_base, skin_count, out_stride;
  uint32_t variant;  // skin pipeline variant (Impl::skin_variant)
};

// One skinning dispatch: consecutive chunks of one pass that use the same pipeline variant.
struct SkinRun {
  uint32_t chunk_first, chunk_count, max_vertices, variant;
};

// An append-only asset array on the device: capacity grows geometrically, so that adding K
// assets uploads O(total size), not O(K^2) (SPEC 8).
struct TexelArray {
  vk::Buffer buffer;  // capacity = buffer.size()
  vk::UniqueBufferView view;
  uint64_t uploaded = 0;  // bytes of the host array the buffer holds
};

// FNV-1a over bytes: the content key of key-time and key-value arrays stored once.
uint64_t content_hash(const void* data, size_t bytes) {
  uint64_t h = 1469598103934665603ull ^ bytes;
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

struct Pass {
  uint32_t first = 0, count = 0;
  // The largest per-instance loop work of the pass, which sizes its dispatch blocks.
  uint32_t max_joints = 0, max_skin = 0, max_levels = 0, joint_cost = 0, level_cost = 0;
  uint64_t base[kFrameBufferCount] = {};
  uint64_t end[kFrameBufferCount] = {};
  uint32_t run_first = 0, run_count = 0;
};

struct Placement {
  uint64_t offset[kFrameBufferCount];  // bytes
  uint64_t size[kFrameBufferCount];    // bytes, aligned
  uint32_t skeleton, joints, vertices, out_stride;
  uint32_t attributes;  // of the mesh: bit 0 normals, bit 1 tangents
  bool skinned;
};

uint64_t align_up(uint64_t v, uint64_t a) { return (v + a - 1) / a * a; }

bool finite(const glm::mat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

Status fail(StatusCode code, uint32_t instance = UINT32_MAX, VkResult r = VK_SUCCESS) { return {code, instance, r}; }

Status from_vk(VkResult r) {
  if (r == VK_ERROR_DEVICE_LOST) return fail(StatusCode::DeviceLost, UINT32_MAX, r);
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY) {
    return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, r);
  }
  return fail(StatusCode::VulkanFailure, UINT32_MAX, r);
}

glm::vec4 to_vec4(const glm::vec3& v) { return glm::vec4(v, 0.0f); }
glm::vec4 to_vec4(const glm::quat& q) { return glm::vec4(q.x, q.y, q.z, q.w); }

}  // namespace

const char* Status::message() const {
  switch (code) {
    case StatusCode::Ok: return "ok";
    case StatusCode::EmptyBatch: return "empty batch: no instances";
    case StatusCode::UnknownSkeleton: return "unknown skeleton id";
    case StatusCode::UnknownClip: return "unknown clip id";
    case StatusCode::UnknownMesh: return "unknown mesh id";
    case StatusCode::AssetMismatch: return "clip or mesh belongs to another skeleton";
    case StatusCode::NonFiniteTime: return "time or speed is not finite";
    case StatusCode::NonFiniteTransform: return "world transform is not finite";
    case StatusCode::NonAffineTransform: return "world transform is not affine (last row must be 0 0 0 1)";
    case StatusCode::BatchTooLarge: return "batch too large for the device's buffer limits";
    case StatusCode::OutOfDeviceMemory: return "batch does not fit in device memory";
    case StatusCode::DeviceLost: return "Vulkan device lost; recreate the context";
    case StatusCode::Timeout: return "GPU frame timed out; the device is treated as lost";
    case StatusCode::VulkanFailure: return "Vulkan call failed";
    case StatusCode::LoopLimit:
      return "batch needs more shader loop iterations per GPU thread than the 49152 the evaluator allows "
             "(lavapipe silently ends loops after 65535): a hierarchy level too wide for the workgroup scheme";
    case StatusCode::NonFiniteResult:
      return "a joint matrix or skinned vertex is not finite (float32 overflow); no result";
  }
  return "unknown status";
}

std::string describe(const Status& status) {
  std::string s = status.message();
  if (status.instance != UINT32_MAX) s = "instance " + std::to_string(status.instance) + ": " + s;
  if (status.result != VK_SUCCESS) s += std::string(" (") + vk_result_name(status.result) + ")";
  return s;
}

float clip_local_time(const Instance& instance, float duration) noexcept {
  const double t = cpu::wrap_time(double(instance.time) * double(instance.speed), double(duration), instance.wrap);
  float f = float(t);
  // Rounding to float may land on the duration itself, which the CPU reference would wrap to 0.
  if (instance.wrap == WrapMode::Loop && duration > 0.0f && f >= duration) f = std::nextafter(duration, 0.0f);
  return f;
}

struct Evaluator::Impl {
  vk::Context& ctx;
  EvaluatorOptions opt;
  uint64_t max_range = 0, align = 256, max_texel_elements = 0, max_alloc = 0;

  // Validated assets and their packed GPU arrays: host copies, appended to in place, whose new
  // tails are uploaded by sync_arrays (a failed add_* truncates them back).
  std::vector<Skeleton> skeletons;
  std::vector<SkeletonRec> skeleton_recs;
  std::vector<Clip> clips;
  std::vector<ClipRec> clip_recs;
  std::vector<SkinnedMesh> meshes;
  std::vector<MeshRec> mesh_recs;
  std::vector<int32_t> parents, levels;
  std::vector<glm::vec4> rest, values, inverse_binds, vertices, influence_weights;
  std::vector<glm::uvec4> tracks, influence_joints;
  std::vector<float> times;
  std::vector<uint32_t> skin_joints;

  TexelArray a_parents, a_rest, a_tracks, a_times, a_values, a_skin_joints, a_inverse_binds, a_vertices,
      a_influence_joints, a_influence_weights, a_levels;
  // Key-time and key-value arrays stored once whatever the number of tracks, clips or files that
  // use them (a sampler shared by many glTF channels, clips repeating a track): content hash ->
  // (first element, element count) of candidates, compared in full before reuse.
  std::unordered_multimap<uint64_t, std::pair<uint32_t, uint32_t>> known_times, known_values;
  uint64_t uploaded_bytes = 0;  // asset bytes sent to the device so far

  vk::Buffer instance_buffer, chunk_buffer;
  vk::Buffer status_buffer;  // GpuFrameStatus, host-mapped: zeroed before a submit, read after the fence
  vk::UniqueBufferView chunk_view;  // the chunk table is read per lane, so through texels
  vk::Buffer frame[kFrameBufferCount];
  vk::UniqueBufferView frame_view[3];  // locals, world, skinmat read back as texels
  uint32_t cap_instances = 0;
  uint64_t cap_bytes[kFrameBufferCount] = {};

  vk::ComputeLayout layout;
  vk::UniqueDescriptorPool descriptor_pool;
  VkDescriptorSet sets[kMaxPasses] = {};
  vk::UniquePipeline p_pose, p_sample, p_compose, p_compose_levels, p_skinmat[2];
  // Skinning pipelines per method and mesh layout, created when a mesh first needs one.
  static constexpr uint32_t kSkinVariants = (kStaticGroupVariants + 1) * 4;
  vk::UniquePipeline p_skin[2][kSkinVariants];
  vk::CommandSlot commands;
  vk::UniqueQueryPool queries;

  // Per-frame scratch, sized at growth.
  std::vector<Placement> placements;
  std::vector<uint32_t> order;
  std::vector<uint32_t> mesh_cursor;
  std::vector<Pass> passes;
  std::vector<SkinRun> runs;
  uint32_t frame_instances = 0;  // of the last successful frame
  bool frame_ok = false;

  Impl(vk::Context& c, const EvaluatorOptions& o) : ctx(c), opt(o) {}

  // Brings a device array up to its host array: uploads the new tail in place while the capacity
  // lasts, else reallocates with doubled capacity and uploads it all (amortized O(1) per element).
  template <class T>
  void sync_array(TexelArray& a, const std::vector<T>& host, VkFormat format, const char* what) {
    const uint64_t texel = (format == VK_FORMAT_R32G32B32A32_SFLOAT || format == VK_FORMAT_R32G32B32A32_UINT) ? 16 : 4;
    const uint64_t bytes = host.size() * sizeof(T);
    if (a.buffer && bytes <= a.buffer.size()) {
      if (bytes > a.uploaded) {
        vk::upload(ctx, a.buffer, a.uploaded, reinterpret_cast<const char*>(host.data()) + a.uploaded, bytes - a.uploaded);
        uploaded_bytes += bytes - a.uploaded;
      }
      a.uploaded = bytes;
      return;
    }
    if ((bytes + 15) / texel > max_texel_elements) {
      throw Error(what, "too large for a texel buffer (maxTexelBufferElements " + std::to_string(max_texel_elements) + ")");
    }
    const uint64_t limit = max_texel_elements * texel / 16 * 16;
    const uint64_t capacity = std::max<uint64_t>(align_up(bytes, 16), std::min<uint64_t>(limit, 2 * (a.buffer ? a.buffer.size() : 0)));
    TexelArray grown;
    grown.buffer = vk::Buffer(ctx, capacity, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, vk::MemoryUse::DeviceLocal);
    vk::upload(ctx, grown.buffer, 0, host.data(), bytes);
    uploaded_bytes += bytes;
    grown.view = vk::make_texel_view(ctx, grown.buffer, format, grown.buffer.size());
    grown.uploaded = bytes;
    a = std::move(grown);
  }

  void sync_arrays() {
    sync_array(a_parents, parents, VK_FORMAT_R32_SINT, "skeleton parents");
    sync_array(a_rest, rest, VK_FORMAT_R32G32B32A32_SFLOAT, "skeleton rest pose");
    sync_array(a_levels, levels, VK_FORMAT_R32_SINT, "skeleton levels");
    sync_array(a_tracks, tracks, VK_FORMAT_R32G32B32A32_UINT, "tracks");
    sync_array(a_times, times, VK_FORMAT_R32_SFLOAT, "key times");
    sync_array(a_values, values, VK_FORMAT_R32G32B32A32_SFLOAT, "key values");
    sync_array(a_skin_joints, skin_joints, VK_FORMAT_R32_UINT, "skin joints");
    sync_array(a_inverse_binds, inverse_binds, VK_FORMAT_R32G32B32A32_SFLOAT, "inverse binds");
    sync_array(a_vertices, vertices, VK_FORMAT_R32G32B32A32_SFLOAT, "vertices");
    sync_array(a_influence_joints, influence_joints, VK_FORMAT_R32G32B32A32_UINT, "influence joints");
    sync_array(a_influence_weights, influence_weights, VK_FORMAT_R32G32B32A32_SFLOAT, "influence weights");
  }

  // Runs an add_*'s appends and uploads; if anything throws, the host arrays are truncated back
  // (the device arrays may keep grown capacity, which is harmless), so that a failed add_* leaves
  // the evaluator as it was.
  template <class Append>
  void append_assets(Append append) {
    const size_t sizes[11] = {parents.size(), rest.size(), levels.size(), tracks.size(), times.size(), values.size(),
                              skin_joints.size(), inverse_binds.size(), vertices.size(), influence_joints.size(),
                              influence_weights.size()};
    try {
      append();
      sync_arrays();
    } catch (...) {
      parents.resize(sizes[0]);
      rest.resize(sizes[1]);
      levels.resize(sizes[2]);
      tracks.resize(sizes[3]);
      times.resize(sizes[4]);
      values.resize(sizes[5]);
      skin_joints.resize(sizes[6]);
      inverse_binds.resize(sizes[7]);
      vertices.resize(sizes[8]);
      influence_joints.resize(sizes[9]);
      influence_weights.resize(sizes[10]);
      for (TexelArray* a : {&a_parents, &a_rest, &a_levels, &a_tracks, &a_times, &a_values, &a_skin_joints, &a_inverse_binds,
                            &a_vertices, &a_influence_joints, &a_influence_weights}) {
        a->uploaded = 0;  // re-upload from the truncated host copy next time (rare: failures only)
      }
      write_all_sets();
      throw;
    }
  }

  // Where `data` (n elements) already is in `arr`, or appends it; the table remembers it either way.
  template <class T>
  uint32_t store_once(std::vector<T>& arr, std::unordered_multimap<uint64_t, std::pair<uint32_t, uint32_t>>& known,
                      const T* data, size_t n) {
    const uint64_t h = content_hash(data, n * sizeof(T));
    const auto range = known.equal_range(h);
    for (auto it = range.first; it != range.second; ++it) {
      const auto [at, count] = it->second;
      if (count == n && at + n <= arr.size() && std::memcmp(arr.data() + at, data, n * sizeof(T)) == 0) return at;
    }
    const uint32_t at = uint32_t(arr.size());
    arr.insert(arr.end(), data, data + n);
    known.emplace(h, std::make_pair(at, uint32_t(n)));
    return at;
  }

  // Appends one track's descriptor; its key times are stored once evaluator-wide (so that the
  // sampler reuses one key search across tracks sharing them), its values too unless the clip is
  // dense (values track after track, places computed in the shader). Near-uniform key times get
  // the rate-based lookup (exactness is kept by the shader's one-step correction, valid while
  // every key is within a quarter interval of the uniform grid).
  template <class T>
  void pack_track(const Track<T>& track, bool dense) {
    Impl& m = *this;
    const uint32_t n = uint32_t(track.times.size());
    const uint32_t times_at = m.store_once(m.times, m.known_times, track.times.data(), n);
    std::vector<glm::vec4>& values = m.values;
    uint32_t values_at = uint32_t(values.size());
    if (dense) {
      for (const T& v : track.values) values.push_back(to_vec4(v));
    } else if (!track.values.empty()) {
      thread_local std::vector<glm::vec4> packed;
      packed.clear();
      for (const T& v : track.values) packed.push_back(to_vec4(v));
      values_at = m.store_once(values, m.known_values, packed.data(), packed.size());
    }
    glm::uvec4 d(times_at, values_at, n, uint32_t(track.interpolation));
    glm::uvec4 p(0);
    if (n >= 3) {
      const double t0 = track.times.front();
      const double dt = (double(track.times.back()) - t0) / double(n - 1);
      bool uniform = dt > 0.0;
      for (uint32_t k = 0; uniform && k < n; ++k) uniform = std::abs(double(track.times[k]) - (t0 + k * dt)) <= 0.25 * dt;
      if (uniform) {
        d.w |= 0x100u;
        const float t0f = track.times.front();
        const float inv = float(1.0 / dt);
        std::memcpy(&p.x, &t0f, 4);
        std::memcpy(&p.y, &inv, 4);
      }
    }
    m.tracks.push_back(d);
    m.tracks.push_back(p);
  }

  void create_frame_buffer(uint32_t b, uint64_t bytes) {
    frame[b] = vk::Buffer();
    if (b < 3) frame_view[b].reset();
    VkBufferUsageFlags usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
    if (b != kVertexOut) usage |= VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
    // Callers may bind the outputs as vertex buffers directly.
    if (b == kWorld || b == kVertexOut) usage |= VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
    frame[b] = vk::Buffer(ctx, bytes, usage, vk::MemoryUse::DeviceLocal);
    if (b < 3) frame_view[b] = vk::make_texel_view(ctx, frame[b], VK_FORMAT_R32G32B32A32_SFLOAT, frame[b].size());
    cap_bytes[b] = frame[b].size();
  }

  void create_table_buffers(uint32_t instances) {
    instance_buffer = vk::Buffer();
    chunk_buffer = vk::Buffer();
    instance_buffer = vk::Buffer(ctx, uint64_t(instances) * sizeof(GpuInstance), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                 vk::MemoryUse::HostMapped);
    chunk_view.reset();
    chunk_buffer = vk::Buffer(ctx, uint64_t(instances) * sizeof(GpuChunk), VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT,
                              vk::MemoryUse::HostMapped);
    chunk_view = vk::make_texel_view(ctx, chunk_buffer, VK_FORMAT_R32G32B32A32_UINT, chunk_buffer.size());
    std::memset(instance_buffer.mapped(), 0, instance_buffer.size());
    std::memset(chunk_buffer.mapped(), 0, chunk_buffer.size());
    placements.resize(instances);
    order.resize(instances);
    runs.reserve(instances + kMaxPasses);  // a run holds at least one chunk of at least one instance
    cap_instances = instances;
  }

  VkDescriptorBufferInfo storage_info(const vk::Buffer& b, uint64_t offset, uint64_t range) const {
    if (offset >= b.size()) offset = 0;  // nothing in this pass writes there
    range = std::min<uint64_t>(std::max<uint64_t>(range, 16), b.size() - offset);
    return {b.get(), offset, std::min<uint64_t>(range, max_range)};
  }

  // Every binding of every set; the pass-dependent storage ranges start at offset 0.
  void write_all_sets() {
    VkBufferView texel_views[kBindingCount] = {};
    texel_views[kParents] = a_parents.view.get();
    texel_views[kRest] = a_rest.view.get();
    texel_views[kTracks] = a_tracks.view.get();
    texel_views[kTimes] = a_times.view.get();
    texel_views[kValues] = a_values.view.get();
    texel_views[kLocalsIn] = frame_view[kLocals].get();
    texel_views[kWorldIn] = frame_view[kWorld].get();
    texel_views[kSkinJoints] = a_skin_joints.view.get();
    texel_views[kInverseBinds] = a_inverse_binds.view.get();
    texel_views[kSkinmatIn] = frame_view[kSkinmat].get();
    texel_views[kVertices] = a_vertices.view.get();
    texel_views[kInfluenceJoints] = a_influence_joints.view.get();
    texel_views[kInfluenceWeights] = a_influence_weights.view.get();
    texel_views[kLevels] = a_levels.view.get();
    texel_views[kChunks] = chunk_view.get();
    VkDescriptorBufferInfo infos[kBindingCount] = {};
    infos[kInstances] = {instance_buffer.get(), 0, VK_WHOLE_SIZE};
    infos[kFrameStatus] = {status_buffer.get(), 0, VK_WHOLE_SIZE};
    infos[kLocalsOut] = storage_info(frame[kLocals], 0, max_range);
    infos[kWorldOut] = storage_info(frame[kWorld], 0, max_range);
    infos[kSkinmatOut] = storage_info(frame[kSkinmat], 0, max_range);
    infos[kVerticesOut] = storage_info(frame[kVertexOut], 0, max_range);
    for (VkDescriptorSet set : sets) {
      VkWriteDescriptorSet writes[kBindingCount];
      for (uint32_t b = 0; b < kBindingCount; ++b) {
        VkWriteDescriptorSet& w = writes[b];
        w = {};
        w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        w.dstSet = set;
        w.dstBinding = b;
        w.descriptorCount = 1;
        if (texel_views[b]) {
          w.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
          w.pTexelBufferView = &texel_views[b];
        } else {
          w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
          w.pBufferInfo = &infos[b];
        }
      }
      vkUpdateDescriptorSets(ctx.device(), kBindingCount, writes, 0, nullptr);
    }
  }

  // Variant index of a mesh layout: influence texels 1..kStaticGroupVariants unrolled, 0 =
  // dynamic; attributes bit 0 normals, bit 1 tangents.
  static uint32_t skin_variant(uint32_t groups, uint32_t attributes) {
    return (groups <= kStaticGroupVariants ? groups : 0) * 4 + attributes;
  }

  vk::UniquePipeline make_pipeline(std::span<const uint32_t> code, uint32_t method, uint32_t variant = 0) {
    // constant_id 0 workgroup size, 1 skinning method, 2-4 skin.comp's mesh layout.
    const uint32_t constants[5] = {opt.workgroup_size, method, variant / 4, variant & 1u, (variant >> 1) & 1u};
    return vk::make_compute_pipeline(ctx.device(), layout.pipeline_layout.get(), code, constants);
  }

  void create_device_objects() {
    VkDescriptorSetLayoutBinding bindings[kBindingCount];
    for (uint32_t b = 0; b < kBindingCount; ++b) {
      const bool storage = b == kInstances || b == kLocalsOut || b == kWorldOut || b == kSkinmatOut ||
                           b == kVerticesOut || b == kFrameStatus;
      bindings[b] = {b, storage ? VK_DESCRIPTOR_TYPE_STORAGE_BUFFER : VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 1,
                     VK_SHADER_STAGE_COMPUTE_BIT, nullptr};
    }
    layout = vk::make_compute_layout(ctx.device(), bindings, sizeof(Push));
    const VkDescriptorSetLayout set_layout = layout.set_layout.get();

    const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 6 * kMaxPasses},
                                           {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, 15 * kMaxPasses}};
    VkDescriptorPoolCreateInfo dpci{};
    dpci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
    dpci.maxSets = kMaxPasses;
    dpci.poolSizeCount = 2;
    dpci.pPoolSizes = sizes;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    vk_check(vkCreateDescriptorPool(ctx.device(), &dpci, nullptr, &pool), "vkCreateDescriptorPool");
    descriptor_pool = vk::UniqueDescriptorPool(ctx.device(), pool);
    VkDescriptorSetLayout layouts[kMaxPasses];
    std::fill(std::begin(layouts), std::end(layouts), set_layout);
    VkDescriptorSetAllocateInfo dsai{};
    dsai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    dsai.descriptorPool = pool;
    dsai.descriptorSetCount = kMaxPasses;
    dsai.pSetLayouts = layouts;
    vk_check(vkAllocateDescriptorSets(ctx.device(), &dsai, sets), "vkAllocateDescriptorSets");

    // Only the chosen scheme's kernels: creating a pipeline costs ~9 ms on lavapipe (cold start).
    switch (opt.compose) {
      case ComposeScheme::InstancePerLane: p_pose = make_pipeline(shaders::pose, 0); break;
      case ComposeScheme::InstancePerLaneTwoPass:
        p_sample = make_pipeline(shaders::sample, 0);
        p_compose = make_pipeline(shaders::compose, 0);
        break;
      case ComposeScheme::WorkgroupPerInstance:
        p_sample = make_pipeline(shaders::sample, 0);
        p_compose_levels = make_pipeline(shaders::compose_levels, 0);
        break;
    }
    for (uint32_t m = 0; m < 2; ++m) p_skinmat[m] = make_pipeline(shaders::skin_matrices, m);

    commands = vk::make_command_slot(ctx, VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT);
    queries = vk::make_timestamp_pool(ctx, kQueries);
  }

  void reset_frame_status() {
    auto* st = static_cast<GpuFrameStatus*>(status_buffer.mapped());
    st->flags = 0;
    st->instance = UINT32_MAX;
  }

  // The kernels' verdict on the frame's values (coherent memory, made visible by the frame's last
  // barrier and the fence).
  Status frame_status() const {
    const auto* st = static_cast<const volatile GpuFrameStatus*>(status_buffer.mapped());
    if (st->flags == 0) return {};
    return fail(StatusCode::NonFiniteResult, st->instance);
  }

  // Submits the recorded command buffer and waits; marks the device lost on loss or timeout.
  Status submit_and_wait() {
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &commands.cmd;
    VkFence f = commands.fence.get();
    reset_frame_status();
    VkResult r = vkQueueSubmit(ctx.queue(), 1, &si, f);
    if (r != VK_SUCCESS) {
      if (r == VK_ERROR_DEVICE_LOST) ctx.mark_device_lost();
      return from_vk(r);
    }
    r = vkWaitForFences(ctx.device(), 1, &f, VK_TRUE, opt.fence_timeout_ns);
    if (r == VK_TIMEOUT) {
      ctx.mark_device_lost();
      return fail(StatusCode::Timeout, UINT32_MAX, r);
    }
    if (r != VK_SUCCESS) {
      if (r == VK_ERROR_DEVICE_LOST) ctx.mark_device_lost();
      return from_vk(r);
    }
    r = vkResetFences(ctx.device(), 1, &f);
    return r == VK_SUCCESS ? Status{} : from_vk(r);
  }

  void compute_barrier() const {
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    vkCmdPipelineBarrier(commands.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb,
                         0, nullptr, 0, nullptr);
  }

  void push(uint32_t first, uint32_t count, uint32_t group_base, uint32_t group_count, uint32_t block_first = 0,
            uint32_t block_count = UINT32_MAX) const {
    const Push p{first, count, group_base, group_count, block_first, block_count};
    vkCmdPushConstants(commands.cmd, layout.pipeline_layout.get(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(p), &p);
  }

  void bind(VkPipeline pipeline, uint32_t set) const {
    vkCmdBindPipeline(commands.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
    vkCmdBindDescriptorSets(commands.cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout.pipeline_layout.get(), 0, 1, &sets[set], 0, nullptr);
  }

  // Runs pipelines once on empty work so that lavapipe's JIT happens now, not in a frame.
  void warm_up(std::span<const VkPipeline> pipelines) {
    vk_check(vkResetCommandBuffer(commands.cmd, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vk_check(vkBeginCommandBuffer(commands.cmd, &bi), "vkBeginCommandBuffer");
    for (VkPipeline p : pipelines) {
      bind(p, 0);
      push(0, 0, 0, 0);
      vkCmdDispatch(commands.cmd, 1, 1, 1);
    }
    vk_check(vkEndCommandBuffer(commands.cmd), "vkEndCommandBuffer");
    const Status s = submit_and_wait();
    if (!s.ok()) throw VulkanError("pipeline warm-up", s.result == VK_SUCCESS ? VK_ERROR_UNKNOWN : s.result);
  }

  void warm_up_frame_pipelines() {
    std::vector<VkPipeline> all = {p_skinmat[0].get(), p_skinmat[1].get()};
    switch (opt.compose) {
      case ComposeScheme::InstancePerLane: all.push_back(p_pose.get()); break;
      case ComposeScheme::InstancePerLaneTwoPass: all.insert(all.end(), {p_sample.get(), p_compose.get()}); break;
      case ComposeScheme::WorkgroupPerInstance: all.insert(all.end(), {p_sample.get(), p_compose_levels.get()}); break;
    }
    warm_up(all);
  }

  // Creates (and warms) the skinning pipelines of a mesh layout for both methods.
  void ensure_skin_pipelines(uint32_t variant) {
    if (p_skin[0][variant]) return;
    for (uint32_t method = 0; method < 2; ++method) p_skin[method][variant] = make_pipeline(shaders::skin, method, variant);
    if (opt.warm_pipelines) {
      const VkPipeline both[2] = {p_skin[0][variant].get(), p_skin[1][variant].get()};
      warm_up(both);
    }
  }

  uint64_t asset_bytes() const {
    uint64_t total = 0;
    for (const TexelArray* a : {&a_parents, &a_rest, &a_tracks, &a_times, &a_values, &a_skin_joints, &a_inverse_binds,
                                &a_vertices, &a_influence_joints, &a_influence_weights, &a_levels}) {
      total += a->buffer.size();
    }
    return total;
  }

  uint64_t frame_bytes() const {
    uint64_t total = instance_buffer.size() + chunk_buffer.size();
    for (const vk::Buffer& b : frame) total += b.size();
    return total;
  }

  // Sweep 1: validates the batch and places every instance's outputs, splitting into passes so
  // that no storage binding exceeds max_range. No allocation while the batch fits the capacity.
  Status plan(std::span<const Instance> in, const FrameOptions& fo, uint64_t totals[kFrameBufferCount]) {
    const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
    if (in.size() > placements.size()) {
      try {
        placements.resize(in.size());
        order.resize(in.size());
        runs.reserve(in.size() + kMaxPasses);
      } catch (const std::bad_alloc&) {
        return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
      }
    }
    passes.clear();
    uint64_t cursor[kFrameBufferCount] = {};
    Pass pass;
    for (uint32_t i = 0; i < in.size(); ++i) {
      const Instance& inst = in[i];
      if (inst.skeleton >= skeletons.size()) return fail(StatusCode::UnknownSkeleton, i);
      if (inst.clip != kNoClip) {
        if (inst.clip >= clips.size()) return fail(StatusCode::UnknownClip, i);
        if (clip_recs[inst.clip].skeleton != inst.skeleton) return fail(StatusCode::AssetMismatch, i);
      }
      if (inst.mesh != kNoMesh) {
        if (inst.mesh >= meshes.size()) return fail(StatusCode::UnknownMesh, i);
        if (mesh_recs[inst.mesh].skeleton != inst.skeleton) return fail(StatusCode::AssetMismatch, i);
      }
      if (!std::isfinite(inst.time) || !std::isfinite(inst.speed) || !std::isfinite(inst.time * inst.speed)) {
        return fail(StatusCode::NonFiniteTime, i);
      }
      if (!finite(inst.world)) return fail(StatusCode::NonFiniteTransform, i);
      if (inst.world[0][3] != 0.0f || inst.world[1][3] != 0.0f || inst.world[2][3] != 0.0f || inst.world[3][3] != 1.0f) {
        return fail(StatusCode::NonAffineTransform, i);
      }

      const SkeletonRec& sk = skeleton_recs[inst.skeleton];
      const bool skinned = fo.skin_vertices && inst.mesh != kNoMesh;
      // A hierarchy level's joints are one loop of the workgroup scheme, which cannot be split.
      const uint64_t level_cost = kLoopOverhead + (uint64_t(sk.widest_level) + opt.workgroup_size - 1) / opt.workgroup_size;
      if (opt.compose == ComposeScheme::WorkgroupPerInstance && level_cost > kLoopBudget) {
        return fail(StatusCode::LoopLimit, i);
      }
      // The fused pose kernel keeps local poses in registers.
      const uint64_t locals = opt.compose == ComposeScheme::InstancePerLane ? 0 : align_up(48ull * sk.joint_count, align);
      uint64_t size[kFrameBufferCount] = {locals, align_up(64ull * sk.joint_count, align), 0, 0};
      Placement& p = placements[i];
      p.skeleton = inst.skeleton;
      p.joints = sk.joint_count;
      p.skinned = skinned;
      p.vertices = 0;
      p.out_stride = 0;
      p.attributes = 0;
      if (skinned) {
        const MeshRec& m = mesh_recs[inst.mesh];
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
      if (skinned) pass.max_skin = std::max(pass.max_skin, mesh_recs[inst.mesh].skin_count);
      pass.max_levels = std::max(pass.max_levels, sk.level_count);
      pass.joint_cost = std::max(pass.joint_cost, inst.clip == kNoClip ? kLoopOverhead : clip_recs[inst.clip].joint_cost);
      pass.level_cost = std::max(pass.level_cost, uint32_t(level_cost));
    }
    pass.count = uint32_t(in.size()) - pass.first;
    std::copy(cursor, cursor + kFrameBufferCount, pass.end);
    passes.push_back(pass);
    std::copy(cursor, cursor + kFrameBufferCount, totals);
    // Memory first: a batch that cannot fit the device is reported as such, whatever else it exceeds.
    uint64_t frame_bytes = 0;
    for (uint32_t b = 0; b < kFrameBufferCount; ++b) frame_bytes += totals[b];
    if (asset_bytes() + frame_bytes > ctx.device_local_heap_size()) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    for (uint32_t b = 0; b < 3; ++b) {
      if (totals[b] / 16 > max_texel_elements) return fail(StatusCode::BatchTooLarge);
    }
    return {};
  }

  // Grows the frame buffers (allocation happens only here).
  Status ensure_capacity(uint32_t instances, const uint64_t totals[kFrameBufferCount]) {
    bool grow = instances > cap_instances;
    uint64_t need = asset_bytes() + uint64_t(std::max(instances, cap_instances)) * (sizeof(GpuInstance) + sizeof(GpuChunk));
    for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
      grow = grow || totals[b] > cap_bytes[b];
      need += std::max(totals[b], cap_bytes[b]);
      if (totals[b] > max_alloc) return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    if (!grow) return {};
    // Checked up front: some drivers (lavapipe) would overcommit host memory instead of failing.
    if (need > ctx.device_local_heap_size()) {
      return fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_DEVICE_MEMORY);
    }
    Status status;
    try {
      if (instances > cap_instances) create_table_buffers(instances);
      for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
        if (totals[b] > cap_bytes[b]) create_frame_buffer(b, totals[b]);
      }
    } catch (const VulkanError& e) {
      status = from_vk(e.result());
    } catch (const std::bad_alloc&) {
      status = fail(StatusCode::OutOfDeviceMemory, UINT32_MAX, VK_ERROR_OUT_OF_HOST_MEMORY);
    }
    if (!status.ok()) {
      // Leave valid (small) buffers behind so that the descriptor sets stay complete.
      try {
        if (!instance_buffer || !chunk_buffer) create_table_buffers(1);
        for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
          if (!frame[b]) create_frame_buffer(b, 16);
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

  // Sweep 2: skinning chunks (a pass's skinned instances grouped by mesh, 16 at most) and their
  // dispatch runs, then the instance records. Within a pass, skinned instances' skinmat and vertex
  // outputs are re-placed in chunk order, so that a chunk's instances lie at a constant stride:
  // the skinning kernel then computes their places instead of reading them per lane.
  void write_tables(std::span<const Instance> in, const FrameOptions& fo) {
    auto* records = static_cast<GpuInstance*>(instance_buffer.mapped());
    auto* chunks = static_cast<GpuChunk*>(chunk_buffer.mapped());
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
          const MeshRec& m = mesh_recs[mesh];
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
          if (runs.size() > pass.run_first && runs.back().variant == m.variant &&
              runs.back().chunk_count < kMaxGroups) {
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
        const SkeletonRec& sk = skeleton_recs[inst.skeleton];
        GpuInstance r{};
        r.joint_base = sk.joint_base;
        r.joint_count = sk.joint_count;
        r.track_base = inst.clip == kNoClip ? sk.rest_track_base : clip_recs[inst.clip].track_base;
        r.level_base = sk.level_base;
        r.local_w = uint32_t((p.offset[kLocals] - pass.base[kLocals]) / 16);
        r.world_w = uint32_t((p.offset[kWorld] - pass.base[kWorld]) / 16);
        r.local_r = uint32_t(p.offset[kLocals] / 16);
        r.world_r = uint32_t(p.offset[kWorld] / 16);
        if (p.skinned) {
          const MeshRec& m = mesh_recs[inst.mesh];
          r.skin_base = m.skin_base;
          r.skin_count = m.skin_count;
          r.skinmat_w = uint32_t((p.offset[kSkinmat] - pass.base[kSkinmat]) / 16);
          r.skinmat_r = uint32_t(p.offset[kSkinmat] / 16);
        }
        r.time = inst.clip == kNoClip ? 0.0f : clip_local_time(inst, clip_recs[inst.clip].duration);
        r.flags = inst.clip == kNoClip ? 0u : clip_recs[inst.clip].flags;
        r.world = inst.world;
        records[i] = r;
      }
    }
  }

  void write_pass_sets() {
    for (uint32_t p = 0; p < passes.size(); ++p) {
      const Pass& pass = passes[p];
      VkDescriptorBufferInfo infos[kFrameBufferCount];
      VkWriteDescriptorSet writes[kFrameBufferCount];
      const uint32_t bindings[kFrameBufferCount] = {kLocalsOut, kWorldOut, kSkinmatOut, kVerticesOut};
      for (uint32_t b = 0; b < kFrameBufferCount; ++b) {
        infos[b] = storage_info(frame[b], pass.base[b], pass.end[b] - pass.base[b]);
        writes[b] = {};
  writes[b].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
        writes[b].dstSet = sets[p];
        writes[b].dstBinding = bindings[b];
        writes[b].descriptorCount = 1;
        writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[b].pBufferInfo = &infos[b];
      }
      vkUpdateDescriptorSets(ctx.device(), kFrameBufferCount, writes, 0, nullptr);
    }
  }

  void timestamp(uint32_t query, VkPipelineStageFlagBits stage) const {
    if (queries) vkCmdWriteTimestamp(commands.cmd, stage, queries.get(), query);
  }

  VkResult record(const FrameOptions& fo) {
    VkResult r = vkResetCommandBuffer(commands.cmd, 0);
    if (r != VK_SUCCESS) return r;
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    r = vkBeginCommandBuffer(commands.cmd, &bi);
    if (r != VK_SUCCESS) return r;
    if (queries) vkCmdResetQueryPool(commands.cmd, queries.get(), 0, kQueries);
    const uint32_t wg = opt.workgroup_size;
    timestamp(0, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT);
    const bool fused = opt.compose == ComposeScheme::InstancePerLane;
    // Joint loops run in blocks, one dispatch each, so that no lane's loops reach the driver's
    // bound (kLoopBudget); a block after the first reads its parents' world matrices from the
    // previous one, hence the barrier between them. W1 and W2 need one block.
    for (uint32_t p = 0; p < passes.size(); ++p) {
      const Pass& pass = passes[p];
      const uint32_t block = block_units(fused ? kLoopOverhead + pass.joint_cost : pass.joint_cost);
      bind(fused ? p_pose.get() : p_sample.get(), p);
      for (uint32_t j = 0; j < pass.max_joints; j += block) {
        if (j > 0 && fused) compute_barrier();
        push(pass.first, pass.count, 0, 0, j, block);
        vkCmdDispatch(commands.cmd, (pass.count + wg - 1) / wg, 1, 1);
      }
    }
    compute_barrier();
    timestamp(1, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
    for (uint32_t p = 0; p < passes.size() && !fused; ++p) {
      const Pass& pass = passes[p];
      if (opt.compose == ComposeScheme::InstancePerLaneTwoPass) {
        const uint32_t block = block_units(kLoopOverhead);
        bind(p_compose.get(), p);
        for (uint32_t j = 0; j < pass.max_joints; j += block) {
          if (j > 0) compute_barrier();
          push(pass.first, pass.count, 0, 0, j, block);
          vkCmdDispatch(commands.cmd, (pass.count + wg - 1) / wg, 1, 1);
        }
      } else {
        const uint32_t block = block_units(pass.level_cost);
        bind(p_compose_levels.get(), p);
        for (uint32_t l = 0; l < pass.max_levels; l += block) {
          if (l > 0) compute_barrier();
          for (uint32_t g = 0; g < pass.count; g += kMaxGroups) {
            const uint32_t n = std::min(kMaxGroups, pass.count - g);
            push(pass.first, pass.count, g, n, l, block);
            vkCmdDispatch(commands.cmd, n, 1, 1);
          }
        }
      }
    }
    const uint32_t method = fo.skinning == SkinningMethod::DualQuaternion ? 1 : 0;
    if (fo.skin_vertices) {
      compute_barrier();
      for (uint32_t p = 0; p < passes.size(); ++p) {
        if (passes[p].run_count == 0) continue;
        // Skin joints are independent: blocks need no barrier between them.
        const uint32_t block = block_units(kLoopOverhead + (method == 1 ? kPolarIterations : 0));
        bind(p_skinmat[method].get(), p);
        for (uint32_t k = 0; k < passes[p].max_skin; k += block) {
          push(passes[p].first, passes[p].count, 0, 0, k, block);
          vkCmdDispatch(commands.cmd, (passes[p].count + wg - 1) / wg, 1, 1);
        }
      }
    }
    compute_barrier();
    timestamp(2, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
    if (fo.skin_vertices) {
      for (uint32_t p = 0; p < passes.size(); ++p) {
        const Pass& pass = passes[p];
        for (uint32_t r = pass.run_first; r < pass.run_first + pass.run_count; ++r) {
          const SkinRun& run = runs[r];
          if (run.max_vertices == 0) continue;
          bind(p_skin[method][run.variant].get(), p);
          push(pass.first, pass.count, run.chunk_first, run.chunk_count);
          vkCmdDispatch(commands.cmd, (run.max_vertices + wg - 1) / wg, run.chunk_count, 1);
        }
      }
    }
    // Outputs become visible to host readback and to later transfers / shader reads.
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_SHADER_READ_BIT;
    vkCmdPipelineBarrier(commands.cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         0, 1, &mb, 0, nullptr, 0, nullptr);
    timestamp(3, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT);
    return vkEndCommandBuffer(commands.cmd);
  }

  void read_timings(FrameTimings& t) const {
    t.gpu_valid = false;
    if (!queries) return;
    uint64_t ts[kQueries] = {};
    if (vkGetQueryPoolResults(ctx.device(), queries.get(), 0, kQueries, sizeof(ts), ts, sizeof(uint64_t),
                              VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) != VK_SUCCESS) {
      return;
    }
    auto ms = [&](int a, int b) { return vk::timestamp_ms(ctx, ts[a], ts[b]); };
    t.sample_ms = ms(0, 1);
    t.compose_ms = ms(1, 2);
    t.skin_ms = ms(2, 3);
    t.gpu_total_ms = ms(0, 3);
    t.gpu_valid = true;
  }
};

Evaluator::Evaluator(vk::Context& ctx, EvaluatorOptions options) : ctx_(ctx), impl_(std::make_unique<Impl>(ctx, options)) {
  Impl& m = *impl_;
  if (options.workgroup_size == 0 || options.workgroup_size > ctx.properties().limits.maxComputeWorkGroupSize[0] ||
      options.workgroup_size > ctx.properties().limits.maxComputeWorkGroupInvocations) {
    throw Error("EvaluatorOptions", "workgroup_size " + std::to_string(options.workgroup_size) + " unsupported");
  }
  const VkPhysicalDeviceLimits& limits = ctx.properties().limits;
  m.align = std::max<uint64_t>(16, limits.minStorageBufferOffsetAlignment);
  m.max_range = limits.maxStorageBufferRange;
  if (options.max_binding_bytes != 0) m.max_range = std::min<uint64_t>(m.max_range, options.max_binding_bytes);
  m.max_range = m.max_range / m.align * m.align;
  if (m.max_range < m.align) throw Error("EvaluatorOptions", "max_binding_bytes below the storage offset alignment");
  m.max_texel_elements = limits.maxTexelBufferElements;
  VkPhysicalDeviceMaintenance3Properties m3{};
  m3.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES;
  VkPhysicalDeviceProperties2 p2{};
  p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  p2.pNext = &m3;
  vkGetPhysicalDeviceProperties2(ctx.physical_device(), &p2);
  m.max_alloc = m3.maxMemoryAllocationSize;
  m.passes.reserve(kMaxPasses);
  if (ctx.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST);

  m.create_device_objects();
  m.sync_arrays();
  m.create_table_buffers(1);
  m.status_buffer = vk::Buffer(ctx, sizeof(GpuFrameStatus), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, vk::MemoryUse::HostMapped);
  if (!m.status_buffer.mapped()) throw VulkanError("Evaluator", VK_ERROR_FEATURE_NOT_PRESENT, "no host-visible coherent memory");
  m.reset_frame_status();
  for (uint32_t b = 0; b < kFrameBufferCount; ++b) m.create_frame_buffer(b, 16);
  m.write_all_sets();
  if (options.warm_pipelines) m.warm_up_frame_pipelines();
}

Evaluator::~Evaluator() {
  // Nothing is in flight between frames (evaluate waits), but a timed-out frame might be.
  if (!ctx_.device_lost()) vkQueueWaitIdle(ctx_.queue());
}

uint32_t Evaluator::add_skeleton(const Skeleton& input) {
  Impl& m = *impl_;
  if (ctx_.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST, "device lost");
  Skeleton s = input;
  std::vector<int32_t> old_to_new = validate_skeleton(s);
  const uint32_t n = uint32_t(s.joint_count());
  SkeletonRec rec{uint32_t(m.parents.size()), n, uint32_t(m.tracks.size() / 2), uint32_t(m.levels.size()), 0, 0,
                  std::move(old_to_new)};
  // Level lists for the level-barrier composition: joints grouped by depth.
  std::vector<int32_t> depth(n);
  int32_t levels = 0;
  for (uint32_t j = 0; j < n; ++j) {
    depth[j] = s.parents[j] < 0 ? 0 : depth[s.parents[j]] + 1;
    levels = std::max(levels, depth[j] + 1);
  }
  std::vector<int32_t> level_list;
  level_list.push_back(levels);
  std::vector<int32_t> starts(levels + 1, 0);
  for (uint32_t j = 0; j < n; ++j) ++starts[depth[j] + 1];
  for (int32_t l = 0; l < levels; ++l) {
    rec.widest_level = std::max(rec.widest_level, uint32_t(starts[l + 1]));
    starts[l + 1] += starts[l];
  }
  rec.level_count = uint32_t(levels);
  level_list.insert(level_list.end(), starts.begin(), starts.end());
  std::vector<int32_t> joints(n);
  std::vector<int32_t> fill(starts.begin(), starts.end() - 1);
  for (uint32_t j = 0; j < n; ++j) joints[fill[depth[j]]++] = int32_t(j);
  level_list.insert(level_list.end(), joints.begin(), joints.end());

  // Commit only once everything that can throw has been done.
  m.append_assets([&] {
    for (uint32_t j = 0; j < n; ++j) {
      m.parents.push_back(s.parents[j]);
      m.rest.push_back(to_vec4(s.rest[j].translation));
      m.rest.push_back(to_vec4(s.rest[j].rotation));
      m.rest.push_back(to_vec4(s.rest[j].scale));
    }
    m.levels.insert(m.levels.end(), level_list.begin(), level_list.end());
    m.tracks.resize(m.tracks.size() + 6ull * n, glm::uvec4(0));  // the rest clip: 3 empty tracks per joint
  });
  m.skeletons.push_back(std::move(s));
  m.skeleton_recs.push_back(std::move(rec));
  m.write_all_sets();
  return uint32_t(m.skeletons.size() - 1);
}

namespace {

// True when some track's values equal an earlier track's: such clips are better stored with
// shared values (generic layout) than dense, which repeats them.
template <class T>
void note_values(const Track<T>& track, std::unordered_multimap<uint64_t, const void*>& seen, bool& repeated) {
  if (track.values.empty() || repeated) return;
  const size_t bytes = track.values.size() * sizeof(T);
  const uint64_t h = content_hash(track.values.data(), bytes);
  const auto range = seen.equal_range(h);
  for (auto it = range.first; it != range.second; ++it) {
    const auto* other = static_cast<const Track<T>*>(it->second);
    if (other->values.size() == track.values.size() && std::memcmp(other->values.data(), track.values.data(), bytes) == 0) {
      repeated = true;
      return;
    }
  }
  seen.emplace(h, &track);
}

}  // namespace

uint32_t Evaluator::add_clip(uint32_t skeleton, const Clip& input) {
  Impl& m = *impl_;
  if (ctx_.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST, "device lost");
  if (skeleton >= m.skeletons.size()) throw Error("clip '" + input.name + "'", "unknown skeleton id " + std::to_string(skeleton));
  const Skeleton& s = m.skeletons[skeleton];
  Clip c = input;
  if (c.joints.size() != s.joint_count()) {
    throw Error("clip '" + c.name + "'", std::to_string(c.joints.size()) + " joint track sets for a skeleton of " +
                                             std::to_string(s.joint_count()) + " joints");
  }
  remap_clip(c, m.skeleton_recs[skeleton].old_to_new);
  validate_clip(c, s);
  // Dense (shaders/sampling.glsl): every track present with the first track's times and
  // interpolation, and no values repeated (a shared sampler is stored once instead).
  const Track<glm::vec3>& first = c.joints.front().translation;
  bool dense = !first.empty();
  for (const JointTracks& jt : c.joints) {
    auto same = [&](const auto& tr) { return tr.interpolation == first.interpolation && tr.times == first.times; };
    dense = dense && same(jt.translation) && same(jt.rotation) && same(jt.scale);
  }
  if (dense) {
    std::unordered_multimap<uint64_t, const void*> seen_vec3, seen_quat;
    bool repeated = false;
    for (const JointTracks& jt : c.joints) {
      note_values(jt.translation, seen_vec3, repeated);
      note_values(jt.rotation, seen_quat, repeated);
      note_values(jt.scale, seen_vec3, repeated);
    }
    dense = !repeated;
  }
  const uint32_t track_base = uint32_t(m.tracks.size() / 2);
  m.append_assets([&] {
    for (const JointTracks& jt : c.joints) {
      m.pack_track(jt.translation, dense);
      m.pack_track(jt.rotation, dense);
      m.pack_track(jt.scale, dense);
    }
  });
  // Loop work per joint for kLoopBudget: the worst joint's key searches and slerps.
  auto track_cost = [](const auto& tr, bool rotation) {
    const size_t n = tr.times.size();
    return (n <= 1 ? 0u : ceil_log2(n) + 2u) + (rotation ? kSlerpIterations : 0u);
  };
  uint32_t worst = 0;
  for (const JointTracks& jt : c.joints) {
    worst = std::max(worst, track_cost(jt.translation, false) + track_cost(jt.rotation, true) + track_cost(jt.scale, false));
  }
  m.clip_recs.push_back({skeleton, track_base, c.duration, dense ? kInstanceDenseClip : 0u, kLoopOverhead + worst});
  m.clips.push_back(std::move(c));
  m.write_all_sets();
  return uint32_t(m.clips.size() - 1);
}

uint32_t Evaluator::add_mesh(uint32_t skeleton, const SkinnedMesh& input) {
  Impl& m = *impl_;
  if (ctx_.device_lost()) throw VulkanError("Evaluator", VK_ERROR_DEVICE_LOST, "device lost");
  if (skeleton >= m.skeletons.size()) throw Error("mesh '" + input.name + "'", "unknown skeleton id " + std::to_string(skeleton));
  const Skeleton& s = m.skeletons[skeleton];
  SkinnedMesh mesh = input;
  validate_mesh(mesh, s.joint_count());
  remap_mesh(mesh, m.skeleton_recs[skeleton].old_to_new);
  const bool normals = !mesh.normals.empty(), tangents = !mesh.tangents.empty();
  MeshRec rec{};
  rec.skeleton = skeleton;
  rec.vertex_count = uint32_t(mesh.vertex_count());
  rec.vertex_stride = 1 + normals + tangents;
  rec.attributes = (normals ? 1u : 0u) | (tangents ? 2u : 0u);
  rec.influence_groups = (mesh.influences_per_vertex + 3) / 4;
  rec.skin_count = uint32_t(mesh.skin_joints.size());
  rec.out_stride = rec.vertex_stride;
  if (rec.influence_groups > kMaxInfluenceGroups) {
    throw Error("mesh '" + input.name + "'", std::to_string(mesh.influences_per_vertex) + " influences per vertex; the GPU path supports " +
                                                 std::to_string(4 * kMaxInfluenceGroups));
  }
  rec.variant = Impl::skin_variant(rec.influence_groups, rec.attributes);
  m.ensure_skin_pipelines(rec.variant);

  auto& skin_joints = m.skin_joints;
  auto& inverse_binds = m.inverse_binds;
  auto& vertices = m.vertices;
  auto& influence_joints = m.influence_joints;
  auto& influence_weights = m.influence_weights;
  rec.skin_base = uint32_t(skin_joints.size());
  rec.vertex_base = uint32_t(vertices.size());
  rec.influence_base = uint32_t(influence_joints.size());
  m.append_assets([&] {
    for (size_t k = 0; k < mesh.skin_joints.size(); ++k) {
      skin_joints.push_back(uint32_t(mesh.skin_joints[k]));
      const glm::mat4 ib = k < mesh.inverse_bind.size() ? mesh.inverse_bind[k] : glm::mat4(1.0f);
      for (int c = 0; c < 4; ++c) inverse_binds.push_back(ib[c]);
    }
    const uint32_t slots = mesh.influences_per_vertex;
    for (size_t v = 0; v < mesh.vertex_count(); ++v) {
      vertices.push_back(glm::vec4(mesh.positions[v], 1.0f));
      if (normals) vertices.push_back(glm::vec4(mesh.normals[v], 0.0f));
      if (tangents) vertices.push_back(mesh.tangents[v]);
      for (uint32_t g = 0; g < rec.influence_groups; ++g) {
        glm::uvec4 j(0);
        glm::vec4 w(0.0f);
        for (uint32_t s4 = 0; s4 < 4; ++s4) {
          const uint32_t slot = g * 4 + s4;
          if (slot >= slots) break;
          j[s4] = mesh.joint_indices[v * slots + slot];
          w[s4] = mesh.weights[v * slots + slot];
        }
        influence_joints.push_back(j);
        influence_weights.push_back(w);
      }
    }
  });
  m.mesh_recs.push_back(rec);
  m.meshes.push_back(std::move(mesh));
  m.mesh_cursor.resize(m.meshes.size());
  m.write_all_sets();
  return uint32_t(m.meshes.size() - 1);
}

void Evaluator::reserve(uint32_t instances, uint64_t joints, uint64_t skin_joints, uint64_t vertices, bool tangents) {
  Impl& m = *impl_;
  const uint64_t slack = uint64_t(instances) * m.align;  // per-instance alignment padding
  const uint64_t totals[kFrameBufferCount] = {48 * joints + slack, 64 * joints + slack,
                                              16ull * kSkinmatTexels[1] * skin_joints + slack,
                                              (tangents ? 48 : 32) * vertices + slack};
  const Status s = m.ensure_capacity(std::max<uint32_t>(instances, 1), totals);
  if (!s.ok()) throw VulkanError("Evaluator::reserve", s.result == VK_SUCCESS ? VK_ERROR_OUT_OF_DEVICE_MEMORY : s.result, s.message());
}

Status Evaluator::evaluate(std::span<const Instance> instances, const FrameOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Impl& m = *impl_;
  m.frame_ok = false;
  if (ctx_.device_lost()) return fail(StatusCode::DeviceLost, UINT32_MAX, VK_ERROR_DEVICE_LOST);
  if (instances.empty()) return fail(StatusCode::EmptyBatch);
  if (instances.size() > UINT32_MAX / 2) return fail(StatusCode::BatchTooLarge);
  uint64_t totals[kFrameBufferCount];
  Status s = m.plan(instances, options, totals);
  if (!s.ok()) return s;
  s = m.ensure_capacity(uint32_t(instances.size()), totals);
  if (!s.ok()) return s;
  m.write_tables(instances, options);
  m.write_pass_sets();
  const auto recording = std::chrono::steady_clock::now();
  const VkResult r = m.record(options);
  if (r != VK_SUCCESS) return from_vk(r);
  const auto submitting = std::chrono::steady_clock::now();
  s = m.submit_and_wait();
  if (!s.ok()) return s;
  s = m.frame_status();
  if (!s.ok()) return s;
  const auto done = std::chrono::steady_clock::now();
  m.read_timings(timings_);
  const auto ms = [](auto from, auto to) { return std::chrono::duration<double, std::milli>(to - from).count(); };
  timings_.upload_ms = ms(start, recording);
  timings_.record_ms = ms(recording, submitting);
  timings_.submit_wait_ms = ms(submitting, done);
  timings_.wall_ms = ms(start, done);
  timings_.passes = uint32_t(m.passes.size());
  timings_.instances = uint32_t(instances.size());
  timings_.joints = 0;
  timings_.vertices = 0;
  for (size_t i = 0; i < instances.size(); ++i) {
    timings_.joints += m.placements[i].joints;
    timings_.vertices += m.placements[i].skinned ? m.placements[i].vertices : 0;
  }
  m.frame_instances = uint32_t(instances.size());
  m.frame_ok = true;
  return {};
}

OutputRange Evaluator::joint_world_range(uint32_t instance) const {
  const Impl& m = *impl_;
  if (!m.frame_ok || instance >= m.frame_instances) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const Placement& p = m.placements[instance];
  return {m.frame[kWorld].get(), p.offset[kWorld], 64ull * p.joints, 64, p.joints};
}

OutputRange Evaluator::vertex_range(uint32_t instance) const {
  const Impl& m = *impl_;
  if (!m.frame_ok || instance >= m.frame_instances) throw Error("instance " + std::to_string(instance), "not in the last successful frame");
  const Placement& p = m.placements[instance];
  if (!p.skinned) return {m.frame[kVertexOut].get(), 0, 0, 0, 0};
  return {m.frame[kVertexOut].get(), p.offset[kVertexOut], uint64_t(p.out_stride) * p.vertices, p.out_stride, p.vertices};
}

std::vector<glm::mat4> Evaluator::joint_world(uint32_t instance) const {
  const Impl& m = *impl_;
  const OutputRange range = joint_world_range(instance);
  std::vector<glm::mat4> gpu(range.count);
  vk::download(ctx_, m.frame[kWorld], range.offset, gpu.data(), range.size);
  const std::vector<int32_t>& old_to_new = m.skeleton_recs[m.placements[instance].skeleton].old_to_new;
  std::vector<glm::mat4> out(range.count);
  for (size_t j = 0; j < out.size(); ++j) out[j] = gpu[old_to_new[j]];
  return out;
}

SkinnedOutput Evaluator::skinned_vertices(uint32_t instance) const {
  const Impl& m = *impl_;
  const OutputRange range = vertex_range(instance);
  SkinnedOutput out;
  if (range.count == 0) return out;
  std::vector<glm::vec4> raw(range.size / 16);
  vk::download(ctx_, m.frame[kVertexOut], range.offset, raw.data(), range.size);
  const uint32_t stride = range.stride / 16;
  const bool normals = (m.placements[instance].attributes & 1u) != 0;
  const bool tangents = (m.placements[instance].attributes & 2u) != 0;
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

size_t Evaluator::skeleton_count() const { return impl_->skeletons.size(); }
size_t Evaluator::clip_count() const { return impl_->clips.size(); }
size_t Evaluator::mesh_count() const { return impl_->meshes.size(); }

const Skeleton& Evaluator::skeleton(uint32_t id) const {
  if (id >= impl_->skeletons.size()) throw Error("skeleton " + std::to_string(id), "unknown id");
  return impl_->skeletons[id];
}
const Clip& Evaluator::clip(uint32_t id) const {
  if (id >= impl_->clips.size()) throw Error("clip " + std::to_string(id), "unknown id");
  return impl_->clips[id];
}
const SkinnedMesh& Evaluator::mesh(uint32_t id) const {
  if (id >= impl_->meshes.size()) throw Error("mesh " + std::to_string(id), "unknown id");
  return impl_->meshes[id];
}
uint32_t Evaluator::clip_skeleton(uint32_t id) const {
  clip(id);
  return impl_->clip_recs[id].skeleton;
}
uint32_t Evaluator::mesh_skeleton(uint32_t id) const {
  mesh(id);
  return impl_->mesh_recs[id].skeleton;
}
const std::vector<int32_t>& Evaluator::joint_order(uint32_t id) const {
  skeleton(id);
  return impl_->skeleton_recs[id].old_to_new;
}

uint64_t Evaluator::device_memory_bytes() const { return impl_->asset_bytes() + impl_->frame_bytes(); }
uint64_t Evaluator::asset_upload_bytes() const { return impl_->uploaded_bytes; }

}  // namespace vkskin::gpu
