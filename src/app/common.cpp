// SPDX-License-Identifier: MIT
#include "app/common.hpp"

#include "app/output.hpp"

#include "vkskin/io/strict_json.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/vk/error.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <new>

namespace vkskin::app {

namespace {

// message_line() counts an escape like \x1b as one character; the line is also kept within
// kMaxMessageChars bytes, cut before an escape or a UTF-8 sequence, never inside one.
std::string within_line_limit(std::string message) {
  if (message.size() <= kMaxMessageChars) return message;
  size_t cut = kMaxMessageChars - 3;
  while (cut > 0 && (static_cast<unsigned char>(message[cut]) & 0xc0) == 0x80) --cut;
  for (size_t k = cut >= 3 ? cut - 3 : 0; k < cut; ++k) {
    if (message[k] == '\\' && message[k + 1] == 'x') cut = k;  // "\xN" would be left half-cut
  }
  message.resize(cut);
  return message + "...";
}

}  // namespace

void print_diagnostic(const char* kind, std::string_view text) {
  const std::string line = std::string(kind) + ": " + within_line_limit(message_line(text)) + "\n";
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

int report_error(const std::string& message) {
  print_diagnostic("error", message);
  return kExitError;
}

void print_warnings(const io::Asset& asset) {
  for (const std::string& w : asset.warnings) print_diagnostic("warning", w);
}

std::string file_label(const std::string& path) {
  if (path.empty()) return "\"\"";
  const std::string name = std::filesystem::path(path).filename().string();
  return printable(name.empty() ? path : name);
}

int report_exception(const std::string& file, bool prefix_errors) {
  try {
    throw;
  } catch (const std::bad_alloc&) {
    return report_error(file + ": out of memory");
  } catch (const VulkanError& e) {
    // Raised inside the evaluator, which does not know the file.
    return report_error(file + ": vulkan: " + e.what());
  } catch (const OutputError& e) {
    return report_error(e.what());
  } catch (const Error& e) {
    // Importer errors already start with the file; the model layer and the CPU reference do not.
    const std::string message = e.what();
    if (!prefix_errors || message.rfind(file + ": ", 0) == 0) return report_error(message);
    return report_error(file + ": " + message);
  } catch (const std::exception& e) {
    // Library text (nlohmann's "[json.exception...]" tags) never reaches the user as it is.
    return report_error(file + ": internal error: " + io::json_problem(e));
  } catch (...) {
    return report_error(file + ": internal error: unknown exception");
  }
}

io::Asset load_asset_or_w1(const std::string& file) {
  if (!file.empty()) return io::load_model(file);
  Character w1 = make_w1_character();
  io::Asset asset;
  asset.file_name = "W1";
  asset.skeleton = std::move(w1.skeleton);
  for (size_t j = 0; j < asset.skeleton.joint_count(); ++j) asset.joint_of_node.push_back(int32_t(j));
  asset.clips.push_back(std::move(w1.clip));
  asset.meshes.push_back(std::move(w1.mesh));
  asset.primitives.push_back(io::SkinnedPrimitive{-1, 0, 0, 0, 0});
  return asset;
}

std::optional<size_t> resolve_clip(const io::Asset& asset, const std::optional<std::string>& clip) {
  const std::string file = printable(asset.file_name);
  if (asset.clips.empty()) {
    if (clip) throw Error(file + ": --clip " + printable(*clip), "the file has no animation");
    return std::nullopt;
  }
  if (!clip) return 0;
  const std::string& wanted = *clip;
  const std::string item = file + ": --clip " + printable(wanted);
  // An empty name would select an unnamed animation by accident.
  if (wanted.empty()) throw Error(item, "empty; expected an animation index or name");
  const bool numeric = wanted.find_first_not_of("0123456789") == std::string::npos;
  if (numeric) {
    // "00" and "1" both meaning clip 1 would let two spellings of one index pass; one is kept.
    if (wanted.size() > 1 && wanted[0] == '0') throw Error(item, "leading zeros are not accepted in an index");
    uint64_t index = 0;
    const auto [end, ec] = std::from_chars(wanted.data(), wanted.data() + wanted.size(), index);
    if (ec != std::errc() || end != wanted.data() + wanted.size() || index >= asset.clips.size()) {
      throw Error(item, "no such animation (the file has " + std::to_string(asset.clips.size()) + ")");
    }
    return size_t(index);
  }
  for (size_t c = 0; c < asset.clips.size(); ++c) {
    if (asset.clips[c].name == wanted) return c;
  }
  throw Error(item, "no animation has that name");
}

namespace {

void check_finite(const nlohmann::ordered_json& j, const std::string& file, const std::string& where) {
  if (j.is_number_float()) {
    if (!std::isfinite(j.get<double>())) throw Error(file + ": " + (where.empty() ? "/" : where), "is not finite");
  } else if (j.is_array()) {
    for (size_t k = 0; k < j.size(); ++k) check_finite(j[k], file, where + "/" + std::to_string(k));
  } else if (j.is_object()) {
    for (const auto& [key, value] : j.items()) check_finite(value, file, where + "/" + printable(key));
  }
}

}  // namespace

std::string json_text(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const size_t n = utf8_sequence_length(text, i);
    if (n > 0) {
      out.append(text.substr(i, n));
      i += n;
    } else {
      const unsigned char b = static_cast<unsigned char>(text[i++]);
      out += char(0xc0 | (b >> 6));
      out += char(0x80 | (b & 0x3f));
    }
  }
  return out;
}

void require_finite(const nlohmann::ordered_json& j, const std::string& file) { check_finite(j, file, ""); }

std::string dump_json(const nlohmann::ordered_json& j, const std::string& file, int indent) {
  require_finite(j, file);
  // Strings went through json_text; `replace` is the net for any that did not.
  return j.dump(indent, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
}

}  // namespace vkskin::app
