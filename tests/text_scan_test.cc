// The readers' text scanning on its own: numbers against strtod (the fast
// path and the fallback, on the edge cases and on many random decimals),
// the UTF-8 check against the RFC 3629 edge cases, lines and fields.
#include "io/text_scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace tcpcal {
namespace text {
namespace {

// The same double, bit for bit (so -0 is not 0, and NaN equals NaN).
::testing::AssertionResult SameBits(double a, double b) {
  uint64_t x, y;
  std::memcpy(&x, &a, sizeof x);
  std::memcpy(&y, &b, sizeof y);
  if (x == y) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << a << " (0x" << std::hex << x << ") vs " << b << " (0x" << y << ")";
}

// ParseNumber must give what strtod gives for the whole string.
void ExpectAsStrtod(const std::string& s) {
  double value = 12345.0;
  ASSERT_EQ(ParseNumber(s, &value), NumberStatus::kOk) << s;
  char* end = nullptr;
  const double expected = std::strtod(s.c_str(), &end);
  ASSERT_EQ(*end, '\0') << s;
  EXPECT_TRUE(SameBits(value, expected)) << s;
}

TEST(ParseNumber, PlainDecimalsAsStrtod) {
  for (const char* s : {"0",
                        "-0",
                        "+0",
                        "1",
                        "-1",
                        "+1",
                        "0.1",
                        "-0.1",
                        ".5",
                        "-.5",
                        "5.",
                        "+5.",
                        "739.398947",
                        "-0.983374494",
                        "0.30000000000000004",
                        "123456789012345",
                        "999999999999999",
                        "00012.5000",
                        "-000.000",
                        "0.0000000000000000000001",
                        "0.00000000000000000000001",
                        "123456.789012345678",
                        "9007199254740993",
                        "1234567890123456789",
                        "18446744073709551616",
                        "0.1000000000000000055511151231257827"}) {
    SCOPED_TRACE(s);
    ExpectAsStrtod(s);
  }
}

TEST(ParseNumber, ExponentsAsStrtod) {
  for (const char* s :
       {"1e0", "1e5", "1E5", "-1e5", "+1e5", "1e+5", "1e-5", "1.5e3", ".5e1",
        "5.e-1", "6.02214076e23", "1.7976931348623157e308",
        "2.2250738585072014e-308", "1e22", "1e23", "9.999999999999999e22",
        "123e-20", "0e999", "0.000001e-300"}) {
    SCOPED_TRACE(s);
    ExpectAsStrtod(s);
  }
}

TEST(ParseNumber, SubnormalsAndUnderflowAsStrtod) {
  // Below the smallest normal double: subnormals, and below the smallest
  // subnormal, zero (with its sign). All are fine numbers here.
  for (const char* s :
       {"4.9e-324", "5e-324", "-4.9e-324", "2.4e-324", "2.5e-324", "1e-310",
        "2.225073858507201e-308", "1e-400", "-1e-400", "0.1e-330"}) {
    SCOPED_TRACE(s);
    ExpectAsStrtod(s);
  }
}

TEST(ParseNumber, TooLargeIsNotFinite) {
  for (const char* s : {"1e999", "-1e999", "1.8e308", "+1e309"}) {
    double value = 0;
    EXPECT_EQ(ParseNumber(s, &value), NumberStatus::kNotFinite) << s;
  }
  // The largest double is still one.
  ExpectAsStrtod("1.7976931348623157e308");
}

TEST(ParseNumber, InfinityAndNanAreNotFinite) {
  for (const char* s : {"inf", "-inf", "+inf", "infinity", "INF", "nan", "-nan",
                        "NaN", "nan(0x1)"}) {
    double value = 0;
    EXPECT_EQ(ParseNumber(s, &value), NumberStatus::kNotFinite) << s;
  }
}

TEST(ParseNumber, HexadecimalIsNotANumber) {
  // strtod would read these; the format has decimal numbers only.
  for (const char* s : {"0x10", "0x1p3", "-0x1.8p1", "0X1A"}) {
    double value = 0;
    EXPECT_EQ(ParseNumber(s, &value), NumberStatus::kNotANumber) << s;
    char* end = nullptr;
    std::strtod(s, &end);
    EXPECT_EQ(*end, '\0') << s;  // strtod's reading, for contrast
  }
}

TEST(ParseNumber, SignsOnce) {
  for (const char* s : {"+-1", "-+1", "--1", "++1", "+", "-", "1-", "1+"}) {
    double value = 0;
    EXPECT_EQ(ParseNumber(s, &value), NumberStatus::kNotANumber) << s;
  }
}

TEST(ParseNumber, AnythingBesideTheNumberIsNotANumber) {
  for (const char* s : {".", "e5", "1e", "1e+", "1.5mm", "1,5", "1 5", "1..5",
                        "1.5.", "abc", " 1", "1 ", "\t1", "1_000", "١"}) {
    double value = 7.0;
    EXPECT_EQ(ParseNumber(s, &value), NumberStatus::kNotANumber) << s;
  }
}

TEST(ParseNumber, EmptyIsEmpty) {
  double value = 0;
  EXPECT_EQ(ParseNumber("", &value), NumberStatus::kEmpty);
}

TEST(ParseNumber, RandomDecimalsAsStrtod) {
  // Decimals as loggers write them: a sign, 1-20 digits with a point
  // somewhere, sometimes an exponent; both the fast path and the fallback.
  std::mt19937_64 random(20240611);
  std::uniform_int_distribution<int> digit(0, 9);
  std::uniform_int_distribution<int> count(1, 20);
  std::uniform_int_distribution<int> exponent(-330, 310);
  std::uniform_int_distribution<int> coin(0, 3);
  for (int n = 0; n < 200000; ++n) {
    std::string s;
    if (coin(random) == 0) s.push_back('-');
    if (coin(random) == 0) s.push_back('+');
    if (s == "-+") s = "-";
    const int digits = count(random);
    const int point = std::uniform_int_distribution<int>(0, digits)(random);
    for (int k = 0; k < digits; ++k) {
      if (k == point) s.push_back('.');
      s.push_back(static_cast<char>('0' + digit(random)));
    }
    if (coin(random) == 0) s += "e" + std::to_string(exponent(random));
    double value = 0;
    const NumberStatus status = ParseNumber(s, &value);
    const double expected = std::strtod(s.c_str(), nullptr);
    if (!std::isfinite(expected)) {
      ASSERT_EQ(status, NumberStatus::kNotFinite) << s;
      continue;
    }
    ASSERT_EQ(status, NumberStatus::kOk) << s;
    ASSERT_TRUE(SameBits(value, expected)) << s;
  }
}

TEST(ParsePlainDecimal, TakesOnlyWhatItCanRoundExactly) {
  double value = 0;
  EXPECT_TRUE(ParsePlainDecimal("123456789012345", &value));    // 15 digits
  EXPECT_FALSE(ParsePlainDecimal("1234567890123456", &value));  // 16
  // 27 digits after the point.
  EXPECT_FALSE(ParsePlainDecimal("0.000000000000000000000012345", &value));
  EXPECT_TRUE(ParsePlainDecimal("0.0000000000000000000001", &value));  // 22
  EXPECT_TRUE(ParsePlainDecimal("000000000000000000001.5", &value));
  EXPECT_EQ(value, 1.5);
  EXPECT_FALSE(ParsePlainDecimal("1e5", &value));
  EXPECT_FALSE(ParsePlainDecimal("", &value));
  EXPECT_FALSE(ParsePlainDecimal("-", &value));
  EXPECT_FALSE(ParsePlainDecimal(".", &value));
  value = 3.0;
  EXPECT_FALSE(ParsePlainDecimal("12x", &value));
  EXPECT_EQ(value, 3.0);  // Left alone.
  EXPECT_TRUE(ParsePlainDecimal("-0", &value));
  EXPECT_TRUE(std::signbit(value));
}

// ---------------------------------------------------------------- UTF-8

size_t BadByte(std::string_view s, bool* is_nul = nullptr) {
  bool nul = false;
  const size_t at = FirstNonTextByte(s, &nul);
  if (is_nul != nullptr) *is_nul = nul;
  return at;
}

constexpr size_t kNone = std::string_view::npos;

TEST(FirstNonTextByte, ValidTextOfEveryLength) {
  EXPECT_EQ(BadByte(""), kNone);
  EXPECT_EQ(BadByte("robot,tool,x\n"), kNone);
  for (const char* s : {"\xC3\xA9",             // é, 2 bytes
                        "\xC2\x80",             // U+0080, smallest 2-byte
                        "\xDF\xBF",             // U+07FF
                        "\xE0\xA0\x80",         // U+0800, smallest 3-byte
                        "\xE2\x82\xAC",         // €
                        "\xED\x9F\xBF",         // U+D7FF, below surrogates
                        "\xEE\x80\x80",         // U+E000, above them
                        "\xEF\xBF\xBF",         // U+FFFF
                        "\xF0\x90\x80\x80",     // U+10000, smallest 4-byte
                        "\xF0\x9D\x84\x9E",     // 𝄞
                        "\xF4\x8F\xBF\xBF"}) {  // U+10FFFF, the largest
    EXPECT_EQ(BadByte(s), kNone) << s;
    EXPECT_EQ(BadByte(std::string("x,") + s + ",0123456789"), kNone) << s;
  }
}

TEST(FirstNonTextByte, OverlongFormsAreRefusedAtTheirFirstByte) {
  for (const char* s : {"\xC0\x80", "\xC0\xAF", "\xC1\xBF",  // 2-byte
                        "\xE0\x80\x80", "\xE0\x9F\xBF",      // 3-byte
                        "\xF0\x80\x80\x80", "\xF0\x8F\xBF\xBF"}) {
    EXPECT_EQ(BadByte(std::string("ab") + s), 2u) << s;
  }
}

TEST(FirstNonTextByte, SurrogatesAreRefused) {
  for (const char* s :
       {"\xED\xA0\x80", "\xED\xAD\xBF", "\xED\xB0\x80", "\xED\xBF\xBF"}) {
    EXPECT_EQ(BadByte(std::string("1,") + s), 2u) << s;
  }
}

TEST(FirstNonTextByte, AboveU10FFFFAndInvalidLeadBytesAreRefused) {
  for (const char* s :
       {"\xF4\x90\x80\x80", "\xF5\x80\x80\x80", "\xF7\xBF\xBF\xBF",
        "\xF8\x88\x80\x80\x80", "\xFE", "\xFF", "\x80", "\xBF"}) {
    EXPECT_EQ(BadByte(std::string("x") + s), 1u) << s;
  }
}

TEST(FirstNonTextByte, TruncatedSequencesAreRefused) {
  // Cut short by the end of the text, or by an ASCII byte.
  for (const char* s : {"\xC3", "\xE2\x82", "\xE2", "\xF0\x9D\x84", "\xF0"}) {
    EXPECT_EQ(BadByte(std::string("abc") + s), 3u) << s;
    EXPECT_EQ(BadByte(std::string("abc") + s + "A"), 3u) << s;
  }
  EXPECT_EQ(BadByte("\xE2\x82\xE2\x82\xAC"), 0u);
}

TEST(FirstNonTextByte, NulBytesAreRefusedAndSaidSo) {
  bool is_nul = false;
  EXPECT_EQ(BadByte(std::string_view("ab\0cd", 5), &is_nul), 2u);
  EXPECT_TRUE(is_nul);
  EXPECT_EQ(BadByte("ab\xFF", &is_nul), 2u);
  EXPECT_FALSE(is_nul);
}

TEST(FirstNonTextByte, TheOffsetIsExactWhereverTheByteIs) {
  // Across the 8-byte ASCII fast path and its tail.
  for (size_t at = 0; at < 40; ++at) {
    for (const char bad : {'\0', '\xFF'}) {
      std::string s(41, 'a');
      s[at] = bad;
      bool is_nul = false;
      EXPECT_EQ(BadByte(s, &is_nul), at) << at;
      EXPECT_EQ(is_nul, bad == '\0') << at;
    }
  }
}

// ---------------------------------------------------------------- lines

std::vector<std::string> Lines(std::string_view text) {
  LineReader reader(text);
  std::vector<std::string> lines;
  std::string_view line;
  while (reader.Next(&line)) {
    lines.emplace_back(line);
    EXPECT_EQ(reader.line_number(), static_cast<int>(lines.size()));
  }
  return lines;
}

TEST(LineReader, EndsLinesAtLfCrLfAndALoneCr) {
  using V = std::vector<std::string>;
  EXPECT_EQ(Lines(""), V{});
  EXPECT_EQ(Lines("a"), V{"a"});
  EXPECT_EQ(Lines("a\n"), V{"a"});
  EXPECT_EQ(Lines("a\nb"), (V{"a", "b"}));
  EXPECT_EQ(Lines("a\r\nb\r\n"), (V{"a", "b"}));
  EXPECT_EQ(Lines("a\rb\r"), (V{"a", "b"}));
  EXPECT_EQ(Lines("a\r\rb"), (V{"a", "", "b"}));
  EXPECT_EQ(Lines("\n\nx"), (V{"", "", "x"}));
  EXPECT_EQ(Lines("a\r\n\rb\n"), (V{"a", "", "b"}));
}

TEST(LineOfOffset, CountsTheSameLineEnds) {
  const std::string_view text = "a\nb\r\nc\rd";
  EXPECT_EQ(LineOfOffset(text, 0), 1);
  EXPECT_EQ(LineOfOffset(text, 2), 2);  // b
  EXPECT_EQ(LineOfOffset(text, 4), 2);  // the \n of \r\n
  EXPECT_EQ(LineOfOffset(text, 5), 3);  // c
  EXPECT_EQ(LineOfOffset(text, 7), 4);  // d
}

TEST(CompleteLinesLength, EndsAfterTheLastCertainLineBreak) {
  auto length = [](std::string_view s) {
    return CompleteLinesLength(s.data(), s.size());
  };
  EXPECT_EQ(length(""), 0u);
  EXPECT_EQ(length("abc"), 0u);
  EXPECT_EQ(length("ab\ncd"), 3u);
  EXPECT_EQ(length("ab\n"), 3u);
  // A final '\r' may be the first half of "\r\n": not yet complete.
  EXPECT_EQ(length("ab\r"), 0u);
  EXPECT_EQ(length("ab\rc"), 3u);
  EXPECT_EQ(length("a\nb\r"), 2u);
}

// ---------------------------------------------------------------- fields

TEST(SplitFields, TrimsSpacesAndTabsAndKeepsEmptyFields) {
  std::vector<std::string_view> fields = {"stale"};
  SplitFields(" a ,\tb\t, , c", &fields);
  EXPECT_EQ(fields, (std::vector<std::string_view>{"a", "b", "", "c"}));
  SplitFields("", &fields);
  EXPECT_EQ(fields, std::vector<std::string_view>{""});
  SplitFields("a,", &fields);
  EXPECT_EQ(fields, (std::vector<std::string_view>{"a", ""}));
  SplitFields("\"a,b\"", &fields);  // No quoting in the format.
  EXPECT_EQ(fields, (std::vector<std::string_view>{"\"a", "b\""}));
}

TEST(IsEmptyRow, OnlySeparators) {
  EXPECT_TRUE(IsEmptyRow(""));
  EXPECT_TRUE(IsEmptyRow(",,, ,\t"));
  EXPECT_FALSE(IsEmptyRow(",,0,"));
}

TEST(Trim, SpacesAndTabsOnly) {
  EXPECT_EQ(Trim(" \t a b \t "), "a b");
  EXPECT_EQ(Trim("\r"), "\r");
  EXPECT_EQ(Trim("   "), "");
}

TEST(EqualsIgnoreCase, AsciiOnly) {
  EXPECT_TRUE(EqualsIgnoreCase("QW", "qw"));
  EXPECT_FALSE(EqualsIgnoreCase("qw", "qx"));
  EXPECT_FALSE(EqualsIgnoreCase("q", "qw"));
  EXPECT_FALSE(EqualsIgnoreCase("\xC3\x89", "\xC3\xA9"));  // É, é
}

TEST(Cat, StringsAndIntegers) {
  EXPECT_EQ(Cat("line ", 12, ", field ", size_t{3}, ": ", std::string("x")),
            "line 12, field 3: x");
  EXPECT_EQ(Join(std::vector<std::string>{"a", "b", "c"}, ", "), "a, b, c");
  EXPECT_EQ(Join(std::vector<std::string>{}, ", "), "");
}

}  // namespace
}  // namespace text
}  // namespace tcpcal
