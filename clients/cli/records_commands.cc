#include "clients/cli/records_commands.h"

#include <google/protobuf/util/time_util.h>

#include <cstdio>
#include <memory>

#include "api/conversion.h"
#include "clients/cli/chart_command.h"
#include "clients/cli/context_flags.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/progress.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/table.h"

namespace rivet::client {
namespace {

namespace v1 = rivet::v1;
using google::protobuf::util::TimeUtil;

std::string VerdictText(v1::MeasurementResult::Verdict verdict) {
  return v1::MeasurementResult::Verdict_Name(verdict);
}

std::string TimeText(const google::protobuf::Timestamp& time) { return TimeUtil::ToString(time); }

google::protobuf::Timestamp ParseTime(const std::string& text, const char* flag) {
  google::protobuf::Timestamp time;
  if (!TimeUtil::FromString(text, &time)) {
    throw std::invalid_argument(std::string(flag) + " '" + text +
                                "' must be RFC 3339, e.g. 2026-12-12T08:00:00Z");
  }
  return time;
}

v1::MeasurementResult::Verdict ParseVerdict(const std::string& text) {
  v1::MeasurementResult::Verdict verdict;
  if (!v1::MeasurementResult::Verdict_Parse(text, &verdict) ||
      verdict == v1::MeasurementResult::VERDICT_UNSPECIFIED) {
    throw std::invalid_argument("--verdict '" + text + "' must be PASS, FAIL or INCONCLUSIVE");
  }
  return verdict;
}

void AddCapture(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  struct Flags {
    ContextFlags context;
    std::string scene;
    bool json = false;
  };
  auto flags = std::make_shared<Flags>();
  CLI::App* command =
      app.add_subcommand("capture", "measure the frame the server's camera takes now, and store it");
  AddContextFlags(*command, flags->context);
  command->add_option("--scene", flags->scene, "simulated camera: a preset name or scene JSON");
  command->add_option("--tolerance-um", flags->context.tolerance_um, "tolerance on |height| in um");
  command->add_option("--method", flags->context.method, "paper or default");
  command->add_flag("--json", flags->json, "print the rivet.v1.MeasureResponse as JSON");
  command->callback([flags, &connection, &exit_code] {
    RivetClient client(connection);
    v1::CaptureRequest request;
    *request.mutable_context() = flags->context.Context();
    *request.mutable_options() = flags->context.Options();
    request.set_simulated_scene(flags->scene);
    v1::MeasureResponse response;
    const grpc::Status status = client.measurements().Capture(client.NewContext().get(), request, &response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "capture");
      return;
    }
    std::printf("%s\n", flags->json ? api::ToJson(response, false).c_str()
                                    : RecordLine(response.record(), response.replayed()).c_str());
    exit_code = kExitOk;
  });
}

void PrintCalibrations(const std::vector<v1::CalibrationRecord>& records) {
  Table table({"device", "version", "active", "created_at", "created_by", "activated_at", "activated_by",
               "pixel_pitch_um", "red_theta_deg", "red_phi_deg", "blue_theta_deg", "blue_phi_deg",
               "lens_corner_pct", "software"});
  for (const auto& r : records) {
    // Never activated: "-", not an empty cell that could read as "by nobody known".
    const bool activated = r.has_activated_at();
    table.Add({r.device_id(), std::to_string(r.version()), r.active() ? "*" : "", TimeText(r.created_at()),
               r.created_by(), activated ? TimeText(r.activated_at()) : "-",
               activated ? r.activated_by() : "-", Fixed(r.pixel_pitch_um().value(), 5),
               Fixed(r.red().theta_deg().value(), 3), Fixed(r.red().phi_deg().value(), 3),
               Fixed(r.blue().theta_deg().value(), 3), Fixed(r.blue().phi_deg().value(), 3),
               Fixed(r.lens_distortion_corner_pct().value(), 4), r.software_version()});
  }
  std::printf("%s", table.Text().c_str());
}

void AddCalibrations(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  CLI::App* group =
      app.add_subcommand("calibrations", "the device calibration versions stored on the server");
  group->require_subcommand(1);

  auto list_device = std::make_shared<std::string>();
  CLI::App* list = group->add_subcommand("list", "every version of one device (--device) or of all devices");
  list->add_option("--device", *list_device, "measuring head serial");
  list->callback([list_device, &connection, &exit_code] {
    RivetClient client(connection);
    v1::ListCalibrationsRequest request;
    request.set_device_id(*list_device);
    v1::ListCalibrationsResponse response;
    const grpc::Status status =
        client.calibrations().ListCalibrations(client.NewContext().get(), request, &response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "calibrations list");
      return;
    }
    PrintCalibrations({response.calibrations().begin(), response.calibrations().end()});
    exit_code = kExitOk;
  });

