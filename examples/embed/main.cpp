// SPDX-License-Identifier: MIT
// vkskin embedded in another program: one pose of a model (a glTF/BVH file, or the built-in W1
// character) on the CPU reference and on the GPU evaluator, compared by SPEC 6's position rule.
#include <vkskin/cpu/reference.hpp>
#include <vkskin/gpu/conformance.hpp>
#include <vkskin/io/asset.hpp>
#include <vkskin/model/w1.hpp>
#include <vkskin/version.hpp>

#include <cstdio>
#include <vector>

int main(int argc, char** argv) try {
  using namespace vkskin;
  Character model = make_w1_character();
  if (argc > 1) {
    io::Asset asset = io::load_model(argv[1]);
    model = {asset.skeleton, asset.clips.at(0), asset.meshes.at(0)};
  }
  const double t = 0.5;  // seconds into the clip
  const cpu::LocalPose pose = cpu::sample_clip(model.skeleton, &model.clip, t, WrapMode::Clamp);
  const std::vector<glm::dmat4> world = cpu::compose(model.skeleton, pose);
  const cpu::SkinnedVertices cpu_out = cpu::skin_linear_blend(model.mesh, cpu::skinning_matrices(model.mesh, world));

  vk::Context ctx;  // the first GPU (VKSKIN_DEVICE picks another), validation as the build type says
  gpu::Evaluator evaluator(ctx);
  gpu::Instance instance{evaluator.add_skeleton(model.skeleton)};
  instance.clip = evaluator.add_clip(instance.skeleton, model.clip);
  instance.mesh = evaluator.add_mesh(instance.skeleton, model.mesh);
  instance.time = float(t);
  if (const gpu::Status status = evaluator.evaluate({&instance, 1}); !status) {
    std::fprintf(stderr, "error: evaluate: %s\n", gpu::describe(status).c_str());
    return 1;
  }
  const std::vector<glm::vec3> gpu_positions = evaluator.skinned_vertices(0).positions;

  gpu::QuantityError error;
  gpu::compare_vectors(error, cpu_out.positions, std::vector<glm::dvec3>(gpu_positions.begin(), gpu_positions.end()),
                       gpu::position_tolerance(model.mesh), 0);
  std::printf("vkskin %s on %s: %zu vertices, GPU vs CPU positions %s: %s\n", kVersion, ctx.device_name().c_str(),
              cpu_out.positions.size(), gpu::describe_max_mean(error).c_str(), error.pass() ? "pass" : "FAIL");
  return error.pass() ? 0 : 1;
} catch (const std::exception& e) {
  std::fprintf(stderr, "error: %s\n", e.what());
  return 1;
}
