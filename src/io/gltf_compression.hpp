// SPDX-License-Identifier: MIT
// Decoders for glTF's compressed-geometry extensions (internal to the glTF importer):
//  - EXT_meshopt_compression / KHR_meshopt_compression: a compressed bufferView decodes into the
//    bytes of the plain bufferView it replaces (meshoptimizer's decoders, Debian libmeshoptimizer);
//  - KHR_draco_mesh_compression: a primitive's Draco bitstream decodes into its indices and
//    attribute values (Debian libdraco).
// Both throw vkskin::Error(item, problem) on corrupt or unsupported data; the importer adds the
// file name. Output sizes are checked by the caller against the file's real size before decoding.
#pragma once

#include "vkskin/model/error.hpp"

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace vkskin::io::detail {

// One EXT_meshopt_compression bufferView. mode: "ATTRIBUTES", "TRIANGLES" or "INDICES";
// filter: "NONE", "OCTAHEDRAL", "QUATERNION" or "EXPONENTIAL". `out` has count * byte_stride
// bytes and receives the decoded view.
void decode_meshopt_view(std::span<const uint8_t> compressed, size_t count, size_t byte_stride,
                         const std::string& mode, const std::string& filter, std::span<uint8_t> out,
                         const std::string& item);

// A Draco-decoded primitive. Attribute values are float per component, in Draco's point order
// (which is the order the decoded indices refer to); normalized integer attributes are already
// dequantized, integer attributes (JOINTS_n) hold their integer values.
struct DracoAttribute {
  int unique_id = -1;  // the id the glTF extension's "attributes" map names
  int components = 0;
  std::vector<float> values;  // point_count * components
};
struct DracoPrimitive {
  uint32_t point_count = 0;
  std::vector<uint32_t> indices;  // 3 per triangle
  std::vector<DracoAttribute> attributes;  // one per requested unique id, in request order
};

// Decodes a Draco mesh bitstream and extracts the attributes with the given unique ids.
DracoPrimitive decode_draco_primitive(std::span<const uint8_t> bitstream, const std::vector<int>& unique_ids,
                                      const std::string& item);

}  // namespace vkskin::io::detail
