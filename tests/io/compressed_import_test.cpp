// SPDX-License-Identifier: MIT
// End to end: io::load_gltf on each file of tests/io/compressed against the uncompressed original
// in data/models, through the decoders of io/gltf_compression.hpp (EXT_meshopt_compression,
// KHR_mesh_quantization, KHR_draco_mesh_compression).
//
// What is compared, and why not more:
//  - Draco files keep the node graph and the animation data byte for byte, so the node count and
//    every clip's name, duration and key count must be equal. gltfpack adds a node (the
//    dequantization node) and removes constant tracks and unnamed leaf nodes, so for its files:
//    every named joint of the original skeleton exists under the same name, clips have the same
//    names and durations within one 30 Hz resampling step.
//  - Skinned positions (cpu reference: sample_clip, compose, skinning_matrices,
//    skin_linear_blend) at times start + k/30 s, start being the clip's first key time
//    (gltfpack's resampling grid, where its keys sit on the original curves; CesiumMan starts at
//    1/24 s). Vertex order changes, so each compressed vertex is paired with the nearest original
//    vertex at the start of the first clip, and the pair must stay within a per-vertex bound at
//    every time, derived from the tools' documented error sources (see `bounds` below): position
//    quantization, 8-bit weights, and for gltfpack its animation resampling, constant-track
//    collapsing and key quantization. Normals are not compared.
#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/model/error.hpp"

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
  // Largest | |q| - 1 | of the original's rotation keys, a property of the source file
  // (SimpleSkin stores 0.383/0.924 and 0.707/0.707: 2.32e-4; the others are unit to float
  // rounding, < 1e-6). vkskin normalizes keys on import, gltfpack interpolates them as stored.
  double key_length_error = 1e-6;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.file; }

// Skinned positions of mesh m at time t of clip (nullptr: rest pose).
std::vector<glm::dvec3> skinned(const io::Asset& a, size_t m, const Clip* clip, double t) {
  const cpu::LocalPose pose = clip ? cpu::sample_clip(a.skeleton, clip, t, WrapMode::Clamp) : cpu::rest_pose(a.skeleton);
  const std::vector<glm::dmat4> world = cpu::compose(a.skeleton, pose);
  const std::vector<glm::dmat4> jm = cpu::skinning_matrices(a.meshes[m], world);
  return cpu::skin_linear_blend(a.meshes[m], jm).positions;
}

// Largest singular value of a 3x3 matrix (power iteration on J^T J): the most J can stretch an
// error vector.
double spectral_norm(const glm::dmat3& j) {
  const glm::dmat3 g = glm::transpose(j) * j;
  glm::dvec3 v(0.577, 0.578, 0.579);
  double l = 0;
  for (int k = 0; k < 64; ++k) {
    const glm::dvec3 w = g * v;
    l = glm::length(w);
    if (l == 0) return 0;
    v = w / l;
  }
  return std::sqrt(l);
}

// gltfpack's resampling grid of a clip: start + i / 30 s, start being the clip's first key time
// (gltfpack processAnimation: frames = 1 + int((max - min) * 30 + 0.8)).
double clip_start(const Clip& c) {
  double t0 = INFINITY;
  for (const JointTracks& j : c.joints) {
    if (!j.translation.empty()) t0 = std::min(t0, double(j.translation.times[0]));
    if (!j.rotation.empty()) t0 = std::min(t0, double(j.rotation.times[0]));
    if (!j.scale.empty()) t0 = std::min(t0, double(j.scale.times[0]));
  }
  return std::isfinite(t0) ? std::min(t0, double(c.duration)) : 0.0;
}

// gltfpack's linear rotation resampling (its interpolateLinear): not slerp but "onlerp", nlerp
// with a corrected parameter (https://zeux.io/2015/07/23/approximating-slerp/).
glm::dquat onlerp(const glm::dquat& l, const glm::dquat& r, double t) {
  const double ca = glm::dot(l, r), d = std::abs(ca);
  const double A = 1.0904 + d * (-3.2452 + d * (3.55645 - d * 1.43519));
  const double B = 0.848013 + d * (-1.06021 + d * 0.215638);
  const double k = A * (t - 0.5) * (t - 0.5) + B;
  const double ot = t + t * (t - 0.5) * (t - 1) * k;
  const glm::dquat q = l * (1 - ot) + r * (ca > 0 ? ot : -ot);
  return q / std::sqrt(glm::dot(q, q));
}

