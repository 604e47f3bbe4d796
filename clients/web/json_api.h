#pragma once
// rivetweb's JSON over HTTP: each GET endpoint is one (or a few) of rivetd's read RPCs, called
// through the public gRPC API for the request's browser certificate (forwarded: Requester below)
// or, without one, with rivetweb's own identity; the answer written with protobuf's
// JSON mapping (the API's field names in lowerCamelCase, every field present, as rivetctl
// --json). Errors are JSON too: {"error": {"code": HTTP, "status": "NOT_FOUND", "message": ...}}
// with rivetd's message, or rivetweb's saying which query parameter to fix. Independent of the
// HTTP library: the server (main.cc) passes the decoded path and query parameters in.
//
// The endpoints, their parameters and answers are one table, JsonApi::Endpoints() (endpoints.cc):
// /healthz, /api/openapi.json (that table as OpenAPI 3, the messages' schemas from the protos),
// and under /api/v1/ parts, statistics, measurements (GET: ListMeasurements; POST: Measure, the
// frame's PNG as the body), measurements/{id}, measurements/{id}/overlay.png, control-chart,
// gauge-study, type1-study, calibrations, calibration, devices, device-check.
#include <grpcpp/grpcpp.h>

#include <google/protobuf/descriptor.h>
#include <google/protobuf/message.h>

#include <memory>
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "clients/web/query.h"

namespace rivet::web {

struct Reply {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::string location;  // the Location header of a 201; empty: none
};

// Who an HTTP request is for.
struct Requester {
  // The browser certificate's names (browser_identity.h), forwarded with every call to rivetd,
  // whose --policy gives them their role. Empty without one (plain HTTP on loopback, or HTTPS
  // without --tls-client-ca): the calls are rivetweb's own.
  std::vector<std::string> forwarded_names;
};

struct ApiSettings {
  int max_page_size = 1000;  // largest page of measurements a request may ask for
  // Measure for a request without a browser certificate, as rivetweb's own identity at rivetd
  // (--allow-anonymous-measure); otherwise such a request is refused, 403.
  bool allow_anonymous_measure = false;
};

// gRPC status -> HTTP status (as Google's HTTP/JSON APIs map them): INVALID_ARGUMENT,
// FAILED_PRECONDITION, OUT_OF_RANGE 400; UNAUTHENTICATED 401; PERMISSION_DENIED 403;
// NOT_FOUND 404; ALREADY_EXISTS, ABORTED 409; RESOURCE_EXHAUSTED 429; CANCELLED 499;
// UNIMPLEMENTED 501; UNAVAILABLE 503; DEADLINE_EXCEEDED 504; the rest 500.
int HttpStatusOf(grpc::StatusCode code);
// The error object, JSON.
Reply ErrorReply(int http_status, const std::string& status_name, const std::string& message);
Reply ErrorReply(const grpc::Status& status);
// A message with protobuf's JSON mapping (every field written, lowerCamelCase names).
std::string ToJson(const google::protobuf::Message& message);

class JsonApi;

// How a query parameter is read (query.h), as /api/openapi.json describes it.
enum class ParameterType { kText, kNumber, kInteger, kFlag, kTime };
struct Parameter {
  std::string name;
  ParameterType type = ParameterType::kText;
  bool required = false;  // the endpoint refuses a request without it (400)
};

// One endpoint. The router serves exactly the endpoints of JsonApi::Endpoints() and
// /api/openapi.json describes exactly them (openapi.h): one table, so they cannot disagree.
struct Endpoint {
  std::string method;  // "GET" or "POST"
  std::string path;    // "{id}" stands for one path segment, as OpenAPI writes it
  std::string summary;
  std::vector<Parameter> parameters;  // the query parameters it takes; any other is a 400
  bool png_body = false;              // takes a frame's PNG as the body (Content-Type image/png)
  int status = 200;                   // of a success
  std::string content_type = "application/json";
  // The success's message (its proto3 JSON); nullptr: `schema`, a JSON Schema written here.
  const google::protobuf::Descriptor* response = nullptr;
  std::string schema;
  Reply (JsonApi::*handler)(const Query& query, const std::string& id) = nullptr;
};

class JsonApi {
 public:
  // Every endpoint, in the order the router tries them.
  static const std::vector<Endpoint>& Endpoints();

  // One per HTTP request: every call it makes to rivetd carries `requester`'s identity.
  JsonApi(client::RivetClient& client, const ApiSettings& settings, Requester requester);

  // The answer to GET `path` (decoded, without the query) with `params`: 404 JSON for a path
  // that is no endpoint.
  Reply Get(const std::string& path, const Params& params);
  // The answer to POST `path`: Measure at /api/v1/measurements, 405 elsewhere.
  Reply Post(const std::string& path, const Params& params, const std::string& content_type,
             const std::string& body);

 private:
  // A call's context: rivetweb's deadline (at least `min_timeout_s`), and the requester's names.
  std::unique_ptr<grpc::ClientContext> Context(double min_timeout_s = 0.0) const;
  Reply Dispatch(const std::string& method, const std::string& path, const Params& params,
                 const std::string& content_type, const std::string* body);
  Reply Route(const std::string& method, const std::string& path, const Params& params,
              const std::string& content_type);
  // The endpoints' handlers: the query checked against the endpoint's parameters, `id` the
  // path's {id} (empty where it has none).
  Reply Measure(const Query& query, const std::string& id);
  Reply Health(const Query& query, const std::string& id);
  Reply OpenApi(const Query& query, const std::string& id);
  Reply Server(const Query& query, const std::string& id);
  Reply Parts(const Query& query, const std::string& id);
  Reply Statistics(const Query& query, const std::string& id);
  Reply Measurements(const Query& query, const std::string& id);
  Reply Measurement(const Query& query, const std::string& id);
  Reply Overlay(const Query& query, const std::string& id);
  Reply ControlChart(const Query& query, const std::string& id);
  Reply GaugeStudy(const Query& query, const std::string& id);
  Reply Type1Study(const Query& query, const std::string& id);
  Reply Calibrations(const Query& query, const std::string& id);
  Reply Calibration(const Query& query, const std::string& id);
  Reply Devices(const Query& query, const std::string& id);
  Reply DeviceCheck(const Query& query, const std::string& id);

  client::RivetClient& client_;
  const ApiSettings& settings_;
  const Requester requester_;
  const std::string* body_ = nullptr;  // of a POST, while it is answered
};

// Whether a Content-Type is image/png (with or without parameters): the one body Measure takes.
bool IsPng(const std::string& content_type);
// The 415 for a body of another type, saying how to send the frame.
Reply NotPngReply(const std::string& content_type);
// The error object of a 4xx / 5xx that cpp-httplib answered itself, with no body: 413 for a body
// over --max-body-mib (or, whatever its size, a form body: cpp-httplib reads at most 8 KiB of
// one, and a form is not a frame: then the 415), 400 for a request it cannot parse.
Reply HttpErrorReply(int http_status, const std::string& content_type, int max_body_mib);

}  // namespace rivet::web
