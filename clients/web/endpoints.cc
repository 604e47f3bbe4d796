// The JSON API's one table of endpoints, and the router that serves exactly it.
#include <sstream>
#include <utility>

#include "clients/web/json_api.h"
#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/device_check.pb.h"
#include "rivet/v1/measurement_service.pb.h"
#include "rivet/v1/quality.pb.h"
#include "rivet/v1/statistics.pb.h"

namespace rivet::web {
namespace {

using T = ParameterType;

Parameter Text(const char* name) { return {name, T::kText, false}; }
Parameter Needed(const char* name, T type = T::kText) { return {name, type, true}; }
Parameter Number(const char* name) { return {name, T::kNumber, false}; }
Parameter Integer(const char* name) { return {name, T::kInteger, false}; }
Parameter Flag(const char* name) { return {name, T::kFlag, false}; }
Parameter Time(const char* name) { return {name, T::kTime, false}; }

constexpr const char* kHealthSchema =
    R"({"type": "object", "properties": {"status": {"type": "string", "enum": ["SERVING", "NOT_SERVING", )"
    R"("UNKNOWN", "SERVICE_UNKNOWN"]}, "rivetd": {"type": "string", "description": "rivetd's address"}}})";
constexpr const char* kDevicesSchema =
    R"({"type": "object", "properties": {"devices": {"type": "array", "items": {"type": "object", )"
    R"("properties": {"deviceId": {"type": "string"}, "calibrations": {"type": "array", "items": )"
    R"({"$ref": "#/components/schemas/rivet.v1.CalibrationRecord"}, "description": "without calibrationJson"}, )"
    R"("checkStatus": {"$ref": "#/components/schemas/rivet.v1.DeviceCheckStatus"}}}}}})";
constexpr const char* kOpenApiSchema = R"({"type": "object", "description": "this document, OpenAPI 3.0"})";

// Splits "/a/b" into {"a", "b"}.
std::vector<std::string> Segments(const std::string& path) {
  std::vector<std::string> segments;
  std::stringstream in(path.substr(path.empty() ? 0 : 1));
  for (std::string segment; std::getline(in, segment, '/');) segments.push_back(segment);
  if (!path.empty() && path.back() == '/') segments.emplace_back();
  return segments;
}

// Whether `path` is the endpoint's, and then its {id}.
bool PathMatches(const std::string& pattern, const std::string& path, std::string& id) {
  const std::vector<std::string> want = Segments(pattern), have = Segments(path);
  if (want.size() != have.size()) return false;
  for (std::size_t i = 0; i < want.size(); ++i) {
    if (want[i] == "{id}" && !have[i].empty()) {
      id = have[i];
    } else if (want[i] != have[i]) {
      return false;
    }
  }
  return true;
}

std::vector<std::string> Names(const std::vector<Parameter>& parameters) {
  std::vector<std::string> names;
  names.reserve(parameters.size());
  for (const Parameter& parameter : parameters) names.push_back(parameter.name);
  return names;
}

std::string EndpointList() {
  std::string list;
  for (const Endpoint& endpoint : JsonApi::Endpoints())
    list += (list.empty() ? "" : ", ") + endpoint.method + " " + endpoint.path;
  return list;
}

}  // namespace

// NOLINTNEXTLINE(readability-function-size): the endpoints' table, one entry an endpoint: data, not stages
const std::vector<Endpoint>& JsonApi::Endpoints() {
  using rivet::v1::CalibrationRecord;
  static const std::vector<Endpoint> kEndpoints = {
      {"GET",
       "/healthz",
       "rivetd's health as rivetweb sees it (503 when not serving)",
       {},
       false,
       200,
       "application/json",
       nullptr,
       kHealthSchema,
       &JsonApi::Health},
      {"GET",
       "/api/openapi.json",
       "this description of the JSON API",
       {},
       false,
       200,
       "application/json",
       nullptr,
       kOpenApiSchema,
       &JsonApi::OpenApi},
      {"GET",
       "/api/v1/server",
       "GetServerInfo: rivetd's version, and whom it takes the browser for (callerIdentity, through "
       "rivetweb: callerGateway) with the role it gives them",
       {},
       false,
       200,
       "application/json",
       rivet::v1::ServerInfo::descriptor(),
       "",
       &JsonApi::Server},
      {"GET",
       "/api/v1/parts",
       "ListParts",
       {},
       false,
       200,
       "application/json",
       rivet::v1::ListPartsResponse::descriptor(),
       "",
       &JsonApi::Parts},
      {"GET",
       "/api/v1/statistics",
       "GetPartStatistics",
       {Needed("part"), Text("serial"), Text("device"), Integer("calibration_version"), Time("from"),
        Time("to"), Number("tolerance_um"), Integer("bins"), Integer("worst"), Number("confidence_level")},
       false,
       200,
       "application/json",
       rivet::v1::PartStatistics::descriptor(),
       "",
       &JsonApi::Statistics},
      {"GET",
       "/api/v1/measurements",
       "ListMeasurements; program and station are filtered by rivetweb (a page may hold fewer records)",
       {Text("part"), Text("serial"), Text("rivet"), Text("device"), Integer("calibration_version"),
        Text("verdict"), Time("from"), Time("to"), Text("program"), Text("station"), Integer("page_size"),
        Text("page_token"), Flag("points")},
       false,
       200,
       "application/json",
       rivet::v1::ListMeasurementsResponse::descriptor(),
       "",
       &JsonApi::Measurements},
      {"POST",
       "/api/v1/measurements",
       "Measure (the operator role): the frame's PNG as the body; 201 stored (Location: the result), 200 a "
       "replayed request_id",
       {Text("part"),
        Text("serial"),
        Text("rivet"),
        Text("device"),
        Text("program"),
        Text("station"),
        Text("operator_id"),
        Text("request_id"),
        Number("part_x_mm"),
        Number("part_y_mm"),
        Text("study"),
        Text("appraiser"),
        Integer("trial"),
        Number("tolerance_um"),
        Text("method"),
        Text("decision_rule"),
        Integer("calibration_version"),
        Flag("return_overlay"),
        Flag("measure_unverified"),
        Flag("simulated")},
       true,
       201,
       "application/json",
       rivet::v1::MeasureResponse::descriptor(),
       "",
       &JsonApi::Measure},
      {"GET",
       "/api/v1/measurements/{id}",
       "GetMeasurement",
       {Flag("points")},
       false,
       200,
       "application/json",
       rivet::v1::MeasurementRecord::descriptor(),
       "",
       &JsonApi::Measurement},
      {"GET",
       "/api/v1/measurements/{id}/overlay.png",
       "GetOverlay: the overlay re-analysed from the archived frame",
       {},
       false,
       200,
       "image/png",
       nullptr,
       R"({"type": "string", "format": "binary"})",
       &JsonApi::Overlay},
      {"GET",
       "/api/v1/control-chart",
       "GetControlChart of a rivet position (part, rivet) or a device",
       {Text("part"), Text("rivet"), Text("device"), Time("from"), Time("to"), Integer("baseline"),
        Flag("checks"), Text("rules"), Number("frozen_centre_um"), Number("frozen_sigma_um")},
       false,
       200,
       "application/json",
       rivet::v1::ControlChart::descriptor(),
       "",
       &JsonApi::ControlChart},
      {"GET",
       "/api/v1/gauge-study",
       "GetGaugeStudy",
       {Needed("study"), Number("tolerance_width_um"), Number("interaction_pool_alpha"),
        Number("study_variation_multiplier"), Number("confidence_level")},
       false,
       200,
       "application/json",
       rivet::v1::GaugeStudy::descriptor(),
       "",
       &JsonApi::GaugeStudy},
      {"GET",
       "/api/v1/type1-study",
       "GetType1Study",
       {Needed("study"), Needed("reference_um", T::kNumber), Number("tolerance_width_um"),
        Number("percent_of_tolerance"), Number("sigma_multiplier"), Number("resolution_um"),
        Number("max_resolution_percent")},
       false,
       200,
       "application/json",
       rivet::v1::Type1Study::descriptor(),
       "",
       &JsonApi::Type1Study},
      {"GET",
       "/api/v1/calibrations",
       "ListCalibrations",
       {Text("device")},
       false,
       200,
       "application/json",
       rivet::v1::ListCalibrationsResponse::descriptor(),
       "",
       &JsonApi::Calibrations},
      {"GET",
       "/api/v1/calibration",
       "GetCalibration (version unset: the active one)",
       {Needed("device"), Integer("version")},
       false,
       200,
       "application/json",
       CalibrationRecord::descriptor(),
       "",
       &JsonApi::Calibration},
      {"GET",
       "/api/v1/devices",
       "every device with calibrations: its versions and interim-check status",
       {},
       false,
       200,
       "application/json",
       nullptr,
       kDevicesSchema,
       &JsonApi::Devices},
      {"GET",
       "/api/v1/device-check",
       "GetDeviceCheckStatus",
       {Needed("device")},
       false,
       200,
       "application/json",
       rivet::v1::DeviceCheckStatus::descriptor(),
       "",
       &JsonApi::DeviceCheck},
  };
  return kEndpoints;
}

Reply JsonApi::Route(const std::string& method, const std::string& path, const Params& params,
                     const std::string& content_type) {
  std::string methods;  // of the endpoints at `path`
  for (const Endpoint& endpoint : Endpoints()) {
    std::string id;
    if (!PathMatches(endpoint.path, path, id)) continue;
    if (endpoint.method != method) {
      methods += (methods.empty() ? "" : " and ") + endpoint.method;
      continue;
    }
    // Before the query: cpp-httplib has read a form body's fields into the parameters.
    if (endpoint.png_body && !IsPng(content_type)) return NotPngReply(content_type);
    return (this->*endpoint.handler)(Query(params, Names(endpoint.parameters)), id);
  }
  if (!methods.empty())
    return ErrorReply(405, "METHOD_NOT_ALLOWED",
                      method + " " + path + ": this endpoint takes " + methods + " only");
  if (method != "GET") {
    return ErrorReply(
        405, "METHOD_NOT_ALLOWED",
        method + " " + path + ": rivetweb reads with GET and measures with POST /api/v1/measurements");
  }
  return ErrorReply(404, "NOT_FOUND",
                    "no endpoint " + path + "; the endpoints are " + EndpointList() +
                        " (GET /api/openapi.json describes them; README.md, rivetweb)");
}

Reply JsonApi::Get(const std::string& path, const Params& params) {
  return Dispatch("GET", path, params, "", nullptr);
}

Reply JsonApi::Post(const std::string& path, const Params& params, const std::string& content_type,
                    const std::string& body) {
  return Dispatch("POST", path, params, content_type, &body);
}

Reply JsonApi::Dispatch(const std::string& method, const std::string& path, const Params& params,
                        const std::string& content_type, const std::string* body) {
  body_ = body;
  try {
    return Route(method, path, params, content_type);
  } catch (const BadRequest& error) {
    return ErrorReply(400, "INVALID_ARGUMENT", error.what());
  } catch (const std::exception& error) {
    return ErrorReply(500, "INTERNAL", std::string("rivetweb failed: ") + error.what());
  }
}

}  // namespace rivet::web