// Rotation angle between two unit quaternions.
double angle(const glm::dquat& a, const glm::dquat& b) { return 2 * std::acos(std::min(1.0, std::abs(glm::dot(a, b)))); }

// A priori animation error of one joint's local transform in a gltfpack file, from the original
// data and gltfpack's rules (processAnimation): every track is resampled at 30 Hz; one whose
// samples all lie within getDeltaTolerance (1e-3) of the first sample is replaced by that sample,
// and dropped when that sample also lies within 1e-3 of the node's rest value; the error of such a
// track is the largest deviation of the samples from the value kept. Other tracks keep every
// sample: linear rotations resampled with onlerp (its deviation from slerp at the samples),
// then quantized (-ar 16: snorm16 quaternions); translations and scales are floats with 16-bit
// mantissas (-at 16 / -as 16). Step tracks are copied, cubic ones use glTF's Hermite-then-normalize
// as vkskin does, so only linear rotations pick up a resampling error. Lerping keys of lengths 1 + e_a and 1 + e_b moves the lerp
// parameter s by s(1 - s)(e_b - e_a) <= 2 eps / 4, i.e. the rotation by angle(a, b) * eps / 2.
struct JointAnimError {
  double angle = 0;        // rotation error, radians
  double translation = 0;  // |delta t| in the parent's frame
  double scale = 0;        // relative scale error
};
constexpr double kPackTol = 1e-3;          // gltfpack getDeltaTolerance (every path)
constexpr double kRotQuant = 2.0 / 32767;  // angle = 2|dq|, |dq| <= sqrt(4) * 0.5 / 32767 (snorm16)
constexpr double kMantissa = 1.0 / 131072;  // meshopt_quantizeFloat(v, 16): half an ulp, 2^-(16+1) |v|

