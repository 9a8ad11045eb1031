// Shared pieces of the vkskin commands: the error line, atomic output files, loading.
#pragma once

#include "io/asset.hpp"
#include "model/w1.hpp"

#include <filesystem>
#include <optional>
#include <string>

namespace vkskin::app {

// SPEC section 8: every failure is one line "error: <file>: <item>: <problem>", exit status 1.
constexpr int kExitError = 1;
// conform: evaluation worked but the GPU is outside the SPEC section 6 tolerances.
constexpr int kExitOutOfTolerance = 2;

int report_error(const std::string& message);
void print_warnings(const io::Asset& asset);

// Writes to a temporary file beside `path` and renames it into place, so a failed command
// leaves no partial file. Throws vkskin::Error naming the file.
void write_file_atomic(const std::filesystem::path& path, const std::string& contents);

// Loads FILE, or the built-in W1 character (as an Asset with one clip and one mesh) when empty.
io::Asset load_asset_or_w1(const std::string& file);

// --clip INDEX|NAME resolved against the asset; nullopt = the file has no animation.
// Throws vkskin::Error when the clip does not exist or the file has no animation at all.
std::optional<size_t> resolve_clip(const io::Asset& asset, const std::optional<std::string>& clip);

}  // namespace vkskin::app
