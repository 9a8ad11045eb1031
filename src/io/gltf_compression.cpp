// SPDX-License-Identifier: MIT
// meshoptimizer and Draco behind the two decoder entry points. Both libraries are C++ code that
// may throw (std::bad_alloc above all) or abort on contract violations (meshoptimizer asserts on
// bad strides), so every documented precondition is checked here first and every exception is
// turned into a vkskin::Error naming the item.
#include "io/gltf_compression.hpp"

#include "vkskin/model/text.hpp"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/metadata/metadata_decoder.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <new>
#include <optional>

namespace vkskin::io::detail {

namespace {

constexpr const char* kMeshopt = "EXT_meshopt_compression";
constexpr const char* kDraco = "KHR_draco_mesh_compression";

// Appending instead of `"\"" + ...` sidesteps a GCC 12 -Wrestrict false positive.
std::string quoted(const std::string& s) {
  std::string q(1, '"');
  q += printable(s);
  q += '"';
  return q;
}

}  // namespace

void decode_meshopt_view(std::span<const uint8_t> compressed, size_t count, size_t byte_stride,
                         const std::string& mode, const std::string& filter, std::span<uint8_t> out,
                         const std::string& item) {
  const std::string ext = kMeshopt;
  enum class Mode { kAttributes, kTriangles, kIndices };
  enum class Filter { kNone, kOctahedral, kQuaternion, kExponential };
  Mode m;
  if (mode == "ATTRIBUTES") {
    m = Mode::kAttributes;
  } else if (mode == "TRIANGLES") {
    m = Mode::kTriangles;
  } else if (mode == "INDICES") {
    m = Mode::kIndices;
  } else {
    throw Error(item, ext + ": unknown mode " + quoted(mode));
  }
  Filter f;
  if (filter == "NONE") {
    f = Filter::kNone;
  } else if (filter == "OCTAHEDRAL") {
    f = Filter::kOctahedral;
  } else if (filter == "QUATERNION") {
    f = Filter::kQuaternion;
  } else if (filter == "EXPONENTIAL") {
    f = Filter::kExponential;
  } else {
    throw Error(item, ext + ": unknown filter " + quoted(filter));
  }

  // The spec's validity rules (EXT_meshopt_compression "JSON schema updates"); meshoptimizer
  // only asserts them, which in a release build means undefined behaviour instead of an error.
  const std::string stride_text = "byteStride " + std::to_string(byte_stride);
  if (byte_stride == 0) throw Error(item, ext + ": byteStride must not be 0");
  switch (m) {
    case Mode::kAttributes:
      if (byte_stride % 4 != 0 || byte_stride > 256)
        throw Error(item, ext + ": " + stride_text + " for mode ATTRIBUTES must be a multiple of 4 and at most 256");
      break;
    case Mode::kTriangles:
      if (count % 3 != 0)
        throw Error(item, ext + ": count " + std::to_string(count) + " for mode TRIANGLES is not a multiple of 3");
      [[fallthrough]];
    case Mode::kIndices:
      if (byte_stride != 2 && byte_stride != 4)
        throw Error(item, ext + ": " + stride_text + " for mode " + mode + " must be 2 or 4");
      if (f != Filter::kNone) throw Error(item, ext + ": filter " + filter + " is only allowed with mode ATTRIBUTES");
      break;
  }
  switch (f) {
    case Filter::kNone:
      break;
    case Filter::kOctahedral:
      if (byte_stride != 4 && byte_stride != 8)
        throw Error(item, ext + ": " + stride_text + " for filter OCTAHEDRAL must be 4 or 8");
      break;
    case Filter::kQuaternion:
      if (byte_stride != 8) throw Error(item, ext + ": " + stride_text + " for filter QUATERNION must be 8");
      break;
    case Filter::kExponential:
      // Already implied by ATTRIBUTES' rule; kept so the message names the filter.
      if (byte_stride % 4 != 0)
        throw Error(item, ext + ": " + stride_text + " for filter EXPONENTIAL must be a multiple of 4");
      break;
  }

  if (count > std::numeric_limits<size_t>::max() / byte_stride)
    throw Error(item, ext + ": count " + std::to_string(count) + " times " + stride_text + " overflows");
  if (out.size() != count * byte_stride)
    throw Error(item, ext + ": output has " + std::to_string(out.size()) + " bytes, count * byteStride is " +
                          std::to_string(count * byte_stride));
  if (count == 0) return;  // nothing to decode; the decoders would still demand a header

  int rc = 0;
  switch (m) {
    case Mode::kAttributes:
      rc = meshopt_decodeVertexBuffer(out.data(), count, byte_stride, compressed.data(), compressed.size());
      break;
    case Mode::kTriangles:
      rc = meshopt_decodeIndexBuffer(out.data(), count, byte_stride, compressed.data(), compressed.size());
      break;
    case Mode::kIndices:
      rc = meshopt_decodeIndexSequence(out.data(), count, byte_stride, compressed.data(), compressed.size());
      break;
  }
  if (rc != 0)
    throw Error(item, "corrupt " + ext + " data (" + mode + " decoder returned " + std::to_string(rc) + ")");

  // Filters run in place on the decoded bytes, as the spec orders (decode, then filter).
  switch (f) {
    case Filter::kNone:
      break;
    case Filter::kOctahedral:
      meshopt_decodeFilterOct(out.data(), count, byte_stride);
      break;
    case Filter::kQuaternion:
      meshopt_decodeFilterQuat(out.data(), count, byte_stride);
      break;
    case Filter::kExponential:
      meshopt_decodeFilterExp(out.data(), count, byte_stride);
      break;
  }
}

namespace {

// Draco sizes its connectivity tables from counts in the bitstream before reading any symbol
// (MeshEdgeBreakerDecoderImpl::DecodeConnectivity resets the corner table to num_faces and the
// vertex arrays to num_encoded_vertices + num_split_symbols; the sequential decoder sizes the
// attributes by num_points), so a 30-byte stream can claim 700 million faces and make the
// library allocate tens of gigabytes. We read those counts ourselves and refuse any that exceed
// kMaxElementsPerByte per byte of the whole bitstream. The densest real connectivity we could
// produce, a perfectly regular flat grid (draco_encoder -cl 10 -qp 11), packs 13.6 faces per byte
// at 180k faces, 26.8 at 980k, and 6.7 at 3.9M faces (where 11 bits no longer hold the grid
// exactly), with half as many vertices; 128 leaves about 5x headroom over that. Draco's peak
// memory is about 80 bytes per face (draco_decoder: 72 MB at 980k faces, 308 MB at 3.9M), so the
// bound keeps it near 10 KB per input byte: 640 MB for the fuzzer's 64 KiB inputs.
// Not covered (found by fuzzing the decoder): counts read later, inside attribute decoding, that
// libdraco 1.5.5 does not bound either - e.g. the portable texture-coordinate predictor reads an
// int32 orientation count and decodes that many bits into a vector<bool>, up to 256 MB and a few
// seconds of CPU per such attribute. Reaching them would mean re-implementing Draco's decoder.
constexpr uint64_t kMaxElementsPerByte = 128;

class HeaderReader {
 public:
  explicit HeaderReader(std::span<const uint8_t> data) : data_(data) {}
  size_t pos() const { return pos_; }
  void skip(size_t n) { pos_ = std::min(data_.size(), pos_ + n); }
  std::optional<uint32_t> u8() {
    if (pos_ >= data_.size()) return std::nullopt;
    return data_[pos_++];
  }
  std::optional<uint32_t> u16() {
    if (data_.size() - pos_ < 2) return std::nullopt;
    uint32_t v = data_[pos_] | (uint32_t(data_[pos_ + 1]) << 8);
    pos_ += 2;
    return v;
  }
  std::optional<uint32_t> u32() {
    if (data_.size() - pos_ < 4) return std::nullopt;
    uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= uint32_t(data_[pos_ + i]) << (8 * i);
    pos_ += 4;
    return v;
  }
  // Draco's unsigned LEB128 (core/varint_decoding.h); more than 5 bytes cannot be a uint32.
  std::optional<uint32_t> varint() {
    uint64_t v = 0;
    for (int i = 0; i < 5; ++i) {
      auto b = u8();
      if (!b) return std::nullopt;
      v |= uint64_t(*b & 0x7f) << (7 * i);
      if (!(*b & 0x80)) {
        if (v > std::numeric_limits<uint32_t>::max()) return std::nullopt;
        return uint32_t(v);
      }
    }
    return std::nullopt;
  }

