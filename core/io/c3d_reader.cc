// C3D reader: header, parameter section, point data. See c3d.h for the guarantees.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>

#include "core/io/c3d.h"
#include "core/io/internal/c3d_binary.h"

namespace skel::io {
namespace {

using internal::ByteReader;

constexpr std::size_t kBlock = 512;
constexpr std::uint8_t kHeaderKey = 0x50;
constexpr int kMaxParameterEntries = 100000;  // far above any real file; stops a looping chain

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return out;
}

std::string TrimRight(std::string s) {
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  return s;
}

// Names go into error messages: anything but printable ASCII becomes '?', so that a corrupt
// file cannot put line breaks or terminal controls into a message.
std::string Printable(std::string s) {
  for (char& c : s) {
    if (c < 0x20 || c > 0x7E) c = '?';
  }
  return s;
}

std::string Trim(std::string_view s) {
  std::size_t b = 0;
  while (b < s.size() && (s[b] == ' ' || s[b] == '\0')) ++b;
  return TrimRight(std::string(s.substr(b)));
}

struct RawParameter {
  int group_id;
  C3dParameter parameter;
};

// Decodes the data of one parameter entry starting at `pos` (its type byte) and ending before
// `end`. Returns the position after the data (where the description length byte should be).
std::size_t DecodeParameterData(const ByteReader& r, std::size_t pos, std::size_t end,
                                C3dParameter& p) {
  const std::string what = p.name;
  if (pos + 2 > end) r.Fail("parameter " + what + ": entry ends before its type and dimensions");
  const int type = r.I8(pos);
  if (type != -1 && type != 1 && type != 2 && type != 4) {
    r.Fail("parameter " + what + ": unknown data type " + std::to_string(type) +
           " (expected -1, 1, 2 or 4)");
  }
  p.type = static_cast<C3dParameter::Type>(type);
  const int ndims = r.U8(pos + 1);
  if (ndims > 7) {
    r.Fail("parameter " + what + ": " + std::to_string(ndims) + " dimensions (at most 7)");
  }
  pos += 2;
  if (pos + static_cast<std::size_t>(ndims) > end) {
    r.Fail("parameter " + what + ": dimensions run past the entry");
  }
  std::uint64_t count = 1;
  for (int i = 0; i < ndims; ++i) {
    const int d = r.U8(pos + static_cast<std::size_t>(i));
    p.dimensions.push_back(d);
    count *= static_cast<std::uint64_t>(d);
  }
  pos += static_cast<std::size_t>(ndims);
  const auto element = static_cast<std::uint64_t>(std::abs(type));
  // count <= 255^7 fits in 64 bits; the product with 4 does too.
  if (count * element > end - pos) {
    r.Fail("parameter " + what + ": its data (" + std::to_string(count * element) +
           " bytes) runs past the end of its entry (" + std::to_string(end - pos) + " bytes)");
  }
  const std::uint8_t* data = r.data() + pos;
  if (p.type == C3dParameter::Type::kChar) {
    const std::size_t width = ndims == 0 ? 1 : static_cast<std::size_t>(p.dimensions[0]);
    const std::size_t strings = width == 0 ? 0 : count / width;
    for (std::size_t s = 0; s < strings; ++s) {
      p.strings.push_back(
          TrimRight(std::string(reinterpret_cast<const char*>(data) + s * width, width)));
    }
  } else {
    p.values.reserve(count);
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::uint8_t* e = data + i * element;
      switch (p.type) {
        case C3dParameter::Type::kByte:
          p.values.push_back(static_cast<double>(*e));
          break;
        case C3dParameter::Type::kInt16:
          p.values.push_back(static_cast<double>(r.I16Unchecked(e)));
          break;
        default:
          p.values.push_back(static_cast<double>(r.F32Unchecked(e)));
          break;
      }
    }
  }
  return pos + count * element;
}

