#pragma once
// Tabular output of rivetctl: an aligned text table for people, CSV (RFC 4180 quoting) for
// spreadsheets, or JSON lines for programs; the same rows in each.
#include <string>
#include <vector>

namespace rivet::client {

enum class TableFormat { kTable, kCsv, kJson };
// "table", "csv" or "json"; std::invalid_argument otherwise.
TableFormat ParseTableFormat(const std::string& text);

class Table {
 public:
  explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}
  void Add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  std::size_t size() const { return rows_.size(); }
  // Text: columns padded to their widest cell, numbers right-aligned.
  std::string Text() const;
  std::string Csv() const;
  // One CSV record, without its line end.
  static std::string CsvLine(const std::vector<std::string>& cells);

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> rows_;
};

std::string CsvField(const std::string& value);
std::string Fixed(double value, int decimals);

}  // namespace rivet::client
