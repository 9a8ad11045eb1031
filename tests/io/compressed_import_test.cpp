// End to end: io::load_gltf on each file of tests/io/compressed against the uncompressed original
// in data/models. NOT in CMake yet: it needs the importer to call the decoders of
// io/gltf_compression.hpp (EXT_meshopt_compression, KHR_mesh_quantization,
// KHR_draco_mesh_compression); add it to vkskin_io_tests (with VKSKIN_COMPRESSED_DIR defined as
// in vkskin_compression_tests) once that is merged.
//
// What is compared, and why not more:
//  - Draco files keep the node graph and the animation data byte for byte, so the node count and
//    every clip's name, duration and key count must be equal. gltfpack adds a node (the
//    dequantization node) and removes constant tracks and unnamed leaf nodes, so for its files:
//    every named joint of the original skeleton exists under the same name, clips have the same
//    names and durations within one 30 Hz resampling step.
//  - Skinned positions (cpu reference: sample_clip, compose, skinning_matrices,
//    skin_linear_blend) at times k/30 s (gltfpack's resampling grid, where its keys sit on the
//    original curves). Vertex order changes, so each compressed vertex is paired with the
//    nearest original vertex at t=0 of the first clip and the pair must stay within the
//    tolerance at every time: half a quantization step of the positions (scaled by the largest
//    original's joint-matrix scale, since skinning scales the error too), plus for gltfpack files the
//    animation quantization (16-bit rotations, -ar 16; 16-bit translations) at 1e-3 of the
//    model's extent.
#include "cpu/reference.hpp"
#include "io/asset.hpp"
#include "model/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace {

using namespace vkskin;

const std::filesystem::path kCompressedDir = std::filesystem::path(VKSKIN_COMPRESSED_DIR);
const std::filesystem::path kModelsDir = std::filesystem::path(VKSKIN_MODELS_DIR);

enum class Tool { Gltfpack, Draco };

struct Case {
  const char* file;
  const char* original;
  Tool tool;
  // Position quantization: bits over the largest bounding-box extent (0: float positions).
  int position_bits;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.file; }

// Skinned positions of mesh m at time t of clip (nullptr: rest pose).
std::vector<glm::dvec3> skinned(const io::Asset& a, size_t m, const Clip* clip, double t) {
  const cpu::LocalPose pose = clip ? cpu::sample_clip(a.skeleton, clip, t, WrapMode::Clamp) : cpu::rest_pose(a.skeleton);
  const std::vector<glm::dmat4> world = cpu::compose(a.skeleton, pose);
  const std::vector<glm::dmat4> jm = cpu::skinning_matrices(a.meshes[m], world);
  return cpu::skin_linear_blend(a.meshes[m], jm).positions;
}

double max_joint_scale(const io::Asset& a, size_t m, const Clip* clip, double t) {
  const cpu::LocalPose pose = clip ? cpu::sample_clip(a.skeleton, clip, t, WrapMode::Clamp) : cpu::rest_pose(a.skeleton);
  double s = 1;
  for (const glm::dmat4& j : cpu::skinning_matrices(a.meshes[m], cpu::compose(a.skeleton, pose)))
    for (int c = 0; c < 3; ++c) s = std::max(s, glm::length(glm::dvec3(j[c])));
  return s;
}

// The compressed file's counterpart of the original's clip k: by name when the name is unique
// in both files, else by position (unnamed clips).
const Clip* counterpart(const io::Asset& comp, const io::Asset& orig, size_t k) {
  auto named = [](const io::Asset& a, const std::string& n) {
    const Clip* found = nullptr;
    for (const Clip& c : a.clips) {
      if (c.name != n) continue;
      if (found) return static_cast<const Clip*>(nullptr);
      found = &c;
    }
    return found;
  };
  const std::string& n = orig.clips[k].name;
  if (!n.empty() && named(orig, n)) return named(comp, n);
  return k < comp.clips.size() ? &comp.clips[k] : nullptr;
}

class CompressedImport : public ::testing::TestWithParam<Case> {};

