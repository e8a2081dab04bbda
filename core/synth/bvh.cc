#include "core/synth/bvh.h"

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>

namespace skel::synth {
namespace {

constexpr int kMaxJoints = 100000;
constexpr int kMaxFrames = 100000000;

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c + 32) : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

// A finite decimal number filling the whole token (a leading '+' is allowed).
std::optional<double> ParseNumber(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return std::nullopt;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (ec != std::errc() || end != token.data() + token.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

std::optional<long long> ParseInteger(std::string_view token) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  long long value = 0;
  const auto [end, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  if (token.empty() || ec != std::errc() || end != token.data() + token.size()) {
    return std::nullopt;
  }
  return value;
}

std::optional<BvhChannel> ParseChannel(std::string_view token) {
  static constexpr BvhChannel kAll[] = {BvhChannel::kXposition, BvhChannel::kYposition,
                                        BvhChannel::kZposition, BvhChannel::kXrotation,
                                        BvhChannel::kYrotation, BvhChannel::kZrotation};
  for (BvhChannel c : kAll) {
    if (EqualsIgnoreCase(token, ToString(c))) return c;
  }
  return std::nullopt;
}

struct Token {
  std::string_view text;  // empty at the end of the text
  int line = 0;
};

// Whitespace-separated tokens with line numbers; '{' and '}' are tokens of their own.
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& source) : text_(text), source_(source) {
    if (text_.starts_with("\xEF\xBB\xBF")) pos_ = 3;
  }

  [[noreturn]] void Fail(int line, const std::string& problem) const {
    throw BvhError(source_ + ":" + std::to_string(line) + ": " + problem);
  }

  Token Next() {
    while (pos_ < text_.size() && (IsSpace(text_[pos_]) || text_[pos_] == '\n')) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
    Token t{{}, line_};
    if (pos_ >= text_.size()) return t;
    const std::size_t start = pos_;
    if (text_[pos_] == '{' || text_[pos_] == '}') {
      ++pos_;
    } else {
      while (pos_ < text_.size() && !IsSpace(text_[pos_]) && text_[pos_] != '\n' &&
             text_[pos_] != '{' && text_[pos_] != '}') {
        ++pos_;
      }
    }
    t.text = text_.substr(start, pos_ - start);
    return t;
  }

  // The next token, which must exist; `what` says what was expected.
  Token Expect(const std::string& what) {
    const Token t = Next();
    if (t.text.empty()) Fail(t.line, "unexpected end of file, expected " + what);
    return t;
  }

  double ExpectNumber(const std::string& what) {
    const Token t = Expect(what);
    const auto v = ParseNumber(t.text);
    if (!v) Fail(t.line, "bad number '" + std::string(t.text) + "' for " + what);
    return *v;
  }

  // The rest of the current line up to '{' (trimmed): a joint name, which may hold spaces.
  Token RestOfLineName() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
    const std::size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n' && text_[pos_] != '{') ++pos_;
    std::size_t end = pos_;
    while (end > start && IsSpace(text_[end - 1])) --end;
    return {text_.substr(start, end - start), line_};
  }

  // Skips the rest of the current line, which must be blank.
  void EndLine(const std::string& after) {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
    if (pos_ < text_.size() && text_[pos_] != '\n') {
      Fail(line_, "unexpected text after " + after);
    }
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }

  // The next line (without its end); false at the end of the text.
  bool NextLine(std::string_view& line, int& number) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    number = line_;
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++line_;
    return true;
  }

  [[nodiscard]] std::size_t remaining() const { return text_.size() - pos_; }
  [[nodiscard]] int line() const { return line_; }

