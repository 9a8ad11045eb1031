// SPDX-License-Identifier: MIT
// The streamed compact JSON writer of `eval` (SPEC 4 and the scene form of SPEC 10): numbers and
// strings come out byte for byte as nlohmann's dump() prints them, without building a DOM.
#pragma once

#include "app/common.hpp"
#include "app/output.hpp"
#include "vkskin/io/asset.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace vkskin::app {

// Compact JSON text written through a 64 KiB buffer to the --out file or stdout (both throw on a
// failed write, so ENOSPC and EPIPE stay errors).
class JsonWriter {
 public:
  explicit JsonWriter(OutputFile* out) : out_(out) { buffer_.reserve(kCapacity); }

  void raw(std::string_view text) {
    if (buffer_.size() + text.size() > kCapacity) flush();
    buffer_.append(text);
  }
  void raw(char c) {
    if (buffer_.size() + 1 > kCapacity) flush();
    buffer_.push_back(c);
  }
  // As nlohmann's serializer: the number checked finite by check_pose/the caller.
  void number(double x) {
    char text[64];
    const char* end = nlohmann::detail::to_chars(text, text + sizeof text, x);
    raw(std::string_view(text, size_t(end - text)));
  }
  template <class Int>
  void integer(Int x) {
    char text[32];
    const auto [end, ec] = std::to_chars(text, text + sizeof text, x);
    raw(std::string_view(text, size_t(end - text)));
  }
  // File text: json_text (invalid UTF-8 bytes read as Latin-1), then escaped as dump() does with
  // ensure_ascii = false: \" \\ \b \t \n \f \r, other control characters as \u00xx, the rest as is.
  void string(std::string_view file_text) {
    const std::string text = json_text(file_text);
    raw('"');
    for (const char ch : text) {
      const unsigned char c = static_cast<unsigned char>(ch);
      switch (c) {
        case '"': raw("\\\""); break;
        case '\\': raw("\\\\"); break;
        case 0x08: raw("\\b"); break;
        case 0x09: raw("\\t"); break;
        case 0x0a: raw("\\n"); break;
        case 0x0c: raw("\\f"); break;
        case 0x0d: raw("\\r"); break;
        default:
          if (c <= 0x1f) {
            static const char kHex[] = "0123456789abcdef";
            const char escape[6] = {'\\', 'u', '0', '0', kHex[c >> 4], kHex[c & 15]};
            raw(std::string_view(escape, 6));
          } else {
            raw(ch);
          }
      }
    }
    raw('"');
  }
  void flush() {
    if (buffer_.empty()) return;
    if (out_ != nullptr) {
      out_->write(buffer_);
    } else {
      write_stdout(buffer_);
    }
    buffer_.clear();
  }

 private:
  static constexpr size_t kCapacity = size_t(64) << 10;
  OutputFile* out_;
  std::string buffer_;
};

inline void write_vec3s(JsonWriter& w, const std::vector<glm::dvec3>& v) {
  w.raw('[');
  for (size_t k = 0; k < v.size(); ++k) {
    if (k > 0) w.raw(',');
    w.number(v[k].x);
    w.raw(',');
    w.number(v[k].y);
    w.raw(',');
    w.number(v[k].z);
  }
  w.raw(']');
}

// One object of SPEC 4's "primitives" array ("normals" null when the mesh has none).
inline void write_primitive(JsonWriter& w, const io::SkinnedPrimitive& sp, const std::vector<glm::dvec3>& positions,
                            const std::vector<glm::dvec3>& normals, const std::vector<double>& morph_weights,
                            bool first) {
  w.raw(first ? "{\"node\":" : ",{\"node\":");
  w.integer(sp.node);
  w.raw(",\"mesh\":");
  w.integer(sp.mesh);
  w.raw(",\"primitive\":");
  w.integer(sp.primitive);
  w.raw(",\"skin\":");
  if (sp.skin < 0) {
    w.raw("null");  // a morph-only primitive (SPEC 14)
  } else {
    w.integer(sp.skin);
  }
  w.raw(",\"vertex_count\":");
  w.integer(positions.size());
  w.raw(",\"positions\":");
  write_vec3s(w, positions);
  w.raw(",\"normals\":");
  if (normals.empty()) {
    w.raw("null");
  } else {
    write_vec3s(w, normals);
  }
  w.raw(",\"morph_weights\":[");
  for (size_t k = 0; k < morph_weights.size(); ++k) {
    if (k > 0) w.raw(',');
    w.number(morph_weights[k]);
  }
  w.raw("]}");
}

}  // namespace vkskin::app
