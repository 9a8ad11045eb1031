// SPDX-License-Identifier: MIT
// Shared pieces of the vkskin commands: diagnostics, loading, JSON output rules.
#pragma once

#include "vkskin/io/asset.hpp"
#include "vkskin/model/w1.hpp"

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace vkskin::app {

// SPEC section 8: every failure is one line "error: <file>: <item>: <problem>", exit status 1.
constexpr int kExitError = 1;
// conform: evaluation worked but the GPU is outside the SPEC section 6 tolerances.
constexpr int kExitOutOfTolerance = 2;

// THE way a diagnostic reaches stderr: "<kind>: " + message_line(text), so no text from a file
// (names, extension strings, paths, however long) can break the line, forge an `error:` line or
// send control characters to the terminal, whether or not the importer escaped it.
void print_diagnostic(const char* kind, std::string_view text);
int report_error(const std::string& message);  // print_diagnostic("error", ...); returns kExitError
void print_warnings(const io::Asset& asset);

// Inside a catch block: prints the exception in flight as one error line and returns kExitError.
// Every line starts with `file` (std::bad_alloc becomes "<file>: out of memory"): importer errors
// already do, model-layer and CPU-reference errors get it prefixed, unless prefix_errors is false
// (errors that name their own item, such as command-line options).
int report_exception(const std::string& file, bool prefix_errors = true);

// The file as the first part of a message: its base name, printable; `""` when empty.
std::string file_label(const std::string& path);

// Loads FILE, or the built-in W1 character (as an Asset with one clip and one mesh) when empty.
io::Asset load_asset_or_w1(const std::string& file);

// --clip INDEX|NAME resolved against the asset; nullopt = the file has no animation. Digits are an
// index (no leading zeros); anything else a name. Throws vkskin::Error when the clip does not
// exist or the file has no animation at all.
std::optional<size_t> resolve_clip(const io::Asset& asset, const std::optional<std::string>& clip);

// File text as a JSON string: valid UTF-8 is kept; each byte that is not part of a valid UTF-8
// sequence (BVH names are bytes, often Latin-1) becomes the code point U+00XX of the same value,
// i.e. it is read as Latin-1. nlohmann's dump() then never meets invalid UTF-8.
std::string json_text(std::string_view text);

// Throws vkskin::Error("<file>: <JSON path>", "is not finite") for the first non-finite number in
// `j` (nlohmann would print it as null). Every JSON writer calls it before printing.
void require_finite(const nlohmann::ordered_json& j, const std::string& file);

// require_finite, then the compact (indent < 0) or indented text with a final newline.
std::string dump_json(const nlohmann::ordered_json& j, const std::string& file, int indent = -1);

}  // namespace vkskin::app
