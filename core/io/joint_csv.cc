#include "core/io/joint_csv.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>

namespace skel::io {
namespace {

constexpr std::array<std::string_view, 4> kSuffixes = {"_x", "_y", "_z", "_state"};

std::vector<std::string_view> SplitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t begin = 0;
  while (true) {
    const auto end = line.find(',', begin);
    if (end == std::string_view::npos) {
      cells.push_back(line.substr(begin));
      return cells;
    }
    cells.push_back(line.substr(begin, end - begin));
    begin = end + 1;
  }
}

std::optional<JointState> ParseState(std::string_view cell) {
  for (std::size_t s = 0; s < kJointStateCount; ++s) {
    const auto state = static_cast<JointState>(s);
    if (cell == ToString(state)) return state;
  }
  return std::nullopt;
}

class Reader {
 public:
  Reader(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  [[noreturn]] void Fail(const std::string& problem) const {
    throw std::runtime_error(source_ + ":" + std::to_string(std::max(line_, 1)) + ": " + problem);
  }

  // The next line without its end (and without a CR); false at the end.
  bool Next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const auto end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end == std::string_view::npos ? text_.size() : end + 1;
    ++line_;
    return true;
  }

  double Number(std::string_view cell, const std::string& what) const {
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), v);
    if (cell.empty() || ec != std::errc() || ptr != cell.data() + cell.size() ||
        !std::isfinite(v)) {
      Fail("bad number '" + std::string(cell) + "' for " + what);
    }
    return v;
  }

 private:
  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  int line_ = 0;
};

}  // namespace

JointCsvWriter::JointCsvWriter(std::FILE* file, const std::vector<std::string>& joint_names)
    : file_(file), count_(joint_names.size()) {
  std::fputs("frame,time_s", file_);
  for (const auto& n : joint_names) {
    std::fprintf(file_, ",%s_x,%s_y,%s_z,%s_state", n.c_str(), n.c_str(), n.c_str(), n.c_str());
  }
  std::fputc('\n', file_);
}

void JointCsvWriter::WriteRow(std::int64_t frame, double time_s,
                              std::span<const JointEstimate> joints) {
  std::fprintf(file_, "%lld,%.6f", static_cast<long long>(frame), time_s);
  for (std::size_t j = 0; j < count_; ++j) {
    const JointEstimate e = j < joints.size() ? joints[j] : JointEstimate{};
    if (e.state == JointState::kUninitialised) {
      std::fprintf(file_, ",,,,%s", ToString(e.state));
    } else {
      std::fprintf(file_, ",%.3f,%.3f,%.3f,%s", e.p_WJ.x(), e.p_WJ.y(), e.p_WJ.z(),
                   ToString(e.state));
    }
  }
  std::fputc('\n', file_);
}

JointTrack ParseJointCsv(std::string_view text, const std::string& source) {
  Reader in(text, source);
  JointTrack track;
  std::string_view line;
  if (!in.Next(line)) in.Fail("empty file, expected the header frame,time_s,...");
  const auto header = SplitCells(line);
  if (header.size() < 2 || header[0] != "frame" || header[1] != "time_s" ||
      (header.size() - 2) % 4 != 0) {
    in.Fail(
        "header must be frame,time_s followed by <joint>_x,<joint>_y,<joint>_z,<joint>_state "
        "per joint");
  }
  for (std::size_t c = 2; c < header.size(); c += 4) {
    const std::string_view x = header[c];
    if (!x.ends_with("_x") || x.size() < 3) {
      in.Fail("header column " + std::to_string(c + 1) + " '" + std::string(x) +
              "' should be <joint>_x");
    }
    const std::string_view name = x.substr(0, x.size() - 2);
    for (std::size_t k = 1; k < 4; ++k) {
      const std::string expected = std::string(name) + std::string(kSuffixes[k]);
      if (header[c + k] != expected) {
        in.Fail("header column " + std::to_string(c + k + 1) + " '" + std::string(header[c + k]) +
                "' should be " + expected);
      }
    }
    track.joints.emplace_back(name);
  }
  const std::size_t columns = header.size();
  while (in.Next(line)) {
    if (line.empty()) continue;
    const auto cells = SplitCells(line);
    if (cells.size() != columns) {
      in.Fail(std::to_string(cells.size()) + " columns, expected " + std::to_string(columns));
    }
    std::int64_t frame = 0;
    const auto [ptr, ec] =
        std::from_chars(cells[0].data(), cells[0].data() + cells[0].size(), frame);
    if (cells[0].empty() || ec != std::errc() || ptr != cells[0].data() + cells[0].size()) {
      in.Fail("bad frame number '" + std::string(cells[0]) + "'");
    }
    track.frame.push_back(frame);
    track.time_s.push_back(in.Number(cells[1], "time_s"));
    std::vector<JointEstimate> row(track.joints.size());
    for (std::size_t j = 0; j < track.joints.size(); ++j) {
      const std::size_t c = 2 + 4 * j;
      const std::string& name = track.joints[j];
      const auto state = ParseState(cells[c + 3]);
      if (!state) {
        in.Fail("unknown state '" + std::string(cells[c + 3]) + "' for " + name +
                " (expected uninitialised, estimated, visible or corrected)");
      }
      row[j].state = *state;
      const bool empty = cells[c].empty() && cells[c + 1].empty() && cells[c + 2].empty();
      if (*state == JointState::kUninitialised) {
        if (!empty) in.Fail("coordinates given for " + name + ", which is uninitialised");
        continue;
      }
      for (int a = 0; a < 3; ++a) {
        row[j].p_WJ[a] = in.Number(cells[c + static_cast<std::size_t>(a)],
                                   name + std::string(kSuffixes[static_cast<std::size_t>(a)]));
      }
    }
    track.rows.push_back(std::move(row));
  }
  return track;
}

JointTrack ReadJointCsv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return ParseJointCsv(text.view(), path);
}

}  // namespace skel::io
