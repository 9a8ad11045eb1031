// SPDX-License-Identifier: MIT
// vkskin snapshot: one pose of a model drawn headless to a PNG (SPEC 11, docs/snapshots.md "Snapshots").
//
// The evaluator skins one instance per skinned primitive; the renderer draws each straight from
// Evaluator::vertex_range (no vertex readback). A scene snapshot is the same call with one
// DrawItem per agent and primitive (see docs/snapshots.md: how scenes plug in).
#include "app/commands.hpp"
#include "app/common.hpp"
#include "vkskin/runtime/evaluate.hpp"
#include "app/gpu_session.hpp"
#include "app/output.hpp"
#include "app/parse.hpp"

#include "vkskin/cpu/morph.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/render/png.hpp"
#include "vkskin/render/renderer.hpp"

#include <filesystem>
#include <string_view>

namespace vkskin::app {

namespace {

std::vector<std::string_view> split(std::string_view text, char sep) {
  std::vector<std::string_view> parts;
  size_t start = 0;
  for (size_t i = 0; i <= text.size(); ++i) {
    if (i == text.size() || text[i] == sep) {
      parts.push_back(text.substr(start, i - start));
      start = i + 1;
    }
  }
  return parts;
}

std::string default_output(const std::string& file) {
  return std::filesystem::path(file).stem().string() + ".png";
}

}  // namespace

void parse_size(const std::string& text, uint32_t& width, uint32_t& height) {
  const std::vector<std::string_view> parts = split(text, 'x');
  if (parts.size() != 2) throw bad_option("--size", text, "expected WIDTHxHEIGHT, e.g. 1280x720");
  width = uint32_t(parse_count(parts[0], "--size", 1, UINT32_MAX));
  height = uint32_t(parse_count(parts[1], "--size", 1, UINT32_MAX));
}

CameraText parse_camera(const std::string& text) {
  const std::vector<std::string_view> halves = split(text, ':');
  const std::string form = "expected ex,ey,ez:tx,ty,tz (eye and target in metres)";
  if (halves.size() != 2) throw bad_option("--camera", text, form);
  CameraText out{};
  for (int h = 0; h < 2; ++h) {
    const std::vector<std::string_view> xyz = split(halves[size_t(h)], ',');
    if (xyz.size() != 3) throw bad_option("--camera", text, form);
    for (int c = 0; c < 3; ++c) (h == 0 ? out.eye : out.target)[c] = parse_time(xyz[size_t(c)], "--camera");
  }
  if (out.eye[0] == out.target[0] && out.eye[1] == out.target[1] && out.eye[2] == out.target[2]) {
    throw bad_option("--camera", text, "the eye is at the target point (no view direction)");
  }
  return out;
}

int run_snapshot(const SnapshotArgs& args) {
  if (std::filesystem::path(args.file).extension() == ".json") return run_scene_snapshot(args);
  const std::string file = file_label(args.file);
  try {
    if (args.frame || args.frames) throw Error("command line: --frame", "only a scene (.json) has frames (use --time)");
    const std::optional<CameraText>& camera_text = args.camera;
    // Created first: a bad --out fails before any work; nothing is left when anything fails.
    OutputFile out(args.out ? *args.out : default_output(args.file), {args.file});
    io::Asset asset = io::load_model(args.file);
    out.protect(asset.sources);
    print_warnings(asset);
    const std::optional<size_t> clip = resolve_clip(asset, args.clip);
    if (asset.meshes.empty()) throw Error(asset.file_name, "has no skinned mesh to draw");

    GpuSession session(args.device, asset.file_name);
    gpu::Evaluator& evaluator = session.evaluator();
    const GpuAsset uploaded = upload_asset(evaluator, asset);
    render::Renderer renderer(session.context());

    // Morph targets (SPEC 14) at the clip's weights, as eval samples them.
    std::vector<float> morph_weights;
    std::vector<gpu::Instance> instances;
    std::vector<uint32_t> render_mesh;
    for (size_t m = 0; m < asset.meshes.size(); ++m) {
      gpu::Instance instance;
      instance.morph_first = uint32_t(morph_weights.size());
      for (double w : cpu::sample_morph_weights(asset.meshes[m], clip ? &asset.clips[*clip] : nullptr, args.time)) {
        morph_weights.push_back(float(w));
      }
      instance.skeleton = uploaded.skeleton;
      instance.clip = clip ? uploaded.clips[*clip] : kNoClip;
      instance.mesh = uploaded.meshes[m];
      instance.time = float(args.time);
      instances.push_back(instance);
      render_mesh.push_back(renderer.add_mesh(asset.meshes[m]));
    }
    gpu::FrameOptions options;
    options.skinning = args.dual_quaternion ? gpu::SkinningMethod::DualQuaternion : gpu::SkinningMethod::LinearBlend;
    options.morph_weights = morph_weights;
    const gpu::Status status = evaluator.evaluate(instances, options);
    if (!status) throw Error(asset.file_name + ": gpu", gpu::describe(status));

    std::vector<render::DrawItem> items;
    for (size_t i = 0; i < instances.size(); ++i) {
      render::DrawItem item;
      item.mesh = render_mesh[i];
      item.vertices = evaluator.vertex_range(uint32_t(i));
      item.has_normals = !asset.meshes[i].normals.empty();
      items.push_back(item);
    }
    render::SnapshotRequest request;
    request.width = args.width;
    request.height = args.height;
    request.items = items;
    request.grid = args.grid;
    if (camera_text) {
      render::Camera camera;
      camera.eye = glm::vec3(float(camera_text->eye[0]), float(camera_text->eye[1]), float(camera_text->eye[2]));
      camera.target = glm::vec3(float(camera_text->target[0]), float(camera_text->target[1]), float(camera_text->target[2]));
      request.camera = camera;
    }
    const render::Picture picture = renderer.render(request);
    session.check_validation(asset.file_name);
    out.write(render::encode_png(picture.rgba, picture.width, picture.height));
    out.commit();
    return 0;
  } catch (...) {
    return report_exception(file);
  }
}

}  // namespace vkskin::app
