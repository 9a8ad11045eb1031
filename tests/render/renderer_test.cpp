// SPDX-License-Identifier: MIT
// The snapshot renderer against independent expectations: the picture of the GPU-skinned
// vertices against the picture of the CPU reference's vertices drawn by the same pipeline, the
// drawn area against the projection of the reference vertices, same input -> same bytes, the
// request checks. Every test runs with the validation layer and fails on any message.
#include "gpu/test_util.hpp"
#include "render/reference_vertices.hpp"

#include "vkskin/cpu/reference.hpp"
#include "vkskin/io/asset.hpp"
#include "vkskin/render/png.hpp"
#include "vkskin/render/renderer.hpp"
#include "vkskin/vk/buffer.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <span>

namespace vkskin {
namespace {

struct Posed {
  io::Asset asset;
  std::vector<gpu::Instance> instances;
  std::vector<cpu::SkinnedVertices> reference;  // per mesh, CPU reference at the same time
};

class RenderTest : public test::GpuTest {
 protected:
  Posed pose_model(const std::string& name, size_t clip, double time) {
    Posed p;
    p.asset = io::load_model(std::string(VKSKIN_MODELS_DIR) + "/" + name);
    gpu::Evaluator& ev = make_evaluator();
    const SkeletonId skeleton = ev.add_skeleton(p.asset.skeleton);
    const ClipId clip_id = ev.add_clip(skeleton, p.asset.clips[clip]);
    const float t = float(time);
    const cpu::LocalPose local = cpu::sample_clip(p.asset.skeleton, &p.asset.clips[clip], double(t), WrapMode::Clamp);
    const std::vector<glm::dmat4> world = cpu::compose(p.asset.skeleton, local);
    for (const SkinnedMesh& mesh : p.asset.meshes) {
      gpu::Instance instance;
      instance.skeleton = skeleton;
      instance.clip = clip_id;
      instance.mesh = ev.add_mesh(skeleton, mesh);
      instance.time = t;
      p.instances.push_back(instance);
      p.reference.push_back(cpu::skin_linear_blend(mesh, cpu::skinning_matrices(mesh, world)));
    }
    const gpu::Status status = ev.evaluate(p.instances);
    EXPECT_TRUE(status.ok()) << gpu::describe(status);
    return p;
  }

  // DrawItems over the evaluator's output of the last frame.
  std::vector<render::DrawItem> gpu_items(const Posed& p, render::Renderer& renderer) {
    std::vector<render::DrawItem> items;
    for (size_t i = 0; i < p.instances.size(); ++i) {
      render::DrawItem item;
      item.mesh = renderer.add_mesh(p.asset.meshes[i]);
      item.vertices = evaluator->vertex_range(uint32_t(i));
      item.has_normals = !p.asset.meshes[i].normals.empty();
      items.push_back(item);
    }
    return items;
  }

  // The CPU reference's vertices in the evaluator's layout, in buffers of their own.
  std::vector<render::DrawItem> cpu_items(const Posed& p, const std::vector<render::DrawItem>& like) {
    std::vector<render::DrawItem> items = like;
    for (size_t i = 0; i < p.reference.size(); ++i) items[i].vertices = test::upload_reference(*ctx, p.reference[i], cpu_buffers);
    return items;
  }

  void TearDown() override {
    cpu_buffers.clear();
    GpuTest::TearDown();
  }

