// Markdown tables for tcpcal-bench's reports, with one number format per
// column: fixed-point, a set number of decimals, thousands grouped
// ("42,300.5"), so a column never mixes "3937" with "1.062e+04". A figure
// that could not be measured (NaN, infinite) is "–".
#ifndef TCPCAL_BENCHMARKS_BENCH_TABLE_H_
#define TCPCAL_BENCHMARKS_BENCH_TABLE_H_

#include <cstdint>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace tcpcal::bench {

struct NumberFormat {
  int decimals = 2;             // digits after the point, 0 to 12
  bool group_thousands = true;  // "12,345.6"
};

// NumberFormat{decimals}: e.g. Fixed(3) for millimetres to the micrometre.
inline NumberFormat Fixed(int decimals) { return NumberFormat{decimals}; }

// value in format; "–" when not finite. A value that rounds to zero is
// written without a sign ("0.00", not "-0.00").
std::string FormatNumber(double value, NumberFormat format = {});

// The fewest decimals, at most max_decimals, that write every finite value
// of values exactly: {0.01, 0.1, 1} -> 2, {4, 12, 200} -> 0. For a column of
// given settings (a sweep's x values), not of measured figures.
int DecimalsFor(const std::vector<double>& values, int max_decimals = 6);

// Markdown-safe cell text: '|' escaped, line breaks as spaces.
std::string MdCell(const std::string& text);

class Table {
 public:
  struct Column {
    std::string header;
    NumberFormat format = {};
  };

  // A number (in its column's format, with an optional text after it, e.g.
  // " (3 failed)"), a whole number (grouped as the column says, no
  // decimals), or text (escaped with MdCell).
  class Cell {
   public:
    Cell(double number, std::string suffix = "")
        : kind_(Kind::kNumber), number_(number), text_(std::move(suffix)) {}
    template <typename T,
              typename std::enable_if<std::is_integral<T>::value &&
                                          !std::is_same<T, bool>::value,
                                      int>::type = 0>
    Cell(T count)
        : kind_(Kind::kInteger), integer_(static_cast<int64_t>(count)) {}
    Cell(std::string text) : kind_(Kind::kText), text_(std::move(text)) {}
    Cell(const char* text) : kind_(Kind::kText), text_(text) {}

    std::string Render(const NumberFormat& format) const;

   private:
    enum class Kind { kNumber, kInteger, kText };
    Kind kind_;
    double number_ = 0;
    int64_t integer_ = 0;
    std::string text_;  // kText: the text; kNumber: the suffix
  };

  explicit Table(std::vector<Column> columns);

  // One row; fewer cells than columns leave the rest empty, extra cells are
  // a programmer error (CHECK).
  void AddRow(std::vector<Cell> cells);
  bool empty() const { return rows_.empty(); }

  // The header, the separator and the rows, each line ending in "\n".
  std::string Markdown() const;

 private:
  std::vector<Column> columns_;
  std::vector<std::vector<std::string>> rows_;
};

// "`text`", escaped: a file or estimator name in a table or heading.
std::string Code(const std::string& text);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_TABLE_H_
