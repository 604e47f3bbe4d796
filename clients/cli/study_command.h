#pragma once
// rivetctl study: the gauge studies of a running rivetd (StatisticsService.GetGaugeStudy and
// GetType1Study) on the results tagged `--study ID` when they were measured.
//   rivetctl study ID [--tolerance-width-um W] [--pool-alpha A] [--study-variation K]
//                     [--readings] [--json]
//   rivetctl study ID --type1 --reference-um R [--tolerance-width-um W] [--json]
// Prints the ANOVA tables, the variance components with %EV / %AV / %GRR / %PV of the total
// variation and of the tolerance, ndc and the AIAG verdicts (or Cg, Cgk and the bias), then the
// results left out (degraded, no height, superseded) by id. Exit codes as every server command.
#include <CLI/CLI.hpp>

#include <string>

#include "clients/cli/client.h"
#include "rivet/v1/quality.pb.h"

namespace rivet::client {

void AddStudyCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

// The text `rivetctl study` prints, exposed for the tests.
std::string GaugeStudyText(const rivet::v1::GaugeStudy& study, bool with_readings);
std::string Type1StudyText(const rivet::v1::Type1Study& study);

}  // namespace rivet::client
