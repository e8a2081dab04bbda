#include "core/io/internal/c3d_binary.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

namespace skel::io::internal {

float DecodeVaxFloat(const std::uint8_t bytes[4]) {
  // First half (bytes 0-1): sign, 8-bit exponent, top 7 mantissa bits; second half: low 16 bits.
  const std::uint32_t high = static_cast<std::uint32_t>(bytes[0]) | (std::uint32_t{bytes[1]} << 8);
  const std::uint32_t low = static_cast<std::uint32_t>(bytes[2]) | (std::uint32_t{bytes[3]} << 8);
  const int exponent = static_cast<int>((high >> 7) & 0xFFU);
  if (exponent == 0) return 0.0F;  // true zero (or the reserved operand, read as zero)
  const std::uint32_t mantissa = ((high & 0x7FU) << 16) | low | 0x800000U;  // hidden bit
  const double magnitude = std::ldexp(static_cast<double>(mantissa), exponent - 128 - 24);
  return static_cast<float>((high & 0x8000U) != 0 ? -magnitude : magnitude);
}

void EncodeVaxFloat(float value, std::uint8_t bytes[4]) {
  std::uint32_t high = 0;
  std::uint32_t low = 0;
  if (value != 0.0F && std::isfinite(value)) {
    int exponent2 = 0;
    const double fraction = std::frexp(std::fabs(static_cast<double>(value)), &exponent2);
    // fraction in [0.5, 1): mantissa with the hidden bit at bit 23.
    auto mantissa = static_cast<std::uint32_t>(std::ldexp(fraction, 24) + 0.5);
    if (mantissa >= 0x1000000U) {  // rounding carried into a new bit
      mantissa >>= 1;
      ++exponent2;
    }
    const int exponent = exponent2 + 128;
    if (exponent >= 1 && exponent <= 255) {
      high = (value < 0.0F ? 0x8000U : 0U) | (static_cast<std::uint32_t>(exponent) << 7) |
             ((mantissa >> 16) & 0x7FU);
      low = mantissa & 0xFFFFU;
    } else if (exponent > 255) {  // beyond the VAX range: largest magnitude
      high = (value < 0.0F ? 0x8000U : 0U) | 0x7FFFU;
      low = 0xFFFFU;
    }  // below the VAX range: zero
  }
  bytes[0] = static_cast<std::uint8_t>(high & 0xFFU);
  bytes[1] = static_cast<std::uint8_t>(high >> 8);
  bytes[2] = static_cast<std::uint8_t>(low & 0xFFU);
  bytes[3] = static_cast<std::uint8_t>(low >> 8);
}

std::uint8_t ByteReader::U8(std::size_t offset) const {
  Require(offset, 1, "a byte");
  return bytes_[offset];
}

std::int16_t ByteReader::I16(std::size_t offset) const {
  Require(offset, 2, "a 16-bit integer");
  return I16Unchecked(bytes_.data() + offset);
}

float ByteReader::F32(std::size_t offset) const {
  Require(offset, 4, "a float");
  return F32Unchecked(bytes_.data() + offset);
}

std::int16_t ByteReader::I16Unchecked(const std::uint8_t* p) const {
  const std::uint16_t v = processor_ == C3dProcessor::kMips
                              ? static_cast<std::uint16_t>((p[0] << 8) | p[1])
                              : static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  return static_cast<std::int16_t>(v);
}

float ByteReader::F32Unchecked(const std::uint8_t* p) const {
  switch (processor_) {
    case C3dProcessor::kDec:
      return DecodeVaxFloat(p);
    case C3dProcessor::kMips: {
      const std::uint32_t u = (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) |
                              (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
      return std::bit_cast<float>(u);
    }
    case C3dProcessor::kIntel:
      break;
  }
  const std::uint32_t u = std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) |
                          (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24);
  return std::bit_cast<float>(u);
}

void ByteReader::Fail(const std::string& what) const { throw C3dError(name_ + ": " + what); }

void ByteReader::Require(std::size_t offset, std::size_t count, const char* what) const {
  if (offset > bytes_.size() || count > bytes_.size() - offset) {
    Fail(std::string("truncated: ") + what + " at byte " + std::to_string(offset) +
         " lies past the end of the file (" + std::to_string(bytes_.size()) + " bytes)");
  }
}

void ByteWriter::I16(std::int16_t v) {
  const auto u = static_cast<std::uint16_t>(v);
  if (processor_ == C3dProcessor::kMips) {
    bytes_.push_back(static_cast<std::uint8_t>(u >> 8));
    bytes_.push_back(static_cast<std::uint8_t>(u & 0xFFU));
  } else {
    bytes_.push_back(static_cast<std::uint8_t>(u & 0xFFU));
    bytes_.push_back(static_cast<std::uint8_t>(u >> 8));
  }
}

void ByteWriter::F32(float v) {
  std::uint8_t b[4];
  if (processor_ == C3dProcessor::kDec) {
    EncodeVaxFloat(v, b);
  } else {
    const auto u = std::bit_cast<std::uint32_t>(v);
    if (processor_ == C3dProcessor::kMips) {
      b[0] = static_cast<std::uint8_t>(u >> 24);
      b[1] = static_cast<std::uint8_t>(u >> 16);
      b[2] = static_cast<std::uint8_t>(u >> 8);
      b[3] = static_cast<std::uint8_t>(u);
    } else {
      b[0] = static_cast<std::uint8_t>(u);
      b[1] = static_cast<std::uint8_t>(u >> 8);
      b[2] = static_cast<std::uint8_t>(u >> 16);
      b[3] = static_cast<std::uint8_t>(u >> 24);
    }
  }
  bytes_.insert(bytes_.end(), b, b + 4);
}

void ByteWriter::Chars(const std::string& s, std::size_t width) {
  for (std::size_t i = 0; i < width; ++i) {
    bytes_.push_back(i < s.size() ? static_cast<std::uint8_t>(s[i]) : std::uint8_t{' '});
  }
}

void ByteWriter::PadToBlock() {
  while (bytes_.size() % 512 != 0) bytes_.push_back(0);
}

void ByteWriter::PutI16At(std::size_t offset, std::int16_t v) {
  ByteWriter w(processor_);
  w.I16(v);
  bytes_[offset] = w.bytes()[0];
  bytes_[offset + 1] = w.bytes()[1];
}

}  // namespace skel::io::internal