  struct ShowFlags {
    std::string device;
    int version = 0;
  };
  auto show_flags = std::make_shared<ShowFlags>();
  CLI::App* show = group->add_subcommand("show", "the complete record of one version (JSON)");
  show->add_option("device", show_flags->device, "measuring head serial")->required();
  show->add_option("version", show_flags->version, "version; 0 or absent: the active one");
  show->callback([show_flags, &connection, &exit_code] {
    RivetClient client(connection);
    v1::GetCalibrationRequest request;
    request.set_device_id(show_flags->device);
    request.set_version(show_flags->version);
    v1::CalibrationRecord record;
    const grpc::Status status =
        client.calibrations().GetCalibration(client.NewContext().get(), request, &record);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "calibrations show");
      return;
    }
    std::printf("%s\n", api::ToJson(record, true).c_str());
    exit_code = kExitOk;
  });

  auto activate_flags = std::make_shared<ShowFlags>();
  CLI::App* activate = group->add_subcommand("activate", "make a stored version the device's active one");
  activate->add_option("device", activate_flags->device, "measuring head serial")->required();
  activate->add_option("version", activate_flags->version, "version to activate")->required();
  activate->callback([activate_flags, &connection, &exit_code] {
    RivetClient client(connection);
    v1::ActivateCalibrationRequest request;
    request.set_device_id(activate_flags->device);
    request.set_version(activate_flags->version);
    v1::CalibrationRecord record;
    const grpc::Status status =
        client.calibrations().ActivateCalibration(client.NewContext().get(), request, &record);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "calibrations activate");
      return;
    }
    std::printf("device %s: calibration v%d is active (activated by %s)\n", record.device_id().c_str(),
                record.version(), record.activated_by().c_str());
    exit_code = kExitOk;
  });
}

struct HistoryFlags {
  std::string part, serial, rivet, device, verdict, from, to, format = "table";
  std::optional<int> calibration_version;
  int limit = 0;
};

v1::MeasurementFilter FilterOf(const HistoryFlags& flags) {
  v1::MeasurementFilter filter;
  filter.set_part_number(flags.part);
  filter.set_aircraft_serial(flags.serial);
  filter.set_rivet_id(flags.rivet);
  filter.set_device_id(flags.device);
  if (flags.calibration_version) filter.set_calibration_version(*flags.calibration_version);
  if (!flags.verdict.empty()) filter.set_verdict(ParseVerdict(flags.verdict));
  if (!flags.from.empty()) *filter.mutable_created_from() = ParseTime(flags.from, "--from");
  if (!flags.to.empty()) *filter.mutable_created_to() = ParseTime(flags.to, "--to");
  return filter;
}

// "BOTH_GRIDS", "RED_ONLY DEGRADED": one cell, readable in a table and a CSV alike.
std::string GridsCell(v1::MeasurementResult::GridUse grids, bool degraded) {
  return v1::MeasurementResult::GridUse_Name(grids) + (degraded ? " DEGRADED" : "");
}

