// SPDX-License-Identifier: MIT
// glTF containers: the GLB chunk layout, data: URIs (base64) and external buffer files.
// Buffers that name the same file (after %XX decoding and normalization) or the GLB BIN chunk
// share one copy of its bytes, so a file cannot multiply its size by aliasing (SPEC section 8).
#include "io/detail.hpp"
#include "io/gltf_doc.hpp"
#include "vkskin/model/text.hpp"

#include <algorithm>
#include <cstring>
#include <map>

namespace vkskin::io::gltf {

namespace {

using detail::at;
namespace fs = std::filesystem;

uint32_t read_u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// RFC 3986 percent-decoding only: '+' is a literal plus in a URI path (it means space only in
// HTML form data), so "a+b.bin" names the file a+b.bin.
std::string percent_decode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && hex_value(s[i + 1]) >= 0 && hex_value(s[i + 2]) >= 0) {
      out.push_back(static_cast<char>(hex_value(s[i + 1]) * 16 + hex_value(s[i + 2])));
      i += 2;
    } else {
      out.push_back(s[i]);
    }
  }
  return out;
}

int base64_value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+' || c == '-') return 62;
  if (c == '/' || c == '_') return 63;
  return -1;
}

// Decodes the payload of a base64 data: URI; throws naming the item on a bad character.
std::vector<uint8_t> base64_decode(const char* p, size_t n, const std::string& file, const std::string& item) {
  while (n > 0 && p[n - 1] == '=') --n;
  std::vector<uint8_t> out;
  out.reserve(n / 4 * 3 + 3);
  uint32_t acc = 0;
  int bits = 0;
  for (size_t i = 0; i < n; ++i) {
    const int v = base64_value(p[i]);
    if (v < 0) {
      throw Error(at(file, item), "data: URI has an invalid base64 character \"" + printable(std::string(1, p[i])) +
                                      "\" at offset " + std::to_string(i));
    }
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(uint8_t(acc >> bits));
    }
  }
  if (bits >= 6) throw Error(at(file, item), "data: URI base64 payload has a dangling character");
  return out;
}

// Checks one external URI and returns its canonical path (throws naming the item otherwise).
fs::path resolve_uri(const std::string& uri, const fs::path& base_dir, const std::string& file, const std::string& item) {
  const std::string decoded = percent_decode(uri);
  const std::string quoted = "uri \"" + printable(uri, 80) + "\"";
  if (decoded.empty()) throw Error(at(file, item), "empty uri");
  if (decoded.find('\0') != std::string::npos) throw Error(at(file, item), quoted + " contains a NUL character");
  const size_t colon = decoded.find(':');
  const size_t slash = decoded.find_first_of("/\\");
  if (colon != std::string::npos && (slash == std::string::npos || colon < slash)) {
    throw Error(at(file, item), quoted + " has a scheme or drive; only relative paths and data: URIs are allowed");
  }
  if (decoded[0] == '/' || decoded[0] == '\\') {
    throw Error(at(file, item), quoted + " is an absolute path; only paths inside the model's folder are allowed");
  }
  if (decoded.find('\\') != std::string::npos) throw Error(at(file, item), quoted + " contains a backslash");
  const fs::path rel = fs::path(decoded).lexically_normal();
  for (const auto& part : rel) {
    if (part == "..") throw Error(at(file, item), quoted + " leaves the model's folder");
  }
  if (base_dir.empty()) {
    throw Error(at(file, item), quoted + " is external, but this input has no folder to resolve it in");
  }
  std::error_code ec;
  const fs::path full = fs::weakly_canonical(base_dir / rel, ec);
  if (ec || !fs::exists(full, ec)) throw Error(at(file, item), quoted + ": file not found next to the model", ErrorCode::Io);
  const auto [end, _] = std::mismatch(base_dir.begin(), base_dir.end(), full.begin(), full.end());
  if (end != base_dir.end()) throw Error(at(file, item), quoted + " resolves outside the model's folder");
  if (!fs::is_regular_file(full, ec)) throw Error(at(file, item), quoted + " is not a regular file", ErrorCode::Io);
  return full;
}

}  // namespace