// Walks the chain of group and parameter entries. Each entry's next-offset word is trusted over
// its description length: some writers (OptiTrack's mocap36.c3d) omit a description length byte.
std::vector<C3dParameter> ParseParameters(const ByteReader& r, std::size_t section_start) {
  std::map<int, std::pair<std::string, std::string>> groups;  // id -> (name, description)
  std::vector<RawParameter> raw;
  std::size_t pos = section_start + 4;
  for (int entries = 0;; ++entries) {
    if (entries > kMaxParameterEntries) r.Fail("parameter section: the entry chain does not end");
    if (pos >= r.size()) r.Fail("truncated: the parameter section runs past the end of the file");
    const int name_length_signed = r.I8(pos);
    if (name_length_signed == 0) break;  // end of the section
    const int group_id = r.I8(pos + 1);
    const auto name_length = static_cast<std::size_t>(std::abs(name_length_signed));
    r.Require(pos + 2, name_length + 2, "a parameter name and its next-offset word");
    const std::string name = Printable(
        Upper(Trim(std::string(reinterpret_cast<const char*>(r.data()) + pos + 2, name_length))));
    const std::size_t offset_pos = pos + 2 + name_length;
    const std::uint16_t next = r.U16(offset_pos);
    const std::size_t next_pos = next == 0 ? 0 : offset_pos + next;
    if (next_pos > r.size()) {
      r.Fail("parameter entry " + name + ": its next-offset points to byte " +
             std::to_string(next_pos) + ", past the end of the file (" + std::to_string(r.size()) +
             " bytes)");
    }
    if (next != 0 && next < 2) {
      r.Fail("parameter entry " + name + ": next-offset " + std::to_string(next) +
             " points inside the entry itself");
    }
    const std::size_t body = offset_pos + 2;
    const std::size_t end = next == 0 ? r.size() : next_pos;

    std::size_t description_pos = body;
    C3dParameter p;
    p.name = name;
    p.locked = name_length_signed < 0;
    if (group_id > 0) description_pos = DecodeParameterData(r, body, end, p);
    std::string description;
    if (description_pos < end) {
      const std::size_t length =
          std::min<std::size_t>(r.U8(description_pos), end - description_pos - 1);
      description =
          Trim(std::string(reinterpret_cast<const char*>(r.data()) + description_pos + 1, length));
    }
    if (group_id < 0) {
      groups[-group_id] = {name, description};
    } else if (group_id > 0) {
      p.description = std::move(description);
      raw.push_back({group_id, std::move(p)});
    }  // group id 0 is not defined by the format; such an entry is skipped
    if (next == 0) break;
    pos = next_pos;
  }
  std::vector<C3dParameter> out;
  out.reserve(raw.size());
  for (auto& [group_id, p] : raw) {
    auto it = groups.find(group_id);
    p.group = it != groups.end() ? it->second.first : "GROUP" + std::to_string(group_id);
    out.push_back(std::move(p));
  }
  return out;
}

// Concatenates LABELS, LABELS2, LABELS3... (the format's way past 255 entries).
std::vector<std::string> ConcatenatedStrings(const C3dFile& file, std::string_view group,
                                             std::string_view base, std::size_t count) {
  std::vector<std::string> out;
  for (int n = 1; out.size() < count; ++n) {
    const std::string name = n == 1 ? std::string(base) : std::string(base) + std::to_string(n);
    const C3dParameter* p = file.FindParameter(group, name);
    if (p == nullptr || p->type != C3dParameter::Type::kChar) break;
    for (const auto& s : p->strings) {
      if (out.size() == count) break;
      out.push_back(Trim(s));
    }
  }
  return out;
}

std::optional<double> NumberParameter(const C3dFile& file, std::string_view group,
                                      std::string_view name, bool as_unsigned) {
  const C3dParameter* p = file.FindParameter(group, name);
  if (p == nullptr || p->values.empty()) return std::nullopt;
  return as_unsigned ? p->UnsignedValue() : std::optional<double>(p->values[0]);
}