 private:
  std::span<const uint8_t> data_;
  size_t pos_ = 0;
};

constexpr uint16_t version(uint32_t major, uint32_t minor) { return uint16_t((major << 8) | minor); }

// Reads the header and connectivity counts and throws when the bitstream is not a Draco mesh or
// claims more elements than kMaxElementsPerByte allows. A stream too short to hold the counts is
// left to Draco, which reports it as corrupt.
void precheck_draco(std::span<const uint8_t> bits, const std::string& item) {
  const std::string ext = kDraco;
  if (bits.size() < 11 || std::memcmp(bits.data(), "DRACO", 5) != 0)
    throw Error(item, "corrupt " + ext + " data (no Draco header)");
  HeaderReader r(bits);
  r.skip(5);
  const uint32_t major = *r.u8();
  const uint32_t minor = *r.u8();
  const uint32_t encoder_type = *r.u8();
  const uint32_t method = *r.u8();
  const uint32_t flags = *r.u16();
  if (encoder_type == draco::POINT_CLOUD)
    throw Error(item, ext + ": the bitstream holds a point cloud, not a triangle mesh");
  if (encoder_type != draco::TRIANGULAR_MESH)
    throw Error(item, "corrupt " + ext + " data (unknown geometry type " + std::to_string(encoder_type) + ")");
  if (major < 1 || major > draco::kDracoMeshBitstreamVersionMajor ||
      (major == draco::kDracoMeshBitstreamVersionMajor && minor > draco::kDracoMeshBitstreamVersionMinor))
    throw Error(item, ext + ": unsupported Draco bitstream version " + std::to_string(major) + "." +
                          std::to_string(minor), ErrorCode::Unsupported);
  const uint16_t v = version(major, minor);

  if (v >= version(1, 3) && (flags & METADATA_FLAG_MASK)) {
    // Metadata is a nested key/value tree in front of the connectivity; Draco's own decoder
    // walks it (its strings are bounded by the buffer), and tells us where it ended.
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bits.data()) + r.pos(), bits.size() - r.pos(), v);
    draco::GeometryMetadata metadata;
    draco::MetadataDecoder decoder;
    if (!decoder.DecodeGeometryMetadata(&buffer, &metadata))
      throw Error(item, "corrupt " + ext + " data (metadata)");
    r.skip(size_t(buffer.decoded_size()));
  }

