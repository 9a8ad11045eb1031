// SPDX-License-Identifier: MIT
// vkskin::Error::code(): the kind of failure beside the message (io, format, unsupported, limit,
// invalid argument), set where the importers know it and kept when an error is rethrown with the
// file and item prefixed. The message texts are the ones malformed_test.cpp checks.
#include "io/detail.hpp"
#include "vkskin/model/layers.hpp"
#include "vkskin/model/w1.hpp"
#include "test_util.hpp"

using namespace vkskin;
using namespace vkskin::io::test;

namespace {

// The code of the Error that loading `path` throws, with its message for the failure report.
std::pair<ErrorCode, std::string> load_code(const std::filesystem::path& path) {
  try {
    (void)io::load_model(path);
  } catch (const Error& e) {
    return {e.code(), e.what()};
  }
  ADD_FAILURE() << path << " loaded without an error";
  return {ErrorCode::Format, ""};
}

void expect_code(const std::filesystem::path& path, ErrorCode code, const std::string& message_part) {
  const auto [got, message] = load_code(path);
  EXPECT_EQ(error_code_name(got), std::string(error_code_name(code))) << message;
  EXPECT_NE(message.find(message_part), std::string::npos) << message;
}

}  // namespace

TEST(ErrorCode, Names) {
  EXPECT_STREQ(error_code_name(ErrorCode::Io), "io");
  EXPECT_STREQ(error_code_name(ErrorCode::Format), "format");
  EXPECT_STREQ(error_code_name(ErrorCode::Unsupported), "unsupported");
  EXPECT_STREQ(error_code_name(ErrorCode::Limit), "limit");
  EXPECT_STREQ(error_code_name(ErrorCode::InvalidArgument), "invalid_argument");
  const Error plain("item", "problem");
  EXPECT_EQ(plain.code(), ErrorCode::Format);
  EXPECT_STREQ(plain.what(), "item: problem");
}

TEST(ErrorCode, Importers) {
  expect_code(corpus_path("no_such_file.gltf"), ErrorCode::Io, "no such file");
  expect_code(corpus_path("uri_missing.gltf"), ErrorCode::Io, "file not found");
  expect_code(corpus_path("good.gltf").replace_extension(".obj"), ErrorCode::Unsupported, "unknown model format");
  expect_code(corpus_path("strict_unknown_required_ext.gltf"), ErrorCode::Unsupported, "required but not supported");
  expect_code(corpus_path("deep_json.gltf"), ErrorCode::Limit, "nested deeper than 64");
  expect_code(corpus_path("bvh_deep.bvh"), ErrorCode::Limit, "nested deeper than 256");
  expect_code(corpus_path("bad_magic.glb"), ErrorCode::Format, "wrong magic");
  expect_code(corpus_path("cycle.gltf"), ErrorCode::Format, "cyclic node graph");
  expect_code(corpus_path("bvh_bad_number.bvh"), ErrorCode::Format, "not a number");
}

TEST(ErrorCode, KeptWhenRethrownWithContext) {
  try {
    io::detail::rethrow_with_file(Error("layer 2", "too many", ErrorCode::Limit), "a.gltf", "animation 0");
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Limit);
    EXPECT_STREQ(e.what(), "a.gltf: animation 0: layer 2: too many");
  }
  const Character w1 = make_w1_character();
  LayerStack nine;
  nine.layers.resize(kMaxLayers + 1);
  try {
    validate_layer_stack(nine, w1.skeleton, {&w1.clip, 1}, {});
    ADD_FAILURE() << "9 layers validated";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Limit) << e.what();
  }
  LayerStack bad_clip;
  bad_clip.layers.resize(2);
  bad_clip.layers[1].clip = ClipId(5);
  try {
    validate_layer_stack(bad_clip, w1.skeleton, {&w1.clip, 1}, {});
    ADD_FAILURE() << "clip 5 of 1 validated";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ErrorCode::Format) << e.what();
    EXPECT_EQ(e.item().rfind("layer 1", 0), 0u) << e.what();
  }
}
