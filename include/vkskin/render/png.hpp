// SPDX-License-Identifier: MIT
// PNG encoding of a picture (stb_image_write, Debian libstb-dev): 8-bit RGBA, row 0 = top. The
// encoder has no time stamp or other varying field, so equal pixels give equal bytes.
#pragma once

#include <cstdint>
#include <span>
#include <string>

namespace vkskin::render {

/// Throws vkskin::Error("png", ...) when the sizes disagree or the encoder fails.
std::string encode_png(std::span<const uint8_t> rgba, uint32_t width, uint32_t height);

}  // namespace vkskin::render