std::vector<JointAnimError> pack_errors(const Skeleton& s, const Clip& c, double eps) {
  const double t0 = clip_start(c);
  const int frames = 1 + int((double(c.duration) - t0) * 30 + 0.8);
  std::vector<double> grid(static_cast<size_t>(frames));
  for (int i = 0; i < frames; ++i) grid[size_t(i)] = t0 + i / 30.0;
  std::vector<JointAnimError> e(s.joint_count());
  for (size_t j = 0; j < s.joint_count() && j < c.joints.size(); ++j) {
    const JointTracks& jt = c.joints[j];
    // gltfpack's getDelta: translation max |component|, rotation acos|dot|, scale max |ratio - 1|.
    if (!jt.rotation.empty()) {
      std::vector<glm::dquat> q;
      for (double t : grid) q.push_back(cpu::sample_track(jt.rotation, t));
      auto half = [](const glm::dquat& a, const glm::dquat& b) { return angle(a, b) / 2; };
      const bool constant = std::all_of(q.begin(), q.end(), [&](const glm::dquat& x) { return half(x, q[0]) <= kPackTol; });
      const glm::dquat rest = glm::normalize(glm::dquat(s.rest[j].rotation));
      const glm::dquat kept = constant && half(q[0], rest) <= kPackTol ? rest : q[0];
      double dev = 0;
      for (size_t i = 0; i < q.size(); ++i) {
        if (constant) {
          dev = std::max(dev, angle(q[i], kept));
        } else if (jt.rotation.interpolation == Interpolation::Linear && jt.rotation.key_count() > 1) {
          // The segment gltfpack interpolates on (clamped outside the keys, as sample_track).
          const auto& times = jt.rotation.times;
          const double t = std::clamp(grid[i], double(times[0]), double(times[times.size() - 1]));
          size_t k = 0;
          while (k + 2 < times.size() && double(times[k + 1]) <= t) ++k;
          const double u = std::clamp((t - times[k]) / (double(times[k + 1]) - times[k]), 0.0, 1.0);
          const glm::dquat a = glm::normalize(glm::dquat(jt.rotation.values[k]));
          const glm::dquat b = glm::normalize(glm::dquat(jt.rotation.values[k + 1]));
          dev = std::max(dev, angle(onlerp(a, b, u), q[i]) + angle(a, b) * eps / 2);
        }
      }
      e[j].angle = dev + kRotQuant;
    }
    if (!jt.translation.empty()) {
      std::vector<glm::dvec3> v;
      double mag = 0;
      for (double t : grid) v.push_back(cpu::sample_track(jt.translation, t)), mag = std::max(mag, glm::length(v.back()));
      auto delta = [](const glm::dvec3& a, const glm::dvec3& b) { const glm::dvec3 d = glm::abs(a - b); return std::max({d.x, d.y, d.z}); };
      const bool constant = std::all_of(v.begin(), v.end(), [&](const glm::dvec3& x) { return delta(x, v[0]) <= kPackTol; });
      const glm::dvec3 rest(s.rest[j].translation);
      const glm::dvec3 kept = constant && delta(v[0], rest) <= kPackTol ? rest : v[0];
      double dev = 0;
      if (constant)
        for (const glm::dvec3& x : v) dev = std::max(dev, glm::length(x - kept));
      e[j].translation = dev + kMantissa * mag;
    }
    if (!jt.scale.empty()) {
      std::vector<glm::dvec3> v;
      for (double t : grid) v.push_back(cpu::sample_track(jt.scale, t));
      auto delta = [](const glm::dvec3& a, const glm::dvec3& b) { const glm::dvec3 d = glm::abs(a / b - 1.0); return std::max({d.x, d.y, d.z}); };
      const bool constant = std::all_of(v.begin(), v.end(), [&](const glm::dvec3& x) { return delta(x, v[0]) <= kPackTol; });
      const glm::dvec3 rest(s.rest[j].scale);
      const glm::dvec3 kept = constant && delta(v[0], rest) <= kPackTol ? rest : v[0];
      double dev = 0;
      if (constant)
        for (const glm::dvec3& x : v) dev = std::max(dev, delta(x, kept));
      e[j].scale = dev + kMantissa;
    }
  }
  return e;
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
    const SkinnedMesh& mo = orig.meshes[m];
    const SkinnedMesh& mc = comp.meshes[m];
    glm::dvec3 lo(INFINITY), hi(-INFINITY);
    for (const glm::vec3& p : mo.positions) lo = glm::min(lo, glm::dvec3(p)), hi = glm::max(hi, glm::dvec3(p));
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
    const double step = c.position_bits ? extent / ((1 << c.position_bits) - 1) : 0.0;
    const double fp = 1e-6 * std::max(1.0, extent);

    // The compressed skin's joints as the original's skin slots: by node name, unnamed joints by
    // slot (both tools keep the skin's joint order).
    std::vector<size_t> slot(mc.skin_joints.size());
    for (size_t k = 0; k < mc.skin_joints.size(); ++k) {
      const std::string& n = comp.skeleton.names[size_t(mc.skin_joints[k])];
      size_t found = SIZE_MAX;
      for (size_t q = 0; q < mo.skin_joints.size(); ++q)
        if (orig.skeleton.names[size_t(mo.skin_joints[q])] == n) found = found == SIZE_MAX ? q : SIZE_MAX - 1;
      if (n.empty() || found >= SIZE_MAX - 1) found = k < mo.skin_joints.size() ? k : SIZE_MAX;
      ASSERT_LT(found, mo.skin_joints.size()) << "skin joint " << k << " \"" << n << "\" has no counterpart";
      slot[k] = found;
    }

    // Error bound of compressed vertex i against original vertex k at time t of clip oc, a sum of
    // the independent sources (first order):
    //  - positions: |dp| <= sqrt(3)/2 step (half a step per component), carried to the world by
    //    the influences' joint matrices: sqrt(3)/2 * step * max_j |J_j|_2;
    //  - weights, 8 bits in both tools, rounding error |e_j| <= h = 0.5/255 for n influences, D the
    //    largest distance between two influences' J_j p: draco_transcoder rounds and validate_mesh
    //    renormalizes, x_c - x_o = sum_j e_j (J_j p - x_o) / R with R >= 1 - n h; gltfpack rounds all
    //    but the largest weight L, which takes the rest: sum_{j != L} e_j (J_j p - J_L p) <= (n - 1) h D;
    //    both <= n h / (1 - n h) * D, plus |sum w_c - sum w_o| * |x_o| for a sum left unnormalized;
    //  - animation (gltfpack): first order over each influence's joint chain, sum over ancestors
    //    a of (angle_a + scale_a) |x - o_a| + |W_parent(a)|_2 translation_a (pack_errors);
    //  - float32 rounding: 1e-6 of the extent.
    const bool pack = c.tool == Tool::Gltfpack;
    constexpr double h = 0.5 / 255;
    auto bounds = [&](const Clip& oc, double t, const std::vector<JointAnimError>& ae,
                      const std::vector<size_t>& pair) {
      const std::vector<glm::dmat4> world =
          cpu::compose(orig.skeleton, cpu::sample_clip(orig.skeleton, &oc, t, WrapMode::Clamp));
      const std::vector<glm::dmat4> jm = cpu::skinning_matrices(mo, world);
      std::vector<double> out(pair.size());
      for (size_t i = 0; i < pair.size(); ++i) {
        const size_t k = pair[i];
        const glm::dvec4 p(glm::dvec3(mo.positions[k]), 1.0);
        std::vector<size_t> infl;
        double wo = 0, wc = 0;
        glm::dvec3 xo(0.0);
        for (size_t s = 0; s < mo.influences_per_vertex; ++s) {
          const size_t at = k * mo.influences_per_vertex + s;
          if (mo.weights[at] == 0) continue;
          infl.push_back(mo.joint_indices[at]);
          wo += mo.weights[at];
          xo += double(mo.weights[at]) * glm::dvec3(jm[mo.joint_indices[at]] * p);
        }
        for (size_t s = 0; s < mc.influences_per_vertex; ++s) {
          const size_t at = i * mc.influences_per_vertex + s;
          if (mc.weights[at] == 0) continue;
          infl.push_back(slot[mc.joint_indices[at]]);
          wc += mc.weights[at];
        }
        std::sort(infl.begin(), infl.end());
        infl.erase(std::unique(infl.begin(), infl.end()), infl.end());
        const double n = double(infl.size());
        double scale = 0, spread = 0, anim = 0;
        for (size_t q : infl) {
          const glm::dvec3 xq(jm[q] * p);
          scale = std::max(scale, spectral_norm(glm::dmat3(jm[q])));
          for (size_t r : infl) spread = std::max(spread, glm::length(xq - glm::dvec3(jm[r] * p)));
          if (!pack) continue;
          double chain = 0;
          for (int32_t a = mo.skin_joints[q]; a >= 0; a = orig.skeleton.parents[size_t(a)]) {
            const int32_t up = orig.skeleton.parents[size_t(a)];
            const double parent_scale = up < 0 ? 1.0 : spectral_norm(glm::dmat3(world[size_t(up)]));
            chain += (ae[size_t(a)].angle + ae[size_t(a)].scale) * glm::length(xq - glm::dvec3(world[size_t(a)][3])) +
                     parent_scale * ae[size_t(a)].translation;
          }
          anim = std::max(anim, chain);
        }
        out[i] = std::sqrt(3.0) / 2 * step * scale + n * h / (1 - n * h) * spread + std::abs(wc - wo) * glm::length(xo) +
                 anim + fp;
      }
      return out;
    };

    // Pair each compressed vertex with its nearest original one at the start of the first clip
    // (not the rest pose: gltfpack may move a constant track's value into the node).
    ASSERT_FALSE(orig.clips.empty());
    const Clip* first_o = &orig.clips[0];
    const Clip* first_c = counterpart(comp, orig, 0);
    ASSERT_NE(first_c, nullptr);
    const double t_first = clip_start(*first_o);
    const std::vector<glm::dvec3> start_o = skinned(orig, m, first_o, t_first);
    const std::vector<glm::dvec3> start_c = skinned(comp, m, first_c, t_first);
    std::vector<size_t> pair(start_c.size());
    std::vector<double> best(start_c.size(), INFINITY);
    for (size_t i = 0; i < start_c.size(); ++i)
      for (size_t k = 0; k < start_o.size(); ++k) {
        const double d = glm::length(start_c[i] - start_o[k]);
        if (d < best[i]) best[i] = d, pair[i] = k;
      }
    {
      const std::vector<double> tol = bounds(*first_o, t_first, pack_errors(orig.skeleton, *first_o, c.key_length_error), pair);
      double worst = 0, worst_bound = 0, worst_ratio = 0;
      for (size_t i = 0; i < start_c.size(); ++i) {
        if (best[i] > worst) worst = best[i], worst_bound = tol[i];
        worst_ratio = std::max(worst_ratio, best[i] / tol[i]);
        ASSERT_LE(best[i], tol[i]) << "compressed vertex " << i << " has no original vertex nearby at t=" << t_first;
      }
      std::printf("%s pairing at t=%.4g: max distance %.3g vs its bound %.3g (largest distance/bound %.2f)\n", c.file,
                  t_first, worst, worst_bound, worst_ratio);
    }

    for (size_t k = 0; k < orig.clips.size(); ++k) {
      const Clip& oc = orig.clips[k];
      const Clip* cc = counterpart(comp, orig, k);
      ASSERT_NE(cc, nullptr);
      const std::vector<JointAnimError> ae = pack_errors(orig.skeleton, oc, c.key_length_error);
      // On gltfpack's grid, where its keys sit on the original curves.
      const double t0 = clip_start(oc);
      double worst = 0, worst_bound = 0, worst_ratio = 0, max_bound = 0;
      for (int f = 0; t0 + f / 30.0 <= oc.duration; f += 7) {
        const double t = t0 + f / 30.0;
        const std::vector<glm::dvec3> po = skinned(orig, m, &oc, t);
        const std::vector<glm::dvec3> pc = skinned(comp, m, cc, t);
        const std::vector<double> tol = bounds(oc, t, ae, pair);
        for (size_t i = 0; i < pc.size(); ++i) {
          const double d = glm::length(pc[i] - po[pair[i]]);
          if (d > worst) worst = d, worst_bound = tol[i];
          worst_ratio = std::max(worst_ratio, d / tol[i]);
          max_bound = std::max(max_bound, tol[i]);
          ASSERT_LE(d, tol[i]) << "clip \"" << oc.name << "\" t=" << t << " vertex " << i;
        }
      }
      std::printf("%s clip \"%s\": max skinned distance %.3g vs its bound %.3g (largest distance/bound %.2f, "
                  "largest bound %.3g; step %.3g, extent %.3g)\n",
                  c.file, oc.name.c_str(), worst, worst_bound, worst_ratio, max_bound, step, extent);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Files, CompressedImport,
                         ::testing::Values(Case{"RiggedFigure_meshopt.glb", "RiggedFigure.glb", Tool::Gltfpack, 14},
                                           Case{"RiggedFigure_meshopt_cc.glb", "RiggedFigure.glb", Tool::Gltfpack, 14},
                                           Case{"CesiumMan_meshopt_cc.glb", "CesiumMan.glb", Tool::Gltfpack, 14},
                                           Case{"Fox_meshopt.glb", "Fox.glb", Tool::Gltfpack, 14},
                                           Case{"RiggedFigure_meshopt_noq.glb", "RiggedFigure.glb", Tool::Gltfpack, 0},
                                           Case{"SimpleSkin_meshopt_noq.glb", "SimpleSkin.glb", Tool::Gltfpack, 0, 2.32e-4},
                                           Case{"RiggedFigure_draco.glb", "RiggedFigure.glb", Tool::Draco, 11},
                                           Case{"CesiumMan_draco.glb", "CesiumMan.glb", Tool::Draco, 11},
                                           Case{"Fox_draco.glb", "Fox.glb", Tool::Draco, 11},
                                           Case{"SimpleSkin_draco.glb", "SimpleSkin.glb", Tool::Draco, 11, 2.32e-4}),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           std::string n = info.param.file;
                           return n.substr(0, n.find('.'));
                         });

}  // namespace
