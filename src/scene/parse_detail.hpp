// SPDX-License-Identifier: MIT
// Field readers of the scene parser: each checks one JSON value and throws vkskin::Error whose
// item is "<file>: <where>" (SPEC 8). Internal to vkskin_scene.
#pragma once

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"
#include "vkskin/scene/scene.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>

namespace vkskin::scene::detail {

using json = nlohmann::json;

struct Reader {
  std::string file;  // base name, printable

  [[noreturn]] void fail(const std::string& where, const std::string& problem) const {
    throw Error(where.empty() ? file : file + ": " + where, problem);
  }

  // An object whose keys are all in `allowed`; the value of `key` or null when absent.
  void object(const json& v, const std::string& where, std::initializer_list<std::string_view> allowed) const {
    if (!v.is_object()) fail(where, "must be an object");
    for (const auto& [k, _] : v.items()) {
      bool known = false;
      for (std::string_view a : allowed) known = known || k == a;
      if (!known) fail(where, "unknown key '" + printable(k) + "'");
    }
  }
  static const json* find(const json& obj, const char* key) {
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
  }
  const json& require(const json& obj, const std::string& where, const char* key) const {
    const json* v = find(obj, key);
    if (!v) fail(where, std::string("missing required key '") + key + "'");
    return *v;
  }

  double number(const json& v, const std::string& where) const {
    if (!v.is_number()) fail(where, "must be a number");
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(where, "is not a finite number");
    return d;
  }
  double number_at_least(const json& v, const std::string& where, double lo) const {
    const double d = number(v, where);
    if (d < lo) fail(where, "must be >= " + format(lo) + ", got " + format(d));
    return d;
  }
  double number_above(const json& v, const std::string& where, double lo) const {
    const double d = number(v, where);
    if (!(d > lo)) fail(where, "must be > " + format(lo) + ", got " + format(d));
    return d;
  }
  // SPEC 10 Limits: a finite number in [lo, hi].
  double number_in(const json& v, const std::string& where, double lo, double hi) const {
    const double d = number(v, where);
    if (!(d >= lo && d <= hi)) fail(where, "must be in [" + format(lo) + ", " + format(hi) + "], got " + format(d));
    return d;
  }
  // Ease times and start: seconds in [0, 1e4].
  double duration(const json& v, const std::string& where) const { return number_in(v, where, 0.0, kMaxDuration); }
  uint64_t integer(const json& v, const std::string& where, uint64_t lo, uint64_t hi) const {
    if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0)) {
      fail(where, "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi));
    }
    const uint64_t n = v.get<uint64_t>();
    if (n < lo || n > hi) {
      fail(where, "must be an integer in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " +
                      std::to_string(n));
    }
    return n;
  }
  const std::string& string(const json& v, const std::string& where) const {
    if (!v.is_string()) fail(where, "must be a string");
    return v.get_ref<const std::string&>();
  }
  bool boolean(const json& v, const std::string& where) const {
    if (!v.is_boolean()) fail(where, "must be true or false");
    return v.get<bool>();
  }
  glm::dvec3 vec3(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 3) fail(where, "must be an array of 3 numbers");
    return {number(v[0], where + "[0]"), number(v[1], where + "[1]"), number(v[2], where + "[2]")};
  }
  glm::dvec2 vec2(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != 2) fail(where, "must be an array of 2 numbers");
    return {number(v[0], where + "[0]"), number(v[1], where + "[1]")};
  }
  // One of `names` (their index), else an error listing them.
  template <size_t N>
  size_t choice(const json& v, const std::string& where, const char* const (&names)[N]) const {
    const std::string& s = string(v, where);
    std::string list;
    for (size_t i = 0; i < N; ++i) {
      if (s == names[i]) return i;
      list += (i ? ", " : "") + std::string("\"") + names[i] + "\"";
    }
    fail(where, "unknown value '" + printable(s) + "' (expected " + list + ")");
  }

  static std::string format(double d) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", d);
    return buf;
  }
};

// Where inside an item list: "agents[12]".
inline std::string indexed(const std::string& where, size_t i) { return where + "[" + std::to_string(i) + "]"; }
inline std::string member(const std::string& where, std::string_view key) {
  return where.empty() ? std::string(key) : where + "." + std::string(key);
}

// A clip of a model by name (unique) or index (a JSON integer).
uint32_t find_clip(const Reader& r, const json& v, const std::string& where, const io::Asset& asset);
// A joint of a model by unique name.
uint32_t find_joint(const Reader& r, const std::string& name, const std::string& where, const io::Asset& asset);

// Parses "characters"; loads models into scene.models (once per resolved file).
void parse_characters(const Reader& r, const json& v, const std::filesystem::path& base_dir, Scene& scene);

}  // namespace vkskin::scene::detail
