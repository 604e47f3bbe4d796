#include "clients/cli/report_command.h"

#include <google/protobuf/util/time_util.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <set>

#include "api/conversion.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/server_commands.h"
#include "core/image/frame.h"
#include "core/util/error.h"

namespace rivet::client {
namespace {

// The square cut around a head, in head diameters: the head's points fill the thumbnail, with a
// ring of skin for context (2.5 diameters was most of a frame: the head too small to judge).
constexpr double kThumbnailHeadDiameters = 1.4;

grpc::Status Fail(const grpc::Status& status, const char* call, std::string* failed_call) {
  *failed_call = call;
  return status;
}

grpc::Status FetchMeasurements(RivetClient& client, const ReportFlags& flags,
                               std::vector<rivet::v1::MeasurementRecord>* records) {
  rivet::v1::ExportMeasurementsRequest request;
  request.mutable_filter()->set_part_number(flags.part_number);
  request.mutable_filter()->set_aircraft_serial(flags.aircraft_serial);
  request.set_include_points(false);
  const auto context = client.NewStreamingContext();
  auto stream = client.measurements().ExportMeasurements(context.get(), request);
  rivet::v1::MeasurementRecord record;
  while (stream->Read(&record)) records->push_back(record);
  return stream->Finish();
}

// Every version of the devices involved, then only the versions the measurements used.
grpc::Status FetchCalibrations(RivetClient& client, const std::vector<rivet::v1::MeasurementRecord>& records,
                               std::vector<rivet::v1::CalibrationRecord>* calibrations) {
  std::set<std::pair<std::string, int>> used;
  for (const auto& record : records)
    used.insert({record.context().device_id(), record.calibration_version()});
  std::set<std::string> devices;
  for (const auto& [device, version] : used) devices.insert(device);
  for (const std::string& device : devices) {
    rivet::v1::ListCalibrationsRequest request;
    request.set_device_id(device);
    rivet::v1::ListCalibrationsResponse response;
    grpc::Status status =
        client.calibrations().ListCalibrations(client.NewContext().get(), request, &response);
    if (!status.ok()) return status;
    for (const auto& calibration : response.calibrations()) {
      if (used.count({calibration.device_id(), calibration.version()}) != 0)
        calibrations->push_back(calibration);
    }
  }
  return grpc::Status::OK;
}

// Rivet positions charted at most (those measured on the most aircraft first): each is a call.
constexpr std::size_t kMaxPositionCharts = 8;

// One chart into the report, or a note why the series has none (too few counted results, an
// older server). Other errors fail the report.
grpc::Status AddControlChart(RivetClient& client, const rivet::v1::GetControlChartRequest& request,
                             report::ControlChartPanel panel, report::PartReportInput* input) {
  grpc::Status status = client.statistics().GetControlChart(client.NewContext().get(), request, &panel.chart);
  if (status.ok()) {
    input->control_charts.push_back(std::move(panel));
  } else if (status.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
             status.error_code() == grpc::StatusCode::NOT_FOUND ||
             status.error_code() == grpc::StatusCode::UNIMPLEMENTED) {
    input->control_chart_notes.push_back(
        panel.title + ": no chart (" +
        (status.error_message().empty() ? "not served by this rivetd" : status.error_message()) + ")");
  } else {
    return status;
  }
  return grpc::Status::OK;
}

// Each device over time on this part, and the rivet positions measured on several aircraft.
grpc::Status FetchControlCharts(RivetClient& client, const ReportFlags& flags,
                                report::PartReportInput* input) {
  for (const auto& device : input->statistics.by_device()) {
    rivet::v1::GetControlChartRequest request;
    request.set_part_number(flags.part_number);
    request.set_device_id(device.key());
    if (grpc::Status status =
            AddControlChart(client, request, {"device " + device.key(), "device " + device.key(), {}}, input);
        !status.ok())
      return status;
  }
  if (!flags.aircraft_serial.empty()) return grpc::Status::OK;  // across aircraft, one is shown
  std::map<std::string, int> aircraft_by_rivet;
  for (const auto& rivet : input->statistics.rivets()) ++aircraft_by_rivet[rivet.rivet_id()];
  std::vector<std::pair<int, std::string>> positions;
  for (const auto& [rivet_id, aircraft] : aircraft_by_rivet) {
    if (aircraft >= 2) positions.push_back({-aircraft, rivet_id});
  }
  std::sort(positions.begin(), positions.end());
  if (positions.size() > kMaxPositionCharts) {
    input->control_chart_notes.push_back(
        std::to_string(positions.size() - kMaxPositionCharts) +
        " more rivet position(s) measured on several aircraft are not charted "
        "here (rivetctl stats PART --chart --rivet R)");
    positions.resize(kMaxPositionCharts);
  }
  for (const auto& [aircraft, rivet_id] : positions) {
    rivet::v1::GetControlChartRequest request;
    request.set_part_number(flags.part_number);
    request.set_rivet_id(rivet_id);
    if (grpc::Status status = AddControlChart(
            client, request, {"rivet " + rivet_id + " across aircraft", "rivet " + rivet_id, {}}, input);
        !status.ok())
      return status;
  }
  return grpc::Status::OK;
}

// The device's interim checks on their own chart. None when it has fewer than two checks with a
// bias (FAILED_PRECONDITION, NOT_FOUND), or when an older rivetd ignored interim_checks and
// answered its results' chart (points without a check id): that one must not be shown as checks.
grpc::Status FetchCheckChart(RivetClient& client, const std::string& device_id,
                             report::PartReportInput* input) {
  rivet::v1::GetControlChartRequest request;
  request.set_device_id(device_id);
  request.set_interim_checks(true);
  report::ControlChartPanel panel{
      "interim checks of device " + device_id + " (bias)", "checks " + device_id, {}};
  grpc::Status status = client.statistics().GetControlChart(client.NewContext().get(), request, &panel.chart);
  if (status.error_code() == grpc::StatusCode::FAILED_PRECONDITION ||
      status.error_code() == grpc::StatusCode::NOT_FOUND)
    return grpc::Status::OK;
  if (!status.ok()) return status;
  if (panel.chart.points_size() > 0 && panel.chart.points(0).check_id() != 0)
    input->device_check_charts.push_back(std::move(panel));
  return grpc::Status::OK;
}

// Each device's interim-check status; an older rivetd without the service answers UNIMPLEMENTED
// and the report says "n/a".
grpc::Status FetchDeviceChecks(RivetClient& client, report::PartReportInput* input) {
  for (const auto& device : input->statistics.by_device()) {
    rivet::v1::GetDeviceCheckStatusRequest request;
    request.set_device_id(device.key());
    rivet::v1::DeviceCheckStatus status;
    grpc::Status answer =
        client.device_checks().GetDeviceCheckStatus(client.NewContext().get(), request, &status);
    if (answer.error_code() == grpc::StatusCode::UNIMPLEMENTED) return grpc::Status::OK;
    if (!answer.ok()) return answer;
    input->device_checks[device.key()] = status;
    if (answer = FetchCheckChart(client, device.key(), input); !answer.ok()) return answer;
  }
  return grpc::Status::OK;
}

grpc::Status FetchThumbnails(RivetClient& client, report::PartReportInput* input) {
  std::map<std::string, const rivet::v1::MeasurementResult*> results;
  for (const auto& record : input->measurements) results[record.result_id()] = &record.result();
  const rivet::v1::MeasurementResult no_result;
  for (const auto& rivet : input->statistics.worst_rivets()) {
    rivet::v1::GetOverlayRequest request;
    request.set_result_id(rivet.result_id());
    rivet::v1::GetOverlayResponse response;
    grpc::Status status = client.measurements().GetOverlay(client.NewContext().get(), request, &response);
    // NOT_FOUND: the frame was not archived; the page shows a placeholder for that rivet.
    if (status.error_code() == grpc::StatusCode::NOT_FOUND) continue;
    if (!status.ok()) return status;
    const auto found = results.find(rivet.result_id());
    const std::string thumbnail =
        OverlayThumbnail(response.overlay_png(), found != results.end() ? *found->second : no_result);
    if (!thumbnail.empty()) input->thumbnails_png[rivet.result_id()] = thumbnail;
  }
  return grpc::Status::OK;
}

// The head's square when the result found one inside the picture, else the whole picture.
cv::Rect ThumbnailArea(const cv::Size& picture, const rivet::v1::MeasurementResult& result) {
  const cv::Rect whole(0, 0, picture.width, picture.height);
  if (!result.head_found() || result.head_diameter_px() <= 0.0) return whole;
  const int side = static_cast<int>(kThumbnailHeadDiameters * result.head_diameter_px());
  const cv::Rect head(static_cast<int>(result.head_centre_u()) - side / 2,
                      static_cast<int>(result.head_centre_v()) - side / 2, side, side);
  const cv::Rect inside = head & whole;
  return inside.area() > 0 ? inside : whole;
}

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out.flush()) throw core::InvalidInputError("cannot write '" + path.string() + "'");
}

}  // namespace

