// SPDX-License-Identifier: MIT
// Strict, bounded JSON DOM building (SPEC 8) for the readers that need a whole document (scene
// files, bake shards): nlohmann-json's SAX parser building the DOM while it refuses duplicate
// keys, nesting deeper than a given depth and documents whose estimated DOM size exceeds a
// budget, so no file can make a parse cost unbounded time or memory. Errors carry no library
// tags ("[json.exception...]"): the problem is reworded, with its line and column or byte.
#pragma once

#include "vkskin/model/error.hpp"
#include "vkskin/model/text.hpp"

#include <nlohmann/json.hpp>

#include <string>
#include <string_view>
#include <vector>

namespace vkskin::io {

/// nlohmann's exception text without its "[json.exception.<kind>.<id>] " tag.
inline std::string json_problem(const std::exception& e) {
  std::string what = e.what();
  if (what.rfind("[json.exception.", 0) == 0) {
    const size_t close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
  }
  return what;
}

template <class Json>
class StrictJsonBuilder : public nlohmann::json_sax<Json> {
 public:
  using typename nlohmann::json_sax<Json>::number_integer_t;
  using typename nlohmann::json_sax<Json>::number_unsigned_t;
  using typename nlohmann::json_sax<Json>::number_float_t;
  using typename nlohmann::json_sax<Json>::string_t;
  using typename nlohmann::json_sax<Json>::binary_t;

  /// Rough heap cost of DOM values (a value is 16 bytes; arrays and objects add their vector or
  /// tree node, strings their buffer): an estimate, used only to refuse absurd documents.
  static constexpr size_t kValueCost = 48;
  static constexpr size_t kKeyCost = 64;

  StrictJsonBuilder(Json& root, size_t budget, size_t max_depth) : root_(root), budget_(budget), max_depth_(max_depth) {}

  bool null() override { return put(Json(nullptr)); }
  bool boolean(bool v) override { return put(Json(v)); }
  bool number_integer(number_integer_t v) override { return put(Json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return put(Json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return put(Json(v)); }
  bool string(string_t& v) override {
    cost_ += v.size();
    return put(Json(std::move(v)));
  }
  bool binary(binary_t&) override { return fail("binary values are not JSON"); }
  bool start_object(std::size_t) override { return open(Json::object()); }
  bool key(string_t& k) override {
    Json& obj = *stack_.back();
    if (obj.contains(k)) return fail("key '" + printable(k) + "' appears twice in one object");
    cost_ += kKeyCost + k.size();
    key_ = std::move(k);
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override { return open(Json::array()); }
  bool end_array() override {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) override {
    /// "parse error at line 1, column 5: ..." without the tag; a message without a place
    /// ("number overflow parsing '1e999'") gets the byte offset.
    std::string what = json_problem(ex);
    if (what.find(" at line ") == std::string::npos) what += " (at byte " + std::to_string(position) + ")";
    error_ = printable(what, kMaxMessageChars / 2);
    return false;
  }

  const std::string& error() const { return error_; }

 private:
  bool fail(std::string problem) {
    error_ = std::move(problem);
    return false;
  }
  bool charge() {
    cost_ += kValueCost;
    if (cost_ > budget_) return fail("the document is too large for its size (its values would need more memory than allowed)");
    return true;
  }
  Json* place(Json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Json& parent = *stack_.back();
    if (parent.is_array()) {
      parent.push_back(std::move(v));
      return &parent.back();
    }
    Json& slot = parent[key_];
    slot = std::move(v);
    return &slot;
  }
  bool put(Json&& v) {
    if (!charge()) return false;
    place(std::move(v));
    return true;
  }
  bool open(Json&& v) {
    if (!charge()) return false;
    if (stack_.size() >= max_depth_) return fail("nesting deeper than " + std::to_string(max_depth_) + " levels");
    stack_.push_back(place(std::move(v)));
    return true;
  }

  Json& root_;
  size_t budget_;
  size_t max_depth_;
  size_t cost_ = 0;
  std::vector<Json*> stack_;
  string_t key_;
  std::string error_;
};

/// The DOM of `text`, at most max_depth levels deep and within SPEC 8's 16 x its size + 64 MiB.
/// Throws vkskin::Error(item, problem) on malformed or refused input.
template <class Json>
Json parse_strict_json(std::string_view text, const std::string& item, size_t max_depth) {
  Json root;
  StrictJsonBuilder<Json> builder(root, 16 * text.size() + (size_t(64) << 20), max_depth);
  const bool ok = Json::sax_parse(text.begin(), text.end(), &builder, nlohmann::detail::input_format_t::json, true);
  if (!ok) throw Error(item, builder.error().empty() ? std::string("not valid JSON") : builder.error());
  return root;
}

/// Scene and IK request files: at most kMaxJsonDepth levels.
inline constexpr size_t kMaxJsonDepth = 16;
inline nlohmann::json parse_strict_json(std::string_view text, const std::string& file_name) {
  return parse_strict_json<nlohmann::json>(text, file_name, kMaxJsonDepth);
}

}  // namespace vkskin::io
