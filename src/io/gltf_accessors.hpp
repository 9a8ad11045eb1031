// SPDX-License-Identifier: MIT
// Accessor and bufferView reading for the glTF importer: every byte range is computed with
// overflow checks and checked before anything is allocated; compressed views (meshopt) are
// decoded once, on first use, and their size is bounded before decoding.
#pragma once

#include "io/gltf_doc.hpp"
#include "vkskin/model/error.hpp"

#include <map>

namespace vkskin::io::gltf {

// Which types / component types a use accepts.
struct AccessorRule {
  std::vector<Type> types;
  bool allow_float = true;
  std::vector<int> normalized_ints;  // integer component types accepted with normalized: true
  std::vector<int> raw_ints;         // integer component types accepted with normalized: false
};

struct AccessorData {
  size_t count = 0;
  int components = 0;
  std::vector<double> values;  // count * components, dequantized
  double at(size_t element, int c) const { return values[element * size_t(components) + size_t(c)]; }
};

// Decoded bytes beyond which a compressed view or primitive is refused: 64 x its compressed
// size + 64 MiB (far above real compression ratios, far below what a forged count could ask).
uint64_t decoded_limit(uint64_t compressed_bytes);

class Accessors {
 public:
  // total_bytes: the file plus the distinct bytes of its buffers (the budget of SPEC 8).
  Accessors(const Document& doc, const BufferSet& buffers, const std::string& file, uint64_t total_bytes);

  // Checks every bufferView and accessor byte range (no data is read).
  void check_all();
  // The bytes of a bufferView (decoded when compressed).
  std::span<const uint8_t> view_bytes(int64_t view, const std::string& item);
  // Type/component rule check, then the dequantized values.
  AccessorData read(int64_t index, const std::string& use, const AccessorRule& rule);
  // The elements that may be non-zero: for a sparse accessor without a bufferView only its sparse
  // entries (`rows` lists them, ascending; element k of the result is row rows[k]), so that
  // memory follows the entries, not count; otherwise every element (read(); `rows` empty).
  AccessorData read_rows(int64_t index, const std::string& use, const AccessorRule& rule, std::vector<uint32_t>& rows);
  // Type/component rule check only (for a Draco-decoded attribute).
  const AccessorDoc& checked(int64_t index, const std::string& use, const AccessorRule& rule) const;

  uint64_t total_bytes() const { return total_bytes_; }
  void add_decoded(uint64_t bytes, const std::string& item);

 private:
  [[noreturn]] void fail(const std::string& item, const std::string& problem, ErrorCode code = ErrorCode::Format) const;
  void check_view(int64_t view, const std::string& item) const;
  // Checks that count elements at byte_offset fit the view; returns the stride.
  uint64_t check_range(const std::string& item, int64_t view, uint64_t byte_offset, uint64_t count, int component,
                       int components) const;
  void check_accessor(int64_t index, bool allocating) const;
  void read_sparse(int64_t index, std::vector<uint32_t>& rows, std::vector<double>& values);
  void read_elements(const std::string& item, int64_t view, uint64_t byte_offset, uint64_t count, int component,
                     int components, bool normalized, double* out);

  const Document& doc_;
  const BufferSet& buffers_;
  const std::string& file_;
  uint64_t total_bytes_;
  std::map<int64_t, std::vector<uint8_t>> decoded_;  // meshopt views, by view index
};

}  // namespace vkskin::io::gltf
