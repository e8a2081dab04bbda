// Byte order and float formats of the three C3D processor types. Internal to core/io.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/io/c3d.h"

namespace skel::io::internal {

// VAX F_floating ("DEC") <-> IEEE single. The VAX value is (0.1f)_2 * 2^(e - 128): the same
// 24-bit mantissa as IEEE, an exponent bias of 128 with the binary point before the hidden bit,
// and its two 16-bit halves stored high half first (each half little-endian).
float DecodeVaxFloat(const std::uint8_t bytes[4]);
void EncodeVaxFloat(float value, std::uint8_t bytes[4]);

// Reads numbers at absolute offsets of a file image in one processor's format. Every read is
// bounds-checked; a read past the end throws C3dError naming the file and the offset.
class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, C3dProcessor processor, const std::string& name)
      : bytes_(bytes), processor_(processor), name_(name) {}

  [[nodiscard]] std::size_t size() const { return bytes_.size(); }
  void set_processor(C3dProcessor processor) { processor_ = processor; }

  std::uint8_t U8(std::size_t offset) const;
  std::int8_t I8(std::size_t offset) const { return static_cast<std::int8_t>(U8(offset)); }
  std::int16_t I16(std::size_t offset) const;
  std::uint16_t U16(std::size_t offset) const { return static_cast<std::uint16_t>(I16(offset)); }
  float F32(std::size_t offset) const;
  // Unchecked forms for the data section, whose bounds are checked once for the whole section.
  std::int16_t I16Unchecked(const std::uint8_t* p) const;
  float F32Unchecked(const std::uint8_t* p) const;

  [[noreturn]] void Fail(const std::string& what) const;
  void Require(std::size_t offset, std::size_t count, const char* what) const;
  [[nodiscard]] const std::uint8_t* data() const { return bytes_.data(); }

 private:
  std::span<const std::uint8_t> bytes_;
  C3dProcessor processor_;
  const std::string& name_;
};

// Appends numbers in one processor's format.
class ByteWriter {
 public:
  explicit ByteWriter(C3dProcessor processor) : processor_(processor) {}

  void U8(std::uint8_t v) { bytes_.push_back(v); }
  void I8(std::int8_t v) { bytes_.push_back(static_cast<std::uint8_t>(v)); }
  void I16(std::int16_t v);
  void F32(float v);
  void Chars(const std::string& s, std::size_t width);  // blank-padded
  void PadToBlock();                                    // zero-fill to a multiple of 512
  void PutI16At(std::size_t offset, std::int16_t v);    // patch an earlier value

  [[nodiscard]] std::size_t size() const { return bytes_.size(); }
  std::vector<std::uint8_t>& bytes() { return bytes_; }

 private:
  C3dProcessor processor_;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace skel::io::internal
