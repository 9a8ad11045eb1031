// SPDX-License-Identifier: MIT
// libFuzzer entry point for `vkskin merge`'s inputs (shard GLBs, SPEC 11): the input is a shard
// with agents [0, 1) of a 3-agent bake of RiggedSimple.glb; it is merged with the real shard of
// agents [1, 3), and on its own. Any crash, sanitizer report, leak, hang or exception other than
// vkskin::Error is a bug, and so is an accepted merge whose file does not load, or does not merge
// again (as one complete shard) into the same bytes.
//
// Seeds: VKSKIN_FUZZ_WRITE_SEEDS=DIR makes LLVMFuzzerInitialize write the genuine shards there
// and exit (scripts/fuzz.sh does this before fuzzing).
#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/io/gltf_writer.hpp"
#include "vkskin/model/error.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace {

struct Shards {
  std::string first, rest;  // agents [0, 1) and [1, 3)
};

Shards make_shards() {
  std::vector<vkskin::io::Asset> characters{vkskin::io::load_gltf(VKSKIN_FUZZ_MODELS_DIR "/RiggedSimple.glb")};
  const vkskin::io::Asset& a = characters[0];
  std::vector<vkskin::io::BakeAgent> agents(3);
  for (uint32_t i = 0; i < 3; ++i) {
    agents[i].name = "agent " + std::to_string(i);
    for (uint32_t f = 0; f < 3; ++f) {
      agents[i].motion.push_back({glm::vec3(float(i), 0.0f, 0.5f * float(f)), glm::quat(1, 0, 0, 0), glm::vec3(1.0f)});
      const vkskin::cpu::LocalPose p = vkskin::cpu::sample_clip(a.skeleton, &a.clips[0], 0.2 * f + i, vkskin::WrapMode::Loop);
      for (size_t j = 0; j < a.skeleton.joint_count(); ++j) {
        agents[i].joints.push_back({glm::vec3(p.translation[j]), glm::quat(p.rotation[j]), glm::vec3(p.scale[j])});
      }
    }
  }
  auto write = [&](uint32_t begin, uint32_t end) {
    vkskin::io::BakeInput in;
    in.characters = characters;
    in.agents = std::span<const vkskin::io::BakeAgent>(agents).subspan(begin, end - begin);
    in.agent_begin = begin;
    in.total_agents = 3;
    in.frame_end = 3;
    in.scene_id = "fuzz";
    return vkskin::io::write_bake_glb(in);
  };
  return {write(0, 1), write(1, 3)};
}

const Shards& shards() {
  static const Shards s = make_shards();
  return s;
}

void check_merge(const std::vector<std::string>& inputs) {
  const std::vector<std::string> names = {"s0.glb", "s1.glb"};
  std::string merged;
  try {
    merged = vkskin::io::merge_bake_glbs(inputs, std::span(names).first(inputs.size()));
  } catch (const vkskin::Error&) {
    return;  // expected: a clear error
  }
  // Accepted: the file loads, and is a complete bake that merges into itself.
  const std::vector<std::string> again{merged};
  const std::vector<std::string> one{"merged.glb"};
  try {
    (void)vkskin::io::load_gltf_memory(reinterpret_cast<const uint8_t*>(merged.data()), merged.size(), "merged.glb", {}, true);
    if (vkskin::io::merge_bake_glbs(again, one) != merged) {
      std::fprintf(stderr, "merged file does not merge into itself\n");
      std::abort();
    }
  } catch (const vkskin::Error& e) {
    std::fprintf(stderr, "accepted merge gives a file that does not load: %s\n", e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("VKSKIN_FUZZ_WRITE_SEEDS")) {
    std::ofstream(std::string(dir) + "/shard0.glb", std::ios::binary) << shards().first;
    std::ofstream(std::string(dir) + "/shard1.glb", std::ios::binary) << shards().rest;
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  check_merge({input, shards().rest});
  check_merge({input});
  return 0;
}
