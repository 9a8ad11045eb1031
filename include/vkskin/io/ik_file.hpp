// SPDX-License-Identifier: MIT
// The IK request file of `vkskin eval --ik FILE.json` (SPEC 13, docs/ik.md):
//   {"ik": [{"type": "two_bone", "start": J, "mid": J, "end": J, "target": [x, y, z], ...},
//           {"type": "aim", "joint": J, "target": [x, y, z], ...}]}
// with J a joint name (unique in the file) or a node index (glTF node / BVH joint in file order),
// vectors as 3 numbers. Unknown keys are errors (a misspelt "wieght" must not be ignored).
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/ik.hpp"

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace vkskin::io {

/// At most this many requests per file (each is a GPU record per instance).
inline constexpr size_t kMaxIkRequests = 64;
inline constexpr uint64_t kMaxIkFileBytes = uint64_t(1) << 20;

/// Parses and resolves against the asset's joints; every request passes validate_ik_request.
/// Throws vkskin::Error("<file_name>: ik request K: FIELD", problem) (or "<file_name>" /
/// "<file_name>: ik" for the document itself).
std::vector<IkRequest> parse_ik_requests(std::string_view text, const std::string& file_name, const Asset& asset);
std::vector<IkRequest> load_ik_requests(const std::filesystem::path& path, const Asset& asset);

}  // namespace vkskin::io
