#include "clients/web/json_api.h"

#include <google/protobuf/util/json_util.h>
#include <nlohmann/json.hpp>

#include <set>
#include <sstream>
#include <utility>

#include "server/auth/forwarded.h"

namespace rivet::web {
namespace {

using rivet::v1::MeasurementResult;

const char* HttpReason(int status) {
  switch (status) {
    case 400: return "INVALID_ARGUMENT";
    case 404: return "NOT_FOUND";
    default: return "INTERNAL";
  }
}

Reply JsonReply(const google::protobuf::Message& message) {
  return Reply{200, "application/json", ToJson(message), {}};
}

// A call's answer: the message as JSON, or the error.
Reply Answer(const grpc::Status& status, const google::protobuf::Message& message) {
  return status.ok() ? JsonReply(message) : ErrorReply(status);
}

MeasurementResult::Verdict VerdictOf(const std::string& text) {
  if (text.empty()) return MeasurementResult::VERDICT_UNSPECIFIED;
  MeasurementResult::Verdict verdict = MeasurementResult::VERDICT_UNSPECIFIED;
  if (!MeasurementResult::Verdict_Parse(text, &verdict) ||
      verdict == MeasurementResult::VERDICT_UNSPECIFIED) {
    throw BadRequest("query parameter 'verdict' = '" + text + "' must be PASS, FAIL or INCONCLUSIVE");
  }
  return verdict;
}

std::string Required(const Query& query, const std::string& name, const std::string& example) {
  std::string value = query.Text(name);
  if (value.empty())
    throw BadRequest("query parameter '" + name + "' is required, e.g. ?" + name + "=" + example);
  return value;
}

// rules=1,2,5: Nelson's tests to run.
void ParseRules(const std::string& text, rivet::v1::NelsonRules* rules) {
  std::stringstream items(text);
  for (std::string item; std::getline(items, item, ',');) {
    if (item.size() != 1 || item[0] < '1' || item[0] > '8') {
      throw BadRequest("query parameter 'rules' = '" + text +
                       "' must be Nelson test numbers 1..8, e.g. rules=1,2,5");
    }
    rules->add_enabled(item[0] - '0');
  }
}

// Whether a record matches the filters rivetd's MeasurementFilter has no field for.
bool MatchesLocal(const rivet::v1::MeasurementRecord& record, const std::string& program,
                  const std::string& station) {
  return (program.empty() || record.context().aircraft_program() == program) &&
         (station.empty() || record.context().station() == station);
}

// Upstream pages read at most per request when program or station filter them here.
constexpr int kMaxUpstreamPages = 20;

}  // namespace

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE: return 400;
    case grpc::StatusCode::UNAUTHENTICATED: return 401;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED: return 409;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 429;
    case grpc::StatusCode::CANCELLED: return 499;
    case grpc::StatusCode::UNIMPLEMENTED: return 501;
    case grpc::StatusCode::UNAVAILABLE: return 503;
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 500;
  }
}

Reply ErrorReply(int http_status, const std::string& status_name, const std::string& message) {
  const nlohmann::json body = {
      {"error", {{"code", http_status}, {"status", status_name}, {"message", message}}}};
  return Reply{http_status, "application/json", body.dump(), {}};
}

Reply ErrorReply(const grpc::Status& status) {
  static const char* const kNames[] = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const int code = static_cast<int>(status.error_code());
  const std::string name = code >= 0 && code <= 16 ? kNames[code] : "UNKNOWN";
  std::string message = status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) message = "rivetd is unreachable: " + message;
  return ErrorReply(HttpStatusOf(status.error_code()), name, message);
}

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;  // a zero height is a measurement, not a gap
  options.preserve_proto_field_names = false;    // lowerCamelCase, as rivetctl --json
  std::string json;
  const auto status = google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) throw std::runtime_error("cannot write JSON: " + status.ToString());
  return json;
}

