#include "scene/json.hpp"

#include "model/error.hpp"
#include "model/text.hpp"

#include <string>
#include <vector>

namespace vkskin::scene::detail {

namespace {

using json = nlohmann::json;

// Rough heap cost of DOM values (nlohmann::json is 16 bytes; arrays and objects add their vector
// or tree node, strings their buffer): an estimate, used only to refuse absurd documents.
constexpr size_t kValueCost = 48;
constexpr size_t kKeyCost = 64;

class StrictBuilder : public nlohmann::json_sax<json> {
 public:
  StrictBuilder(json& root, size_t budget) : root_(root), budget_(budget) {}

  bool null() override { return put(json(nullptr)); }
  bool boolean(bool v) override { return put(json(v)); }
  bool number_integer(number_integer_t v) override { return put(json(v)); }
  bool number_unsigned(number_unsigned_t v) override { return put(json(v)); }
  bool number_float(number_float_t v, const string_t&) override { return put(json(v)); }
  bool string(string_t& v) override {
    cost_ += v.size();
    return put(json(std::move(v)));
  }
  bool binary(binary_t&) override { return fail("binary values are not JSON"); }
  bool start_object(std::size_t) override { return open(json::object()); }
  bool key(string_t& k) override {
    json& obj = *stack_.back();
    if (obj.contains(k)) return fail("key '" + printable(k) + "' appears twice in one object");
    cost_ += kKeyCost + k.size();
    key_ = std::move(k);
    return true;
  }
  bool end_object() override {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_array() override {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::detail::exception& ex) override {
    // "[json.exception.parse_error.101] parse error at line 1, column 5: ..." without the tag; a
    // message without a place ("number overflow parsing '1e999'") gets the byte offset.
    std::string what = ex.what();
    const size_t close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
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
  json* place(json&& v) {
    if (stack_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    json& parent = *stack_.back();
    if (parent.is_array()) {
      parent.push_back(std::move(v));
      return &parent.back();
    }
    json& slot = parent[key_];
    slot = std::move(v);
    return &slot;
  }
  bool put(json&& v) {
    if (!charge()) return false;
    place(std::move(v));
    return true;
  }
  bool open(json&& v) {
    if (!charge()) return false;
    if (stack_.size() >= kMaxJsonDepth) {
      return fail("nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    }
    stack_.push_back(place(std::move(v)));
    return true;
  }

  json& root_;
  size_t budget_;
  size_t cost_ = 0;
  std::vector<json*> stack_;
  std::string key_;
  std::string error_;
};

}  // namespace

nlohmann::json parse_strict_json(std::string_view text, const std::string& file_name) {
  json root;
  StrictBuilder builder(root, 16 * text.size() + (64u << 20));
  const bool ok = json::sax_parse(text.begin(), text.end(), &builder, nlohmann::detail::input_format_t::json, true);
  if (!ok) {
    throw Error(file_name, builder.error().empty() ? std::string("not valid JSON") : builder.error());
  }
  return root;
}

}  // namespace vkskin::scene::detail