  std::vector<vk::Buffer> cpu_buffers;
};

struct PixelBox {
  int x0 = INT32_MAX, y0 = INT32_MAX, x1 = -1, y1 = -1;  // inclusive
};

// Pixels that differ from the clear colour (first pixel; the grid is off).
PixelBox drawn_box(const render::Picture& p) {
  PixelBox b;
  const uint8_t* bg = p.rgba.data();
  for (uint32_t y = 0; y < p.height; ++y) {
    for (uint32_t x = 0; x < p.width; ++x) {
      const uint8_t* px = &p.rgba[(size_t(y) * p.width + x) * 4];
      if (std::equal(px, px + 4, bg)) continue;
      b.x0 = std::min(b.x0, int(x));
      b.y0 = std::min(b.y0, int(y));
      b.x1 = std::max(b.x1, int(x));
      b.y1 = std::max(b.y1, int(y));
    }
  }
  return b;
}

size_t differing_pixels(const render::Picture& a, const render::Picture& b, int threshold) {
  size_t n = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) {
    for (int c = 0; c < 3; ++c) {
      if (std::abs(int(a.rgba[i + c]) - int(b.rgba[i + c])) > threshold) {
        ++n;
        break;
      }
    }
  }
  return n;
}

TEST_F(RenderTest, GpuPictureEqualsCpuReferencePicture) {
  const Posed p = pose_model("CesiumMan.glb", 0, 0.7);
  render::Renderer renderer(*ctx);
  const std::vector<render::DrawItem> gpu = gpu_items(p, renderer);
  const std::vector<render::DrawItem> cpu = cpu_items(p, gpu);
  render::SnapshotRequest request;
  request.width = 640;
  request.height = 360;
  request.items = gpu;
  const render::Picture from_gpu = renderer.render(request);
  request.items = cpu;
  request.camera = from_gpu.camera;  // the same view: framing from float bounds could move by 1 ulp
  const render::Picture from_cpu = renderer.render(request);
  // Positions agree to ~1e-7 of the model size, so only pixels on silhouette and facet edges may
  // flip; interior pixels are equal within the lighting's rounding.
  const PixelBox box = drawn_box(from_gpu);
  const size_t drawn = size_t(box.x1 - box.x0 + 1) * size_t(box.y1 - box.y0 + 1);
  const size_t diff = differing_pixels(from_gpu, from_cpu, 2);
  std::printf("pixels differing by more than 2/255: %zu of %zu in the model's box\n", diff, drawn);
  EXPECT_LE(diff, 40u);
  EXPECT_GT(drawn, 10000u);  // the model is really in the picture
}

TEST_F(RenderTest, DrawnAreaMatchesProjectedReferenceBounds) {
  for (const auto& [model, clip, time] : {std::tuple{"CesiumMan.glb", size_t(0), 0.3}, std::tuple{"Fox.glb", size_t(2), 0.4}}) {
    SCOPED_TRACE(model);
    const Posed p = pose_model(model, clip, time);
    render::Renderer renderer(*ctx);
    const std::vector<render::DrawItem> items = gpu_items(p, renderer);
    render::SnapshotRequest request;
    request.width = 800;
    request.height = 450;
    request.items = items;
    request.grid = false;
    const render::Picture pic = renderer.render(request);
    // Expected: the 2D box of every reference vertex projected with the picture's matrix.
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    glm::dvec3 lo(1e30), hi(-1e30);
    for (const cpu::SkinnedVertices& r : p.reference) {
      for (const glm::dvec3& v : r.positions) {
        const glm::vec3 px = render::project_to_pixel(pic.view_proj, pic.width, pic.height, glm::vec3(v));
        ASSERT_GT(px.z, 0.0f);
        x0 = std::min(x0, px.x), y0 = std::min(y0, px.y), x1 = std::max(x1, px.x), y1 = std::max(y1, px.y);
        lo = glm::min(lo, v), hi = glm::max(hi, v);
      }
    }
    const PixelBox box = drawn_box(pic);
    std::printf("%s: drawn x %d..%d y %d..%d, projected x %.1f..%.1f y %.1f..%.1f\n", model, box.x0, box.x1, box.y0,
                box.y1, x0, x1, y0, y1);
    EXPECT_NEAR(box.x0, x0, 2.0);
    EXPECT_NEAR(box.x1 + 1, x1, 2.0);
    EXPECT_NEAR(box.y0, y0, 2.0);
    EXPECT_NEAR(box.y1 + 1, y1, 2.0);
    // The device-side bounds are the reference's bounds (float rounding only).
    const double tol = 1e-5 * glm::length(hi - lo);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(pic.bounds.min[c], lo[c], tol);
      EXPECT_NEAR(pic.bounds.max[c], hi[c], tol);
    }
    // The default camera frames everything: the box lies inside the picture.
    EXPECT_GE(box.x0, 1);
    EXPECT_GE(box.y0, 1);
    EXPECT_LE(box.x1, int(pic.width) - 2);
    EXPECT_LE(box.y1, int(pic.height) - 2);
  }
}