JsonApi::JsonApi(client::RivetClient& client, const ApiSettings& settings, Requester requester)
    : client_(client), settings_(settings), requester_(std::move(requester)) {}

std::unique_ptr<grpc::ClientContext> JsonApi::Context(double min_timeout_s) const {
  std::unique_ptr<grpc::ClientContext> context = client_.NewContext(min_timeout_s);
  for (const std::string& name : requester_.forwarded_names)
    context->AddMetadata(server::kForwardedNameKey, name);
  return context;
}

Reply HttpErrorReply(int http_status, const std::string& content_type, int max_body_mib) {
  switch (http_status) {
    case 413:
      if (!IsPng(content_type)) return NotPngReply(content_type);
      return ErrorReply(
          413, "PAYLOAD_TOO_LARGE",
          "the request body is over rivetweb's --max-body-mib " + std::to_string(max_body_mib) +
              " MiB; send a smaller frame or raise --max-body-mib (and rivetd's --max-message-mib)");
    case 404: return ErrorReply(404, HttpReason(404), "no such path");
    default:
      return ErrorReply(
          http_status, http_status < 500 ? "INVALID_ARGUMENT" : "INTERNAL",
          "rivetweb could not read the HTTP request (HTTP " + std::to_string(http_status) + ")");
  }
}

Reply JsonApi::Health(const Query& /*query*/, const std::string& /*id*/) {
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = client_.Health(&response);
  if (!status.ok()) return ErrorReply(status);
  const bool serving = response.status() == grpc::health::v1::HealthCheckResponse::SERVING;
  const nlohmann::json body = {
      {"status", grpc::health::v1::HealthCheckResponse::ServingStatus_Name(response.status())},
      {"rivetd", client_.options().address}};
  return Reply{serving ? 200 : 503, "application/json", body.dump(), {}};
}

Reply JsonApi::Server(const Query& /*query*/, const std::string& /*id*/) {
  rivet::v1::ServerInfo response;
  return Answer(client_.system().GetServerInfo(Context().get(), {}, &response), response);
}

Reply JsonApi::Parts(const Query& /*query*/, const std::string& /*id*/) {
  rivet::v1::ListPartsResponse response;
  return Answer(client_.statistics().ListParts(Context().get(), {}, &response), response);
}

Reply JsonApi::Statistics(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetPartStatisticsRequest request;
  request.set_part_number(Required(query, "part", "D5347001-200"));
  request.set_aircraft_serial(query.Text("serial"));
  request.set_device_id(query.Text("device"));
  if (auto version = query.Integer("calibration_version", 1, 1000000))
    request.set_calibration_version(*version);
  if (auto from = query.Time("from")) *request.mutable_created_from() = *from;
  if (auto to = query.Time("to", true)) *request.mutable_created_to() = *to;
  if (auto tolerance = query.Number("tolerance_um")) request.set_tolerance_um(*tolerance);
  if (auto bins = query.Integer("bins", 1, 200)) request.set_histogram_bins(*bins);
  if (auto worst = query.Integer("worst", 0, 1000)) request.set_worst_count(*worst);
  if (auto level = query.Number("confidence_level")) request.set_confidence_level(*level);
  rivet::v1::PartStatistics response;
  return Answer(client_.statistics().GetPartStatistics(Context().get(), request, &response), response);
}