GlbChunks split_glb(const uint8_t* data, size_t size, const std::string& file) {
  if (size < 12) {
    throw Error(at(file, "GLB header"), "file is " + std::to_string(size) + " bytes, shorter than the 12-byte header");
  }
  if (std::memcmp(data, "glTF", 4) != 0) throw Error(at(file, "GLB header"), "wrong magic (expected \"glTF\")");
  const uint32_t version = read_u32(data + 4);
  if (version != 2) {
    throw Error(at(file, "GLB header"), "unsupported container version " + std::to_string(version) + " (expected 2)", ErrorCode::Unsupported);
  }
  const uint64_t length = read_u32(data + 8);
  if (length > size) {
    throw Error(at(file, "GLB header"), "truncated: header says " + std::to_string(length) + " bytes, file has " +
                                            std::to_string(size));
  }
  if (length < 20) throw Error(at(file, "GLB header"), "length " + std::to_string(length) + " leaves no room for the JSON chunk");
  GlbChunks out;
  uint64_t pos = 12;
  int index = 0;
  // All arithmetic in uint64 on values below 2^32 + 20: no overflow possible.
  while (pos < length) {
    const std::string item = "GLB chunk " + std::to_string(index);
    if (length - pos < 8) throw Error(at(file, item), "truncated chunk header at byte " + std::to_string(pos));
    const uint64_t chunk_length = read_u32(data + pos);
    const uint32_t type = read_u32(data + pos + 4);
    if (chunk_length > length - pos - 8) {
      throw Error(at(file, item), "truncated: chunk of " + std::to_string(chunk_length) + " bytes at byte " +
                                      std::to_string(pos) + " exceeds the file length " + std::to_string(length));
    }
    if (chunk_length % 4 != 0) throw Error(at(file, item), "length " + std::to_string(chunk_length) + " is not a multiple of 4");
    const std::span<const uint8_t> body(data + pos + 8, size_t(chunk_length));
    if (index == 0) {
      if (type != 0x4E4F534Au) throw Error(at(file, item), "first chunk is not JSON");
      if (chunk_length == 0) throw Error(at(file, item), "empty JSON chunk");
      out.json = body;
    } else if (type == 0x004E4942u) {
      if (index != 1) throw Error(at(file, item), "BIN chunk must be the second chunk");
      out.bin = body;
      out.has_bin = true;
    } else if (type == 0x4E4F534Au) {
      throw Error(at(file, item), "second JSON chunk");
    }  // other chunk types are skipped (glTF 2.0 section 4.4.3)
    pos += 8 + chunk_length;
    ++index;
  }
  return out;
}

BufferSet load_buffers(const Document& doc, const GlbChunks* glb, const fs::path& base_dir, const std::string& file) {
  BufferSet set;
  std::map<fs::path, size_t> files;  // canonical path -> index into set.owned
  for (size_t i = 0; i < doc.buffers.size(); ++i) {
    const BufferDoc& b = doc.buffers[i];
    const std::string item = "buffer " + std::to_string(i);
    LoadedBuffer lb;
    std::span<const uint8_t> bytes;
    if (!b.has_uri) {
      if (glb != nullptr && i == 0 && glb->has_bin) {
        bytes = glb->bin;
      } else if (b.meshopt_fallback) {
        set.buffers.push_back(lb);  // placeholder: only views decoded from other buffers use it
        continue;
      } else {
        throw Error(at(file, item), glb != nullptr && i == 0 ? "has no uri and the GLB has no BIN chunk"
                                                             : "has no uri (only the first buffer of a GLB may omit it)");
      }
    } else if (b.uri.rfind("data:", 0) == 0) {
      const size_t comma = b.uri.find(',');
      if (comma == std::string::npos || b.uri.compare(comma >= 7 ? comma - 7 : 0, 7, ";base64") != 0) {
        throw Error(at(file, item), "data: URI is not base64 (expected \"data:...;base64,\")");
      }
      set.owned.push_back(std::make_unique<std::vector<uint8_t>>(
          base64_decode(b.uri.data() + comma + 1, b.uri.size() - comma - 1, file, item)));
      bytes = *set.owned.back();
      set.bytes_read += bytes.size();
    } else {
      const fs::path full = resolve_uri(b.uri, base_dir, file, item);
      auto it = files.find(full);
      if (it == files.end()) {
        auto data = std::make_unique<std::vector<uint8_t>>(detail::read_file(full, file, item));
        set.bytes_read += data->size();
        if (set.bytes_read > detail::kMaxTotalBytes) {
          throw Error(at(file, item), "the buffers' files add up to more than the limit of " +
                                          std::to_string(detail::kMaxTotalBytes) + " bytes", ErrorCode::Limit);
        }
        if (std::optional<SourceFile> source = identify_file(full)) set.sources.push_back(std::move(*source));
        set.owned.push_back(std::move(data));
        it = files.emplace(full, set.owned.size() - 1).first;
      }
      bytes = *set.owned[it->second];
    }
    // GLB pads the BIN chunk to 4 bytes; any buffer may be longer than it says, never shorter.
    if (bytes.size() < b.byte_length) {
      throw Error(at(file, item), "byteLength " + std::to_string(b.byte_length) + " exceeds the " +
                                      std::to_string(bytes.size()) + " bytes of its data");
    }
    lb.bytes = bytes.first(size_t(b.byte_length));
    lb.has_data = true;
    set.buffers.push_back(lb);
  }
  return set;
}

std::vector<SourceFile> image_sources(const Document& doc, const fs::path& base_dir) {
  std::vector<SourceFile> out;
  if (base_dir.empty()) return out;
  for (const std::string& uri : doc.image_uris) {
    if (uri.rfind("data:", 0) == 0) continue;
    try {
      if (std::optional<SourceFile> source = identify_file(resolve_uri(uri, base_dir, "", ""))) out.push_back(std::move(*source));
    } catch (const Error&) {
      // Not a file inside the folder: nothing there to protect.
    }
  }
  return out;
}

}  // namespace vkskin::io::gltf
