// Plain-text tables for the CLI's output: every column as wide as its
// widest cell, numbers right-aligned, two spaces between columns, no
// trailing blanks. Cells are text already formatted, one format per column
// (Fixed below), so that a column never mixes 3937 and 1.062e+04.
#ifndef TCPCAL_CLI_TABLE_H_
#define TCPCAL_CLI_TABLE_H_

#include <string>
#include <vector>

namespace tcpcal::cli {

class TextTable {
 public:
  enum class Align { kLeft, kRight };

  // Columns in order: header text and alignment.
  void AddColumn(std::string header, Align align);
  // One cell per column (missing cells are empty).
  void AddRow(std::vector<std::string> cells);
  // The header line and the rows, each ending in a newline.
  std::string Render() const;

 private:
  std::vector<std::string> headers_;
  std::vector<Align> align_;
  std::vector<std::vector<std::string>> rows_;
};

// value in fixed point with `decimals` digits after the point ("-0.0000"
// prints as "0.0000"); "nan", "inf" or "-inf" when not finite.
std::string Fixed(double value, int decimals);

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_TABLE_H_
