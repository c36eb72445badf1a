// Table rendering.
#include "io/table.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.h"

namespace mp::io {
namespace {
bool numeric(const std::string& cell) {
  if (cell.empty()) return false;
  for (char c : cell) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == ',' ||
          c == '+' || c == 'e' || c == '%' || c == ' ' || c == '\xc2' || c == '\xb1')) {
      return false;
    }
  }
  return std::isdigit(static_cast<unsigned char>(cell[0])) || cell[0] == '-';
}
}  // namespace

Table::Table(std::vector<std::string> headers) : headers_(std::move(headers)) {}

void Table::add_row(std::vector<std::string> cells) {
  MP_CHECK(cells.size() == headers_.size(), "table row width");
  rows_.push_back(std::move(cells));
}

std::string Table::markdown() const {
  // Width in code points, so "±" and "°" align.
  auto width = [](const std::string& s) {
    size_t n = 0;
    for (unsigned char c : s) n += (c & 0xC0) != 0x80;
    return n;
  };
  std::vector<size_t> widths(headers_.size());
  for (size_t i = 0; i < headers_.size(); ++i) widths[i] = std::max<size_t>(3, width(headers_[i]));
  for (const auto& row : rows_) {
    for (size_t i = 0; i < row.size(); ++i) widths[i] = std::max(widths[i], width(row[i]));
  }
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& cells, bool header) {
    out << '|';
    for (size_t i = 0; i < cells.size(); ++i) {
      const size_t pad = widths[i] - width(cells[i]);
      const bool right = !header && numeric(cells[i]);
      out << ' ' << (right ? std::string(pad, ' ') : "") << cells[i]
          << (right ? "" : std::string(pad, ' ')) << " |";
    }
    out << '\n';
  };
  line(headers_, true);
  out << '|';
  for (size_t w : widths) out << std::string(w + 2, '-') << '|';
  out << '\n';
  for (const auto& row : rows_) line(row, false);
  return out.str();
}

std::string Table::csv() const {
  std::ostringstream out;
  auto cell = [&](const std::string& s) {
    if (s.find_first_of(",\"\n") == std::string::npos) {
      out << s;
      return;
    }
    out << '"';
    for (char c : s) out << (c == '"' ? "\"\"" : std::string(1, c));
    out << '"';
  };
  auto line = [&](const std::vector<std::string>& cells) {
    for (size_t i = 0; i < cells.size(); ++i) {
      if (i) out << ',';
      cell(cells[i]);
    }
    out << '\n';
  };
  line(headers_);
  for (const auto& row : rows_) line(row);
  return out.str();
}

std::string format_fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "n/a";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, value);
  return buffer;
}

std::string format_count(int64_t value) {
  std::string digits = std::to_string(value < 0 ? -value : value);
  std::string out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return value < 0 ? "-" + out : out;
}

}  // namespace mp::io
