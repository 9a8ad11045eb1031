// Placeholder until the decoders land: every compressed input is refused by name.
#include "io/gltf_compression.hpp"

namespace vkskin::io::detail {

void decode_meshopt_view(std::span<const uint8_t>, size_t, size_t, const std::string&, const std::string&,
                         std::span<uint8_t>, const std::string& item) {
  throw Error(item, "EXT_meshopt_compression is not supported by this build");
}

DracoPrimitive decode_draco_primitive(std::span<const uint8_t>, const std::vector<int>&, const std::string& item) {
  throw Error(item, "KHR_draco_mesh_compression is not supported by this build");
}

}  // namespace vkskin::io::detail
