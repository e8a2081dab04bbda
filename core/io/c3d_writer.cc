// C3D writer: one header block, a parameter section with the POINT, ANALOG, TRIAL and
// MANUFACTURER groups, then the point data (no analog channels).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>

#include "core/io/c3d.h"
#include "core/io/internal/c3d_binary.h"

namespace skel::io {
namespace {

using internal::ByteWriter;

constexpr std::size_t kBlock = 512;
constexpr int kMaxPerParameter = 255;  // a dimension is one byte

[[noreturn]] void Fail(const std::string& what) { throw C3dError("C3D writer: " + what); }

// Builds the chain of group and parameter entries, each entry's next-offset word pointing at
// the next; the last entry's word is 0, which ends the section.
class ParameterSection {
 public:
  explicit ParameterSection(C3dProcessor processor) : processor_(processor) {}

  void Group(int id, const std::string& name, const std::string& description) {
    ByteWriter w = Begin(-id, name);
    Description(w, description);
  }
  void Int16s(int group, const std::string& name, const std::vector<int>& values,
              bool scalar = false) {
    ByteWriter w = Begin(group, name);
    w.I8(2);
    Dimensions(w, scalar ? std::vector<int>{} : std::vector<int>{static_cast<int>(values.size())});
    for (int v : values) w.I16(static_cast<std::int16_t>(static_cast<std::uint16_t>(v)));
    Description(w, "");
  }
  void Float(int group, const std::string& name, float value) {
    ByteWriter w = Begin(group, name);
    w.I8(4);
    Dimensions(w, {});
    w.F32(value);
    Description(w, "");
  }
  void Strings(int group, const std::string& name, const std::vector<std::string>& values) {
    std::size_t width = 1;
    for (const auto& v : values) width = std::max(width, v.size());
    if (width > kMaxPerParameter) Fail("parameter " + name + ": a string is longer than 255");
    ByteWriter w = Begin(group, name);
    w.I8(-1);
    Dimensions(w, {static_cast<int>(width), static_cast<int>(values.size())});
    for (const auto& v : values) w.Chars(v, width);
    Description(w, "");
  }
  // A string list split into NAME, NAME2, NAME3... of at most 255 entries each.
  void StringList(int group, const std::string& base, const std::vector<std::string>& values) {
    for (std::size_t start = 0, n = 1; start < values.size() || n == 1;
         start += kMaxPerParameter, ++n) {
      const std::size_t end = std::min(values.size(), start + kMaxPerParameter);
      Strings(group, n == 1 ? base : base + std::to_string(n),
              std::vector<std::string>(values.begin() + static_cast<std::ptrdiff_t>(start),
                                       values.begin() + static_cast<std::ptrdiff_t>(end)));
      if (end == values.size()) break;
    }
  }

  // Section header plus entries, padded to whole blocks.
  [[nodiscard]] std::vector<std::uint8_t> Bytes() const {
    ByteWriter out(processor_);
    const std::size_t total = 4 + Size();
    const std::size_t blocks = (total + kBlock - 1) / kBlock;
    out.U8(1);
    out.U8(0x50);
    out.U8(static_cast<std::uint8_t>(blocks));
    out.U8(static_cast<std::uint8_t>(83 + static_cast<int>(processor_)));
    for (std::size_t i = 0; i < entries_.size(); ++i) {
      std::vector<std::uint8_t> e = entries_[i].bytes;
      // The next-offset word counts from its own first byte to the start of the next entry.
      const std::size_t offset_pos = entries_[i].offset_pos;
      const bool last = i + 1 == entries_.size();
      const auto next = static_cast<std::int16_t>(last ? 0 : e.size() - offset_pos);
      ByteWriter patch(processor_);
      patch.I16(next);
      e[offset_pos] = patch.bytes()[0];
      e[offset_pos + 1] = patch.bytes()[1];
      out.bytes().insert(out.bytes().end(), e.begin(), e.end());
    }
    out.PadToBlock();
    if (blocks > 255) Fail("the parameter section needs more than 255 blocks");
    return std::move(out.bytes());
  }
  [[nodiscard]] std::size_t Size() const {
    std::size_t n = 0;
    for (const auto& e : entries_) n += e.bytes.size();
    return n;
  }

