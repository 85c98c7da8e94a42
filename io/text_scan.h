// Text scanning for the readers of tcpcal::io (internal: not part of the
// library's API): the UTF-8 check, lines and comma-separated fields, decimal
// numbers, and message building.
//
// Written here rather than taken from a library because each piece is small
// and on the reader's hot path: the UTF-8 check runs over every byte of a
// log (8 bytes at a time while the text is ASCII), fields are views into
// the line (no copy), and numbers take Clinger's fast path before
// std::from_chars. Debian's abseil has its own absl::string_view, distinct
// from std::string_view, which absl::StrCat does not take: hence Cat.
#ifndef TCPCAL_IO_TEXT_SCAN_H_
#define TCPCAL_IO_TEXT_SCAN_H_

#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace tcpcal {
namespace text {

// ---------------------------------------------------------------- characters

inline char ToLower(char c) { return c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c; }

inline bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Spaces and tabs: what Trim removes around a field.
inline bool IsBlank(char c) { return c == ' ' || c == '\t'; }

inline std::string_view Trim(std::string_view s) {
  size_t begin = 0;
  size_t end = s.size();
  while (begin < end && IsBlank(s[begin])) ++begin;
  while (end > begin && IsBlank(s[end - 1])) --end;
  return s.substr(begin, end - begin);
}

// ASCII case-insensitive equality.
inline bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (ToLower(a[i]) != ToLower(b[i])) return false;
  }
  return true;
}

// ---------------------------------------------------------------- UTF-8

// Byte offset of the first byte that does not begin a valid UTF-8 sequence
// (RFC 3629: no overlong forms, no surrogates U+D800..U+DFFF, nothing above
// U+10FFFF, no sequence cut short by the end of text), or of the first NUL
// byte, which text files do not have; npos when the whole text is valid.
// *is_nul says which of the two it is (untouched when npos).
size_t FirstNonTextByte(std::string_view text, bool* is_nul);

// ---------------------------------------------------------------- lines

// The 1-based line of byte offset in text, lines ending at "\n", "\r\n" or
// a lone "\r".
int LineOfOffset(std::string_view text, size_t offset);

// Splits text into lines at "\n", "\r\n" or a lone "\r" (old Mac files).
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {}

  // The next line without its terminator; false at the end. A text that
  // ends with a terminator has no empty last line.
  bool Next(std::string_view* line);

  // 1-based number of the line last returned (0 before the first).
  int line_number() const { return line_number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

// The length of the longest prefix of data[0, size) that ends at a complete
// line break: after a '\n', or after a '\r' whose next byte is known not to
// be '\n'. 0 if there is none. For feeding a file to a parser in pieces of
// whole lines.
size_t CompleteLinesLength(const char* data, size_t size);

// ---------------------------------------------------------------- fields

// The comma-separated fields of line, each trimmed of spaces and tabs, into
// *fields (cleared first): views into line. No quoting: the approach-log
// format has none. "" gives one empty field, "a," two.
void SplitFields(std::string_view line, std::vector<std::string_view>* fields);

// True for a line of only commas, spaces and tabs, e.g. a spreadsheet's
// empty row.
bool IsEmptyRow(std::string_view line);

// ---------------------------------------------------------------- numbers

enum class NumberStatus { kOk, kEmpty, kNotANumber, kNotFinite };

// The whole field (already trimmed) as a decimal number, e.g. "-12.5",
// "+3", ".5", "1.", "6.02e23": the double std::strtod gives for it, i.e.
// the correctly rounded one (a value too small for a double rounds to a
// subnormal or to zero, and is fine). kEmpty for "", kNotFinite for a
// number too large for a double ("1e999") and for "inf" or "nan",
// kNotANumber for anything else, including hexadecimal ("0x1p3", which
// strtod would take) and anything after the number ("1.5mm").
NumberStatus ParseNumber(std::string_view field, double* value);

// Clinger's fast path, which ParseNumber tries first: a plain decimal with
// an optional sign, at most 15 significant digits, at most 22 after the
// point and no exponent ("-123.456"), so that the mantissa and 10^k are
// exact doubles and mantissa / 10^k is correctly rounded. false, leaving
// *value alone, for anything else.
bool ParsePlainDecimal(std::string_view s, double* value);

// ---------------------------------------------------------------- messages

inline void AppendPiece(std::string* out, std::string_view piece) {
  out->append(piece);
}
template <typename Int, std::enable_if_t<std::is_integral_v<Int> &&
                                             !std::is_same_v<Int, bool> &&
                                             !std::is_same_v<Int, char>,
                                         int> = 0>
void AppendPiece(std::string* out, Int number) {
  out->append(std::to_string(number));
}

// The pieces (strings and integers) put together.
template <typename... Pieces>
std::string Cat(const Pieces&... pieces) {
  std::string out;
  (AppendPiece(&out, pieces), ...);
  return out;
}

// strings with separator between them.
template <typename Strings>
std::string Join(const Strings& strings, std::string_view separator) {
  std::string out;
  bool first = true;
  for (const auto& s : strings) {
    if (!first) out.append(separator);
    out.append(s);
    first = false;
  }
  return out;
}

}  // namespace text
}  // namespace tcpcal

#endif  // TCPCAL_IO_TEXT_SCAN_H_