  // Fixed-width counts before bitstream 2.0 (edgebreaker) or 2.2 (sequential), varints after.
  uint64_t faces = 0;
  uint64_t vertices = 0;
  std::optional<uint32_t> a, b, c, d;
  if (method == draco::MESH_SEQUENTIAL_ENCODING) {
    if (v < version(2, 2)) {
      a = r.u32();
      b = r.u32();
    } else {
      a = r.varint();
      b = r.varint();
    }
    if (!a || !b) return;
    faces = *a;
    vertices = *b;
  } else if (method == draco::MESH_EDGEBREAKER_ENCODING) {
    r.skip(1);  // traversal decoder type
    auto next = [&]() { return v < version(2, 0) ? r.u32() : r.varint(); };
    if (v < version(2, 2) && !next()) return;  // num_new_vertices, bounded by the vertex count
    a = next();  // num_encoded_vertices
    b = next();  // num_faces
    if (!a || !b || !r.u8()) return;  // num_attribute_data
    c = next();  // num_encoded_symbols
    d = next();  // num_encoded_split_symbols
    if (!c || !d) return;
    faces = *b;
    vertices = uint64_t(*a) + *d;
  } else {
    throw Error(item, "corrupt " + ext + " data (unknown encoding method " + std::to_string(method) + ")");
  }
  const uint64_t limit = kMaxElementsPerByte * bits.size();
  if (faces > limit || vertices > limit)
    throw Error(item, ext + ": the bitstream claims " + std::to_string(faces) + " faces and " +
                          std::to_string(vertices) + " vertices in " + std::to_string(bits.size()) +
                          " bytes (at most " + std::to_string(kMaxElementsPerByte) + " per byte are accepted)");
}