// A POINT count that the format stores in 16 bits; anything else in the file is rejected.
int CountParameter(const ByteReader& r, const C3dFile& file, std::string_view name, int fallback) {
  const double v = NumberParameter(file, "POINT", name, true).value_or(fallback);
  if (!(v >= 0.0 && v <= 65535.0)) {
    r.Fail("POINT:" + std::string(name) + " is " + std::to_string(v) + " (must be 0..65535)");
  }
  return static_cast<int>(v);
}

// TRIAL:ACTUAL_START_FIELD / ACTUAL_END_FIELD hold a frame number as two unsigned 16-bit words,
// low word first, so that takes longer than 65535 frames can be numbered.
std::optional<std::int64_t> TrialField(const C3dFile& file, std::string_view name) {
  const C3dParameter* p = file.FindParameter("TRIAL", name);
  if (p == nullptr || p->type != C3dParameter::Type::kInt16 || p->values.size() < 2) {
    return std::nullopt;
  }
  return static_cast<std::int64_t>(*p->UnsignedValue(0)) +
         static_cast<std::int64_t>(*p->UnsignedValue(1)) * 65536;
}

double UnitsToMillimetres(const ByteReader& r, const std::string& units) {
  std::string u;
  for (char c : units) u.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  if (u.empty() || u == "mm") return 1.0;
  if (u == "cm") return 10.0;
  if (u == "m") return 1000.0;
  r.Fail("POINT:UNITS is '" + Printable(units) + "'; this reader knows mm, cm and m");
}

void DecodePoints(const ByteReader& r, std::size_t data_offset, C3dFile& file, double to_mm) {
  PointRecording& rec = file.points;
  const int points = rec.point_count();
  const std::size_t sample_bytes = file.float_data ? 4 : 2;
  const std::size_t frame_bytes = (static_cast<std::size_t>(points) * 4 +
                                   static_cast<std::size_t>(file.analog_samples_per_frame)) *
                                  sample_bytes;
  const auto scale = static_cast<double>(file.point_scale);
  const double residual_scale = std::fabs(scale) * to_mm;
  for (int f = 0; f < rec.frame_count; ++f) {
    const std::uint8_t* frame = r.data() + data_offset + static_cast<std::size_t>(f) * frame_bytes;
    for (int p = 0; p < points; ++p) {
      const std::uint8_t* s = frame + static_cast<std::size_t>(p) * 4 * sample_bytes;
      double xyz[3];
      double word = 0.0;
      if (file.float_data) {
        for (int a = 0; a < 3; ++a) xyz[a] = r.F32Unchecked(s + 4 * a);
        word = r.F32Unchecked(s + 12);
      } else {
        for (int a = 0; a < 3; ++a) xyz[a] = r.I16Unchecked(s + 2 * a) * scale;
        word = r.I16Unchecked(s + 6);
      }
      const std::size_t index = static_cast<std::size_t>(f) * points + p;
      const bool finite = std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]);
      const bool all_zero = xyz[0] == 0.0 && xyz[1] == 0.0 && xyz[2] == 0.0;
      // Negative residual word: not measured. For float data the word is a float whose integer
      // part packs the camera mask (high byte) and the residual / |scale| (low byte).
      if (!(word >= 0.0) || !std::isfinite(word) || !finite || all_zero) continue;
      const auto packed = static_cast<std::int64_t>(std::min(word, 65535.0));
      rec.residual[index] = static_cast<float>(static_cast<double>(packed & 0xFF) * residual_scale);
      float* out = &rec.xyz[index * 3];
      for (int a = 0; a < 3; ++a) out[a] = static_cast<float>(xyz[a] * to_mm);
    }
  }
}

}  // namespace

std::string_view ToString(C3dProcessor processor) {
  switch (processor) {
    case C3dProcessor::kIntel:
      return "Intel";
    case C3dProcessor::kDec:
      return "DEC";
    case C3dProcessor::kMips:
      return "MIPS";
  }
  return "unknown";
}

std::optional<double> C3dParameter::UnsignedValue(std::size_t index) const {
  if (index >= values.size()) return std::nullopt;
  double v = values[index];
  if (type == Type::kInt16 && v < 0) v += 65536.0;
  return v;
}

