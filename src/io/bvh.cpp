// SPDX-License-Identifier: MIT
// BVH importer: HIERARCHY (ROOT / JOINT / End Site, OFFSET, CHANNELS) and MOTION.
//
// A joint's local transform is T(OFFSET + position channels) * R(c1) * R(c2) * R(c3), with the
// rotation channels in file order, in degrees (SPEC section 4). The Skeleton lists the joints in
// file order (End Sites excluded); the Clip has one LINEAR rotation track per joint with rotation
// channels and one LINEAR translation track per joint with position channels, key k at
// k * Frame Time. Joints without channels keep their rest transform (T(OFFSET), no rotation).
#include "vkskin/io/asset.hpp"
#include "vkskin/model/text.hpp"

#include "io/detail.hpp"

#include <glm/gtc/quaternion.hpp>

#include <array>
#include <charconv>
#include <cmath>
#include <string_view>

namespace vkskin::io {

namespace {

using detail::at;

constexpr int kMaxDepth = 256;

struct Token {
  std::string_view text;
  size_t line = 0;
};

enum Channel : uint8_t { Xpos, Ypos, Zpos, Xrot, Yrot, Zrot };

struct BvhJoint {
  std::string name;
  int32_t parent = -1;
  glm::dvec3 offset{0.0};
  std::vector<Channel> channels;
  size_t first_channel = 0;  // column of its first channel in a frame line
};

class Parser {
 public:
  Parser(std::string_view text, std::string file) : s_(text), file_(std::move(file)) {}

  Asset run();

 private:
  [[noreturn]] void fail(size_t line, const std::string& problem, ErrorCode code = ErrorCode::Format) const {
    throw Error(at(file_, "line " + std::to_string(line)), problem, code);
  }

  void skip_space() {
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == '\n') {
        ++line_;
      } else if (c != ' ' && c != '\t' && c != '\r' && c != '\f' && c != '\v') {
        break;
      }
      ++pos_;
    }
  }