 private:
  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// "Frames:" or "Frames:12" (and likewise "Time:"): the value glued to the keyword, if any.
bool KeywordWithColon(std::string_view token, std::string_view keyword, std::string_view& glued) {
  if (token.size() < keyword.size() + 1) return false;
  if (!EqualsIgnoreCase(token.substr(0, keyword.size()), keyword)) return false;
  if (token[keyword.size()] != ':') return false;
  glued = token.substr(keyword.size() + 1);
  return true;
}

void ParseHierarchy(Lexer& lex, Bvh& bvh) {
  const Token head = lex.Next();
  if (head.text.empty()) lex.Fail(head.line, "empty file, expected HIERARCHY");
  if (!EqualsIgnoreCase(head.text, "HIERARCHY")) {
    lex.Fail(head.line, "expected HIERARCHY, found '" + std::string(head.text) + "'");
  }
  const Token root = lex.Expect("ROOT");
  if (!EqualsIgnoreCase(root.text, "ROOT")) {
    lex.Fail(root.line, "expected ROOT, found '" + std::string(root.text) + "'");
  }

  struct Open {
    int joint;  // -1 for an End Site
    bool has_offset;
    bool has_channels;
  };
  std::vector<Open> stack;
  int channels = 0;
  auto open_joint = [&](int parent, int line) {
    const Token name = lex.RestOfLineName();
    if (name.text.empty()) lex.Fail(line, "joint without a name");
    if (static_cast<int>(bvh.joints.size()) >= kMaxJoints) lex.Fail(line, "too many joints");
    BvhJoint j;
    j.name = std::string(name.text);
    j.parent = parent;
    j.line = line;
    for (const BvhJoint& other : bvh.joints) {
      if (other.name == j.name) lex.Fail(line, "duplicate joint name '" + j.name + "'");
    }
    const Token brace = lex.Expect("'{' after joint '" + j.name + "'");
    if (brace.text != "{") {
      lex.Fail(brace.line, "expected '{' after joint '" + j.name + "', found '" +
                               std::string(brace.text) + "'");
    }
    bvh.joints.push_back(std::move(j));
    stack.push_back({static_cast<int>(bvh.joints.size()) - 1, false, false});
  };
  open_joint(-1, root.line);

  while (!stack.empty()) {
    Open& top = stack.back();
    const std::string where =
        top.joint >= 0 ? "joint '" + bvh.joints[static_cast<std::size_t>(top.joint)].name + "'"
                       : std::string("an End Site");
    const Token t = lex.Next();
    if (t.text.empty()) lex.Fail(t.line, "unexpected end of file in " + where + " (missing '}')");
    if (EqualsIgnoreCase(t.text, "OFFSET")) {
      if (top.has_offset) lex.Fail(t.line, "second OFFSET in " + where);
      Eigen::Vector3d v;
      for (int a = 0; a < 3; ++a) v[a] = lex.ExpectNumber("OFFSET of " + where);
      top.has_offset = true;
      if (top.joint >= 0) {
        bvh.joints[static_cast<std::size_t>(top.joint)].offset = v;
      } else {
        bvh.joints[static_cast<std::size_t>(stack[stack.size() - 2].joint)].end_sites.back() = v;
      }
    } else if (EqualsIgnoreCase(t.text, "CHANNELS")) {
      if (top.joint < 0) lex.Fail(t.line, "CHANNELS in an End Site");
      if (top.has_channels) lex.Fail(t.line, "second CHANNELS in " + where);
      const Token n = lex.Expect("channel count");
      const auto count = ParseInteger(n.text);
      if (!count || *count < 0 || *count > 6) {
        lex.Fail(n.line, "bad channel count '" + std::string(n.text) + "' in " + where +
                             " (expected 0 to 6)");
      }
      BvhJoint& j = bvh.joints[static_cast<std::size_t>(top.joint)];
      j.first_channel = channels;
      for (long long c = 0; c < *count; ++c) {
        const Token name = lex.Expect("channel name");
        const auto channel = ParseChannel(name.text);
        if (!channel) {
          lex.Fail(name.line, "unknown channel '" + std::string(name.text) + "' in " + where);
        }
        for (BvhChannel seen : j.channels) {
          if (seen == *channel) {
            lex.Fail(name.line, "channel " + std::string(name.text) + " twice in " + where);
          }
        }
        j.channels.push_back(*channel);
      }
      channels += static_cast<int>(*count);
      top.has_channels = true;
    } else if (EqualsIgnoreCase(t.text, "JOINT")) {
      if (top.joint < 0) lex.Fail(t.line, "JOINT inside an End Site");
      open_joint(top.joint, t.line);
    } else if (EqualsIgnoreCase(t.text, "End")) {
      if (top.joint < 0) lex.Fail(t.line, "End Site inside an End Site");
      const Token site = lex.Expect("'Site' after 'End'");
      if (!EqualsIgnoreCase(site.text, "Site")) {
        lex.Fail(site.line, "expected 'Site' after 'End', found '" + std::string(site.text) + "'");
      }
      const Token brace = lex.Expect("'{' after End Site");
      if (brace.text != "{") {
        lex.Fail(brace.line,
                 "expected '{' after End Site, found '" + std::string(brace.text) + "'");
      }
      bvh.joints[static_cast<std::size_t>(top.joint)].end_sites.emplace_back(
          Eigen::Vector3d::Zero());
      stack.push_back({-1, false, true});
    } else if (t.text == "}") {
      if (!top.has_offset) lex.Fail(t.line, where + " has no OFFSET");
      stack.pop_back();
    } else {
      lex.Fail(t.line, "unexpected '" + std::string(t.text) + "' in " + where +
                           (EqualsIgnoreCase(t.text, "MOTION") ? " (missing '}')" : ""));
    }
  }
  bvh.channel_count = channels;
}

void ParseMotion(Lexer& lex, Bvh& bvh) {
  const Token motion = lex.Next();
  if (motion.text.empty()) lex.Fail(motion.line, "unexpected end of file, expected MOTION");
  if (EqualsIgnoreCase(motion.text, "ROOT")) {
    lex.Fail(motion.line, "a second ROOT (only one skeleton per file is supported)");
  }
  if (!EqualsIgnoreCase(motion.text, "MOTION")) {
    lex.Fail(motion.line, "expected MOTION, found '" + std::string(motion.text) + "'");
  }

  std::string_view glued;
  const Token frames = lex.Expect("Frames:");
  if (!KeywordWithColon(frames.text, "Frames", glued)) {
    lex.Fail(frames.line, "expected 'Frames:', found '" + std::string(frames.text) + "'");
  }
  const Token count_token = glued.empty() ? lex.Expect("frame count") : frames;
  const auto count = ParseInteger(glued.empty() ? count_token.text : glued);
  if (!count || *count < 0 || *count > kMaxFrames) {
    lex.Fail(frames.line,
             "bad frame count '" + std::string(glued.empty() ? count_token.text : glued) + "'");
  }
  lex.EndLine("the frame count");

  const Token frame = lex.Expect("Frame Time:");
  const Token time = EqualsIgnoreCase(frame.text, "Frame") ? lex.Expect("Time:") : frame;
  if (!EqualsIgnoreCase(frame.text, "Frame") || !KeywordWithColon(time.text, "Time", glued)) {
    lex.Fail(frame.line, "expected 'Frame Time:', found '" + std::string(frame.text) + "'");
  }
  const Token dt_token = glued.empty() ? lex.Expect("frame time") : time;
  const auto dt = ParseNumber(glued.empty() ? dt_token.text : glued);
  if (!dt || !(*dt > 0.0) || *dt > 3600.0) {
    lex.Fail(time.line,
             "bad frame time '" + std::string(glued.empty() ? dt_token.text : glued) + "'");
  }
  lex.EndLine("the frame time");
  bvh.frame_time_s = *dt;
  bvh.frame_count = static_cast<int>(*count);
  if (bvh.frame_count > 0 && bvh.channel_count == 0) {
    lex.Fail(frames.line, "frames given but the hierarchy has no channels");
  }

  // Each value takes at least two characters (digit and separator), which bounds what the
  // text can hold whatever the header claims.
  const std::size_t wanted =
      static_cast<std::size_t>(bvh.frame_count) * static_cast<std::size_t>(bvh.channel_count);
  bvh.values.reserve(std::min(wanted, lex.remaining() / 2 + 1));
  const auto channels = static_cast<std::size_t>(bvh.channel_count);
  std::string_view line;
  int number = 0;
  int read = 0;
  while (lex.NextLine(line, number)) {
    std::size_t pos = 0;
    std::size_t n = 0;
    while (true) {
      while (pos < line.size() && IsSpace(line[pos])) ++pos;
      if (pos >= line.size()) break;
      std::size_t end = pos;
      while (end < line.size() && !IsSpace(line[end])) ++end;
      const std::string_view token = line.substr(pos, end - pos);
      pos = end;
      ++n;
      if (n > channels) continue;  // counted for the message below
      const auto v = ParseNumber(token);
      if (!v) {
        lex.Fail(number, "bad number '" + std::string(token) + "' in frame " +
                             std::to_string(read + 1) + " (value " + std::to_string(n) + ")");
      }
      bvh.values.push_back(*v);
    }
    if (n == 0) continue;  // blank line
    if (read == bvh.frame_count) {
      lex.Fail(number, "more frame lines than 'Frames: " + std::to_string(bvh.frame_count) + "'");
    }
    if (n != channels) {
      lex.Fail(number, "frame " + std::to_string(read + 1) + " has " + std::to_string(n) +
                           " values, expected " + std::to_string(channels));
    }
    ++read;
  }
  if (read != bvh.frame_count) {
    lex.Fail(lex.line(), "motion ends after " + std::to_string(read) + " of the " +
                             std::to_string(bvh.frame_count) + " frames of 'Frames:' (line " +
                             std::to_string(frames.line) + ")");
  }
}

Eigen::Matrix3d AxisRotation(int axis, double degrees) {
  const double a = degrees * (std::numbers::pi / 180.0);
  const double c = std::cos(a);
  const double s = std::sin(a);
  Eigen::Matrix3d R;
  switch (axis) {
    case 0:
      R << 1, 0, 0, 0, c, -s, 0, s, c;
      break;
    case 1:
      R << c, 0, s, 0, 1, 0, -s, 0, c;
      break;
    default:
      R << c, -s, 0, s, c, 0, 0, 0, 1;
      break;
  }
  return R;
}

}  // namespace

