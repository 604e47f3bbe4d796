#pragma once
// rivetctl report: the part report of one aircraft part, from a running rivetd.
//   rivetctl report PART -o DIR [--serial S] [--tolerance-um T] [--no-thumbnails]
// Writes DIR/index.html (one self-contained page: statistics, histogram, run chart, part map,
// worst rivets with their overlays, calibrations) and DIR/report.json (the statistics, the
// protobuf JSON of rivet.v1.PartStatistics), and prints the page's path. Exit codes as every
// server command: 3 unreachable, 4 refused (e.g. NOT_FOUND: nothing measured on that part).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <optional>
#include <string>

#include "clients/cli/client.h"
#include "clients/report/part_report.h"

namespace rivet::client {

struct ReportFlags {
  std::string part_number;
  std::string output_dir;
  std::string aircraft_serial;         // empty: every aircraft
  std::optional<double> tolerance_um;  // unset: the latest measurement's tolerance
  bool thumbnails = true;              // fetch the worst rivets' overlays (one re-analysis each)
};

// Fetches what the page shows: server version, statistics, measurements, the calibrations
// used and the worst rivets' overlays (a frame not archived gives a placeholder, not an
// error). A failed call returns its status, and its name in `failed_call`.
grpc::Status FetchPartReport(RivetClient& client, const ReportFlags& flags, report::PartReportInput* input,
                             std::string* failed_call);

// The overlay cut to the rivet head (when the result found one) and scaled to at most
// `width_px`, PNG; empty when `overlay_png` is no image. A whole frame per rivet would make
// the page tens of megabytes.
std::string OverlayThumbnail(const std::string& overlay_png, const rivet::v1::MeasurementResult& result,
                             int width_px = 240);

// Writes DIR/index.html and DIR/report.json, creating DIR; returns the page's path. Throws
// core::InvalidInputError when DIR cannot be written.
std::filesystem::path WritePartReport(const report::PartReportInput& input, const std::string& output_dir);

// The whole command; returns the exit code.
int RunReport(RivetClient& client, const ReportFlags& flags);

void AddReportCommand(CLI::App& app, const ClientOptions& options, int& exit_code);

}  // namespace rivet::client