// program and station are not in rivetd's MeasurementFilter: rivetweb keeps the matching records
// of up to kMaxUpstreamPages pages of the other filters' results, so such a page may hold fewer
// (or, by one upstream page, more) records than page_size; next_page_token goes on from there.
Reply JsonApi::Measurements(const Query& query, const std::string& /*id*/) {
  rivet::v1::ListMeasurementsRequest request;
  auto& filter = *request.mutable_filter();
  filter.set_part_number(query.Text("part"));
  filter.set_aircraft_serial(query.Text("serial"));
  filter.set_rivet_id(query.Text("rivet"));
  filter.set_device_id(query.Text("device"));
  if (auto version = query.Integer("calibration_version", 1, 1000000))
    filter.set_calibration_version(*version);
  filter.set_verdict(VerdictOf(query.Text("verdict")));
  if (auto from = query.Time("from")) *filter.mutable_created_from() = *from;
  if (auto to = query.Time("to", true)) *filter.mutable_created_to() = *to;
  const int page_size =
      query.Integer("page_size", 1, settings_.max_page_size).value_or(std::min(100, settings_.max_page_size));
  request.set_page_size(page_size);
  request.set_page_token(query.Text("page_token"));
  request.set_include_points(query.Flag("points"));
  const std::string program = query.Text("program");
  const std::string station = query.Text("station");
  rivet::v1::ListMeasurementsResponse answer;
  for (int page = 0; page < kMaxUpstreamPages; ++page) {
    rivet::v1::ListMeasurementsResponse response;
    const grpc::Status status = client_.measurements().ListMeasurements(Context().get(), request, &response);
    if (!status.ok()) return ErrorReply(status);
    for (auto& record : *response.mutable_records()) {
      if (MatchesLocal(record, program, station)) *answer.add_records() = std::move(record);
    }
    answer.set_next_page_token(response.next_page_token());
    if (response.next_page_token().empty() || answer.records_size() >= page_size) break;
    request.set_page_token(response.next_page_token());
  }
  return JsonReply(answer);
}

Reply JsonApi::Measurement(const Query& query, const std::string& result_id) {
  rivet::v1::GetMeasurementRequest request;
  request.set_result_id(result_id);
  request.set_include_points(query.Flag("points"));
  rivet::v1::MeasurementRecord response;
  return Answer(client_.measurements().GetMeasurement(Context().get(), request, &response), response);
}

Reply JsonApi::Overlay(const Query& /*query*/, const std::string& result_id) {
  rivet::v1::GetOverlayRequest request;
  request.set_result_id(result_id);
  rivet::v1::GetOverlayResponse response;
  // An overlay is a re-analysis of the archived frame: seconds of work on a loaded server.
  const grpc::Status status = client_.measurements().GetOverlay(Context(120.0).get(), request, &response);
  if (!status.ok()) return ErrorReply(status);
  return Reply{200, "image/png", response.overlay_png(), {}};
}

Reply JsonApi::ControlChart(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetControlChartRequest request;
  request.set_part_number(query.Text("part"));
  request.set_rivet_id(query.Text("rivet"));
  request.set_device_id(query.Text("device"));
  if (request.device_id().empty() && (request.part_number().empty() || request.rivet_id().empty())) {
    throw BadRequest(
        "a control chart is of a rivet position (part=P&rivet=R) or of a device (device=D; with checks=true "
        "its "
        "interim checks)");
  }
  if (auto from = query.Time("from")) *request.mutable_created_from() = *from;
  if (auto to = query.Time("to", true)) *request.mutable_created_to() = *to;
  if (auto baseline = query.Integer("baseline", 2, 10000)) request.set_baseline_count(*baseline);
  if (auto centre = query.Number("frozen_centre_um")) request.set_frozen_centre_um(*centre);
  if (auto sigma = query.Number("frozen_sigma_um")) request.set_frozen_sigma_um(*sigma);
  request.set_interim_checks(query.Flag("checks"));
  if (query.Has("rules")) ParseRules(query.Text("rules"), request.mutable_rules());
  rivet::v1::ControlChart response;
  return Answer(client_.statistics().GetControlChart(Context().get(), request, &response), response);
}

Reply JsonApi::GaugeStudy(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetGaugeStudyRequest request;
  request.set_study_id(Required(query, "study", "GRR-2026-07-RH1"));
  if (auto width = query.Number("tolerance_width_um")) request.set_tolerance_width_um(*width);
  if (auto alpha = query.Number("interaction_pool_alpha")) request.set_interaction_pool_alpha(*alpha);
  if (auto multiplier = query.Number("study_variation_multiplier"))
    request.set_study_variation_multiplier(*multiplier);
  if (auto level = query.Number("confidence_level")) request.set_confidence_level(*level);
  rivet::v1::GaugeStudy response;
  return Answer(client_.statistics().GetGaugeStudy(Context().get(), request, &response), response);
}

