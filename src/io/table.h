// Small result tables: markdown for terminals and reports, CSV for scripts.
#pragma once

#include <string>
#include <vector>

namespace mp::io {

class Table {
 public:
  explicit Table(std::vector<std::string> headers);
  void add_row(std::vector<std::string> cells);  // kInternal if the width differs
  std::string markdown() const;                  // aligned columns, numbers right-aligned
  std::string csv() const;                       // RFC 4180 quoting
  size_t rows() const { return rows_.size(); }

 private:
  std::vector<std::string> headers_;
  std::vector<std::vector<std::string>> rows_;
};

// "%.*f" formatting helpers for table cells.
std::string format_fixed(double value, int decimals);
std::string format_count(int64_t value);  // 1234567 -> "1,234,567"

}  // namespace mp::io