std::vector<std::string> HistoryRow(const v1::MeasurementRecord& r) {
  return {TimeText(r.created_at()),
          r.context().aircraft_serial(),
          r.context().part_number(),
          r.context().rivet_id(),
          VerdictText(r.result().verdict()),
          Fixed(r.result().mean_height_um(), 2),
          Fixed(r.result().max_abs_height_um(), 2),
          Fixed(r.result().mean_uncertainty_um(), 2),
          Fixed(r.result().tolerance_um(), 1),
          r.context().device_id(),
          std::to_string(r.calibration_version()),
          r.result_id(),
          GridsCell(r.result().grids(), r.result().degraded())};
}

const std::vector<std::string> kHistoryColumns = {
    "created_at", "serial",       "part",   "rivet",       "verdict",   "mean_um", "max_abs_um",
    "U_mean_um",  "tolerance_um", "device", "calibration", "result_id", "grids"};

void RunHistory(const HistoryFlags& flags, const ClientOptions& connection, int& exit_code) {
  const TableFormat format = ParseTableFormat(flags.format);
  if (flags.limit < 0) throw std::invalid_argument("--limit must be >= 0 (0: no limit)");
  v1::ExportMeasurementsRequest request;
  *request.mutable_filter() = FilterOf(flags);
  RivetClient client(connection);
  auto context = client.NewStreamingContext();
  auto reader = client.measurements().ExportMeasurements(context.get(), request);
  Table table(kHistoryColumns);
  ProgressBar progress("history", 0, true);
  if (format == TableFormat::kCsv) progress.Print(Table::CsvLine(kHistoryColumns));
  v1::MeasurementRecord record;
  int count = 0;
  while ((flags.limit == 0 || count < flags.limit) && reader->Read(&record)) {
    ++count;
    progress.Step();
    if (format == TableFormat::kJson) {
      progress.Print(api::ToJson(record, false));
    } else if (format == TableFormat::kCsv) {
      progress.Print(Table::CsvLine(HistoryRow(record)));
    } else {
      table.Add(HistoryRow(record));
    }
  }
  if (flags.limit > 0 && count == flags.limit) context->TryCancel();
  const grpc::Status status = reader->Finish();
  if (!status.ok() && !(flags.limit > 0 && count == flags.limit)) {
    exit_code = ReportStatus(status, "history");
    return;
  }
  if (format == TableFormat::kTable) {
    std::printf("%s", table.Text().c_str());
    std::fflush(stdout);
    std::fprintf(stderr, "%d measurement(s)\n", count);
  }
  exit_code = kExitOk;
}

void AddHistory(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto flags = std::make_shared<HistoryFlags>();
  CLI::App* command = app.add_subcommand("history", "stored measurements, newest first, by filter");
  command->add_option("--part", flags->part, "part number");
  command->add_option("--serial", flags->serial, "aircraft serial number");
  command->add_option("--rivet", flags->rivet, "rivet id");
  command->add_option("--device", flags->device, "measuring head serial");
  command->add_option("--calibration-version", flags->calibration_version,
                      "calibration version of the device");
  command->add_option("--verdict", flags->verdict, "PASS, FAIL or INCONCLUSIVE");
  command->add_option("--from", flags->from, "measured at or after (RFC 3339, e.g. 2026-12-12T08:00:00Z)");
  command->add_option("--to", flags->to, "measured at or before (RFC 3339)");
  command->add_option("--limit", flags->limit, "at most this many (0: all)")->capture_default_str();
  command->add_option("--format", flags->format, "table, csv or json (one object per line)")
      ->capture_default_str();
  command->callback([flags, &connection, &exit_code] { RunHistory(*flags, connection, exit_code); });
}

std::string Percent(int part, int whole) { return whole > 0 ? Fixed(100.0 * part / whole, 1) : "n/a"; }

