// SPDX-License-Identifier: MIT
#include "vkskin/render/png.hpp"

#include "vkskin/model/error.hpp"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_WRITE_STATIC
#define STBI_WRITE_NO_STDIO
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

#include <climits>

namespace vkskin::render {

namespace {
void append(void* context, void* data, int size) {
  static_cast<std::string*>(context)->append(static_cast<const char*>(data), size_t(size));
}
}  // namespace

std::string encode_png(std::span<const uint8_t> rgba, uint32_t width, uint32_t height) {
  if (width == 0 || height == 0 || rgba.size() != size_t(width) * height * 4) {
    throw Error("png", "pixel data does not match " + std::to_string(width) + "x" + std::to_string(height));
  }
  if (uint64_t(width) * 4 > INT_MAX || height > INT_MAX) throw Error("png", "picture too large");
  std::string out;
  if (stbi_write_png_to_func(append, &out, int(width), int(height), 4, rgba.data(), int(width * 4)) == 0) {
    throw Error("png", "the encoder failed (out of memory?)");
  }
  return out;
}

}  // namespace vkskin::render
