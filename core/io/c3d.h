// C3D reading and writing.
//
// Written from c3d.org's "The C3D File Format User Guide". A C3D file is a sequence of 512-byte
// blocks: a header block, a parameter section (groups and parameters, each entry linked to the
// next by a byte offset), and a data section of frames, each frame holding every 3D point
// (x, y, z, residual/camera word) followed by that frame's analog samples. Numbers use the byte
// order and float format of the processor named in the parameter section: Intel (little-endian
// IEEE), DEC (little-endian integers, VAX F floats) or MIPS (big-endian IEEE).
//
// What the reader guarantees:
// - Coordinates are always returned in millimetres, whatever POINT:UNITS says ("mm", "cm", "m").
// - A sample is missing when its residual word is negative or when x = y = z = 0 (the
//   convention of several writers); missing samples have residual -1 and coordinates 0.
// - Analog data is skipped, never decoded.
// - Bad input (truncated file, wrong magic, offsets past the end, absurd counts) throws
//   C3dError with a one-line message that names the file and the problem. Memory is only
//   allocated after the sizes it depends on have been checked against the file's size.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace skel::io {

// The processor types of the C3D parameter header (the byte's value minus 83).
enum class C3dProcessor : std::uint8_t { kIntel = 1, kDec = 2, kMips = 3 };

std::string_view ToString(C3dProcessor processor);

class C3dError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// One parameter of the parameter section, decoded to host values.
struct C3dParameter {
  enum class Type : std::int8_t { kChar = -1, kByte = 1, kInt16 = 2, kFloat = 4 };

  std::string group;  // upper case, as stored
  std::string name;   // upper case, as stored
  std::string description;
  Type type = Type::kChar;
  bool locked = false;
  std::vector<int> dimensions;  // empty for a scalar
  // For kChar: the strings of the array (first dimension is the string length, trailing blanks
  // and NULs removed), one per combination of the remaining dimensions.
  std::vector<std::string> strings;
  // For numeric types: every element, in storage order. Int16 is stored signed; use
  // UnsignedValue() for counts that the format allows up to 65535.
  std::vector<double> values;

  // The first numeric value interpreted as unsigned 16-bit (for kInt16), else as stored.
  [[nodiscard]] std::optional<double> UnsignedValue(std::size_t index = 0) const;
};

// The 3D points of a recording, in millimetres.
struct PointRecording {
  double rate_hz = 0.0;
  int first_frame = 1;              // the file's number of the first frame (header or TRIAL group)
  std::vector<std::string> labels;  // as stored, possibly with a "Subject:" prefix
  std::vector<std::string> descriptions;  // may be empty
  int frame_count = 0;
  // Frame-major: xyz[(frame * point_count + point) * 3 + axis], millimetres.
  std::vector<float> xyz;
  // residual[frame * point_count + point] in millimetres; negative means missing.
  std::vector<float> residual;

  [[nodiscard]] int point_count() const { return static_cast<int>(labels.size()); }
  [[nodiscard]] int last_frame() const { return first_frame + frame_count - 1; }
  [[nodiscard]] bool missing(int frame, int point) const {
    return residual[static_cast<std::size_t>(frame) * labels.size() + point] < 0.0F;
  }
  [[nodiscard]] const float* position(int frame, int point) const {
    return &xyz[(static_cast<std::size_t>(frame) * labels.size() + point) * 3];
  }
  float* position(int frame, int point) {
    return &xyz[(static_cast<std::size_t>(frame) * labels.size() + point) * 3];
  }
  // Sizes xyz and residual for frame_count frames of labels.size() points, all missing.
  void Allocate(int frames);
};

// Everything the reader learned about a file.
struct C3dFile {
  std::string path;
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_data = true;            // POINT:SCALE < 0
  float point_scale = -1.0;          // as stored (negative for float data)
  std::string units;                 // POINT:UNITS as stored ("mm" when absent)
  int analog_samples_per_frame = 0;  // total analog values stored after each frame's points
  double analog_rate_hz = 0.0;
  std::vector<C3dParameter> parameters;
  PointRecording points;

  [[nodiscard]] const C3dParameter* FindParameter(std::string_view group,
                                                  std::string_view name) const;
};

// Reads a whole file. Throws C3dError ("PATH: what is wrong") on any defect.
C3dFile ReadC3d(const std::string& path);
// Parses a file image already in memory; `name` is used in error messages.
C3dFile ParseC3d(std::span<const std::uint8_t> bytes, const std::string& name);

struct C3dWriteOptions {
  C3dProcessor processor = C3dProcessor::kIntel;
  // Float data by default. Integer data stores round(coordinate / integer_scale); with
  // integer_scale <= 0 the writer picks the smallest scale that fits every coordinate.
  bool float_data = true;
  float integer_scale = 0.0F;
  // For float data, the |POINT:SCALE| that quantises residuals (residual byte = r / scale).
  float residual_scale = 0.1F;
  std::string units = "mm";  // "mm" or "m"; coordinates in `points` are always mm
};

// Encodes a recording as a C3D image. Throws C3dError on data the format cannot hold.
std::vector<std::uint8_t> EncodeC3d(const PointRecording& points, const C3dWriteOptions& options);
void WriteC3d(const std::string& path, const PointRecording& points,
              const C3dWriteOptions& options = {});

// "Subject:LFHD" -> "LFHD"; labels without a prefix are returned unchanged (trimmed).
std::string_view StripSubjectPrefix(std::string_view label);

// The labels of a recording without their subject prefix: a "Subject:" prefix is removed from
// each label, and a prefix of three or more characters and '_' that every labelled point shares
// (OptiTrack writes "Skeleton_Hip1") is removed from all of them. Unlabelled points stay empty.
std::vector<std::string> SubjectFreeLabels(const std::vector<std::string>& labels);

}  // namespace skel::io
