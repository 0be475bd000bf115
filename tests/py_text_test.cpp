// Python-compatible strip / float() / repr(float); expected strings are what python3 prints.
#include "core/py_text.h"

#include <gtest/gtest.h>

#include <cmath>

namespace stmc::core {
namespace {

TEST(PyText, FloatRepr) {
  const std::pair<double, const char*> cases[] = {{0.1, "0.1"},
                                                  {1e16, "1e+16"},
                                                  {1e15, "1000000000000000.0"},
                                                  {1e-5, "1e-05"},
                                                  {0.0001, "0.0001"},
                                                  {123456789.0, "123456789.0"},
                                                  {9.62, "9.62"},
                                                  {-0.0, "-0.0"},
                                                  {0.0, "0.0"},
                                                  {1e22, "1e+22"},
                                                  {5e-324, "5e-324"},
                                                  {1.5e16, "1.5e+16"},
                                                  {100.0, "100.0"},
                                                  {2.5, "2.5"},
                                                  {-3.25e-7, "-3.25e-07"},
                                                  {1234567890123456.7, "1234567890123456.8"},
                                                  {8.64, "8.64"}};
  for (const auto& [v, want] : cases) EXPECT_EQ(py_float_repr(v), want);
}

TEST(PyText, ParseFloat) {
  double v = 0;
  const std::pair<const char*, double> ok[] = {
      {"1_000.5", 1000.5}, {"+2", 2.0},      {".5", 0.5},    {"5.", 5.0},
      {"1e3", 1000.0},     {"-0.03", -0.03}, {"1E-2", 0.01}, {"0.47", 0.47}};
  for (const auto& [s, want] : ok) {
    ASSERT_EQ(py_parse_float(s, &v), FloatParse::kOk) << s;
    EXPECT_EQ(v, want) << s;
  }
  for (const char* s : {"nan", "-inf", "Infinity", "1e999"})
    EXPECT_EQ(py_parse_float(s, &v), FloatParse::kNotFinite) << s;
  for (const char* s :
       {"", "abc", "1__0", "_1", "1_", "1.5e", ".", "e5", "1.2.3", "--1", "+-1", "0x10", "1 2"}) {
    EXPECT_EQ(py_parse_float(s, &v), FloatParse::kNotANumber) << s;
  }
  // int(20.0 * float(s)) as the reference converts seconds to frames.
  ASSERT_EQ(py_parse_float("0.47", &v), FloatParse::kOk);
  EXPECT_EQ(static_cast<int>(20.0 * v), 9);
  ASSERT_EQ(py_parse_float("14.76", &v), FloatParse::kOk);
  EXPECT_EQ(static_cast<int>(20.0 * v), 295);
}

TEST(PyText, StripAndUtf8) {
  EXPECT_EQ(py_strip("  a b \t\r\n"), "a b");
  EXPECT_EQ(py_strip("\x1c"
                     "x"
                     "\x1f"),
            "x");
  EXPECT_EQ(py_strip("\xc2\xa0walk\xe3\x80\x80"), "walk");  // U+00A0, U+3000
  EXPECT_EQ(py_strip("\xc3\xa9"), "\xc3\xa9");              // é is not space
  EXPECT_EQ(py_strip("   "), "");
  EXPECT_FALSE(find_invalid_utf8("walk \xc3\xa9 \xf0\x9f\x98\x80"));
  EXPECT_EQ(find_invalid_utf8("ab\xff"), 2u);
  EXPECT_EQ(find_invalid_utf8("a\xc0\xaf"), 1u);          // overlong '/'
  EXPECT_EQ(find_invalid_utf8("a\xed\xa0\x80"), 1u);      // surrogate
  EXPECT_EQ(find_invalid_utf8("a\xf4\x90\x80\x80"), 1u);  // > U+10FFFF
  EXPECT_EQ(find_invalid_utf8("a\xe2\x82"), 1u);          // truncated
}

}  // namespace
}  // namespace stmc::core
