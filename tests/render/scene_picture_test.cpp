// SPDX-License-Identifier: MIT
// Scene pictures (SPEC 11) against independent expectations, ground grid on:
//  - `vkskin snapshot SCENE --frame N` (the GPU's agents) against the picture of the scene
//    library's CPU reference vertices of every agent, drawn here by the same renderer with the
//    same camera, colours and ground: only silhouette and facet-edge pixels may differ;
//  - the ground is fixed in the world: two frames with one camera differ only inside the agents'
//    boxes (their reference vertices projected with GLM's own look-at and perspective).
// Validation layer on in both processes.
#include "app/cli.hpp"
#include "gpu/test_util.hpp"
#include "render/reference_vertices.hpp"

#include "vkskin/render/renderer.hpp"
#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/scene.hpp"
#include "vkskin/vk/buffer.hpp"

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

namespace vkskin {
namespace {

namespace fs = std::filesystem;
using cli_test::quote;
using cli_test::read_text;
using cli_test::run_vkskin;

constexpr uint32_t kWidth = 400, kHeight = 240;
const fs::path kScene = fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json";

struct Rgba {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> pixels;
  const uint8_t* at(uint32_t x, uint32_t y) const { return &pixels[(size_t(y) * width + x) * 4]; }
};

Rgba decode_png(const fs::path& path) {
  const std::string bytes = read_text(path);
  int w = 0, h = 0, channels = 0;
  unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()), int(bytes.size()), &w,
                                            &h, &channels, 4);
  Rgba out;
  EXPECT_NE(px, nullptr) << path;
  if (px == nullptr) return out;
  out.width = uint32_t(w);
  out.height = uint32_t(h);
  out.pixels.assign(px, px + size_t(w) * size_t(h) * 4);
  stbi_image_free(px);
  return out;
}

// Pixels where some channel differs by more than `threshold`.
size_t differing_pixels(const Rgba& a, const Rgba& b, int threshold) {
  size_t n = 0;
  for (size_t i = 0; i + 3 < a.pixels.size() && i + 3 < b.pixels.size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(int(a.pixels[i + c]) - int(b.pixels[i + c])) > threshold) {
        ++n;
        break;
      }
    }
  }
  return n;
}

std::vector<scene::AgentPose> reference_agents(const scene::Scene& scene, uint64_t frame) {
  std::vector<scene::AgentPose> out;
  for (size_t a = 0; a < scene.agents.size(); ++a) {
    std::vector<scene::FootLockState> locks = scene::foot_locks_before(scene, a, frame);
    out.push_back(scene::evaluate_agent_pose_ik(scene, scene::agent_frame(scene, a, frame, scene::agent_phase_at(scene, a, frame)),
                                                locks, true));
  }
  return out;
}

struct Box {
  double x0 = 1e30, y0 = 1e30, x1 = -1e30, y1 = -1e30;
  bool contains(double x, double y) const { return x >= x0 && x <= x1 && y >= y0 && y <= y1; }
};

// Each agent's reference vertices projected with the scene's camera (row 0 at the top), grown
// by `margin` pixels.
std::vector<Box> agent_boxes(const scene::Scene& scene, const std::vector<scene::AgentPose>& agents, double margin) {
  const scene::Camera& cam = *scene.camera;
  const glm::dmat4 view = glm::lookAt(cam.eye, cam.target, glm::dvec3(0, 1, 0));
  const glm::dmat4 proj = glm::perspective(glm::radians(cam.fov_y_deg), double(kWidth) / kHeight, 0.1, 1000.0);
  std::vector<Box> boxes;
  for (const scene::AgentPose& agent : agents) {
    Box b;
    for (const cpu::SkinnedVertices& prim : agent.primitives) {
      for (const glm::dvec3& v : prim.positions) {
        const glm::dvec4 c = proj * view * glm::dvec4(v, 1.0);
        EXPECT_GT(c.w, 0.0);
        const double x = (c.x / c.w + 1.0) / 2.0 * kWidth, y = (1.0 - c.y / c.w) / 2.0 * kHeight;
        b.x0 = std::min(b.x0, x - margin), b.x1 = std::max(b.x1, x + margin);
        b.y0 = std::min(b.y0, y - margin), b.y1 = std::max(b.y1, y + margin);
      }
    }
    boxes.push_back(b);
  }
  return boxes;
}

std::string snapshot(const std::string& frames, const fs::path& out) {
  return "snapshot " + quote(kScene) + " --validate --size " + std::to_string(kWidth) + "x" + std::to_string(kHeight) +
         " " + frames + " --out " + quote(out);
}

class ScenePicture : public test::GpuTest {
 protected:
  // The reference agents drawn by the renderer as `vkskin snapshot SCENE` draws the GPU's: agent
  // by agent, one item per primitive, agent_color(agent), the scene's camera, the ground on.
  Rgba draw_reference(const scene::Scene& scene, const std::vector<scene::AgentPose>& agents) {
    render::Renderer renderer(*ctx);
    std::vector<render::DrawItem> items;
    for (size_t a = 0; a < agents.size(); ++a) {
      const io::Asset& model = scene.models[scene.characters[scene.agents[a].character].model];
      for (size_t p = 0; p < agents[a].primitives.size(); ++p) {
        const cpu::SkinnedVertices& r = agents[a].primitives[p];
        render::DrawItem item;
        item.mesh = renderer.add_mesh(model.meshes[model.primitives[p].mesh_index]);
        item.vertices = test::upload_reference(*ctx, r, buffers);
        item.has_normals = !r.normals.empty();
        item.color = render::agent_color(uint32_t(a));
        items.push_back(item);
      }
    }
    render::SnapshotRequest request;
    request.width = kWidth;
    request.height = kHeight;
    request.items = items;
    request.camera = render::Camera{glm::vec3(scene.camera->eye), glm::vec3(scene.camera->target),
                                    float(scene.camera->fov_y_deg)};
    const render::Picture pic = renderer.render(request);
    return {pic.width, pic.height, pic.rgba};
  }

