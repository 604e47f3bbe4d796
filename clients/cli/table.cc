#include "clients/cli/table.h"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace rivet::client {
namespace {

bool LooksNumeric(const std::string& cell) {
  return !cell.empty() && cell.find_first_not_of("0123456789.+-e") == std::string::npos;
}

}  // namespace

TableFormat ParseTableFormat(const std::string& text) {
  if (text == "table") return TableFormat::kTable;
  if (text == "csv") return TableFormat::kCsv;
  if (text == "json") return TableFormat::kJson;
  throw std::invalid_argument("--format '" + text + "' must be table, csv or json");
}

std::string Table::Text() const {
  std::vector<std::size_t> widths(columns_.size());
  for (std::size_t c = 0; c < columns_.size(); ++c) widths[c] = columns_[c].size();
  for (const auto& row : rows_) {
    for (std::size_t c = 0; c < row.size() && c < widths.size(); ++c)
      widths[c] = std::max(widths[c], row[c].size());
  }
  std::string out;
  auto append_row = [&](const std::vector<std::string>& row, bool header) {
    for (std::size_t c = 0; c < columns_.size(); ++c) {
      const std::string cell = c < row.size() ? row[c] : "";
      const std::string pad(widths[c] - cell.size(), ' ');
      out += (!header && LooksNumeric(cell)) ? pad + cell : cell + pad;
      if (c + 1 < columns_.size()) out += "  ";
    }
    while (!out.empty() && out.back() == ' ') out.pop_back();
    out += '\n';
  };
  append_row(columns_, true);
  for (const auto& row : rows_) append_row(row, false);
  return out;
}

std::string CsvField(const std::string& value) {
  if (value.find_first_of(",\"\r\n") == std::string::npos) return value;
  std::string quoted = "\"";
  for (char c : value) {
    quoted += c;
    if (c == '"') quoted += '"';
  }
  return quoted + "\"";
}

std::string Table::CsvLine(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t c = 0; c < cells.size(); ++c) {
    line += CsvField(cells[c]);
    if (c + 1 < cells.size()) line += ',';
  }
  return line;
}

std::string Table::Csv() const {
  std::string out = CsvLine(columns_) + "\r\n";
  for (const auto& row : rows_) out += CsvLine(row) + "\r\n";
  return out;
}

std::string Fixed(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

}  // namespace rivet::client
