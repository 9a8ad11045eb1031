// SPDX-License-Identifier: MIT
// `vkskin snapshot SCENE.json` (SPEC 11) on lavapipe with the validation layer: the drawn area
// equals the projection of the scene library's reference vertices of every agent (the scene's
// camera, its fov 50; projected here with GLM's own look-at and perspective, not the renderer's
// matrix) within 2 px; the same input gives the same bytes; --frames A:B writes name_%04d.png,
// each the picture --frame of that frame gives; failures leave no file.
#include "cli.hpp"

#include "vkskin/scene/evaluate.hpp"
#include "vkskin/scene/foot_lock.hpp"
#include "vkskin/scene/scene.hpp"

#define STB_IMAGE_IMPLEMENTATION
#include <stb/stb_image.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace vkskin::cli_test {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 400, kHeight = 240;

const fs::path kScene = fs::path(VKSKIN_SCENES_DIR) / "fox_paths.json";

struct Box {
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
};

// Pixels that differ from the top-left corner (the background, with --no-grid).
Box drawn_box(const fs::path& png, int& width, int& height) {
  int channels = 0;
  const std::string bytes = read_text(png);
  unsigned char* px = stbi_load_from_memory(reinterpret_cast<const unsigned char*>(bytes.data()), int(bytes.size()),
                                            &width, &height, &channels, 4);
  EXPECT_NE(px, nullptr);
  Box b;
  if (px == nullptr) return b;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const unsigned char* p = px + 4 * (size_t(y) * size_t(width) + size_t(x));
      if (std::equal(p, p + 4, px)) continue;
      b.x0 = std::min(b.x0, double(x));
      b.x1 = std::max(b.x1, double(x));
      b.y0 = std::min(b.y0, double(y));
      b.y1 = std::max(b.y1, double(y));
    }
  }
  stbi_image_free(px);
  return b;
}

std::vector<glm::dvec3> reference_vertices(const scene::Scene& scene, size_t agent, uint64_t k) {
  const scene::AgentFrame frame = scene::agent_frame(scene, agent, k, scene::agent_phase_at(scene, agent, k));
  std::vector<scene::FootLockState> locks = scene::foot_locks_before(scene, agent, k);
  const scene::AgentPose pose = scene::evaluate_agent_pose_ik(scene, frame, locks, true);
  std::vector<glm::dvec3> out;
  for (const auto& prim : pose.primitives) out.insert(out.end(), prim.positions.begin(), prim.positions.end());
  return out;
}

// Vertices projected (row 0 at the top) with a camera, as pixel coordinates; w <= 0 fails unless
// `behind` counts them instead.
Box project(const std::vector<glm::dvec3>& vertices, const scene::Camera& cam, size_t* behind = nullptr) {
  const glm::dmat4 view = glm::lookAt(cam.eye, cam.target, glm::dvec3(0, 1, 0));
  const glm::dmat4 proj = glm::perspective(glm::radians(cam.fov_y_deg), double(kWidth) / kHeight, 0.1, 1000.0);
  Box b;
  for (const glm::dvec3& v : vertices) {
    const glm::dvec4 c = proj * view * glm::dvec4(v, 1.0);
    if (behind != nullptr && c.w <= 0.0) {
      ++*behind;
      continue;
    }
    EXPECT_GT(c.w, 0.0);
    const double x = (c.x / c.w + 1.0) / 2.0 * kWidth, y = (1.0 - c.y / c.w) / 2.0 * kHeight;
    b.x0 = std::min(b.x0, x);
    b.x1 = std::max(b.x1, x);
    b.y0 = std::min(b.y0, y);
    b.y1 = std::max(b.y1, y);
  }
  return b;
}