std::string OverlayThumbnail(const std::string& overlay_png, const rivet::v1::MeasurementResult& result,
                             int width_px) {
  const std::vector<std::uint8_t> bytes(overlay_png.begin(), overlay_png.end());
  const cv::Mat picture = bytes.empty() ? cv::Mat() : cv::imdecode(bytes, cv::IMREAD_COLOR);
  if (picture.empty()) return {};
  const cv::Mat area = picture(ThumbnailArea(picture.size(), result));
  cv::Mat thumbnail = area;
  if (area.cols > width_px) {
    const int height_px = std::max(1, area.rows * width_px / area.cols);
    cv::resize(area, thumbnail, cv::Size(width_px, height_px), 0, 0, cv::INTER_AREA);
  }
  const std::vector<std::uint8_t> png = core::EncodePng(thumbnail);
  return std::string(png.begin(), png.end());
}

grpc::Status FetchPartReport(RivetClient& client, const ReportFlags& flags, report::PartReportInput* input,
                             std::string* failed_call) {
  rivet::v1::ServerInfo info;
  if (const grpc::Status status = client.GetServerInfo(&info); !status.ok()) {
    return Fail(status, "GetServerInfo", failed_call);
  }
  input->server_version = info.software_version();

  rivet::v1::GetPartStatisticsRequest request;
  request.set_part_number(flags.part_number);
  request.set_aircraft_serial(flags.aircraft_serial);
  if (flags.tolerance_um) request.set_tolerance_um(*flags.tolerance_um);
  if (const grpc::Status status =
          client.statistics().GetPartStatistics(client.NewContext().get(), request, &input->statistics);
      !status.ok()) {
    return Fail(status, "GetPartStatistics", failed_call);
  }
  if (const grpc::Status status = FetchMeasurements(client, flags, &input->measurements); !status.ok()) {
    return Fail(status, "ExportMeasurements", failed_call);
  }
  if (const grpc::Status status = FetchCalibrations(client, input->measurements, &input->calibrations);
      !status.ok()) {
    return Fail(status, "ListCalibrations", failed_call);
  }
  if (const grpc::Status status = FetchControlCharts(client, flags, input); !status.ok()) {
    return Fail(status, "GetControlChart", failed_call);
  }
  if (const grpc::Status status = FetchDeviceChecks(client, input); !status.ok()) {
    return Fail(status, "GetDeviceCheckStatus", failed_call);
  }
  if (!flags.thumbnails) {
    input->missing_thumbnail_note = "thumbnails not requested (--no-thumbnails)";
  } else if (const grpc::Status status = FetchThumbnails(client, input); !status.ok()) {
    return Fail(status, "GetOverlay", failed_call);
  }
  input->scope =
      flags.aircraft_serial.empty() ? "every aircraft serial" : "aircraft serial " + flags.aircraft_serial;
  input->generated_at = google::protobuf::util::TimeUtil::GetCurrentTime();
  return grpc::Status::OK;
}

