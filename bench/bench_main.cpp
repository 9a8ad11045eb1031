// SPDX-License-Identifier: MIT
// Per-stage benchmarks (Google Benchmark): the CPU reference's sample, compose and linear blend
// skinning on a few W1 instances, and on the Vulkan device the W1 frame, the W2 pose-only frame,
// W1's skin stage alone and the conventional baseline skin kernel.
//
// Every benchmark uses manual time: the CPU ones time their work with steady_clock, the GPU ones
// report GPU timestamps (FrameTimings, BaselineSkinner::run), so a counter "joints/s" or
// "vertices/s" is the items processed divided by the reported time, never by the host's CPU time.
// The GPU objects are created on the first GPU benchmark only (a CPU-only filter needs no device).
#include "vkskin/cpu/reference.hpp"
#include "vkskin/gpu/baseline_skinner.hpp"
#include "vkskin/gpu/evaluator.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/w1.hpp"
#include "vkskin/vk/context.hpp"

#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vkskin {
namespace {

constexpr uint32_t kW1Instances = 1024, kW2Instances = 10000;

using Clock = std::chrono::steady_clock;

// Counts the items and the seconds a benchmark reported, and turns them into a rate counter.
class Rate {
 public:
  void add(double items, double seconds) {
    items_ += items;
    seconds_ += seconds;
  }
  void report(benchmark::State& state, const char* name) const {
    state.counters[name] = benchmark::Counter(seconds_ > 0.0 ? items_ / seconds_ : 0.0);
  }

