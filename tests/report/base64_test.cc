// SPDX-License-Identifier: MIT
#include "report/base64.h"

#include <gtest/gtest.h>

namespace irtrack::report {
namespace {

// RFC 4648 section 10 test vectors.
TEST(Base64Encode, Rfc4648Vectors) {
  EXPECT_EQ(Base64Encode(""), "");
  EXPECT_EQ(Base64Encode("f"), "Zg==");
  EXPECT_EQ(Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(Base64Encode("foobar"), "Zm9vYmFy");
}

TEST(Base64Encode, EveryByteValue) {
  // High bytes must not sign-extend: 0xff 0xfe 0xfd -> "//79".
  EXPECT_EQ(Base64Encode(std::string("\xff\xfe\xfd", 3)), "//79");
  EXPECT_EQ(Base64Encode(std::string("\x00\x00\x00", 3)), "AAAA");
  std::string all;
  for (int i = 0; i < 256; ++i) all += static_cast<char>(i);
  const std::string encoded = Base64Encode(all);
  EXPECT_EQ(encoded.size(), 344u);  // ceil(256 / 3) * 4 (Python: len(b64encode(bytes(range(256)))))
  EXPECT_EQ(encoded.substr(0, 8), "AAECAwQF");
  EXPECT_EQ(encoded.substr(encoded.size() - 8), "/P3+/w==");  // 256 = 85 x 3 + 1: one byte padded
}

TEST(DataUri, PrefixesTheMimeType) {
  EXPECT_EQ(DataUri("image/png", "foo"), "data:image/png;base64,Zm9v");
}

}  // namespace
}  // namespace irtrack::report