  void TearDown() override {
    buffers.clear();
    GpuTest::TearDown();
  }

  std::vector<vk::Buffer> buffers;
};

TEST_F(ScenePicture, GpuSceneEqualsCpuReferencePicture) {
  const fs::path dir = cli_test::scratch_dir();
  const scene::Scene scene = scene::load_scene(kScene);
  ASSERT_TRUE(scene.camera.has_value());
  const uint64_t frame = 45;
  const cli_test::CliRun run = run_vkskin(snapshot("--frame " + std::to_string(frame), dir / "gpu.png"));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(run.err, "");
  const Rgba gpu = decode_png(dir / "gpu.png");
  ASSERT_EQ(gpu.width, kWidth);
  ASSERT_EQ(gpu.height, kHeight);

  const std::vector<scene::AgentPose> agents = reference_agents(scene, frame);
  const Rgba cpu = draw_reference(scene, agents);
  // The agents cover this many pixels' worth of boxes; frame 0 draws them elsewhere, so the
  // comparison can tell one frame from another.
  double box_area = 0.0;
  for (const Box& b : agent_boxes(scene, agents, 0.0)) box_area += (b.x1 - b.x0) * (b.y1 - b.y0);
  const size_t diff = differing_pixels(gpu, cpu, 2);
  const size_t other_frame = differing_pixels(gpu, draw_reference(scene, reference_agents(scene, 0)), 2);
  std::printf("frame %llu: %zu pixels differ by more than 2/255 (agents' boxes %.0f pixels; frame 0: %zu differ)\n",
              static_cast<unsigned long long>(frame), diff, box_area, other_frame);
  EXPECT_LE(double(diff), 0.02 * box_area);
  EXPECT_GT(other_frame, 20 * diff + 100);
}

TEST_F(ScenePicture, TwoFramesDifferOnlyWhereTheAgentsAre) {
  const fs::path dir = cli_test::scratch_dir();
  const scene::Scene scene = scene::load_scene(kScene);
  const cli_test::CliRun run = run_vkskin(snapshot("--frames 30:32", dir / "f.png"));
  ASSERT_EQ(run.status, 0) << run.err;
  EXPECT_EQ(run.err, "");
  const Rgba a = decode_png(dir / "f_0030.png"), b = decode_png(dir / "f_0031.png");
  ASSERT_EQ(a.width, kWidth);
  ASSERT_EQ(b.width, kWidth);
  std::vector<Box> boxes = agent_boxes(scene, reference_agents(scene, 30), 2.0);
  for (const Box& box : agent_boxes(scene, reference_agents(scene, 31), 2.0)) boxes.push_back(box);
  size_t outside = 0, inside = 0, changed_outside = 0, changed_inside = 0;
  // The default background (0.80, 0.84, 0.90) in sRGB bytes (IEC 61966-2-1).
  uint8_t background[3];
  for (int c = 0; c < 3; ++c) {
    const double l = std::array{0.80, 0.84, 0.90}[size_t(c)];
    background[c] = uint8_t(std::lround(255.0 * (1.055 * std::pow(l, 1.0 / 2.4) - 0.055)));
  }
  size_t ground = 0;  // pixels outside the boxes that are not the background
  std::set<uint32_t> ground_colours;
  for (uint32_t y = 0; y < kHeight; ++y) {
    for (uint32_t x = 0; x < kWidth; ++x) {
      const bool in = std::any_of(boxes.begin(), boxes.end(),
                                  [&](const Box& box) { return box.contains(x + 0.5, y + 0.5); });
      const bool changed = !std::equal(a.at(x, y), a.at(x, y) + 4, b.at(x, y));
      (in ? inside : outside) += 1;
      (in ? changed_inside : changed_outside) += changed ? 1 : 0;
      if (in) continue;
      const uint8_t* p = a.at(x, y);
      if (std::abs(p[0] - background[0]) > 2 || std::abs(p[1] - background[1]) > 2 || std::abs(p[2] - background[2]) > 2) ++ground;
      ground_colours.insert(uint32_t(p[0]) << 16 | uint32_t(p[1]) << 8 | p[2]);
    }
  }
  std::printf("outside the agents' boxes: %zu of %zu pixels changed; inside: %zu of %zu; %zu ground pixels (%zu "
              "colours)\n",
              changed_outside, outside, changed_inside, inside, ground, ground_colours.size());
  EXPECT_EQ(changed_outside, 0u);
  EXPECT_GT(changed_inside, 100u);       // the agents moved
  EXPECT_GT(outside, size_t(kWidth) * kHeight / 2);
  // The camera looks down 38 degrees +- 25: the ground with its lines fills the picture.
  EXPECT_GT(ground, outside * 9 / 10);
  EXPECT_GE(ground_colours.size(), 8u);
}

}  // namespace
}  // namespace vkskin