DracoPrimitive extract(const draco::Mesh& mesh, const std::vector<int>& unique_ids, const std::string& item) {
  const std::string ext = kDraco;
  DracoPrimitive out;
  out.point_count = mesh.num_points();
  out.indices.reserve(size_t(mesh.num_faces()) * 3);
  for (draco::FaceIndex fi(0); fi < mesh.num_faces(); ++fi) {
    for (draco::PointIndex p : mesh.face(fi)) {
      // Draco validates this for sequential streams only; cheap to hold for both.
      if (p.value() >= out.point_count)
        throw Error(item, "corrupt " + ext + " data (face " + std::to_string(fi.value()) + " indexes point " +
                              std::to_string(p.value()) + " of " + std::to_string(out.point_count) + ")");
      out.indices.push_back(p.value());
    }
  }
  for (int id : unique_ids) {
    const draco::PointAttribute* att = id < 0 ? nullptr : mesh.GetAttributeByUniqueId(uint32_t(id));
    if (att == nullptr) throw Error(item, ext + ": the bitstream has no attribute with unique id " + std::to_string(id));
    // glTF attributes have 1 to 4 components (16 for a matrix); Draco allows 255, which would
    // also overflow ConvertValue's int8_t component count.
    const int components = att->num_components();
    if (components < 1 || components > 16)
      throw Error(item, ext + ": attribute " + std::to_string(id) + " has " + std::to_string(components) +
                            " components (1 to 16 are accepted)");
    DracoAttribute a;
    a.unique_id = id;
    a.components = components;
    a.values.resize(size_t(out.point_count) * size_t(components));
    // glTF's rule for signed normalized integers is max(c / (2^(n-1) - 1), -1); Draco divides by
    // the type's maximum too but does not clamp the most negative value.
    const draco::DataType type = att->data_type();
    const bool clamp = att->normalized() &&
                       (type == draco::DT_INT8 || type == draco::DT_INT16 || type == draco::DT_INT32 ||
                        type == draco::DT_INT64);
    for (uint32_t p = 0; p < out.point_count; ++p) {
      const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(p));
      if (avi.value() >= att->size())
        throw Error(item, "corrupt " + ext + " data (point " + std::to_string(p) + " maps past attribute " +
                              std::to_string(id) + "'s values)");
      float* dst = a.values.data() + size_t(p) * size_t(components);
      if (!att->ConvertValue<float>(avi, int8_t(components), dst))
        throw Error(item, ext + ": attribute " + std::to_string(id) + " has values that do not convert to float");
      if (clamp)
        for (int k = 0; k < components; ++k) dst[k] = std::max(dst[k], -1.0f);
    }
    out.attributes.push_back(std::move(a));
  }
  return out;
}

}  // namespace

DracoPrimitive decode_draco_primitive(std::span<const uint8_t> bitstream, const std::vector<int>& unique_ids,
                                      const std::string& item) {
  const std::string ext = kDraco;
  try {
    precheck_draco(bitstream, item);
    draco::DecoderBuffer buffer;
    buffer.Init(reinterpret_cast<const char*>(bitstream.data()), bitstream.size());
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&buffer);
    if (!decoded.ok())
      throw Error(item, "corrupt " + ext + " data (Draco: " + printable(decoded.status().error_msg_string()) + ")");
    std::unique_ptr<draco::Mesh> mesh = std::move(decoded).value();
    if (!mesh) throw Error(item, "corrupt " + ext + " data (Draco returned no mesh)");
    return extract(*mesh, unique_ids, item);
  } catch (const Error&) {
    throw;
  } catch (const std::bad_alloc&) {
    throw Error(item, ext + ": out of memory while decoding");
  } catch (const std::exception& e) {
    throw Error(item, "corrupt " + ext + " data (" + printable(e.what()) + ")");
  }
}

}  // namespace vkskin::io::detail