// Every agent's reference vertices of frame k with the scene's camera, clamped to the picture.
Box projected_box(uint64_t k) {
  const scene::Scene scene = scene::load_scene(kScene);
  std::vector<glm::dvec3> all;
  for (size_t a = 0; a < scene.agents.size(); ++a) {
    const std::vector<glm::dvec3> v = reference_vertices(scene, a, k);
    all.insert(all.end(), v.begin(), v.end());
  }
  Box b = project(all, *scene.camera);
  b.x0 = std::max(b.x0, 0.0);
  b.y0 = std::max(b.y0, 0.0);
  b.x1 = std::min(b.x1, double(kWidth - 1));
  b.y1 = std::min(b.y1, double(kHeight - 1));
  return b;
}

std::string snapshot(const std::string& options, const fs::path& out) {
  return "snapshot " + quote(kScene) + " --validate --no-grid --size " + std::to_string(kWidth) + "x" +
         std::to_string(kHeight) + " " + options + " --out " + quote(out);
}

TEST(SceneSnapshot, DrawnAreaIsTheProjectionOfTheReferenceAgents) {
  const fs::path dir = scratch_dir();
  for (uint64_t k : {0u, 45u}) {
    SCOPED_TRACE("frame " + std::to_string(k));
    const fs::path a = dir / "a.png", b = dir / "b.png";
    const CliRun first = run_vkskin(snapshot("--frame " + std::to_string(k), a));
    ASSERT_EQ(first.status, 0) << first.err;
    EXPECT_EQ(first.err, "");  // validation clean
    ASSERT_EQ(run_vkskin(snapshot("--frame " + std::to_string(k), b)).status, 0);
    EXPECT_TRUE(read_text(a) == read_text(b));  // same input, same bytes

    int w = 0, h = 0;
    const Box drawn = drawn_box(a, w, h);
    ASSERT_EQ(w, kWidth);
    ASSERT_EQ(h, kHeight);
    // A pixel is drawn when a sample inside it is covered: its index is floor of the coordinate.
    const Box expected = projected_box(k);
    std::printf("frame %llu: drawn x %.0f..%.0f y %.0f..%.0f, projected x %.1f..%.1f y %.1f..%.1f\n",
                static_cast<unsigned long long>(k), drawn.x0, drawn.x1, drawn.y0, drawn.y1, expected.x0, expected.x1,
                expected.y0, expected.y1);
    EXPECT_NEAR(drawn.x0, std::floor(expected.x0), 2.0);
    EXPECT_NEAR(drawn.x1, std::floor(expected.x1), 2.0);
    EXPECT_NEAR(drawn.y0, std::floor(expected.y0), 2.0);
    EXPECT_NEAR(drawn.y1, std::floor(expected.y1), 2.0);
    EXPECT_GT((drawn.x1 - drawn.x0) * (drawn.y1 - drawn.y0), 0.05 * kWidth * kHeight);
  }
}

