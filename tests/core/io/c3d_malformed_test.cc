// Malformed C3D input: truncations at many offsets, corrupted counts and pointers. Every case
// must end in a C3dError with a one-line message naming the file, or in a successful parse;
// never a crash (the sanitizer build runs these too).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>

#include "core/io/c3d.h"
#include "tests/core/io/c3d_test_util.h"

namespace skel::io {
namespace {

using testing::RandomRecording;

std::vector<std::uint8_t> ValidImage(C3dProcessor processor = C3dProcessor::kIntel) {
  C3dWriteOptions options;
  options.processor = processor;
  return EncodeC3d(RandomRecording(11, 5, 20), options);
}

// Offset of the first data byte of parameter `name` in group `group_id` (Intel image).
std::size_t ParameterValueOffset(const std::vector<std::uint8_t>& image, int group_id,
                                 const std::string& name) {
  for (std::size_t i = 512; i + 2 + name.size() < image.size(); ++i) {
    if (image[i] == name.size() && image[i + 1] == group_id &&
        std::memcmp(&image[i + 2], name.data(), name.size()) == 0) {
      const std::size_t type_pos = i + 2 + name.size() + 2;
      return type_pos + 2 + image[type_pos + 1];  // skip type, ndims and dims
    }
  }
  ADD_FAILURE() << "parameter " << name << " not found";
  return 0;
}

void PutI16(std::vector<std::uint8_t>& image, std::size_t offset, int value) {
  image[offset] = static_cast<std::uint8_t>(value & 0xFF);
  image[offset + 1] = static_cast<std::uint8_t>((value >> 8) & 0xFF);
}

// Parses and returns the error message ("" when the image parsed).
std::string ParseError(const std::vector<std::uint8_t>& image,
                       const std::string& name = "bad.c3d") {
  try {
    ParseC3d(image, name);
  } catch (const C3dError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(name + ": ", 0), 0U) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  return "";
}

void ExpectError(const std::vector<std::uint8_t>& image, const std::string& fragment) {
  const std::string what = ParseError(image);
  EXPECT_NE(what.find(fragment), std::string::npos) << "got: '" << what << "'";
}

TEST(Malformed, EveryTruncationBeforeTheEndOfTheDataIsRejected) {
  for (auto processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    const std::vector<std::uint8_t> image = ValidImage(processor);
    const C3dFile full = ParseC3d(image, "full");
    const std::size_t frame_bytes = 5 * 4 * 4;
    const auto data_start =
        static_cast<std::size_t>(*full.FindParameter("POINT", "DATA_START")->UnsignedValue());
    const std::size_t needed = (data_start - 1) * 512 + 20 * frame_bytes;
    ASSERT_LE(needed, image.size());
    for (std::size_t length = 0; length < needed; length += (length < 1200 ? 1 : 13)) {
      const std::vector<std::uint8_t> cut(image.begin(), image.begin() + static_cast<long>(length));
      ASSERT_NE(ParseError(cut), "") << "truncated to " << length << " bytes was accepted";
    }
    // Cutting only block padding after the last frame is harmless.
    const std::vector<std::uint8_t> cut(image.begin(), image.begin() + static_cast<long>(needed));
    EXPECT_EQ(ParseError(cut), "");
  }
}

TEST(Malformed, NamedDefects) {
  const std::vector<std::uint8_t> good = ValidImage();
  ASSERT_EQ(ParseError(good), "");
  {
    auto image = good;
    image[1] = 0x51;
    ExpectError(image, "not a C3D file");
  }
  {
    auto image = good;
    image[0] = 200;  // parameter section far past the end
    ExpectError(image, "truncated");
  }
  {
    auto image = good;
    image[0] = 1;  // parameter section on top of the header
    ExpectError(image, "parameter section at block 1");
  }
  {
    auto image = good;
    image[512 + 3] = 99;
    ExpectError(image, "unknown processor type 99");
  }
  {
    auto image = good;
    PutI16(image, ParameterValueOffset(image, 1, "USED"), 30000);  // absurd point count
    ExpectError(image, "truncated");
  }
  {
    auto image = good;
    PutI16(image, ParameterValueOffset(image, 1, "DATA_START"), 60000);
    ExpectError(image, "truncated");
  }
  {
    auto image = good;
    PutI16(image, ParameterValueOffset(image, 1, "DATA_START"), 1);
    ExpectError(image, "DATA_START");
  }
  {
    auto image = good;
    // TRIAL end field: frame 1 + 2^31 -> absurd.
    const std::size_t end = ParameterValueOffset(image, 3, "ACTUAL_END_FIELD");
    PutI16(image, end + 2, 0x7FFF);
    ExpectError(image, "absurd");
  }
  {
    auto image = good;
    // The next-offset word of the first entry (the POINT group) pointing past the end.
    PutI16(image, 512 + 4 + 2 + 5, 0x7FFF);
    ExpectError(image, "past the end");
  }
  {
    auto image = good;
    const std::size_t units = ParameterValueOffset(image, 1, "UNITS");
    image[units] = 'f';
    image[units + 1] = 't';
    ExpectError(image, "POINT:UNITS is 'ft'");
  }
  {
    auto image = good;
    // Type byte of POINT:SCALE set to 3, which the format does not define.
    const std::size_t value = ParameterValueOffset(image, 1, "SCALE");
    image[value - 2] = 3;
    ExpectError(image, "unknown data type 3");
  }
  {
    auto image = good;
    const std::size_t value = ParameterValueOffset(image, 1, "RATE");
    std::memset(&image[value], 0, 4);
    ExpectError(image, "POINT:RATE");
  }
  EXPECT_NE(ParseError({}).find("too short"), std::string::npos);
}

TEST(Malformed, RandomCorruptionOfHeaderAndParametersNeverCrashes) {
  const std::vector<std::uint8_t> good = ValidImage();
  const std::size_t data_start =
      512 * (static_cast<std::size_t>(
                 *ParseC3d(good, "g").FindParameter("POINT", "DATA_START")->UnsignedValue()) -
             1);
  std::mt19937 rng(99);
  int rejected = 0;
  for (std::size_t pos = 0; pos < data_start; ++pos) {
    for (std::uint8_t value : {std::uint8_t{0}, std::uint8_t{0xFF}, std::uint8_t{0x80},
                               std::uint8_t{0x7F}, static_cast<std::uint8_t>(rng())}) {
      auto image = good;
      if (image[pos] == value) continue;
      image[pos] = value;
      if (!ParseError(image).empty()) ++rejected;
    }
  }
  // Many single-byte corruptions hit padding or descriptions and parse fine; many do not.
  EXPECT_GT(rejected, 50);
  // Multi-byte garbage anywhere before the data.
  for (int trial = 0; trial < 3000; ++trial) {
    auto image = good;
    std::uniform_int_distribution<std::size_t> where(0, data_start - 1);
    for (int k = 0; k < 8; ++k) image[where(rng)] = static_cast<std::uint8_t>(rng());
    ParseError(image);
  }
}

TEST(Malformed, MissingFileIsAOneLineError) {
  try {
    ReadC3d("/nonexistent/file.c3d");
    FAIL() << "no error";
  } catch (const C3dError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/file.c3d: cannot open the file");
  }
}

}  // namespace
}  // namespace skel::io
