#pragma once
// rivetctl export: the current status of every rivet of an aircraft or a part, from a running
// rivetd, as a QIF 3.0 document (clients/qif/qif_export.h) or CSV, for a quality system.
//   rivetctl export --format qif|csv --part PART [--serial MSN] [-o FILE]
//   rivetctl export --format qif|csv --serial MSN [-o FILE]          every part of that aircraft
//   rivetctl export --format qif|csv --document statistics --part PART [--serial MSN]
//                   [--tolerance-um T] [-o FILE]
// The results are each rivet's latest measurement (what GetPartStatistics lists, the same
// numbers as `rivetctl stats --json`); the statistics are the part's tolerance statistics.
// FILE "-" (the default) is standard output. Exit codes as every server command.
#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/qif/qif_export.h"

namespace rivet::client {

// CSV (RFC 4180): a header line, then one line a rivet; numbers as qif::ExactNumber writes them.
std::string ResultsCsv(const std::vector<qif::Rivet>& rivets);
// A header line and one line: the part's statistics as the QIF Statistics document gives them.
std::string StatisticsCsv(const rivet::v1::PartStatistics& statistics);

// The header of a QIF document this rivetctl writes from that rivetd (its software version, now):
// not OK when the server cannot be asked.
grpc::Status QifDocumentInfo(RivetClient& client, const std::string& scope, qif::DocumentInfo* info);
// `text` to the file `output` ("-": standard output); throws core::InvalidInputError when the
// file cannot be written.
void WriteExport(const std::string& output, const std::string& text);

void AddExportCommand(CLI::App& app, const ClientOptions& connection, int& exit_code);

}  // namespace rivet::client