TEST_F(RenderTest, SeveralInstancesOfDifferentMeshes) {
  // Two skeletons and meshes in one batch, each instance with its own world (a scene's agents):
  // the second instance's vertices start at a non-zero offset of the evaluator's buffer.
  const io::Asset man = io::load_model(std::string(VKSKIN_MODELS_DIR) + "/CesiumMan.glb");
  const io::Asset fox = io::load_model(std::string(VKSKIN_MODELS_DIR) + "/Fox.glb");
  gpu::Evaluator& ev = make_evaluator();
  render::Renderer renderer(*ctx);
  std::vector<gpu::Instance> instances;
  std::vector<render::DrawItem> items;
  std::vector<std::vector<glm::dvec3>> reference;
  const io::Asset* models[] = {&man, &fox, &man};
  const glm::mat4 worlds[] = {glm::translate(glm::mat4(1.0f), glm::vec3(-1.2f, 0.0f, 0.0f)),
                              glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(1.0f, 0.0f, 0.5f)), glm::vec3(0.012f)),
                              glm::rotate(glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, -2.0f)), 1.0f, glm::vec3(0, 1, 0))};
  const glm::vec3 colors[] = {{0.8f, 0.3f, 0.2f}, {0.2f, 0.6f, 0.3f}, {0.2f, 0.3f, 0.8f}};
  for (int k = 0; k < 3; ++k) {
    const io::Asset& a = *models[k];
    const SkeletonId sk = ev.add_skeleton(a.skeleton);
    const ClipId clip = ev.add_clip(sk, a.clips[0]);
    gpu::Instance in;
    in.skeleton = sk;
    in.clip = clip;
    in.mesh = ev.add_mesh(sk, a.meshes[0]);
    in.time = 0.25f * float(k + 1);
    in.world = worlds[k];
    instances.push_back(in);
    const cpu::LocalPose local = cpu::sample_clip(a.skeleton, &a.clips[0], double(in.time), WrapMode::Clamp);
    const std::vector<glm::dmat4> world = cpu::compose(a.skeleton, local, glm::dmat4(worlds[k]));
    reference.push_back(cpu::skin_linear_blend(a.meshes[0], cpu::skinning_matrices(a.meshes[0], world)).positions);
    render::DrawItem item;
    item.mesh = renderer.add_mesh(a.meshes[0]);
    item.color = colors[k];
    item.has_normals = !a.meshes[0].normals.empty();
    items.push_back(item);
  }
  ASSERT_TRUE(ev.evaluate(instances).ok());
  for (int k = 0; k < 3; ++k) items[size_t(k)].vertices = ev.vertex_range(uint32_t(k));
  EXPECT_GT(items[1].vertices.offset, 0u);
  render::SnapshotRequest request;
  request.width = 900;
  request.height = 500;
  request.items = items;
  request.grid = false;
  const render::Picture pic = renderer.render(request);
  float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
  for (const auto& r : reference) {
    for (const glm::dvec3& v : r) {
      const glm::vec3 px = render::project_to_pixel(pic.view_proj, pic.width, pic.height, glm::vec3(v));
      x0 = std::min(x0, px.x), y0 = std::min(y0, px.y), x1 = std::max(x1, px.x), y1 = std::max(y1, px.y);
    }
  }
  const PixelBox box = drawn_box(pic);
  EXPECT_NEAR(box.x0, x0, 2.0);
  EXPECT_NEAR(box.x1 + 1, x1, 2.0);
  EXPECT_NEAR(box.y0, y0, 2.0);
  EXPECT_NEAR(box.y1 + 1, y1, 2.0);
  // Each instance in its own colour where its reference vertices project (the pixel at the
  // projection of its centroid has that colour's dominant channel).
  for (int k = 0; k < 3; ++k) {
    glm::dvec3 c(0.0);
    for (const glm::dvec3& v : reference[size_t(k)]) c += v / double(reference[size_t(k)].size());
    const glm::vec3 px = render::project_to_pixel(pic.view_proj, pic.width, pic.height, glm::vec3(c));
    const uint8_t* rgb = &pic.rgba[(size_t(px.y) * pic.width + size_t(px.x)) * 4];
    const int dominant = int(std::max_element(rgb, rgb + 3) - rgb);
    const int expected = int(std::max_element(&colors[k].x, &colors[k].x + 3) - &colors[k].x);
    EXPECT_EQ(dominant, expected) << "instance " << k;
  }
}

