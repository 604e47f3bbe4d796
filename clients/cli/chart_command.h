#pragma once
// rivetctl stats --chart: the individuals / moving-range control chart of a running rivetd
// (StatisticsService.GetControlChart), with Nelson's tests (1-4 unless --rules says otherwise):
//   rivetctl stats PART --chart --rivet R [--device D]      a rivet position across aircraft
//   rivetctl stats --chart --device D [PART]                a head over time
//   [--baseline N | --frozen-centre-um C --frozen-sigma-um S] [--json]
//   rivetctl stats --chart --device D --checks              a head's interim checks (bias)
//   [--rules 1,2,5,6] [--rule2-run N ... --rule8-run N]     the tests and their run lengths
// Prints the limits, the tests applied with their run lengths, each point with its moving range
// and the rules it is part of, and the violations with their result ids, then the results left
// out. rivetd checks the rules (a bad one is INVALID_ARGUMENT naming its field).
#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "rivet/v1/quality.pb.h"

namespace rivet::client {

struct ChartFlags {
  bool chart = false;
  std::string rivet;
  int baseline_count = 0;  // 0: the server's default (20)
  std::optional<double> frozen_centre_um, frozen_sigma_um;
  bool interim_checks = false;         // the device's interim checks, not its results
  std::vector<int> rules;              // empty: the server's default (1-4)
  rivet::v1::NelsonRules run_lengths;  // the --ruleN-* flags given (unset: the server's default)
};

void AddChartFlags(CLI::App& command, ChartFlags& flags);

// The whole `stats --chart`; returns the exit code.
int RunChart(RivetClient& client, const std::string& part_number, const std::string& device_id,
             const ChartFlags& flags, bool json);

// rivetctl flag RESULT_ID --reason TEXT [--withdraw]: a result's assignable cause (admin), which
// Phase I control limits leave out; --withdraw stores the withdrawal (nothing is deleted).
void AddFlagCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

// The text it prints, exposed for the tests.
std::string ControlChartText(const rivet::v1::ControlChart& chart, const std::string& title);

}  // namespace rivet::client