// "1.23 [1.15, 1.31]", or "n/a" for an index that could not be computed.
std::string IndexText(bool defined, const v1::CapabilityIndex& index) {
  if (!defined) return "n/a";
  return Fixed(index.value(), 2) + " [" + Fixed(index.lower(), 2) + ", " + Fixed(index.upper(), 2) + "]";
}

std::string WithinText(const v1::Capability& c) {
  if (c.within_method() == v1::Capability::POOLED_SUBGROUPS) {
    return "pooled within " + std::to_string(c.subgroup_count()) + " aircraft, " +
           Fixed(c.within_degrees_of_freedom(), 0) + " df";
  }
  return "moving range, " + Fixed(c.within_degrees_of_freedom(), 0) + " df";
}

std::string NormalityText(const v1::Capability& c) {
  if (!c.has_normality()) return "not tested";
  return "A2 " + Fixed(c.normality().a_squared(), 3) + " p " + Fixed(c.normality().p_value(), 3) +
         (c.normality_rejected() ? " rejected" : "");
}

void PrintCapability(const v1::Capability& c) {
  std::printf("  capability of mean heights in [%.1f, %.1f] um, n %d, %.0f %% intervals%s\n",
              c.lower_limit_um(), c.upper_limit_um(), c.sample_size(), 100.0 * c.confidence_level(),
              c.meaningful() ? "" : "  (NOT MEANINGFUL)");
  std::printf("    Pp  %-22s Ppk %-22s overall sigma %.3f um\n", IndexText(c.has_pp(), c.pp()).c_str(),
              IndexText(c.has_ppk(), c.ppk()).c_str(), c.overall_sigma_um());
  std::printf("    Cp  %-22s Cpk %-22s within sigma %.3f um (%s)\n", IndexText(c.has_cp(), c.cp()).c_str(),
              IndexText(c.has_cpk(), c.cpk()).c_str(), c.within_sigma_um(), WithinText(c).c_str());
  std::printf("    normality (Anderson-Darling): %s%s%s\n", NormalityText(c).c_str(),
              c.note().empty() ? "" : "; ", c.note().c_str());
}

// One row per rivet position or device: the four indices, n and the normality test.
void AddCapabilityRow(Table& table, const char* by, const std::string& key, const v1::Capability& c) {
  table.Add({by, key, std::to_string(c.sample_size()), IndexText(c.has_pp(), c.pp()),
             IndexText(c.has_ppk(), c.ppk()), IndexText(c.has_cp(), c.cp()), IndexText(c.has_cpk(), c.cpk()),
             NormalityText(c), c.meaningful() ? "yes" : "no"});
}