TEST_F(RenderTest, RowZeroIsTheTop) {
  // A camera level with the model's middle: the head (largest world y) lands in the top rows.
  const Posed p = pose_model("CesiumMan.glb", 0, 0.0);
  render::Renderer renderer(*ctx);
  const std::vector<render::DrawItem> items = gpu_items(p, renderer);
  render::SnapshotRequest request;
  request.width = 320;
  request.height = 320;
  request.items = items;
  request.grid = false;
  const render::Picture pic = renderer.render(request);
  const glm::vec3 top = render::project_to_pixel(pic.view_proj, pic.width, pic.height,
                                                 glm::vec3(pic.bounds.center().x, pic.bounds.max.y, pic.bounds.center().z));
  const glm::vec3 bottom = render::project_to_pixel(pic.view_proj, pic.width, pic.height,
                                                    glm::vec3(pic.bounds.center().x, pic.bounds.min.y, pic.bounds.center().z));
  EXPECT_LT(top.y, bottom.y);
  const PixelBox box = drawn_box(pic);
  EXPECT_NEAR(box.y0, top.y, 0.1 * pic.height);
}

TEST_F(RenderTest, SameInputSameBytes) {
  const Posed p = pose_model("Fox.glb", 1, 0.5);
  render::Renderer renderer(*ctx);
  const std::vector<render::DrawItem> items = gpu_items(p, renderer);
  render::SnapshotRequest request;
  request.items = items;
  std::vector<double> ms;
  std::string first;
  for (int run = 0; run < 5; ++run) {
    const render::Picture pic = renderer.render(request);
    ms.push_back(pic.gpu_ms);
    const std::string png = render::encode_png(pic.rgba, pic.width, pic.height);
    if (run == 0) first = png;
    EXPECT_EQ(png, first) << "run " << run;
  }
  // A second renderer (fresh targets and pipelines) gives the same bytes too.
  render::Renderer other(*ctx);
  const std::vector<render::DrawItem> again = gpu_items(p, other);
  request.items = again;
  const render::Picture pic = other.render(request);
  EXPECT_EQ(render::encode_png(pic.rgba, pic.width, pic.height), first);
  std::sort(ms.begin(), ms.end());
  std::printf("1280x720 render (bounds + draw + readback), median of 5: %.1f ms, %u samples\n", ms[2], renderer.samples());
}

