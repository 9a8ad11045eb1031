// SPDX-License-Identifier: MIT
// libFuzzer entry point: feeds the input to the glTF (JSON or GLB) or BVH importer, by content,
// then evaluates whatever loaded (rest pose and mid-clip, skinning). Any crash, sanitizer report,
// leak or exception other than vkskin::Error is a bug. In-memory glTF has no folder, so external
// URIs are refused and the fuzzer never touches the file system.
#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/model/error.hpp"

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace {

void evaluate(const vkskin::io::Asset& a) {
  if (a.skeleton.joint_count() > 20000) return;
  const vkskin::Clip* clip = a.clips.empty() ? nullptr : &a.clips[0];
  const double t = clip ? 0.5 * double(clip->duration) : 0.0;
  const auto world = vkskin::cpu::compose(a.skeleton, vkskin::cpu::sample_clip(a.skeleton, clip, t, vkskin::WrapMode::Clamp));
  for (const auto& m : a.meshes) {
    if (m.vertex_count() * m.influences_per_vertex > 1000000) continue;
    (void)vkskin::cpu::skin_linear_blend(m, vkskin::cpu::skinning_matrices(m, world));
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    size_t i = 0;
    while (i < size && (data[i] == ' ' || data[i] == '\t' || data[i] == '\r' || data[i] == '\n')) ++i;
    if (size >= 4 && std::memcmp(data, "glTF", 4) == 0) {
      evaluate(vkskin::io::load_gltf_memory(data, size, "fuzz.glb", {}, true));
    } else if (size - i >= 9 && std::memcmp(data + i, "HIERARCHY", 9) == 0) {
      evaluate(vkskin::io::load_bvh_memory(reinterpret_cast<const char*>(data), size, "fuzz.bvh"));
    } else {
      evaluate(vkskin::io::load_gltf_memory(data, size, "fuzz.gltf", {}, false));
    }
  } catch (const vkskin::Error&) {
    // expected: a clear error
  }
  return 0;
}
