#include "io/text_scan.h"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <system_error>

namespace tcpcal {
namespace text {

size_t FirstNonTextByte(std::string_view text, bool* is_nul) {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const size_t n = text.size();
  size_t i = 0;
  while (i < n) {
    // ASCII fast path, 8 bytes at a time.
    if (i + 8 <= n) {
      uint64_t chunk;
      std::memcpy(&chunk, s + i, 8);
      // No high bit set and no zero byte.
      const bool ascii = (chunk & 0x8080808080808080ULL) == 0;
      const bool has_zero = ((chunk - 0x0101010101010101ULL) & ~chunk &
                             0x8080808080808080ULL) != 0;
      if (ascii && !has_zero) {
        i += 8;
        continue;
      }
    }
    const unsigned char c = s[i];
    if (c == 0) {
      *is_nul = true;
      return i;
    }
    if (c < 0x80) {
      ++i;
      continue;
    }
    *is_nul = false;
    int length;
    unsigned char low = 0x80;  // Allowed range of the second byte.
    unsigned char high = 0xBF;
    if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) low = 0xA0;   // Overlong.
      if (c == 0xED) high = 0x9F;  // Surrogates.
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) low = 0x90;   // Overlong.
      if (c == 0xF4) high = 0x8F;  // Above U+10FFFF.
    } else {
      return i;
    }
    if (i + length > n) return i;
    if (s[i + 1] < low || s[i + 1] > high) return i;
    for (int k = 2; k < length; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    }
    i += length;
  }
  return std::string_view::npos;
}

int LineOfOffset(std::string_view text, size_t offset) {
  int line = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n' ||
        (text[i] == '\r' && (i + 1 >= text.size() || text[i + 1] != '\n'))) {
      ++line;
    }
  }
  return line;
}

bool LineReader::Next(std::string_view* line) {
  if (pos_ >= text_.size()) return false;
  const char* begin = text_.data() + pos_;
  const size_t remaining = text_.size() - pos_;
  const void* newline = std::memchr(begin, '\n', remaining);
  size_t length =
      newline ? static_cast<const char*>(newline) - begin : remaining;
  // A lone '\r' (old Mac files) also ends a line.
  const void* cr = std::memchr(begin, '\r', length);
  if (cr != nullptr) {
    const size_t cr_length = static_cast<const char*>(cr) - begin;
    if (cr_length + 1 != length) {
      *line = std::string_view(begin, cr_length);
      pos_ += cr_length + 1;
      ++line_number_;
      return true;
    }
  }
  size_t consumed = newline ? length + 1 : length;
  if (length > 0 && begin[length - 1] == '\r') --length;
  *line = std::string_view(begin, length);
  pos_ += consumed;
  ++line_number_;
  return true;
}

size_t CompleteLinesLength(const char* data, size_t size) {
  for (size_t i = size; i > 0; --i) {
    const char c = data[i - 1];
    if (c == '\n' || (c == '\r' && i < size)) return i;
  }
  return 0;
}

void SplitFields(std::string_view line, std::vector<std::string_view>* fields) {
  fields->clear();
  size_t begin = 0;
  while (true) {
    const void* comma =
        std::memchr(line.data() + begin, ',', line.size() - begin);
    if (comma == nullptr) {
      fields->push_back(Trim(line.substr(begin)));
      return;
    }
    const size_t end = static_cast<const char*>(comma) - line.data();
    fields->push_back(Trim(line.substr(begin, end - begin)));
    begin = end + 1;
  }
}

bool IsEmptyRow(std::string_view line) {
  for (char c : line) {
    if (c != ',' && !IsBlank(c)) return false;
  }
  return true;
}

bool ParsePlainDecimal(std::string_view s, double* value) {
  static constexpr double kPowersOf10[] = {
      1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
      1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  size_t i = 0;
  bool negative = false;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) {
    negative = s[i] == '-';
    ++i;
  }
  uint64_t mantissa = 0;
  int significant_digits = 0;
  int fraction_digits = 0;
  bool any_digit = false;
  for (; i < s.size() && IsDigit(s[i]); ++i) {
    mantissa = mantissa * 10 + (s[i] - '0');
    significant_digits += mantissa != 0 ? 1 : 0;
    any_digit = true;
  }
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && IsDigit(s[i]); ++i) {
      mantissa = mantissa * 10 + (s[i] - '0');
      significant_digits += mantissa != 0 ? 1 : 0;
      ++fraction_digits;
      any_digit = true;
    }
  }
  if (i != s.size() || !any_digit || significant_digits > 15 ||
      fraction_digits > 22) {
    return false;
  }
  const double magnitude =
      static_cast<double>(mantissa) / kPowersOf10[fraction_digits];
  *value = negative ? -magnitude : magnitude;
  return true;
}

NumberStatus ParseNumber(std::string_view field, double* value) {
  if (field.empty()) return NumberStatus::kEmpty;
  if (ParsePlainDecimal(field, value)) return NumberStatus::kOk;
  std::string_view digits = field;
  // from_chars refuses a leading '+'; a sign before a number is fine.
  if (digits.size() > 1 && digits[0] == '+' && digits[1] != '-' &&
      digits[1] != '+') {
    digits.remove_prefix(1);
  }
  const char* end = digits.data() + digits.size();
  const auto [ptr, ec] = std::from_chars(digits.data(), end, *value);
  if (ptr != end) return NumberStatus::kNotANumber;
  if (ec == std::errc::result_out_of_range) {
    // Too large (inf) or too small (rounds to 0 or a subnormal): let strtod
    // tell which.
    const std::string copy(digits);
    *value = std::strtod(copy.c_str(), nullptr);
    return std::isfinite(*value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
  }
  if (ec != std::errc()) return NumberStatus::kNotANumber;
  return std::isfinite(*value) ? NumberStatus::kOk : NumberStatus::kNotFinite;
}

}  // namespace text
}  // namespace tcpcal
