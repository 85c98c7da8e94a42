#include "benchmarks/bench/table.h"

#include <glog/logging.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace tcpcal::bench {
namespace {

// "-12345.60" -> "-12,345.60".
std::string GroupThousands(const std::string& plain) {
  const size_t start = plain[0] == '-' ? 1 : 0;
  size_t end = plain.find('.');
  if (end == std::string::npos) end = plain.size();
  std::string out = plain.substr(0, start);
  for (size_t i = start; i < end; ++i) {
    out.push_back(plain[i]);
    const size_t left = end - i - 1;
    if (left > 0 && left % 3 == 0) out.push_back(',');
  }
  return out + plain.substr(end);
}

}  // namespace

std::string FormatNumber(double value, NumberFormat format) {
  if (!std::isfinite(value)) return "–";
  const int decimals = std::clamp(format.decimals, 0, 12);
  char buffer[400];  // DBL_MAX in %f is 309 digits
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  std::string text = buffer;
  if (text[0] == '-' && text.find_first_not_of("-0.") == std::string::npos) {
    text.erase(0, 1);  // "-0.00" -> "0.00"
  }
  return format.group_thousands ? GroupThousands(text) : text;
}

int DecimalsFor(const std::vector<double>& values, int max_decimals) {
  int most = 0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    int d = 0;
    for (; d < max_decimals; ++d) {
      const double scale = std::pow(10.0, d);
      if (std::abs(std::round(v * scale) / scale - v) <=
          1e-9 * std::max(1.0, std::abs(v))) {
        break;
      }
    }
    most = std::max(most, d);
  }
  return most;
}

std::string MdCell(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') {
      out += "\\|";
    } else if (c == '\n' || c == '\r') {
      out += ' ';
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string Code(const std::string& text) { return "`" + text + "`"; }

std::string Table::Cell::Render(const NumberFormat& format) const {
  switch (kind_) {
    case Kind::kNumber:
      return FormatNumber(number_, format) + MdCell(text_);
    case Kind::kInteger:
      return FormatNumber(static_cast<double>(integer_),
                          {0, format.group_thousands});
    case Kind::kText:
      return MdCell(text_);
  }
  return "";
}

Table::Table(std::vector<Column> columns) : columns_(std::move(columns)) {}

void Table::AddRow(std::vector<Cell> cells) {
  CHECK_LE(cells.size(), columns_.size()) << "a row wider than its table";
  std::vector<std::string> row(columns_.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    row[i] = cells[i].Render(columns_[i].format);
  }
  rows_.push_back(std::move(row));
}

std::string Table::Markdown() const {
  std::string header = "|", separator = "|";
  for (const Column& c : columns_) {
    header += " " + MdCell(c.header) + " |";
    separator += "---|";
  }
  std::string out = header + "\n" + separator + "\n";
  for (const std::vector<std::string>& row : rows_) {
    out += "|";
    for (const std::string& cell : row) out += " " + cell + " |";
    out += "\n";
  }
  return out;
}

}  // namespace tcpcal::bench
