// SPDX-License-Identifier: MIT
// vkskin info: what a file holds, after reading and validating all of it (SPEC section 8).
#include "app/commands.hpp"
#include "app/common.hpp"

#include "vkskin/model/text.hpp"

#include <cstdio>
#include <set>

namespace vkskin::app {
namespace {

std::string interpolation_modes(const Clip& clip) {
  std::set<std::string> modes;
  for (const JointTracks& j : clip.joints) {
    if (!j.translation.empty()) modes.insert(interpolation_name(j.translation.interpolation));
    if (!j.rotation.empty()) modes.insert(interpolation_name(j.rotation.interpolation));
    if (!j.scale.empty()) modes.insert(interpolation_name(j.scale.interpolation));
    if (!j.weights.empty()) modes.insert(interpolation_name(j.weights.interpolation));
  }
  std::string out;
  for (const std::string& m : modes) out += (out.empty() ? "" : " ") + m;
  return out.empty() ? "none" : out;
}

uint32_t max_used_influences(const SkinnedMesh& mesh) {
  uint32_t most = 0;
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    uint32_t used = 0;
    for (size_t i = 0; i < mesh.influences_per_vertex; ++i) used += mesh.weights[v * mesh.influences_per_vertex + i] > 0;
    most = std::max(most, used);
  }
  return most;
}

}  // namespace

int run_info(const InfoArgs& args) {
  try {
    const io::Asset asset = io::load_model(args.file);
    // SPEC 8: info validates as eval does, so the rest pose is evaluated too (the CPU reference's
    // float32 overflow checks of world matrices, skinning matrices and positions).
    check_rest_pose(asset, file_label(args.file));
    print_warnings(asset);
    const Skeleton& s = asset.skeleton;
    size_t roots = 0;
    for (int32_t p : s.parents) roots += p < 0;
    // Names come from the file: printable() keeps each on its line.
    std::printf("%s: %s\n", printable(asset.file_name).c_str(), asset.format == io::SourceFormat::Gltf ? "glTF 2.0" : "BVH");
    std::printf("hierarchy: %zu %s, %zu roots, depth %d\n", s.joint_count(),
                asset.format == io::SourceFormat::Gltf ? "nodes" : "joints", roots, skeleton_depth(s));
    std::printf("clips: %zu\n", asset.clips.size());
    for (size_t c = 0; c < asset.clips.size(); ++c) {
      const Clip& clip = asset.clips[c];
      std::printf("  [%zu] \"%s\": %.4f s, %zu tracks, %zu keys, %s\n", c, printable(clip.name).c_str(), double(clip.duration),
                  clip.track_count(), clip.key_count(), interpolation_modes(clip).c_str());
    }
    // Primitives with the same mesh and skin share one decoded mesh (SPEC 3 ignores the node).
    std::printf("skinned primitives: %zu (%zu distinct meshes)\n", asset.primitives.size(), asset.meshes.size());
    for (size_t m = 0; m < asset.primitives.size(); ++m) {
      const io::SkinnedPrimitive& p = asset.primitives[m];
      const SkinnedMesh& mesh = asset.meshes[p.mesh_index];
      std::printf("  [%zu] node %d mesh %d primitive %d skin %d: %zu vertices, %zu joints, %u influence slots "
                  "(at most %u used), normals %s, tangents %s\n",
                  m, p.node, p.mesh, p.primitive, p.skin, mesh.vertex_count(), mesh.skin_joints.size(),
                  mesh.influences_per_vertex, max_used_influences(mesh), mesh.normals.empty() ? "no" : "yes",
                  mesh.tangents.empty() ? "no" : "yes");
      if (!mesh.morph_targets.empty()) {
        std::printf("      %zu morph targets, %zu (target, vertex) entries\n", mesh.morph_targets.size(),
                    mesh.morph_entries());
      }
    }
    std::printf("warnings: %zu\n", asset.warnings.size());
    return 0;
  } catch (...) {
    return report_exception(file_label(args.file));
  }
}

}  // namespace vkskin::app