void PrintStatistics(const v1::PartStatistics& s) {
  const v1::VerdictCounts& c = s.current();
  const int total = c.pass() + c.fail() + c.inconclusive();
  std::printf("part %s: %d rivet(s), tolerance +-%.1f um\n", s.part_number().c_str(), s.rivets_measured(),
              s.tolerance_um());
  std::printf("  current   PASS %d  FAIL %d  INCONCLUSIVE %d  (pass rate %s %%)\n", c.pass(), c.fail(),
              c.inconclusive(), Percent(c.pass(), total).c_str());
  const v1::VerdictCounts& a = s.all_measurements();
  std::printf("  all       PASS %d  FAIL %d  INCONCLUSIVE %d  (%d measurements)\n", a.pass(), a.fail(),
              a.inconclusive(), a.pass() + a.fail() + a.inconclusive());
  const v1::HeightSummary& h = s.mean_height();
  std::printf(
      "  mean height  n %d  mean %.2f  sd %.2f  min %.2f  p05 %.2f  p50 %.2f  p95 %.2f  max %.2f um\n",
      h.count(), h.mean_um(), h.stddev_um(), h.min_um(), h.p05_um(), h.p50_um(), h.p95_um(), h.max_um());
  std::printf("  degraded (one grid only)  %d rivet(s) now, %d measurement(s) in all\n", s.degraded_rivets(),
              s.degraded_measurements());
  std::printf("  points beyond tolerance %.2f %%\n", s.out_of_tolerance_points_pct());
  PrintCapability(s.capability());
  Table worst({"serial", "rivet", "verdict", "mean_um", "max_abs_um", "measured_at", "result_id", "grids"});
  for (const auto& r : s.worst_rivets()) {
    worst.Add({r.aircraft_serial(), r.rivet_id(), VerdictText(r.verdict()), Fixed(r.mean_height_um(), 2),
               Fixed(r.max_abs_height_um(), 2), TimeText(r.measured_at()), r.result_id(),
               GridsCell(r.grids(), r.degraded())});
  }
  std::printf("\nworst rivets\n%s", worst.Text().c_str());
  Table breakdown({"by", "key", "pass", "fail", "inconclusive", "degraded", "mean_um", "sd_um"});
  for (const auto& [name, list] :
       {std::pair{"calibration", &s.by_calibration()}, {"device", &s.by_device()}}) {
    for (const auto& b : *list) {
      breakdown.Add({name, b.key(), std::to_string(b.measurements().pass()),
                     std::to_string(b.measurements().fail()), std::to_string(b.measurements().inconclusive()),
                     std::to_string(b.degraded_measurements()), Fixed(b.mean_height().mean_um(), 2),
                     Fixed(b.mean_height().stddev_um(), 2)});
    }
  }
  std::printf("\n%s", breakdown.Text().c_str());
  Table capability({"by", "key", "n", "Pp", "Ppk", "Cp", "Cpk", "normality", "meaningful"});
  for (const auto& p : s.by_rivet_position())
    AddCapabilityRow(capability, "rivet", p.rivet_id(), p.capability());
  for (const auto& d : s.by_device()) AddCapabilityRow(capability, "device", d.key(), d.capability());
  std::printf("\ncapability per rivet position (across aircraft) and per device\n%s",
              capability.Text().c_str());
}

void AddStats(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  struct Flags {
    std::string part, serial, device;
    std::optional<double> tolerance_um;
    bool json = false;
    ChartFlags chart;
  };
  auto flags = std::make_shared<Flags>();
  CLI::App* command = app.add_subcommand(
      "stats", "tolerance statistics of one part (rivets by latest measurement), or a control chart");
  command->add_option("part", flags->part, "part number (required but for a device's chart)");
  command->add_option("--serial", flags->serial, "one aircraft serial only");
  command->add_option("--device", flags->device, "one measuring head only");
  command->add_option("--tolerance-um", flags->tolerance_um,
                      "band +-T for the capability indices (default: the measurements')");
  command->add_flag("--json", flags->json, "print rivet.v1.PartStatistics as JSON");
  AddChartFlags(*command, flags->chart);
  command->callback([flags, &connection, &exit_code] {
    RivetClient client(connection);
    if (flags->chart.chart) {
      exit_code = RunChart(client, flags->part, flags->device, flags->chart, flags->json);
      return;
    }
    if (flags->part.empty()) throw std::invalid_argument("stats needs a part number (or --chart --device)");
    v1::GetPartStatisticsRequest request;
    request.set_part_number(flags->part);
    request.set_aircraft_serial(flags->serial);
    request.set_device_id(flags->device);
    if (flags->tolerance_um) request.set_tolerance_um(*flags->tolerance_um);
    v1::PartStatistics statistics;
    const grpc::Status status =
        client.statistics().GetPartStatistics(client.NewContext().get(), request, &statistics);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "stats");
      return;
    }
    if (flags->json) {
      std::printf("%s\n", api::ToJson(statistics, true).c_str());
    } else {
      PrintStatistics(statistics);
    }
    exit_code = kExitOk;
  });
}

}  // namespace

void AddRecordsCommands(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  AddCapture(app, connection, exit_code);
  AddCalibrations(app, connection, exit_code);
  AddHistory(app, connection, exit_code);
  AddStats(app, connection, exit_code);
}

}  // namespace rivet::client