  bool next(Token& t) {
    skip_space();
    if (pos_ >= s_.size()) {
      return false;
    }
    const size_t start = pos_;
    while (pos_ < s_.size()) {
      const char c = s_[pos_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v') break;
      ++pos_;
    }
    t.text = s_.substr(start, pos_ - start);
    t.line = line_;
    return true;
  }

  Token expect_any(const char* what) {
    Token t;
    if (!next(t)) {
      fail(line_, std::string("unexpected end of file, expected ") + what);
    }
    return t;
  }

  void expect(std::string_view word) {
    const Token t = expect_any(std::string(word).c_str());
    if (t.text != word) {
      fail(t.line, "expected \"" + std::string(word) + "\", got \"" + shown(t.text) + "\"");
    }
  }

  static std::string shown(std::string_view v) {
    std::string out(v.substr(0, 40));
    for (char& c : out) {
      if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
    }
    return v.size() > 40 ? out + "..." : out;
  }

  double number(const Token& t, const char* what) const {
    std::string_view v = t.text;
    if (!v.empty() && v[0] == '+') v.remove_prefix(1);
    double d = 0.0;
    const auto [ptr, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
    if (ec != std::errc() || ptr != v.data() + v.size()) {
      fail(t.line, std::string(what) + " \"" + shown(t.text) + "\" is not a number");
    }
    if (!std::isfinite(d)) {
      fail(t.line, std::string(what) + " \"" + shown(t.text) + "\" is not a finite number");
    }
    return d;
  }

  // The rest of the current line (a joint name may contain spaces), trimmed.
  std::string rest_of_line(size_t& line, bool& brace) {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t')) ++pos_;
    const size_t start = pos_;
    while (pos_ < s_.size() && s_[pos_] != '\n') ++pos_;
    std::string_view v = s_.substr(start, pos_ - start);
    while (!v.empty() && (v.back() == '\r' || v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    brace = false;
    if (!v.empty() && v.back() == '{') {
      brace = true;
      v.remove_suffix(1);
      while (!v.empty() && (v.back() == ' ' || v.back() == '\t')) v.remove_suffix(1);
    }
    line = line_;
    return std::string(v);
  }

  void parse_joint(int32_t parent, int depth);
  void parse_end_site(size_t line);
  glm::dvec3 parse_offset();

  std::string_view s_;
  std::string file_;
  size_t pos_ = 0;
  size_t line_ = 1;
  std::vector<BvhJoint> joints_;
  size_t channel_count_ = 0;
};

glm::dvec3 Parser::parse_offset() {
  expect("OFFSET");
  glm::dvec3 o;
  for (int i = 0; i < 3; ++i) o[i] = number(expect_any("an OFFSET value"), "OFFSET value");
  return o;
}

void Parser::parse_end_site(size_t line) {
  const Token site = expect_any("\"Site\"");
  if (site.text != "Site") {
    fail(line, "expected \"End Site\", got \"End " + shown(site.text) + "\"");
  }
  expect("{");
  (void)parse_offset();
  expect("}");
}

void Parser::parse_joint(int32_t parent, int depth) {
  if (depth > kMaxDepth) {
    fail(line_, "joints nested deeper than " + std::to_string(kMaxDepth) + " levels", ErrorCode::Limit);
  }
  size_t name_line = 0;
  bool brace = false;
  std::string name = rest_of_line(name_line, brace);
  if (name.empty()) {
    fail(name_line, "joint has no name");
  }
  if (!brace) expect("{");
  BvhJoint j;
  j.name = name;
  j.parent = parent;
  j.offset = parse_offset();
  const std::string jitem = "joint " + quoted_name(name);
  Token t = expect_any("CHANNELS, JOINT, End Site or }");
  if (t.text == "CHANNELS") {
    const Token nt = expect_any("a channel count");
    const double n = number(nt, "channel count");
    if (n != std::floor(n) || n < 0 || n > 6) {
      fail(nt.line, jitem + " channel count " + shown(nt.text) + " is not 0..6");
    }
    bool seen[6] = {false, false, false, false, false, false};
    for (int i = 0; i < int(n); ++i) {
      const Token c = expect_any("a channel name");
      static constexpr std::array<std::string_view, 6> names = {"Xposition", "Yposition", "Zposition",
                                                                "Xrotation", "Yrotation", "Zrotation"};
      int found = -1;
      for (int k = 0; k < 6; ++k) {
        if (c.text == names[size_t(k)]) found = k;
      }
      if (found < 0) {
        fail(c.line, jitem + " unknown channel \"" + shown(c.text) + "\" (expected Xposition..Zrotation)");
      }
      if (seen[found]) {
        fail(c.line, jitem + " channel " + std::string(names[size_t(found)]) + " appears twice");
      }
      seen[found] = true;
      j.channels.push_back(Channel(found));
    }
    t = expect_any("JOINT, End Site or }");
  }
  j.first_channel = channel_count_;
  channel_count_ += j.channels.size();
  const int32_t self = int32_t(joints_.size());
  joints_.push_back(std::move(j));
  bool had_end_site = false;
  while (true) {
    if (t.text == "}") {
      return;
    }
    if (t.text == "JOINT") {
      parse_joint(self, depth + 1);
    } else if (t.text == "End") {
      if (had_end_site) {
        fail(t.line, jitem + " has two End Sites");
      }
      had_end_site = true;
      parse_end_site(t.line);
    } else {
      fail(t.line, "expected JOINT, End Site or } in " + jitem + ", got \"" + shown(t.text) + "\"");
    }
    t = expect_any("JOINT, End Site or }");
  }
}

Asset Parser::run() {
  Token t;
  if (!next(t) || t.text != "HIERARCHY") {
    fail(t.line == 0 ? 1 : t.line, "file does not start with HIERARCHY (not a BVH file?)");
  }
  t = expect_any("ROOT");
  while (t.text == "ROOT") {
    parse_joint(-1, 1);
    t = expect_any("ROOT or MOTION");
  }
  if (joints_.empty()) {
    fail(t.line, "expected ROOT, got \"" + shown(t.text) + "\"");
  }
  if (t.text != "MOTION") {
    fail(t.line, "expected ROOT or MOTION, got \"" + shown(t.text) + "\"");
  }
  // Frames: N
  Token ft = expect_any("Frames:");
  if (ft.text == "Frames") {
    expect(":");
  } else if (ft.text != "Frames:") {
    fail(ft.line, "expected \"Frames:\", got \"" + shown(ft.text) + "\"");
  }
  const Token nt = expect_any("the frame count");
  const double frames_d = number(nt, "frame count");
  if (frames_d != std::floor(frames_d) || frames_d < 1) {
    fail(nt.line, "frame count " + shown(nt.text) + " is not a positive integer");
  }
  // Every frame needs at least one byte per channel: bound the count by the file size.
  const double max_frames = channel_count_ == 0 ? double(s_.size()) + 1.0 : double(s_.size()) / double(channel_count_);
  if (frames_d > max_frames) {
    fail(nt.line, "frame count " + shown(nt.text) + " is more than the file can hold");
  }
  const size_t frames = size_t(frames_d);
  expect("Frame");
  Token tt = expect_any("Time:");
  if (tt.text == "Time") {
    expect(":");
  } else if (tt.text != "Time:") {
    fail(tt.line, "expected \"Frame Time:\", got \"Frame " + shown(tt.text) + "\"");
  }
  const Token dt = expect_any("the frame time");
  const double frame_time = number(dt, "Frame Time");
  if (!(frame_time > 0.0) || float(frame_time) <= 0.0f) {
    fail(dt.line, "Frame Time " + shown(dt.text) + " must be positive");
  }
  if (double(frames - 1) * frame_time > 1e7) {
    fail(dt.line, "clip would last " + std::to_string(double(frames - 1) * frame_time) + " s; too long");
  }

  Asset asset;
  asset.file_name = file_;
  asset.format = SourceFormat::Bvh;
  const size_t n = joints_.size();
  Skeleton& sk = asset.skeleton;
  sk.names.resize(n);
  sk.parents.resize(n);
  sk.rest.resize(n);
  Clip clip;
  clip.name = "";
  clip.joints.resize(n);
  std::vector<float> times(frames);
  for (size_t k = 0; k < frames; ++k) times[k] = float(double(k) * frame_time);
  for (size_t k = 1; k < frames; ++k) {
    if (!(times[k] > times[k - 1])) {
      fail(dt.line, "Frame Time " + shown(dt.text) + " is too small for " + std::to_string(frames) +
                        " distinct key times in single precision");
    }
  }
  for (size_t j = 0; j < n; ++j) {
    const BvhJoint& bj = joints_[j];
    sk.names[j] = bj.name;
    sk.parents[j] = bj.parent;
    sk.rest[j].translation = glm::vec3(bj.offset);
    bool has_pos = false;
    bool has_rot = false;
    for (Channel c : bj.channels) {
      (c <= Zpos ? has_pos : has_rot) = true;
    }
    if (has_pos) {
      clip.joints[j].translation.times = times;
      clip.joints[j].translation.interpolation = Interpolation::Linear;
      clip.joints[j].translation.values.resize(frames);
    }
    if (has_rot) {
      clip.joints[j].rotation.times = times;
      clip.joints[j].rotation.interpolation = Interpolation::Linear;
      clip.joints[j].rotation.values.resize(frames);
    }
  }
  std::vector<double> row(channel_count_);
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (size_t k = 0; k < frames; ++k) {
    for (size_t c = 0; c < channel_count_; ++c) {
      Token v;
      if (!next(v)) {
        fail(line_, "truncated MOTION data: frame " + std::to_string(k) + " of " + std::to_string(frames) + " has " +
                        std::to_string(c) + " of " + std::to_string(channel_count_) + " values");
      }
      row[c] = number(v, "motion value");
    }
    for (size_t j = 0; j < n; ++j) {
      const BvhJoint& bj = joints_[j];
      glm::dvec3 t = bj.offset;
      glm::dquat q(1.0, 0.0, 0.0, 0.0);
      bool has_pos = false;
      bool has_rot = false;
      for (size_t i = 0; i < bj.channels.size(); ++i) {
        const double value = row[bj.first_channel + i];
        const Channel ch = bj.channels[i];
        if (ch <= Zpos) {
          t[int(ch)] += value;
          has_pos = true;
        } else {
          glm::dvec3 axis(0.0);
          axis[int(ch) - 3] = 1.0;
          q = q * glm::angleAxis(value * kDeg, axis);
          has_rot = true;
        }
      }
      if (has_pos) clip.joints[j].translation.values[k] = glm::vec3(t);
      if (has_rot) clip.joints[j].rotation.values[k] = glm::quat(glm::normalize(q));
    }
  }
  Token extra;
  if (next(extra)) {
    asset.warnings.push_back(at(file_, "line " + std::to_string(extra.line)) +
                             ": data after the last of " + std::to_string(frames) + " frames ignored");
  }
  try {
    asset.joint_of_node = validate_skeleton(sk);
  } catch (const Error& e) {
    detail::rethrow_with_file(e, file_, "HIERARCHY");
  }
  try {
    remap_clip(clip, asset.joint_of_node);
    validate_clip(clip, sk);
  } catch (const Error& e) {
    detail::rethrow_with_file(e, file_, "MOTION");
  }
  asset.clips.push_back(std::move(clip));
  return asset;
}

}  // namespace

Asset load_bvh_memory(const char* data, size_t size, const std::string& file_name) {
  Parser parser(std::string_view(data, size), file_name);
  return parser.run();
}

Asset load_bvh(const std::filesystem::path& path) {
  const std::string file = path.filename().string();
  const std::vector<uint8_t> bytes = detail::read_file(path, file);
  const std::optional<SourceFile> source = identify_file(path);
  Asset asset = load_bvh_memory(reinterpret_cast<const char*>(bytes.data()), bytes.size(), file);
  if (source) asset.sources.push_back(*source);
  return asset;
}

}  // namespace vkskin::io