void PointRecording::Allocate(int frames) {
  frame_count = frames;
  const std::size_t samples = static_cast<std::size_t>(frames) * labels.size();
  xyz.assign(samples * 3, 0.0F);
  residual.assign(samples, -1.0F);
}

const C3dParameter* C3dFile::FindParameter(std::string_view group, std::string_view name) const {
  const std::string g = Upper(group);
  const std::string n = Upper(name);
  for (const auto& p : parameters) {
    if (p.group == g && p.name == n) return &p;
  }
  return nullptr;
}

std::string_view StripSubjectPrefix(std::string_view label) {
  const std::size_t colon = label.rfind(':');
  if (colon != std::string_view::npos) label.remove_prefix(colon + 1);
  while (!label.empty() && label.front() == ' ') label.remove_prefix(1);
  while (!label.empty() && label.back() == ' ') label.remove_suffix(1);
  return label;
}

std::vector<std::string> SubjectFreeLabels(const std::vector<std::string>& labels) {
  std::vector<std::string> out;
  out.reserve(labels.size());
  for (const auto& l : labels) out.emplace_back(StripSubjectPrefix(l));
  // A shared "Name_" prefix: the text up to the first '_' of the first label (at least three
  // characters, so that side markers like "L_" stay), if every other non-empty label starts with
  // it and none would become empty.
  std::string prefix;
  for (const auto& l : out) {
    if (l.empty()) continue;
    if (prefix.empty()) {
      const std::size_t underscore = l.find('_');
      if (underscore == std::string::npos || underscore < 3) return out;  // "L_", "R_" are sides
      prefix = l.substr(0, underscore + 1);
    }
    if (!l.starts_with(prefix) || l.size() == prefix.size()) return out;
  }
  if (prefix.empty() || out.size() < 2) return out;
  for (auto& l : out) {
    if (!l.empty()) l.erase(0, prefix.size());
  }
  return out;
}

