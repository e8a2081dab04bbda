// Byte order and float formats of the three processor types, against hand-computed bytes.
#include "core/io/internal/c3d_binary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

namespace skel::io::internal {
namespace {

TEST(VaxFloat, DecodesHandComputedValues) {
  // VAX F: 1.0 = 0.5 * 2^1 -> exponent 129, fraction 0 -> first half 0x4080, second 0x0000.
  const std::uint8_t one[4] = {0x80, 0x40, 0x00, 0x00};
  EXPECT_EQ(DecodeVaxFloat(one), 1.0F);
  // -2.5 = -0.625 * 2^2 -> sign, exponent 130 (0x82), fraction 0.25 -> 0xC120 0x0000.
  const std::uint8_t minus_two_and_half[4] = {0x20, 0xC1, 0x00, 0x00};
  EXPECT_EQ(DecodeVaxFloat(minus_two_and_half), -2.5F);
  // 0.1 has a full mantissa: IEEE 0x3DCCCCCD; VAX exponent = IEEE exponent + 2 -> 0x3ECC 0xCCCD
  // written as halves: CC 3E CD CC.
  const std::uint8_t tenth[4] = {0xCC, 0x3E, 0xCD, 0xCC};
  EXPECT_EQ(DecodeVaxFloat(tenth), 0.1F);
  const std::uint8_t zero[4] = {0, 0, 0, 0};
  EXPECT_EQ(DecodeVaxFloat(zero), 0.0F);
}

TEST(VaxFloat, RoundTripsSeededValues) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> mantissa(-1.0F, 1.0F);
  std::uniform_int_distribution<int> exponent(-100, 100);
  for (int i = 0; i < 100000; ++i) {
    const float v = std::ldexp(mantissa(rng), exponent(rng));
    std::uint8_t b[4];
    EncodeVaxFloat(v, b);
    ASSERT_EQ(DecodeVaxFloat(b), v) << "value " << v;
  }
}

TEST(ByteReader, ReadsEachProcessorsByteOrder) {
  const std::string name = "test";
  const std::uint8_t le[4] = {0x34, 0x12, 0x00, 0x00};
  ByteReader intel(std::span(le, 4), C3dProcessor::kIntel, name);
  EXPECT_EQ(intel.I16(0), 0x1234);
  ByteReader mips(std::span(le, 4), C3dProcessor::kMips, name);
  EXPECT_EQ(mips.I16(0), 0x3412);
  // 1.5f big-endian IEEE = 3F C0 00 00.
  const std::uint8_t be[4] = {0x3F, 0xC0, 0x00, 0x00};
  ByteReader mipsf(std::span(be, 4), C3dProcessor::kMips, name);
  EXPECT_EQ(mipsf.F32(0), 1.5F);
  const std::uint8_t lef[4] = {0x00, 0x00, 0xC0, 0x3F};
  ByteReader intelf(std::span(lef, 4), C3dProcessor::kIntel, name);
  EXPECT_EQ(intelf.F32(0), 1.5F);
}

TEST(ByteReader, RejectsReadsPastTheEnd) {
  const std::string name = "short.c3d";
  const std::uint8_t b[3] = {1, 2, 3};
  ByteReader r(std::span(b, 3), C3dProcessor::kIntel, name);
  EXPECT_EQ(r.U8(2), 3);
  EXPECT_THROW(r.I16(2), C3dError);
  EXPECT_THROW(r.F32(0), C3dError);
  try {
    r.F32(0);
  } catch (const C3dError& e) {
    EXPECT_NE(std::string(e.what()).find("short.c3d: truncated"), std::string::npos) << e.what();
  }
}

TEST(ByteWriter, WritesWhatTheReaderReads) {
  for (auto p : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    ByteWriter w(p);
    w.I16(-12345);
    w.F32(3.25F);
    w.F32(-1234.5678F);
    const std::string name = "w";
    ByteReader r(w.bytes(), p, name);
    EXPECT_EQ(r.I16(0), -12345);
    EXPECT_EQ(r.F32(2), 3.25F);
    EXPECT_EQ(r.F32(6), -1234.5678F);
  }
}

}  // namespace
}  // namespace skel::io::internal