std::string_view ToString(BvhChannel channel) {
  switch (channel) {
    case BvhChannel::kXposition:
      return "Xposition";
    case BvhChannel::kYposition:
      return "Yposition";
    case BvhChannel::kZposition:
      return "Zposition";
    case BvhChannel::kXrotation:
      return "Xrotation";
    case BvhChannel::kYrotation:
      return "Yrotation";
    case BvhChannel::kZrotation:
      break;
  }
  return "Zrotation";
}

std::optional<int> Bvh::FindJoint(std::string_view name) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return std::nullopt;
}

std::vector<int> Bvh::Children(int j) const {
  std::vector<int> out;
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].parent == j) out.push_back(static_cast<int>(i));
  }
  return out;
}

Bvh ParseBvh(std::string_view text, const std::string& source) {
  Bvh bvh;
  bvh.source = source;
  Lexer lex(text, source);
  ParseHierarchy(lex, bvh);
  ParseMotion(lex, bvh);
  return bvh;
}

Bvh ReadBvh(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BvhError(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw BvhError(path + ": read error");
  return ParseBvh(text.view(), path);
}

Eigen::Matrix3d LocalRotation(const BvhJoint& joint, std::span<const double> frame_values) {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (std::size_t c = 0; c < joint.channels.size(); ++c) {
    const auto k = static_cast<int>(joint.channels[c]);
    if (k >= static_cast<int>(BvhChannel::kXrotation)) {
      const double v = frame_values[static_cast<std::size_t>(joint.first_channel) + c];
      R = R * AxisRotation(k - static_cast<int>(BvhChannel::kXrotation), v);
    }
  }
  return R;
}

BvhPose ForwardKinematics(const Bvh& bvh, int f, double mm_per_unit) {
  if (f < 0 || f >= bvh.frame_count) {
    throw std::out_of_range("BVH frame " + std::to_string(f) + " out of range");
  }
  const std::span<const double> values = bvh.frame(f);
  BvhPose pose;
  pose.R_WJ.resize(bvh.joints.size());
  pose.p_WJ.resize(bvh.joints.size());
  for (std::size_t j = 0; j < bvh.joints.size(); ++j) {
    const BvhJoint& joint = bvh.joints[j];
    Eigen::Vector3d t = joint.offset;
    for (std::size_t c = 0; c < joint.channels.size(); ++c) {
      const auto k = static_cast<int>(joint.channels[c]);
      if (k < static_cast<int>(BvhChannel::kXrotation)) {
        t[k] = values[static_cast<std::size_t>(joint.first_channel) + c];
      }
    }
    const Eigen::Matrix3d R = LocalRotation(joint, values);
    if (joint.parent < 0) {
      pose.R_WJ[j] = R;
      pose.p_WJ[j] = mm_per_unit * t;
    } else {
      const auto p = static_cast<std::size_t>(joint.parent);
      pose.R_WJ[j] = pose.R_WJ[p] * R;
      pose.p_WJ[j] = pose.p_WJ[p] + pose.R_WJ[p] * (mm_per_unit * t);
    }
  }
  return pose;
}

BvhPose ZeroPose(const Bvh& bvh, double mm_per_unit) {
  BvhPose pose;
  pose.R_WJ.assign(bvh.joints.size(), Eigen::Matrix3d::Identity());
  pose.p_WJ.resize(bvh.joints.size());
  for (std::size_t j = 0; j < bvh.joints.size(); ++j) {
    const BvhJoint& joint = bvh.joints[j];
    pose.p_WJ[j] = mm_per_unit * joint.offset;
    if (joint.parent >= 0) pose.p_WJ[j] += pose.p_WJ[static_cast<std::size_t>(joint.parent)];
  }
  return pose;
}

}  // namespace skel::synth