std::filesystem::path WritePartReport(const report::PartReportInput& input, const std::string& output_dir) {
  const std::filesystem::path dir(output_dir);
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error || !std::filesystem::is_directory(dir)) {
    throw core::InvalidInputError("cannot create the output folder '" + output_dir + "'");
  }
  std::filesystem::path page = dir / "index.html";
  WriteFile(page, report::RenderPartReport(input));
  WriteFile(dir / "report.json", api::ToJson(input.statistics, true) + "\n");
  return page;
}

int RunReport(RivetClient& client, const ReportFlags& flags) {
  report::PartReportInput input;
  std::string failed_call;
  if (grpc::Status status = FetchPartReport(client, flags, &input, &failed_call); !status.ok()) {
    // gRPC says nothing for a method the server lacks; say which, and the likely reason.
    if (status.error_code() == grpc::StatusCode::UNIMPLEMENTED && status.error_message().empty()) {
      status = grpc::Status(status.error_code(),
                            "this rivetd does not serve " + failed_call + " (an older version?)");
    }
    return ReportStatus(status, ("report (" + failed_call + ")").c_str());
  }
  const std::filesystem::path page = WritePartReport(input, flags.output_dir);
  std::printf("%s\n", page.string().c_str());
  return kExitOk;
}

void AddReportCommand(CLI::App& app, const ClientOptions& options, int& exit_code) {
  auto flags = std::make_shared<ReportFlags>();
  // CLI11 binds plain values: the optional tolerance and the negative flag are mapped after parsing.
  auto tolerance_um = std::make_shared<double>(0.0);
  auto no_thumbnails = std::make_shared<bool>(false);
  CLI::App* command =
      app.add_subcommand("report", "write the HTML report of one aircraft part (DIR/index.html)");
  command->add_option("part", flags->part_number, "part number, e.g. D5347001-200")->required();
  command->add_option("-o,--output", flags->output_dir, "folder to write index.html and report.json to")
      ->required();
  command->add_option("--serial", flags->aircraft_serial, "only this aircraft serial (MSN)");
  CLI::Option* tolerance = command->add_option(
      "--tolerance-um", *tolerance_um,
      "band for Cp, Cpk and the charts, um (default: the latest measurement's tolerance)");
  command->add_flag("--no-thumbnails", *no_thumbnails, "do not fetch the worst rivets' overlays");
  command->callback([flags, tolerance_um, tolerance, no_thumbnails, &options, &exit_code] {
    if (tolerance->count() > 0) {
      if (!(*tolerance_um > 0.0)) {
        throw core::InvalidInputError("--tolerance-um must be a positive number of um");
      }
      flags->tolerance_um = *tolerance_um;
    }
    flags->thumbnails = !*no_thumbnails;
    RivetClient client(options);
    exit_code = RunReport(client, *flags);
  });
}

}  // namespace rivet::client
