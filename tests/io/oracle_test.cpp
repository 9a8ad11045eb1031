// SPDX-License-Identifier: MIT
// Importer + CPU reference against the independent three.js oracle in data/oracle (see its README):
// node world matrices, skinned positions and normals of CesiumMan and RiggedFigure, and BVH joint
// positions of test_mocapbank.
#include "test_util.hpp"

#include "vkskin/cpu/reference.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

using namespace vkskin;
using namespace vkskin::io;
using namespace vkskin::io::test;

namespace {

std::filesystem::path oracle(const std::string& rel) { return std::filesystem::path(VKSKIN_ORACLE_DIR) / rel; }

nlohmann::json read_json(const std::filesystem::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

std::vector<float> read_floats(const std::filesystem::path& p) {
  const auto bytes = read_bytes(p);
  std::vector<float> f(bytes.size() / 4);
  std::memcpy(f.data(), bytes.data(), f.size() * 4);
  return f;
}

const float* record(const std::vector<float>& data, const nlohmann::json& r, size_t expected_count) {
  const size_t offset = r.at("offset").get<size_t>() / 4;
  const size_t count = r.at("count").get<size_t>();
  EXPECT_EQ(count, expected_count);
  EXPECT_LE(offset + count, data.size());
  return data.data() + offset;
}

void check_gltf_model(const std::string& name) {
  const auto manifest = read_json(oracle(name + "/manifest.json"));
  const auto data = read_floats(oracle(name + "/data.bin"));
  const Asset a = load_model(model_path(manifest.at("model").get<std::string>()));
  const size_t nodes = manifest.at("node_count").get<size_t>();
  ASSERT_EQ(a.node_count(), nodes);
  ASSERT_EQ(a.primitives.size(), manifest.at("skinned_primitives").size());
  const double diag = manifest.at("model_size_bbox_diag").get<double>();
  for (const auto& c : manifest.at("cases")) {
    const size_t anim = c.at("animation").get<size_t>();
    const double t = c.at("time").get<double>();
    SCOPED_TRACE(name + " animation " + std::to_string(anim) + " t=" + std::to_string(t));
    ASSERT_LT(anim, a.clips.size());
    const auto world = cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, &a.clips[anim], t, WrapMode::Clamp));
    const float* nw = record(data, c.at("node_world"), nodes * 16);
    double largest_t = 0.0;
    for (size_t n = 0; n < nodes; ++n)
      for (int r = 0; r < 3; ++r) largest_t = std::max(largest_t, std::abs(double(nw[n * 16 + 12 + size_t(r)])));
    double worst_node = 0.0;
    for (size_t n = 0; n < nodes; ++n) {
      const glm::dmat4& m = world[size_t(a.joint_of_node[n])];
      for (int k = 0; k < 16; ++k) worst_node = std::max(worst_node, std::abs(m[k / 4][k % 4] - double(nw[n * 16 + size_t(k)])));
    }
    // Limits are ~10x the errors achieved (float32 oracle): nodes 9.6e-7 x (1 + |translation|),
    // positions 4.2e-7 x bbox diagonal, normals 1.2e-6, BVH joints 3.1e-7 x bbox diagonal.
    EXPECT_LT(worst_node, 1e-5 * (1.0 + largest_t));
    for (size_t p = 0; p < a.primitives.size(); ++p) {
      const SkinnedMesh& mesh = a.meshes[a.primitives[p].mesh_index];
      const auto v = cpu::skin_linear_blend(mesh, cpu::skinning_matrices(mesh, world));
      const float* pos = record(data, c.at("positions")[p], mesh.vertex_count() * 3);
      double worst = 0.0;
      for (size_t i = 0; i < mesh.vertex_count(); ++i)
        for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(v.positions[i][k] - double(pos[i * 3 + size_t(k)])));
      EXPECT_LT(worst, 5e-6 * diag) << "primitive " << p;
      if (!mesh.normals.empty()) {
        const float* nrm = record(data, c.at("normals")[p], mesh.vertex_count() * 3);
        double worst_n = 0.0;
        for (size_t i = 0; i < mesh.vertex_count(); ++i)
          for (int k = 0; k < 3; ++k) worst_n = std::max(worst_n, std::abs(v.normals[i][k] - double(nrm[i * 3 + size_t(k)])));
        EXPECT_LT(worst_n, 1.5e-5) << "primitive " << p;
      }
    }
  }
}

}  // namespace

TEST(Oracle, CesiumMan) { check_gltf_model("CesiumMan"); }
TEST(Oracle, RiggedFigure) { check_gltf_model("RiggedFigure"); }

TEST(Oracle, BvhMocapbank) {
  const auto manifest = read_json(oracle("bvh/test_mocapbank/manifest.json"));
  const auto frames = read_floats(oracle("bvh/test_mocapbank/frames.bin"));
  const Asset a = load_model(model_path(manifest.at("file").get<std::string>()));
  const auto& joints = manifest.at("joints");
  // Oracle joint index (End Sites included) -> our file joint index.
  std::vector<int> ours;
  int next = 0;
  for (const auto& j : joints) ours.push_back(j.at("end_site").get<bool>() ? -1 : next++);
  ASSERT_EQ(size_t(next), a.node_count());
  for (size_t j = 0; j < joints.size(); ++j) {
    if (ours[j] >= 0) {
      EXPECT_EQ(a.skeleton.names[size_t(ours[j])], joints[j].at("name").get<std::string>());
    }
  }
  const size_t nj = joints.size();
  const size_t nframes = manifest.at("frames").get<size_t>();
  ASSERT_EQ(frames.size(), nframes * nj * 3);
  const double frame_time = manifest.at("frame_time").get<double>();
  const double tol = 3e-6 * manifest.at("check_vs_spec_reference").at("first_frame_bbox_diag").get<double>();
  auto check = [&](double t, const float* expected, const std::string& what) {
    const auto world = cpu::compose(a.skeleton, cpu::sample_clip(a.skeleton, &a.clips[0], t, WrapMode::Clamp));
    double worst = 0.0;
    for (size_t j = 0; j < nj; ++j) {
      if (ours[j] < 0) continue;
      const glm::dvec3 p(world[size_t(a.joint_of_node[size_t(ours[j])])][3]);
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(p[k] - double(expected[j * 3 + size_t(k)])));
    }
    EXPECT_LT(worst, tol) << what;
  };
  for (size_t f = 0; f < nframes; f += 7) check(double(f) * frame_time, &frames[f * nj * 3], "frame " + std::to_string(f));
  check(double(nframes - 1) * frame_time, &frames[(nframes - 1) * nj * 3], "last frame");
  for (const auto& s : manifest.at("samples")) {
    std::vector<float> pos = s.at("positions").get<std::vector<float>>();
    ASSERT_EQ(pos.size(), nj * 3);
    check(s.at("time").get<double>(), pos.data(), "sample t=" + std::to_string(s.at("time").get<double>()));
  }
}