 private:
  struct Entry {
    std::vector<std::uint8_t> bytes;
    std::size_t offset_pos;
  };

  ByteWriter Begin(int group_id, const std::string& name) {
    ByteWriter w(processor_);
    w.I8(static_cast<std::int8_t>(name.size()));
    w.I8(static_cast<std::int8_t>(group_id));
    w.Chars(name, name.size());
    pending_offset_pos_ = w.size();
    w.I16(0);  // patched in Bytes()
    return w;
  }
  void Dimensions(ByteWriter& w, const std::vector<int>& dims) {
    w.U8(static_cast<std::uint8_t>(dims.size()));
    for (int d : dims) w.U8(static_cast<std::uint8_t>(d));
  }
  void Description(ByteWriter& w, const std::string& description) {
    w.U8(static_cast<std::uint8_t>(description.size()));
    w.Chars(description, description.size());
    entries_.push_back({std::move(w.bytes()), pending_offset_pos_});
  }

  C3dProcessor processor_;
  std::vector<Entry> entries_;
  std::size_t pending_offset_pos_ = 0;
};

void Validate(const PointRecording& points, const C3dWriteOptions& options) {
  const std::size_t n = points.labels.size();
  const std::size_t samples = static_cast<std::size_t>(std::max(points.frame_count, 0)) * n;
  if (points.frame_count < 0) Fail("negative frame count");
  if (n > 65535) Fail(std::to_string(n) + " points; the format holds at most 65535");
  if (points.xyz.size() != samples * 3 || points.residual.size() != samples) {
    Fail("xyz/residual sizes do not match frame_count x labels");
  }
  if (!(points.rate_hz > 0.0) || !std::isfinite(points.rate_hz)) {
    Fail("rate " + std::to_string(points.rate_hz) + " Hz is not a positive number");
  }
  if (points.first_frame < 1) Fail("first frame must be 1 or later");
  for (const auto& label : points.labels) {
    if (label.size() > 255) Fail("label '" + label.substr(0, 20) + "...' is longer than 255");
  }
  if (options.units != "mm" && options.units != "m") {
    Fail("units '" + options.units + "' (the writer writes mm or m)");
  }
  if (!options.float_data && options.integer_scale < 0.0F) Fail("negative integer scale");
  if (options.float_data && !(options.residual_scale > 0.0F)) Fail("residual scale must be > 0");
}

}  // namespace

std::vector<std::uint8_t> EncodeC3d(const PointRecording& points, const C3dWriteOptions& options) {
  Validate(points, options);
  const double from_mm = options.units == "m" ? 1e-3 : 1.0;
  const int n = points.point_count();
  const std::size_t samples = points.residual.size();

  // Scale: for float data, |scale| quantises residuals; for integer data it is the coordinate
  // step, chosen (unless given) as the smallest that keeps every coordinate within int16.
  float scale = -options.residual_scale * static_cast<float>(from_mm);
  if (!options.float_data) {
    scale = options.integer_scale * static_cast<float>(from_mm);
    if (scale <= 0.0F) {
      double max_abs = 0.0;
      for (std::size_t i = 0; i < samples; ++i) {
        if (points.residual[i] < 0.0F) continue;
        for (int a = 0; a < 3; ++a) {
          max_abs = std::max(max_abs, std::fabs(points.xyz[i * 3 + a] * from_mm));
        }
      }
      scale = max_abs > 0.0 ? static_cast<float>(max_abs / 32000.0) : 1.0F;
    }
  }

  const std::int64_t last = std::int64_t{points.first_frame} + points.frame_count - 1;
  const auto low_high = [](std::int64_t frame) {
    return std::vector<int>{static_cast<int>(frame & 0xFFFF), static_cast<int>(frame >> 16)};
  };
  auto build_parameters = [&](int data_start) {
    ParameterSection s(options.processor);
    s.Group(1, "POINT", "3-D point parameters");
    s.Int16s(1, "USED", {n}, true);
    s.Float(1, "SCALE", scale);
    s.Float(1, "RATE", static_cast<float>(points.rate_hz));
    s.Int16s(1, "DATA_START", {data_start}, true);
    s.Int16s(1, "FRAMES", {static_cast<int>(std::min<std::int64_t>(points.frame_count, 65535))},
             true);
    s.StringList(1, "LABELS", points.labels);
    if (!points.descriptions.empty()) {
      std::vector<std::string> d = points.descriptions;
      d.resize(points.labels.size());
      s.StringList(1, "DESCRIPTIONS", d);
    }
    s.Strings(1, "UNITS", {options.units});
    s.Group(2, "ANALOG", "Analog data parameters");
    s.Int16s(2, "USED", {0}, true);
    s.Float(2, "RATE", static_cast<float>(points.rate_hz));
    s.Group(3, "TRIAL", "Trial frame numbers");
    s.Int16s(3, "ACTUAL_START_FIELD", low_high(points.first_frame));
    s.Int16s(3, "ACTUAL_END_FIELD", low_high(last));  // first - 1 for an empty recording
    s.Group(4, "MANUFACTURER", "Writer of this file");
    s.Strings(4, "COMPANY", {"skeletond"});
    s.Strings(4, "SOFTWARE", {"skel"});
    return s.Bytes();
  };
  std::vector<std::uint8_t> parameters = build_parameters(0);
  const int data_start = 2 + static_cast<int>(parameters.size() / kBlock);
  if (data_start > 65535) Fail("parameter section too large");
  parameters = build_parameters(data_start);

  ByteWriter out(options.processor);
  out.U8(2);  // parameter section starts at block 2
  out.U8(0x50);
  out.I16(static_cast<std::int16_t>(static_cast<std::uint16_t>(n)));
  out.I16(0);  // analog values per frame
  out.I16(static_cast<std::int16_t>(std::min(points.first_frame, 65535)));
  out.I16(static_cast<std::int16_t>(
      static_cast<std::uint16_t>(std::min<std::int64_t>(std::max<std::int64_t>(last, 0), 65535))));
  out.I16(0);  // maximum interpolation gap
  out.F32(scale);
  out.I16(static_cast<std::int16_t>(data_start));
  out.I16(0);  // analog samples per frame
  out.F32(static_cast<float>(points.rate_hz));
  while (out.size() < 298) out.U8(0);
  out.I16(12345);  // word 150: four-character event labels
  out.PadToBlock();
  out.bytes().insert(out.bytes().end(), parameters.begin(), parameters.end());

  const double residual_step = std::fabs(static_cast<double>(scale)) / from_mm;  // mm per unit
  for (std::size_t i = 0; i < samples; ++i) {
    const bool missing = points.residual[i] < 0.0F;
    double word = -1.0;
    if (!missing) word = std::clamp(std::round(points.residual[i] / residual_step), 0.0, 255.0);
    for (int a = 0; a < 3; ++a) {
      const double v = missing ? 0.0 : points.xyz[i * 3 + a] * from_mm;
      if (options.float_data) {
        out.F32(static_cast<float>(v));
      } else {
        out.I16(static_cast<std::int16_t>(std::clamp(std::round(v / scale), -32768.0, 32767.0)));
      }
    }
    if (options.float_data) {
      out.F32(static_cast<float>(word));
    } else {
      out.I16(static_cast<std::int16_t>(word));
    }
  }
  out.PadToBlock();
  return std::move(out.bytes());
}

void WriteC3d(const std::string& path, const PointRecording& points,
              const C3dWriteOptions& options) {
  const std::vector<std::uint8_t> bytes = EncodeC3d(points, options);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw C3dError(path + ": cannot open for writing");
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  if (!out) throw C3dError(path + ": write failed");
}

}  // namespace skel::io