C3dFile ParseC3d(std::span<const std::uint8_t> bytes, const std::string& name) {
  C3dFile file;
  file.path = name;
  ByteReader r(bytes, C3dProcessor::kIntel, name);
  if (bytes.size() < kBlock) {
    r.Fail("too short for a C3D header (" + std::to_string(bytes.size()) +
           " bytes, a header is 512)");
  }
  if (r.U8(1) != kHeaderKey) {
    r.Fail("not a C3D file: header byte 2 is " + std::to_string(r.U8(1)) + ", expected 80 (0x50)");
  }
  const std::size_t parameter_block = r.U8(0);
  if (parameter_block < 2) {
    r.Fail("header points the parameter section at block " + std::to_string(parameter_block) +
           " (must be 2 or later)");
  }
  const std::size_t section = (parameter_block - 1) * kBlock;
  r.Require(section, 4, "the parameter section header");
  const int processor = r.U8(section + 3);
  if (processor < 84 || processor > 86) {
    r.Fail("unknown processor type " + std::to_string(processor) +
           " in the parameter section (84 Intel, 85 DEC, 86 MIPS)");
  }
  file.processor = static_cast<C3dProcessor>(processor - 83);
  r.set_processor(file.processor);

  // Header words (1-based word n is at byte 2(n-1)).
  const int header_points = r.U16(2);
  const int header_analog = r.U16(4);
  const int header_first = r.U16(6);
  const int header_last = r.U16(8);
  const float header_scale = r.F32(12);
  const int header_data_start = r.U16(16);
  const float header_rate = r.F32(20);

  file.parameters = ParseParameters(r, section);

  const int point_count = CountParameter(r, file, "USED", header_points);
  file.point_scale =
      static_cast<float>(NumberParameter(file, "POINT", "SCALE", false).value_or(header_scale));
  file.float_data = file.point_scale < 0.0F;
  if (!std::isfinite(file.point_scale) || file.point_scale == 0.0F) {
    r.Fail("POINT:SCALE is " + std::to_string(file.point_scale) + "; it must be non-zero");
  }
  const double rate = NumberParameter(file, "POINT", "RATE", false).value_or(header_rate);
  const int data_start = CountParameter(r, file, "DATA_START", header_data_start);
  file.analog_samples_per_frame = header_analog;
  file.analog_rate_hz = NumberParameter(file, "ANALOG", "RATE", false).value_or(0.0);

  // Frame numbering: the header's 16-bit words, or the TRIAL group's 32-bit fields.
  std::int64_t first = header_first;
  std::int64_t last = header_last;
  const auto trial_first = TrialField(file, "ACTUAL_START_FIELD");
  const auto trial_last = TrialField(file, "ACTUAL_END_FIELD");
  if (trial_first && trial_last && *trial_last >= *trial_first && *trial_first > 0) {
    first = *trial_first;
    last = *trial_last;
  }
  if (last < first - 1) {
    r.Fail("last frame " + std::to_string(last) + " comes before first frame " +
           std::to_string(first));
  }
  std::int64_t frames = last - first + 1;
  const auto point_frames = NumberParameter(file, "POINT", "FRAMES", true);
  if (header_last == 65535 && !trial_last && point_frames && *point_frames > frames) {
    frames = static_cast<std::int64_t>(*point_frames);  // header overflowed; POINT:FRAMES knows
  }

  if (frames > std::int64_t{1} << 30) {
    r.Fail("frame count " + std::to_string(frames) + " is absurd");
  }
  if (frames > 0 && (!std::isfinite(rate) || rate <= 0.0 || rate > 1e6)) {
    r.Fail("POINT:RATE is " + std::to_string(rate) + "; expected a positive frame rate");
  }
  if (data_start < 2) {
    r.Fail("DATA_START is block " + std::to_string(data_start) + " (must be 2 or later)");
  }
  const std::size_t data_offset = static_cast<std::size_t>(data_start - 1) * kBlock;
  if (data_offset <= section) {
    r.Fail("DATA_START (block " + std::to_string(data_start) +
           ") does not come after the parameter section (block " + std::to_string(parameter_block) +
           ")");
  }
  const std::uint64_t sample_bytes = file.float_data ? 4 : 2;
  const std::uint64_t frame_bytes =
      (static_cast<std::uint64_t>(point_count) * 4 + static_cast<std::uint64_t>(header_analog)) *
      sample_bytes;
  const std::uint64_t available = bytes.size() > data_offset ? bytes.size() - data_offset : 0;
  if (frame_bytes == 0 && frames > 0 && point_count == 0) {
    // No points and no analog data: nothing to read, whatever the frame count says.
  } else if (static_cast<std::uint64_t>(frames) >
             available / std::max<std::uint64_t>(frame_bytes, 1)) {
    r.Fail("truncated: " + std::to_string(frames) + " frames of " + std::to_string(frame_bytes) +
           " bytes need " + std::to_string(static_cast<std::uint64_t>(frames) * frame_bytes) +
           " bytes from byte " + std::to_string(data_offset) + ", but only " +
           std::to_string(available) + " remain");
  }

  PointRecording& rec = file.points;
  rec.rate_hz = rate;
  rec.first_frame = static_cast<int>(first);
  rec.labels = ConcatenatedStrings(file, "POINT", "LABELS", static_cast<std::size_t>(point_count));
  rec.labels.resize(static_cast<std::size_t>(point_count));
  rec.descriptions =
      ConcatenatedStrings(file, "POINT", "DESCRIPTIONS", static_cast<std::size_t>(point_count));
  const C3dParameter* units = file.FindParameter("POINT", "UNITS");
  file.units = units != nullptr && !units->strings.empty() ? Trim(units->strings[0]) : "mm";
  const double to_mm = UnitsToMillimetres(r, file.units);
  rec.Allocate(static_cast<int>(frames));
  DecodePoints(r, data_offset, file, to_mm);
  return file;
}

C3dFile ReadC3d(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw C3dError(path + ": cannot open the file");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) throw C3dError(path + ": read error");
  return ParseC3d(bytes, path);
}

}  // namespace skel::io
