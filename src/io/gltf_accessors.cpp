// SPDX-License-Identifier: MIT
#include "io/gltf_accessors.hpp"

#include "io/detail.hpp"
#include "io/gltf_compression.hpp"

#include <algorithm>
#include <cstring>

namespace vkskin::io::gltf {

using detail::at;
using detail::checked_add;
using detail::checked_mul;

uint64_t decoded_limit(uint64_t compressed_bytes) {
  uint64_t limit = 0;
  if (!checked_mul(compressed_bytes, 64, limit) || !checked_add(limit, uint64_t(64) << 20, limit)) {
    return UINT64_MAX;
  }
  return limit;
}

namespace {

double read_component(const uint8_t* p, int ct, bool normalized) {
  switch (ct) {
    case kByte: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(double(v) / 127.0, -1.0) : double(v);
    }
    case kUByte: {
      uint8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? double(v) / 255.0 : double(v);
    }
    case kShort: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(double(v) / 32767.0, -1.0) : double(v);
    }
    case kUShort: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? double(v) / 65535.0 : double(v);
    }
    case kUInt: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return double(v);
    }
    default: {
      float v;
      std::memcpy(&v, p, 4);
      return double(v);
    }
  }
}

std::string component_text(int ct) {
  const char* n = component_name(ct);
  return n ? std::string(n) : "component type " + std::to_string(ct);
}

}  // namespace

Accessors::Accessors(const Document& doc, const BufferSet& buffers, const std::string& file, uint64_t total_bytes)
    : doc_(doc), buffers_(buffers), file_(file), total_bytes_(total_bytes) {}

void Accessors::fail(const std::string& item, const std::string& problem, ErrorCode code) const {
  throw Error(at(file_, item), problem, code);
}

void Accessors::add_decoded(uint64_t bytes, const std::string& item) {
  if (!checked_add(total_bytes_, bytes, total_bytes_) || total_bytes_ > detail::kMaxTotalBytes) {
    fail(item, "decoded data would exceed the limit of " + std::to_string(detail::kMaxTotalBytes) + " bytes in all");
  }
}

void Accessors::check_view(int64_t view, const std::string& item) const {
  if (view < 0 || size_t(view) >= doc_.views.size()) {
    fail(item, "bufferView " + std::to_string(view) + " does not exist (the file has " +
                   std::to_string(doc_.views.size()) + ")");
  }
  const ViewDoc& bv = doc_.views[size_t(view)];
  const std::string vitem = "bufferView " + std::to_string(view);
  auto check_buffer = [&](int64_t buffer, uint64_t offset, uint64_t length, const std::string& what) {
    if (buffer < 0 || size_t(buffer) >= doc_.buffers.size()) {
      fail(vitem, what + "buffer " + std::to_string(buffer) + " does not exist (the file has " +
                      std::to_string(doc_.buffers.size()) + ")");
    }
    const uint64_t size = doc_.buffers[size_t(buffer)].byte_length;
    uint64_t end = 0;
    if (!checked_add(offset, length, end) || end > size) {
      fail(vitem, what + "byte range " + std::to_string(offset) + "..(" + std::to_string(offset) + " + " +
                      std::to_string(length) + ") exceeds buffer " + std::to_string(buffer) + " (" +
                      std::to_string(size) + " bytes)");
    }
  };
  check_buffer(bv.buffer, bv.byte_offset, bv.byte_length, "");
  if (bv.has_meshopt) {
    const MeshoptDoc& m = bv.meshopt;
    check_buffer(m.buffer, m.byte_offset, m.byte_length, m.extension + " ");
    uint64_t size = 0;
    if (!checked_mul(m.count, m.byte_stride, size) || size != bv.byte_length) {
      fail(vitem, m.extension + " count " + std::to_string(m.count) + " x byteStride " + std::to_string(m.byte_stride) +
                      " does not equal the view's byteLength " + std::to_string(bv.byte_length));
    }
    if (size > decoded_limit(m.byte_length)) {
      fail(vitem, m.extension + " would decode " + std::to_string(m.byte_length) + " bytes into " +
                      std::to_string(size) + " (more than 64x + 64 MiB)");
    }
    if (!buffers_.buffers[size_t(m.buffer)].has_data) {
      fail(vitem, m.extension + " buffer " + std::to_string(m.buffer) + " is a fallback buffer without data");
    }
  } else if (!buffers_.buffers[size_t(bv.buffer)].has_data) {
    fail(vitem, "buffer " + std::to_string(bv.buffer) + " is a meshopt fallback without data, and the view is not compressed");
  }
}

