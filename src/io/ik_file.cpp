// SPDX-License-Identifier: MIT
#include "vkskin/io/ik_file.hpp"

#include "vkskin/io/strict_json.hpp"
#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <string>

namespace vkskin::io {
namespace {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& problem) { throw Error(field, problem); }

glm::dvec3 vector3(const json& v, const char* field) {
  if (!v.is_array() || v.size() != 3) fail(field, "is not an array of 3 numbers");
  glm::dvec3 out;
  for (int k = 0; k < 3; ++k) {
    if (!v[size_t(k)].is_number()) fail(field, "is not an array of 3 numbers");
    out[k] = v[size_t(k)].get<double>();
    if (!std::isfinite(out[k])) fail(field, "is not finite");
  }
  return out;
}

double number(const json& v, const char* field) {
  if (!v.is_number()) fail(field, "is not a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) fail(field, "is not finite");
  return x;
}

// A joint by unique name, or by node index (an integer, as in the glTF file).
uint32_t joint(const json& v, const char* field, const Asset& asset) {
  if (v.is_number_integer() || v.is_number_unsigned()) {
    const bool negative = v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0;
    if (negative || v.get<uint64_t>() >= asset.joint_of_node.size()) {
      fail(field, "node " + v.dump() + " does not exist (the file has " + std::to_string(asset.joint_of_node.size()) +
                      " nodes)");
    }
    return uint32_t(asset.joint_of_node[v.get<size_t>()]);
  }
  if (!v.is_string()) fail(field, "is not a joint name or a node index");
  const std::string& name = v.get_ref<const std::string&>();
  int64_t found = -1;
  for (size_t j = 0; j < asset.skeleton.names.size(); ++j) {
    if (asset.skeleton.names[j] != name) continue;
    if (found >= 0) fail(field, "joint name '" + printable(name) + "' is ambiguous (several nodes have it); give its index");
    found = int64_t(j);
  }
  if (found < 0) fail(field, "no joint is named '" + printable(name) + "'");
  return uint32_t(found);
}

void check_keys(const json& entry, std::initializer_list<const char*> allowed, const char* type) {
  for (auto it = entry.begin(); it != entry.end(); ++it) {
    bool known = false;
    for (const char* k : allowed) known = known || it.key() == k;
    if (!known) fail(printable(it.key()), std::string("is not a field of a ") + type + " request");
  }
}

const json& required(const json& entry, const char* field) {
  const auto it = entry.find(field);
  if (it == entry.end()) fail(field, "is missing");
  return *it;
}

IkRequest parse_request(const json& e, const Asset& asset) {
  if (!e.is_object()) fail("", "is not an object");
  const json& type = required(e, "type");
  IkRequest r;
  if (type == "two_bone") {
    check_keys(e, {"type", "start", "mid", "end", "target", "pole", "mid_axis", "weight", "soften", "twist"}, "two_bone");
    r.type = IkType::TwoBone;
    r.start = joint(required(e, "start"), "start", asset);
    r.mid = joint(required(e, "mid"), "mid", asset);
    r.end = joint(required(e, "end"), "end", asset);
    if (e.contains("mid_axis")) {
      r.has_mid_axis = true;
      r.mid_axis = vector3(e["mid_axis"], "mid_axis");
    }
    if (e.contains("soften")) r.soften = number(e["soften"], "soften");
  } else if (type == "aim") {
    check_keys(e, {"type", "joint", "target", "forward", "up", "offset", "pole", "weight", "twist"}, "aim");
    r.type = IkType::Aim;
    r.joint = joint(required(e, "joint"), "joint", asset);
    if (e.contains("forward")) r.forward = vector3(e["forward"], "forward");
    if (e.contains("up")) r.up = vector3(e["up"], "up");
    if (e.contains("offset")) r.offset = vector3(e["offset"], "offset");
  } else {
    fail("type", "is not \"two_bone\" or \"aim\"");
  }
  r.target = vector3(required(e, "target"), "target");
  if (e.contains("pole")) r.pole = vector3(e["pole"], "pole");
  if (e.contains("weight")) r.weight = number(e["weight"], "weight");
  if (e.contains("twist")) r.twist = number(e["twist"], "twist");
  validate_ik_request(r, asset.skeleton);
  return r;
}

}  // namespace

std::vector<IkRequest> parse_ik_requests(std::string_view text, const std::string& file_name, const Asset& asset) {
  const std::string file = printable(file_name);
  const json doc = parse_strict_json(text, file);
  if (!doc.is_object()) throw Error(file, "is not a JSON object {\"ik\": [...]}");
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (it.key() != "ik") throw Error(file + ": " + printable(it.key()), "is not a field of an IK file (only \"ik\")");
  }
  const auto list = doc.find("ik");
  if (list == doc.end() || !list->is_array()) throw Error(file + ": ik", "is missing or not an array");
  if (list->size() > kMaxIkRequests) {
    throw Error(file + ": ik", std::to_string(list->size()) + " requests, more than the limit of " +
                                   std::to_string(kMaxIkRequests));
  }
  std::vector<IkRequest> out;
  for (size_t k = 0; k < list->size(); ++k) {
    const std::string item = file + ": ik request " + std::to_string(k);
    try {
      out.push_back(parse_request((*list)[k], asset));
    } catch (const Error& e) {
      throw Error(e.item().empty() ? item : item + ": " + e.item(), e.problem());
    }
  }
  return out;
}

std::vector<IkRequest> load_ik_requests(const std::filesystem::path& path, const Asset& asset) {
  const std::string file = printable(path.filename().string());
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw Error(file, "cannot open '" + printable(path.string()) + "': no such file", ErrorCode::Io);
  if (!std::filesystem::is_regular_file(status)) throw Error(file, "is not a regular file", ErrorCode::Io);
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(file, "cannot read its size: " + ec.message(), ErrorCode::Io);
  if (size > kMaxIkFileBytes) {
    throw Error(file, std::to_string(size) + " bytes, more than the limit of " + std::to_string(kMaxIkFileBytes),
                ErrorCode::Limit);
  }
  std::ifstream in(path, std::ios::binary);
  std::string text(size_t(size), '\0');
  if (!in || (size > 0 && !in.read(text.data(), std::streamsize(size)))) throw Error(file, "cannot read the file", ErrorCode::Io);
  return parse_ik_requests(text, path.filename().string(), asset);
}

}  // namespace vkskin::io