// A close-up of agent 2, whose additive Survey layer (weight 0.4, masked to the neck) turns its
// head: its drawn box is its own projection (the other agents are outside the picture).
TEST(SceneSnapshot, CloseUpOfALayeredAgent) {
  const fs::path dir = scratch_dir();
  const scene::Scene scene = scene::load_scene(kScene);
  // The first of these frames where the close-up shows agent 2 alone.
  for (uint64_t k : {50u, 80u, 110u, 140u, 170u, 200u, 230u, 260u}) {
    const std::vector<glm::dvec3> vertices = reference_vertices(scene, 2, k);
    glm::dvec3 lo(1e9), hi(-1e9);
    for (const glm::dvec3& v : vertices) {
      lo = glm::min(lo, v);
      hi = glm::max(hi, v);
    }
    const glm::dvec3 centre = (lo + hi) / 2.0;
    const double radius = glm::length(hi - lo) / 2.0;
    scene::Camera cam;
    cam.eye = glm::vec3(centre + glm::normalize(glm::dvec3(0.5, 1.0, 0.4)) * (1.15 * radius / std::tan(glm::radians(20.0))));
    cam.target = glm::vec3(centre);
    cam.fov_y_deg = 40.0;
    bool alone = true;
    for (size_t a = 0; a < scene.agents.size() && alone; ++a) {
      if (a == 2) continue;
      const std::vector<glm::dvec3> v = reference_vertices(scene, a, k);
      size_t behind = 0;
      const Box other = project(v, cam, &behind);
      const bool outside = other.x1 < 0 || other.x0 > kWidth || other.y1 < 0 || other.y0 > kHeight;
      alone = behind == v.size() || (behind == 0 && outside);
    }
    if (!alone) continue;
    // The text the command reads: the float values used above.
    char text[200];
    std::snprintf(text, sizeof text, "%.9g,%.9g,%.9g:%.9g,%.9g,%.9g", cam.eye.x, cam.eye.y, cam.eye.z, cam.target.x,
                  cam.target.y, cam.target.z);
    const fs::path png = dir / "close.png";
    const CliRun run = run_vkskin(snapshot("--frame " + std::to_string(k) + " --camera " + text, png));
    ASSERT_EQ(run.status, 0) << run.err;
    int w = 0, h = 0;
    const Box drawn = drawn_box(png, w, h);
    const Box expected = project(vertices, cam);
    std::printf("close-up, frame %llu: drawn x %.0f..%.0f y %.0f..%.0f, projected x %.1f..%.1f y %.1f..%.1f\n",
                static_cast<unsigned long long>(k), drawn.x0, drawn.x1, drawn.y0, drawn.y1, expected.x0, expected.x1,
                expected.y0, expected.y1);
    EXPECT_NEAR(drawn.x0, std::floor(expected.x0), 2.0);
    EXPECT_NEAR(drawn.x1, std::floor(expected.x1), 2.0);
    EXPECT_NEAR(drawn.y0, std::floor(expected.y0), 2.0);
    EXPECT_NEAR(drawn.y1, std::floor(expected.y1), 2.0);
    EXPECT_GT(expected.x0, 0.0);
    EXPECT_LT(expected.x1, double(kWidth));
    return;
  }
  FAIL() << "no frame shows agent 2 alone";
}

TEST(SceneSnapshot, FramesWriteOnePictureEach) {
  const fs::path dir = scratch_dir();
  const CliRun run = run_vkskin(snapshot("--frames 30:33", dir / "run.png"));
  ASSERT_EQ(run.status, 0) << run.err;
  for (int f : {30, 31, 32}) EXPECT_TRUE(fs::exists(dir / ("run_00" + std::to_string(f) + ".png"))) << f;
  EXPECT_FALSE(fs::exists(dir / "run.png"));
  EXPECT_FALSE(fs::exists(dir / "run_0033.png"));
  // The phase is stepped from frame 0 to 30 and on: frame 32 equals a picture of frame 32 alone.
  ASSERT_EQ(run_vkskin(snapshot("--frame 32", dir / "alone.png")).status, 0);
  EXPECT_TRUE(read_text(dir / "run_0032.png") == read_text(dir / "alone.png"));
  EXPECT_FALSE(read_text(dir / "run_0030.png") == read_text(dir / "alone.png"));
}

TEST(SceneSnapshot, ErrorsAreOneLineAndLeaveNoFile) {
  const fs::path dir = scratch_dir();
  const fs::path out = dir / "never.png";
  expect_one_error(run_vkskin(snapshot("--frames 5:5", out)), "--frames");
  expect_one_error(run_vkskin(snapshot("--frame x", out)), "--frame");
  expect_one_error(run_vkskin(snapshot("--frame 1 --time 0.5", out)), "--time");
  expect_one_error(run_vkskin(snapshot("--clip Run", out)), "--clip");
  expect_one_error(run_vkskin("snapshot " + model("Fox.glb") + " --frame 3 --out " + quote(out)), "--frame");
  expect_one_error(run_vkskin(snapshot("--frames 0:3", dir / "missing" / "x.png")), "x_0000.png");
  EXPECT_TRUE(fs::is_empty(dir));
}

}  // namespace
}  // namespace vkskin::cli_test