std::span<const uint8_t> Accessors::view_bytes(int64_t view, const std::string& item) {
  check_view(view, item);
  const ViewDoc& bv = doc_.views[size_t(view)];
  if (!bv.has_meshopt) {
    return buffers_.buffers[size_t(bv.buffer)].bytes.subspan(size_t(bv.byte_offset), size_t(bv.byte_length));
  }
  auto it = decoded_.find(view);
  if (it == decoded_.end()) {
    const MeshoptDoc& m = bv.meshopt;
    const std::string vitem = "bufferView " + std::to_string(view);
    add_decoded(bv.byte_length, vitem);
    std::vector<uint8_t> out(size_t(bv.byte_length));
    const auto src = buffers_.buffers[size_t(m.buffer)].bytes.subspan(size_t(m.byte_offset), size_t(m.byte_length));
    try {
      detail::decode_meshopt_view(src, size_t(m.count), size_t(m.byte_stride), m.mode, m.filter, out, vitem);
    } catch (const Error& e) {
      detail::rethrow_with_file(e, file_, "");
    }
    it = decoded_.emplace(view, std::move(out)).first;
  }
  return it->second;
}

uint64_t Accessors::check_range(const std::string& item, int64_t view, uint64_t byte_offset, uint64_t count,
                                int component, int components) const {
  check_view(view, item);
  const ViewDoc& bv = doc_.views[size_t(view)];
  const uint64_t elem = uint64_t(component_size(component)) * uint64_t(components);
  const uint64_t stride = bv.byte_stride != 0 ? bv.byte_stride : elem;
  if (stride < elem) {
    fail(item, "bufferView " + std::to_string(view) + " byteStride " + std::to_string(stride) +
                   " is smaller than one element (" + std::to_string(elem) + " bytes)");
  }
  // Last byte needed: byte_offset + (count - 1) * stride + elem, each step overflow-checked.
  uint64_t need = 0;
  const bool fits = count > 0 && checked_mul(count - 1, stride, need) && checked_add(need, elem, need) &&
                    checked_add(need, byte_offset, need) && need <= bv.byte_length;
  if (!fits) {
    const std::string end = count > 0 && checked_mul(count - 1, stride, need) && checked_add(need, elem, need) &&
                                    checked_add(need, byte_offset, need)
                                ? std::to_string(need)
                                : "(beyond 2^64)";
    fail(item, "byte range " + std::to_string(byte_offset) + ".." + end + " (" + std::to_string(count) +
                   " elements) exceeds bufferView " + std::to_string(view) + " (" + std::to_string(bv.byte_length) +
                   " bytes)");
  }
  return stride;
}

void Accessors::check_accessor(int64_t index, bool allocating) const {
  const AccessorDoc& a = doc_.accessors[size_t(index)];
  const std::string item = "accessor " + std::to_string(index);
  const int components = type_components(a.type);
  if (a.view >= 0) {
    (void)check_range(item, a.view, a.byte_offset, a.count, a.component, components);
  } else if (allocating) {
    // Zero-filled (or sparse-only) accessor: bound what it allocates by the bytes really read.
    // (Draco attributes have no bufferView either; their decoded size is bounded separately.)
    uint64_t n = 0;
    if (!checked_mul(a.count, uint64_t(components), n) || n > total_bytes_ / 4 + 1024) {
      fail(item, "count " + std::to_string(a.count) + " without a bufferView is more than the file's " +
                     std::to_string(total_bytes_) + " bytes can justify");
    }
  }
  if (a.has_sparse) {
    const std::string sitem = item + " sparse";
    const SparseDoc& s = a.sparse;
    if (s.count == 0 || s.count > a.count) {
      fail(sitem, "count " + std::to_string(s.count) + " is not in 1.." + std::to_string(a.count));
    }
    if (s.indices_component != kUByte && s.indices_component != kUShort && s.indices_component != kUInt) {
      fail(sitem, "indices component type " + component_text(s.indices_component) + " is not an unsigned integer type");
    }
    (void)check_range(sitem + " indices", s.indices_view, s.indices_offset, s.count, s.indices_component, 1);
    (void)check_range(sitem + " values", s.values_view, s.values_offset, s.count, a.component, components);
  }
}

void Accessors::check_all() {
  for (size_t v = 0; v < doc_.views.size(); ++v) check_view(int64_t(v), "bufferView " + std::to_string(v));
  for (size_t a = 0; a < doc_.accessors.size(); ++a) check_accessor(int64_t(a), false);
}