TEST_F(RenderTest, BadRequestsAreErrors) {
  const Posed p = pose_model("CesiumMan.glb", 0, 0.0);
  render::Renderer renderer(*ctx);
  const std::vector<render::DrawItem> items = gpu_items(p, renderer);
  const glm::uvec2 limit = render::max_picture_size(*ctx);
  auto fails = [&](render::SnapshotRequest r, const std::string& what) {
    try {
      renderer.render(r);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  render::SnapshotRequest r;
  r.items = items;
  r.width = 0;
  fails(r, "size 0x720");
  r.width = limit.x + 1;
  fails(r, "device's image limits");
  r.width = 64;
  r.height = limit.y + 1;
  fails(r, "device's image limits");
  // The largest size the limits allow, where its images would take more than half the memory.
  r.width = limit.x;
  r.height = limit.y;
  if (uint64_t(limit.x) * limit.y * 40 > ctx->device_local_heap_size() / 2) fails(r, "more than half the device's memory");
  r.width = 64;
  r.height = 64;
  r.camera = render::Camera{glm::vec3(1, 2, 3), glm::vec3(1, 2, 3), 40.0f};
  fails(r, "eye is at the target");
  r.camera = render::Camera{glm::vec3(NAN, 2, 3), glm::vec3(1, 2, 3), 40.0f};
  fails(r, "finite");
  // A direction that underflows float32 (NaN view matrix), and one below 1e-6 of the model's
  // size (CesiumMan is about 1.5 m): errors, not blank pictures.
  r.camera = render::Camera{glm::vec3(0, 0, 1e-30f), glm::vec3(0), 40.0f};
  fails(r, "less than 1e-6 of the scene's size");
  r.camera = render::Camera{glm::vec3(0, 1, 1e-6f), glm::vec3(0, 1, 0), 40.0f};
  fails(r, "less than 1e-6 of the scene's size");
  r.camera = render::Camera{glm::vec3(3e38f, 0, 0), glm::vec3(-3e38f, 0, 0), 40.0f};
  fails(r, "not finite");
  // 1e-4 of the size is a valid (close) view.
  r.camera = render::Camera{glm::vec3(0, 1, 3e-4f), glm::vec3(0, 1, 0), 40.0f};
  EXPECT_NO_THROW(renderer.render(r));
  r.camera.reset();
  std::vector<render::DrawItem> bad = items;
  bad[0].mesh = 99;
  r.items = bad;
  fails(r, "unknown mesh");
  bad = items;
  bad[0].vertices.count -= 1;
  r.items = bad;
  fails(r, "vertex count");
  bad = items;
  bad[0].vertices.stride = 20;
  r.items = bad;
  fails(r, "output layout");
  r.items = {};
  fails(r, "nothing to draw");
}

// The projection of a box's corners, grown by `margin` pixels.
PixelBox projected_box(const render::Picture& pic, const render::Bounds& b, int margin) {
  PixelBox box;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 p((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
    const glm::vec3 px = render::project_to_pixel(pic.view_proj, pic.width, pic.height, p);
    EXPECT_GT(px.z, 0.0f);
    box.x0 = std::min(box.x0, int(std::floor(px.x)) - margin), box.x1 = std::max(box.x1, int(std::ceil(px.x)) + margin);
    box.y0 = std::min(box.y0, int(std::floor(px.y)) - margin), box.y1 = std::max(box.y1, int(std::ceil(px.y)) + margin);
  }
  return box;
}

bool inside(const PixelBox& b, uint32_t x, uint32_t y) { return int(x) >= b.x0 && int(x) <= b.x1 && int(y) >= b.y0 && int(y) <= b.y1; }

// CesiumMan skinned with `world`, drawn with the ground on.
render::Picture draw_placed(gpu::Evaluator& ev, render::Renderer& renderer, const io::Asset& man,
                            uint32_t mesh, const glm::mat4& world, std::optional<render::Camera> camera) {
  gpu::Instance in;
  in.skeleton = SkeletonId(0);
  in.clip = ClipId(0);
  in.mesh = MeshId(0);
  in.time = 0.4f;
  in.world = world;
  EXPECT_TRUE(ev.evaluate(std::span(&in, 1)).ok());
  render::DrawItem item;
  item.mesh = mesh;
  item.vertices = ev.vertex_range(0);
  item.has_normals = !man.meshes[0].normals.empty();
  render::SnapshotRequest request;
  request.width = 480;
  request.height = 270;
  request.items = std::span(&item, 1);
  request.camera = camera;
  return renderer.render(request);
}

TEST_F(RenderTest, GroundIsFixedInTheWorld) {
  // SPEC 11: with one camera, pictures differ only where the characters are, whatever their size
  // and place (a character at full size, one at 1/100 elsewhere, one 100 times larger far away).
  const io::Asset man = io::load_model(std::string(VKSKIN_MODELS_DIR) + "/CesiumMan.glb");
  gpu::Evaluator& ev = make_evaluator();
  ASSERT_EQ(ev.add_skeleton(man.skeleton), SkeletonId(0));
  ASSERT_EQ(ev.add_clip(SkeletonId(0), man.clips[0]), ClipId(0));
  ASSERT_EQ(ev.add_mesh(SkeletonId(0), man.meshes[0]), MeshId(0));
  render::Renderer renderer(*ctx);
  const uint32_t mesh = renderer.add_mesh(man.meshes[0]);
  const render::Camera camera{glm::vec3(2.5f, 1.6f, 4.0f), glm::vec3(0.0f, 0.5f, 0.0f), 40.0f};
  const glm::mat4 worlds[] = {glm::mat4(1.0f), glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(-1.0f, 0.0f, 1.0f)), glm::vec3(0.01f)),
                              glm::scale(glm::translate(glm::mat4(1.0f), glm::vec3(-500.0f, 0.0f, -800.0f)), glm::vec3(100.0f))};
  std::vector<render::Picture> pics;
  std::vector<PixelBox> boxes;
  for (const glm::mat4& w : worlds) {
    pics.push_back(draw_placed(ev, renderer, man, mesh, w, camera));
    boxes.push_back(projected_box(pics.back(), pics.back().bounds, 2));
  }
  for (size_t k = 1; k < pics.size(); ++k) {
    size_t outside = 0, changed = 0, inside_changed = 0;
    for (uint32_t y = 0; y < pics[0].height; ++y) {
      for (uint32_t x = 0; x < pics[0].width; ++x) {
        const size_t i = (size_t(y) * pics[0].width + x) * 4;
        const bool differs = !std::equal(&pics[0].rgba[i], &pics[0].rgba[i] + 4, &pics[k].rgba[i]);
        if (inside(boxes[0], x, y) || inside(boxes[k], x, y)) {
          inside_changed += differs;
          continue;
        }
        ++outside;
        changed += differs;
      }
    }
    std::printf("placement %zu: %zu of %zu pixels outside the boxes changed, %zu inside\n", k, changed, outside, inside_changed);
    EXPECT_EQ(changed, 0u) << "placement " << k;
    EXPECT_GT(inside_changed, 500u) << "placement " << k;
    EXPECT_GT(outside, size_t(pics[0].width) * pics[0].height / 2);
  }
}

TEST_F(RenderTest, GroundBrightnessDoesNotDependOnTheScale) {
  // Default framing of the same pose at 0.003, 1 and 70 times its size: the same picture up to
  // where the 10^k grid lines fall, so the ground's mean colour outside the model agrees.
  const io::Asset man = io::load_model(std::string(VKSKIN_MODELS_DIR) + "/CesiumMan.glb");
  gpu::Evaluator& ev = make_evaluator();
  ev.add_skeleton(man.skeleton);
  ev.add_clip(SkeletonId(0), man.clips[0]);
  ev.add_mesh(SkeletonId(0), man.meshes[0]);
  render::Renderer renderer(*ctx);
  const uint32_t mesh = renderer.add_mesh(man.meshes[0]);
  std::vector<double> means;
  for (const float scale : {3e-3f, 1.0f, 70.0f}) {
    const render::Picture pic = draw_placed(ev, renderer, man, mesh, glm::scale(glm::mat4(1.0f), glm::vec3(scale)), std::nullopt);
    const PixelBox box = projected_box(pic, pic.bounds, 2);
    double sum = 0.0;
    size_t n = 0;
    for (uint32_t y = pic.height / 2; y < pic.height; ++y) {  // the lower half: ground, not haze
      for (uint32_t x = 0; x < pic.width; ++x) {
        if (inside(box, x, y)) continue;
        const uint8_t* p = &pic.rgba[(size_t(y) * pic.width + x) * 4];
        sum += (p[0] + p[1] + p[2]) / 3.0;
        ++n;
      }
    }
    ASSERT_GT(n, 10000u);
    means.push_back(sum / double(n));
    std::printf("scale %g: ground mean %.2f over %zu pixels\n", double(scale), means.back(), n);
  }
  EXPECT_NEAR(means[0], means[1], 3.0);
  EXPECT_NEAR(means[2], means[1], 3.0);
}

TEST(RenderCamera, ViewRaysMatchTheProjection) {
  // eye + d * ray(x, y) projects to device (x, y) at view depth d, for the ground shader's rays.
  for (const render::Camera& c : {render::Camera{glm::vec3(2, 3, 5), glm::vec3(0, 1, 0), 40.0f},
                                  render::Camera{glm::vec3(0, 10, 0), glm::vec3(0.0f), 60.0f},
                                  render::Camera{glm::vec3(-4, -1, 2), glm::vec3(1, 0.5f, -3), 25.0f}}) {
    const uint32_t w = 320, h = 180;
    const glm::mat4 vp = render::view_projection(c, w, h, {0.1f, 100.0f});
    const render::ViewRays rays = render::view_rays(c, w, h);
    EXPECT_NEAR(glm::length(rays.forward), 1.0f, 1e-6f);
    for (const glm::vec2 ndc : {glm::vec2(0, 0), glm::vec2(-1, -1), glm::vec2(1, -1), glm::vec2(0.3f, 0.8f)}) {
      const float d = 7.0f;
      const glm::vec3 ray = rays.forward + ndc.x * rays.dx + ndc.y * rays.dy;
      EXPECT_NEAR(glm::dot(ray, rays.forward), 1.0f, 1e-6f);
      const glm::vec3 px = render::project_to_pixel(vp, w, h, c.eye + d * ray);
      EXPECT_NEAR(px.x, (ndc.x * 0.5f + 0.5f) * float(w), 1e-3f);
      EXPECT_NEAR(px.y, (ndc.y * 0.5f + 0.5f) * float(h), 1e-3f);
      EXPECT_NEAR(px.z, d, 1e-4f);  // w = view depth
    }
  }
}

TEST(RenderCamera, FramingFitsEveryCornerOfTheBox) {
  const render::Bounds b{glm::vec3(-1, 0, -2), glm::vec3(3, 2, 4)};
  for (const glm::uvec2 size : {glm::uvec2(1280, 720), glm::uvec2(360, 720), glm::uvec2(500, 500)}) {
    const render::Camera c = render::frame_bounds(b, size.x, size.y, 40.0f);
    EXPECT_EQ(c.target, b.center());
    const glm::mat4 vp = render::view_projection(c, size.x, size.y, render::depth_range(c, b));
    // Every corner inside, 4% margin; some corner at the margin (the framing is tight).
    float closest = 1.0f;
    for (int i = 0; i < 8; ++i) {
      const glm::vec3 p((i & 1) ? b.max.x : b.min.x, (i & 2) ? b.max.y : b.min.y, (i & 4) ? b.max.z : b.min.z);
      const glm::vec3 px = render::project_to_pixel(vp, size.x, size.y, p);
      const float fx = px.x / float(size.x), fy = px.y / float(size.y);
      EXPECT_GT(px.z, 0.0f);
      EXPECT_GE(fx, 0.039f);
      EXPECT_LE(fx, 0.961f);
      EXPECT_GE(fy, 0.039f);
      EXPECT_LE(fy, 0.961f);
      closest = std::min({closest, fx, 1.0f - fx, fy, 1.0f - fy});
    }
    EXPECT_NEAR(closest, 0.04f, 0.002f) << size.x << "x" << size.y;
  }
}

TEST(RenderCamera, AgentColoursAreDistinctAndStable) {
  for (uint32_t i = 0; i < 16; ++i) {
    const glm::vec3 c = render::agent_color(i);
    EXPECT_EQ(c, render::agent_color(i));
    EXPECT_GE(glm::min(c.r, glm::min(c.g, c.b)), 0.0f);
    EXPECT_LE(glm::max(c.r, glm::max(c.g, c.b)), 1.0f);
    for (uint32_t j = 0; j < i; ++j) EXPECT_GT(glm::length(c - render::agent_color(j)), 0.02f) << i << " " << j;
  }
}

TEST(RenderCamera, ViewProjectionMapsTargetToCentreAndUpToTop) {
  const render::Camera c{glm::vec3(0, 1, 5), glm::vec3(0, 1, 0), 40.0f};
  const glm::mat4 vp = render::view_projection(c, 200, 100, {0.1f, 100.0f});
  const glm::vec3 centre = render::project_to_pixel(vp, 200, 100, c.target);
  EXPECT_NEAR(centre.x, 100.0f, 1e-3);
  EXPECT_NEAR(centre.y, 50.0f, 1e-3);
  // A point tan(20 deg) * 5 above the target sits on the top edge.
  const glm::vec3 top = render::project_to_pixel(vp, 200, 100, glm::vec3(0, 1 + 5 * std::tan(glm::radians(20.0f)), 0));
  EXPECT_NEAR(top.y, 0.0f, 1e-3);
  // +x is to the right for a camera on +z looking at -z.
  EXPECT_GT(render::project_to_pixel(vp, 200, 100, glm::vec3(1, 1, 0)).x, 100.0f);
  // Straight down works (up falls back off +Y) and stays finite.
  const glm::mat4 down = render::view_projection({glm::vec3(0, 10, 0), glm::vec3(0), 40.0f}, 100, 100, {0.1f, 100.0f});
  EXPECT_TRUE(std::isfinite(render::project_to_pixel(down, 100, 100, glm::vec3(1, 0, 1)).x));
}

}  // namespace
}  // namespace vkskin