TEST_P(CompressedImport, MatchesOriginal) {
  const Case& c = GetParam();
  io::Asset orig, comp;
  ASSERT_NO_THROW(orig = io::load_gltf(kModelsDir / c.original));
  try {
    comp = io::load_gltf(kCompressedDir / c.file);
  } catch (const Error& e) {
    FAIL() << e.what();
  }

  // Structure.
  if (c.tool == Tool::Draco) {
    EXPECT_EQ(comp.node_count(), orig.node_count());
  } else {
    const std::set<std::string> names(comp.skeleton.names.begin(), comp.skeleton.names.end());
    for (const std::string& n : orig.skeleton.names)
      if (!n.empty()) {
        EXPECT_TRUE(names.count(n)) << "joint \"" << n << "\" lost";
      }
  }
  ASSERT_EQ(comp.clips.size(), orig.clips.size());
  for (size_t k = 0; k < orig.clips.size(); ++k) {
    const Clip* cc = counterpart(comp, orig, k);
    ASSERT_NE(cc, nullptr) << "clip \"" << orig.clips[k].name << "\"";
    EXPECT_NEAR(cc->duration, orig.clips[k].duration, c.tool == Tool::Draco ? 0.0 : 1.0 / 30 + 1e-6);
    if (c.tool == Tool::Draco) {
      EXPECT_EQ(cc->key_count(), orig.clips[k].key_count());
    }
  }
  ASSERT_EQ(comp.meshes.size(), orig.meshes.size());

  for (size_t m = 0; m < orig.meshes.size(); ++m) {
    SCOPED_TRACE("mesh " + std::to_string(m));
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::vec3& p : orig.meshes[m].positions) lo = glm::min(lo, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    const double step = c.position_bits ? extent / ((1 << c.position_bits) - 1) : 0.0;
    const double anim = c.tool == Tool::Gltfpack ? 1e-3 * extent : 0.0;
    const double fp = 1e-6 * std::max(1.0, extent);

    // Pair each compressed vertex with its nearest original one at the start of the first clip
    // (not the rest pose: gltfpack may move a constant track's value into the node).
    ASSERT_FALSE(orig.clips.empty());
    const Clip* first_o = &orig.clips[0];
    const Clip* first_c = counterpart(comp, orig, 0);
    ASSERT_NE(first_c, nullptr);
    const std::vector<glm::dvec3> start_o = skinned(orig, m, first_o, 0);
    const std::vector<glm::dvec3> start_c = skinned(comp, m, first_c, 0);
    std::vector<size_t> pair(start_c.size());
    double worst_start = 0;
    // The quantization error lives in mesh space; the original's joint matrices carry it to the
    // world (the compressed file's also hold gltfpack's dequantization scale).
    const double start_tol = std::sqrt(3.0) * 0.5 * step * max_joint_scale(orig, m, first_o, 0) + anim + fp;
    for (size_t i = 0; i < start_c.size(); ++i) {
      double best = INFINITY;
      for (size_t k = 0; k < start_o.size(); ++k) {
        const double d = glm::length(start_c[i] - start_o[k]);
        if (d < best) best = d, pair[i] = k;
      }
      worst_start = std::max(worst_start, best);
      ASSERT_LE(best, start_tol) << "compressed vertex " << i << " has no original vertex nearby at t=0";
    }

    for (size_t k = 0; k < orig.clips.size(); ++k) {
      const Clip& oc = orig.clips[k];
      const Clip* cc = counterpart(comp, orig, k);
      ASSERT_NE(cc, nullptr);
      double worst = 0;
      for (int f = 0; f / 30.0 <= oc.duration; f += 7) {
        const double t = f / 30.0;
        const std::vector<glm::dvec3> po = skinned(orig, m, &oc, t);
        const std::vector<glm::dvec3> pc = skinned(comp, m, cc, t);
        const double tol = std::sqrt(3.0) * 0.5 * step * max_joint_scale(orig, m, &oc, t) + anim + fp;
        for (size_t i = 0; i < pc.size(); ++i) {
          const double d = glm::length(pc[i] - po[pair[i]]);
          worst = std::max(worst, d);
          ASSERT_LE(d, tol) << "clip \"" << oc.name << "\" t=" << t << " vertex " << i;
        }
      }
      std::printf("%s clip \"%s\": max skinned distance %.3g (pairing %.3g; step %.3g, extent %.3g)\n", c.file,
                  oc.name.c_str(), worst, worst_start, step, extent);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Files, CompressedImport,
                         ::testing::Values(Case{"RiggedFigure_meshopt.glb", "RiggedFigure.glb", Tool::Gltfpack, 14},
                                           Case{"RiggedFigure_meshopt_cc.glb", "RiggedFigure.glb", Tool::Gltfpack, 14},
                                           Case{"CesiumMan_meshopt_cc.glb", "CesiumMan.glb", Tool::Gltfpack, 14},
                                           Case{"Fox_meshopt.glb", "Fox.glb", Tool::Gltfpack, 14},
                                           Case{"RiggedFigure_meshopt_noq.glb", "RiggedFigure.glb", Tool::Gltfpack, 0},
                                           Case{"SimpleSkin_meshopt_noq.glb", "SimpleSkin.glb", Tool::Gltfpack, 0},
                                           Case{"RiggedFigure_draco.glb", "RiggedFigure.glb", Tool::Draco, 11},
                                           Case{"CesiumMan_draco.glb", "CesiumMan.glb", Tool::Draco, 11},
                                           Case{"Fox_draco.glb", "Fox.glb", Tool::Draco, 11},
                                           Case{"SimpleSkin_draco.glb", "SimpleSkin.glb", Tool::Draco, 11}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