void Accessors::read_elements(const std::string& item, int64_t view, uint64_t byte_offset, uint64_t count,
                              int component, int components, bool normalized, double* out) {
  const uint64_t stride = check_range(item, view, byte_offset, count, component, components);
  const std::span<const uint8_t> bytes = view_bytes(view, item);
  const size_t csize = size_t(component_size(component));
  const uint8_t* base = bytes.data() + byte_offset;
  for (size_t e = 0; e < count; ++e) {
    const uint8_t* p = base + e * stride;
    for (int c = 0; c < components; ++c) {
      out[e * size_t(components) + size_t(c)] = read_component(p + size_t(c) * csize, component, normalized);
    }
  }
}

const AccessorDoc& Accessors::checked(int64_t index, const std::string& use, const AccessorRule& rule) const {
  if (index < 0 || size_t(index) >= doc_.accessors.size()) {
    fail(use, "accessor " + std::to_string(index) + " does not exist (the file has " +
                  std::to_string(doc_.accessors.size()) + ")");
  }
  const AccessorDoc& a = doc_.accessors[size_t(index)];
  const std::string item = "accessor " + std::to_string(index);
  if (std::find(rule.types.begin(), rule.types.end(), a.type) == rule.types.end()) {
    std::string expected;
    for (Type t : rule.types) expected += (expected.empty() ? "" : " or ") + std::string(type_name(t));
    fail(item, std::string("type ") + type_name(a.type) + " is not valid for " + use + " (expected " + expected + ")");
  }
  bool ok = false;
  if (a.component == kFloat) {
    ok = rule.allow_float;
  } else if (a.normalized) {
    ok = std::find(rule.normalized_ints.begin(), rule.normalized_ints.end(), a.component) != rule.normalized_ints.end();
  } else {
    ok = std::find(rule.raw_ints.begin(), rule.raw_ints.end(), a.component) != rule.raw_ints.end();
  }
  if (!ok) {
    fail(item, "component type " + component_text(a.component) + (a.normalized ? " (normalized)" : "") +
                   " is not valid for " + use);
  }
  if ((a.type == Type::Mat2 || a.type == Type::Mat3) && a.component != kFloat) {
    fail(item, "matrix accessors with integer components are not supported", ErrorCode::Unsupported);
  }
  return a;
}

void Accessors::read_sparse(int64_t index, std::vector<uint32_t>& rows, std::vector<double>& values) {
  const AccessorDoc& a = doc_.accessors[size_t(index)];
  const std::string sitem = "accessor " + std::to_string(index) + " sparse";
  const int components = type_components(a.type);
  const size_t n = size_t(a.sparse.count);
  std::vector<double> idx(n);
  values.resize(n * size_t(components));
  read_elements(sitem + " indices", a.sparse.indices_view, a.sparse.indices_offset, n, a.sparse.indices_component, 1,
                false, idx.data());
  read_elements(sitem + " values", a.sparse.values_view, a.sparse.values_offset, n, a.component, components,
                a.normalized, values.data());
  rows.resize(n);
  for (size_t k = 0; k < n; ++k) {
    if (idx[k] >= double(a.count) || (k > 0 && idx[k] <= idx[k - 1])) {
      fail(sitem, "index " + std::to_string(uint64_t(idx[k])) + " at " + std::to_string(k) +
                      " is out of range or not strictly increasing");
    }
    rows[k] = uint32_t(idx[k]);
  }
}

AccessorData Accessors::read(int64_t index, const std::string& use, const AccessorRule& rule) {
  const AccessorDoc& a = checked(index, use, rule);
  const std::string item = "accessor " + std::to_string(index);
  check_accessor(index, true);  // every range before the allocation below
  const int components = type_components(a.type);
  AccessorData out;
  out.count = size_t(a.count);
  out.components = components;
  out.values.assign(size_t(a.count) * size_t(components), 0.0);
  if (a.view >= 0) {
    read_elements(item, a.view, a.byte_offset, a.count, a.component, components, a.normalized, out.values.data());
  }
  if (a.has_sparse) {
    std::vector<uint32_t> rows;
    std::vector<double> vals;
    read_sparse(index, rows, vals);
    for (size_t k = 0; k < rows.size(); ++k) {
      for (int c = 0; c < components; ++c) {
        out.values[size_t(rows[k]) * size_t(components) + size_t(c)] = vals[k * size_t(components) + size_t(c)];
      }
    }
  }
  return out;
}

AccessorData Accessors::read_rows(int64_t index, const std::string& use, const AccessorRule& rule,
                                  std::vector<uint32_t>& rows) {
  const AccessorDoc& a = checked(index, use, rule);
  rows.clear();
  if (a.view >= 0 || !a.has_sparse) return read(index, use, rule);
  check_accessor(index, false);  // the ranges of the sparse entries; nothing of size count is allocated
  AccessorData out;
  out.components = type_components(a.type);
  read_sparse(index, rows, out.values);
  out.count = rows.size();
  return out;
}

}  // namespace vkskin::io::gltf
