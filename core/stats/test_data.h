#pragma once
// The published worked examples the statistics are verified against, read from tests/data/stats/
// (each file names its source in its leading '#' lines, then a header row, then comma-separated
// rows). Test-only.
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/stats/gauge_rr.h"

namespace rivet::core::testing {

using DataRow = std::vector<std::string>;

// The rows after the header of tests/data/stats/NAME, each split at commas.
inline std::vector<DataRow> ReadStatsData(const std::string& name) {
  const std::string path = std::string(RIVET_TEST_DATA_DIR) + "/stats/" + name;
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read " + path);
  std::vector<DataRow> rows;
  bool header = true;
  for (std::string line; std::getline(file, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    DataRow& row = rows.emplace_back();
    std::stringstream fields(line);
    for (std::string field; std::getline(fields, field, ',');) row.push_back(field);
  }
  return rows;
}

// A file of one column "value".
inline std::vector<double> ReadStatsValues(const std::string& name) {
  std::vector<double> values;
  for (const DataRow& row : ReadStatsData(name)) values.push_back(std::stod(row.at(0)));
  return values;
}

// A file of columns part, appraiser, trial, value.
inline std::vector<GaugeMeasurement> ReadGaugeStudy(const std::string& name) {
  std::vector<GaugeMeasurement> readings;
  for (const DataRow& row : ReadStatsData(name))
    readings.push_back({row.at(0), row.at(1), std::stoi(row.at(2)), std::stod(row.at(3))});
  return readings;
}

}  // namespace rivet::core::testing