Reply JsonApi::Type1Study(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetType1StudyRequest request;
  request.set_study_id(Required(query, "study", "T1-3"));
  const auto reference = query.Number("reference_um");
  if (!reference)
    throw BadRequest(
        "query parameter 'reference_um' is required: the reference rivet's certified height, um");
  request.set_reference_um(*reference);
  if (auto width = query.Number("tolerance_width_um")) request.set_tolerance_width_um(*width);
  if (auto percent = query.Number("percent_of_tolerance")) request.set_percent_of_tolerance(*percent);
  if (auto multiplier = query.Number("sigma_multiplier")) request.set_sigma_multiplier(*multiplier);
  if (auto resolution = query.Number("resolution_um")) request.set_resolution_um(*resolution);
  if (auto percent = query.Number("max_resolution_percent")) request.set_max_resolution_percent(*percent);
  rivet::v1::Type1Study response;
  return Answer(client_.statistics().GetType1Study(Context().get(), request, &response), response);
}

Reply JsonApi::Calibrations(const Query& query, const std::string& /*id*/) {
  rivet::v1::ListCalibrationsRequest request;
  request.set_device_id(query.Text("device"));
  rivet::v1::ListCalibrationsResponse response;
  return Answer(client_.calibrations().ListCalibrations(Context().get(), request, &response), response);
}

Reply JsonApi::Calibration(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetCalibrationRequest request;
  request.set_device_id(Required(query, "device", "RH-0001"));
  request.set_version(query.Integer("version", 1, 1000000).value_or(0));
  rivet::v1::CalibrationRecord response;
  return Answer(client_.calibrations().GetCalibration(Context().get(), request, &response), response);
}

// {"devices": [{"deviceId", "calibrations": [CalibrationRecord without calibrationJson],
// "checkStatus": DeviceCheckStatus}]}, by device id.
Reply JsonApi::Devices(const Query& /*query*/, const std::string& /*id*/) {
  rivet::v1::ListCalibrationsResponse calibrations;
  grpc::Status status = client_.calibrations().ListCalibrations(Context().get(), {}, &calibrations);
  if (!status.ok()) return ErrorReply(status);
  std::map<std::string, nlohmann::json> devices;
  for (rivet::v1::CalibrationRecord& record : *calibrations.mutable_calibrations()) {
    record.clear_calibration_json();  // the whole model: GET /api/v1/calibration has it
    nlohmann::json& device = devices[record.device_id()];
    device["deviceId"] = record.device_id();
    device["calibrations"].push_back(nlohmann::json::parse(ToJson(record)));
  }
  nlohmann::json body = {{"devices", nlohmann::json::array()}};
  for (auto& [device_id, device] : devices) {
    rivet::v1::GetDeviceCheckStatusRequest request;
    request.set_device_id(device_id);
    rivet::v1::DeviceCheckStatus check;
    status = client_.device_checks().GetDeviceCheckStatus(Context().get(), request, &check);
    if (!status.ok()) return ErrorReply(status);
    device["checkStatus"] = nlohmann::json::parse(ToJson(check));
    body["devices"].push_back(std::move(device));
  }
  return Reply{200, "application/json", body.dump(), {}};
}

Reply JsonApi::DeviceCheck(const Query& query, const std::string& /*id*/) {
  rivet::v1::GetDeviceCheckStatusRequest request;
  request.set_device_id(Required(query, "device", "RH-0001"));
  rivet::v1::DeviceCheckStatus response;
  return Answer(client_.device_checks().GetDeviceCheckStatus(Context().get(), request, &response), response);
}

}  // namespace rivet::web