 private:
  double items_ = 0.0, seconds_ = 0.0;
};

// W1's character, the time rule and the grid, shared by every benchmark.
struct W1Data {
  Character character = make_w1_character();
  double time(uint32_t instance, uint32_t frame) const {
    return w1_instance_time(instance, frame, character.clip.duration);
  }
};

void cpu_sample(benchmark::State& state, const W1Data& w1) {
  const uint32_t instances = uint32_t(state.range(0));
  Rate joints;
  uint32_t frame = 0;
  for (auto _ : state) {
    const auto start = Clock::now();
    for (uint32_t i = 0; i < instances; ++i) {
      cpu::LocalPose pose = cpu::sample_clip(w1.character.skeleton, &w1.character.clip, w1.time(i, frame), WrapMode::Clamp);
      benchmark::DoNotOptimize(pose);
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    state.SetIterationTime(seconds);
    joints.add(double(instances) * double(w1.character.skeleton.joint_count()), seconds);
    ++frame;
  }
  joints.report(state, "joints/s");
}

void cpu_compose(benchmark::State& state, const W1Data& w1) {
  const uint32_t instances = uint32_t(state.range(0));
  std::vector<cpu::LocalPose> poses;
  for (uint32_t i = 0; i < instances; ++i) {
    poses.push_back(cpu::sample_clip(w1.character.skeleton, &w1.character.clip, w1.time(i, 0), WrapMode::Clamp));
  }
  Rate joints;
  for (auto _ : state) {
    const auto start = Clock::now();
    for (uint32_t i = 0; i < instances; ++i) {
      auto world = cpu::compose(w1.character.skeleton, poses[i], glm::dmat4(w1_instance_world(i, kW1Instances)));
      benchmark::DoNotOptimize(world);
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    state.SetIterationTime(seconds);
    joints.add(double(instances) * double(w1.character.skeleton.joint_count()), seconds);
  }
  joints.report(state, "joints/s");
}

void cpu_skin(benchmark::State& state, const W1Data& w1) {
  const uint32_t instances = uint32_t(state.range(0));
  const SkinnedMesh& mesh = w1.character.mesh;
  std::vector<std::vector<glm::dmat4>> palettes;
  for (uint32_t i = 0; i < instances; ++i) {
    const cpu::LocalPose pose = cpu::sample_clip(w1.character.skeleton, &w1.character.clip, w1.time(i, 0), WrapMode::Clamp);
    palettes.push_back(cpu::skinning_matrices(
        mesh, cpu::compose(w1.character.skeleton, pose, glm::dmat4(w1_instance_world(i, kW1Instances)))));
  }
  Rate vertices;
  for (auto _ : state) {
    const auto start = Clock::now();
    for (uint32_t i = 0; i < instances; ++i) {
      cpu::SkinnedVertices out = cpu::skin_linear_blend(mesh, palettes[i]);
      benchmark::DoNotOptimize(out);
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
    state.SetIterationTime(seconds);
    vertices.add(double(instances) * double(mesh.vertex_count()), seconds);
  }
  vertices.report(state, "vertices/s");
}

// The device, one evaluator with W1 uploaded, the W1 and W2 batches and the baseline skinner.
class GpuState {
 public:
  explicit GpuState(const W1Data& w1) : w1_(w1) {}

  // Creates everything on first use; false (with the benchmark skipped) when there is no device.
  bool ready(benchmark::State& state) {
    if (!failure_.empty()) {
      state.SkipWithError(failure_.c_str());
      return false;
    }
    if (evaluator_) return true;
    try {
      context_ = std::make_unique<vk::Context>();
      evaluator_ = std::make_unique<gpu::Evaluator>(*context_);
      skeleton_ = evaluator_->add_skeleton(w1_.character.skeleton);
      clip_ = evaluator_->add_clip(skeleton_, w1_.character.clip);
      mesh_ = evaluator_->add_mesh(skeleton_, w1_.character.mesh);
      w1_batch_ = batch(kW1Instances, mesh_);
      w2_batch_ = batch(kW2Instances, kNoMesh);
      // Grow the frame buffers for both batches now, not inside a timed frame.
      evaluate(w2_batch_, false);
      evaluate(w1_batch_, true);
      std::vector<glm::mat4> palettes;
      for (uint32_t i = 0; i < kW1Instances; ++i) {
        const cpu::LocalPose pose =
            cpu::sample_clip(w1_.character.skeleton, &w1_.character.clip, w1_.time(i, 0), WrapMode::Clamp);
        const auto world = cpu::compose(w1_.character.skeleton, pose, glm::dmat4(w1_instance_world(i, kW1Instances)));
        for (const glm::dmat4& m : cpu::skinning_matrices(w1_.character.mesh, world)) palettes.push_back(glm::mat4(m));
      }
      baseline_ = std::make_unique<gpu::BaselineSkinner>(*context_, w1_.character.mesh);
      baseline_->set_palettes(palettes, kW1Instances);
      baseline_->run();  // lavapipe compiles the shader at the first dispatch
    } catch (const std::exception& e) {
      failure_ = std::string("no usable Vulkan device: ") + e.what();
      evaluator_.reset();
      state.SkipWithError(failure_.c_str());
      return false;
    }
    return true;
  }

  // One frame at the next frame index of the time rule; throws on failure.
  const gpu::FrameTimings& next_frame(bool w1) {
    std::vector<gpu::Instance>& b = w1 ? w1_batch_ : w2_batch_;
    ++frame_;
    for (uint32_t i = 0; i < b.size(); ++i) b[i].time = float(w1_.time(i, frame_));
    return evaluate(b, w1);
  }

  gpu::BaselineSkinner& baseline() { return *baseline_; }
  double joints_per_instance() const { return double(w1_.character.skeleton.joint_count()); }
  double vertices_per_instance() const { return double(w1_.character.mesh.vertex_count()); }

 private:
  std::vector<gpu::Instance> batch(uint32_t instances, MeshId mesh) const {
    std::vector<gpu::Instance> b(instances);
    for (uint32_t i = 0; i < instances; ++i) {
      b[i].skeleton = skeleton_;
      b[i].clip = clip_;
      b[i].mesh = mesh;
      b[i].time = float(w1_.time(i, 0));
      b[i].world = w1_instance_world(i, instances);
    }
    return b;
  }
  const gpu::FrameTimings& evaluate(const std::vector<gpu::Instance>& b, bool skin) {
    gpu::FrameOptions options;
    options.skin_vertices = skin;
    const gpu::Status status = evaluator_->evaluate(b, options);
    if (!status) throw Error("gpu frame", gpu::describe(status));
    return evaluator_->timings();
  }

  const W1Data& w1_;
  std::string failure_;
  std::unique_ptr<vk::Context> context_;
  std::unique_ptr<gpu::Evaluator> evaluator_;
  std::unique_ptr<gpu::BaselineSkinner> baseline_;
  SkeletonId skeleton_;
  ClipId clip_;
  MeshId mesh_;
  uint32_t frame_ = 0;
  std::vector<gpu::Instance> w1_batch_, w2_batch_;
};

enum class GpuCase { W1Frame, W2PoseFrame, W1SkinStage, BaselineSkin };

void gpu_bench(benchmark::State& state, GpuState& gpu, GpuCase what) {
  if (!gpu.ready(state)) return;
  const double instances = what == GpuCase::W2PoseFrame ? kW2Instances : kW1Instances;
  const double joints = instances * gpu.joints_per_instance();
  const double vertices = what == GpuCase::W2PoseFrame ? 0.0 : instances * gpu.vertices_per_instance();
  Rate joint_rate, vertex_rate;
  for (auto _ : state) {
    double ms = 0.0;
    switch (what) {
      case GpuCase::W1Frame: ms = gpu.next_frame(true).gpu_total_ms; break;
      case GpuCase::W2PoseFrame: ms = gpu.next_frame(false).gpu_total_ms; break;
      case GpuCase::W1SkinStage: ms = gpu.next_frame(true).skin_ms; break;
      case GpuCase::BaselineSkin: ms = gpu.baseline().run(); break;
    }
    state.SetIterationTime(ms * 1e-3);
    joint_rate.add(joints, ms * 1e-3);
    vertex_rate.add(vertices, ms * 1e-3);
  }
  if (what == GpuCase::W1Frame || what == GpuCase::W2PoseFrame) joint_rate.report(state, "joints/s");
  if (what != GpuCase::W2PoseFrame) vertex_rate.report(state, "vertices/s");
}

}  // namespace
}  // namespace vkskin

int main(int argc, char** argv) {
  using namespace vkskin;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  const W1Data w1;
  GpuState gpu(w1);

  // Small instance counts: the CPU reference is plain double-precision code, one thread.
  benchmark::RegisterBenchmark("CpuReference/Sample", cpu_sample, std::cref(w1))->Arg(1)->Arg(32)->UseManualTime();
  benchmark::RegisterBenchmark("CpuReference/Compose", cpu_compose, std::cref(w1))->Arg(1)->Arg(32)->UseManualTime();
  benchmark::RegisterBenchmark("CpuReference/SkinLinearBlend", cpu_skin, std::cref(w1))
      ->Arg(1)->Arg(8)->UseManualTime()->Unit(benchmark::kMillisecond);
  const struct {
    const char* name;
    GpuCase what;
  } gpu_cases[] = {{"Gpu/W1Frame", GpuCase::W1Frame},
                   {"Gpu/W2PoseFrame", GpuCase::W2PoseFrame},
                   {"Gpu/W1SkinStage", GpuCase::W1SkinStage},
                   {"Gpu/BaselineSkin", GpuCase::BaselineSkin}};
  for (const auto& c : gpu_cases) {
    benchmark::RegisterBenchmark(c.name, gpu_bench, std::ref(gpu), c.what)->UseManualTime()->Unit(benchmark::kMillisecond);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
