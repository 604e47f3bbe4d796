#include "server/metrics.h"

#include <arpa/inet.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

#include <charconv>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <unordered_set>

#include "server/admission.h"
#include "server/version.h"

namespace rivet::server {
namespace {

// Buckets, s: a call spans 1 ms (a read) to tens of seconds (Calibrate on a loaded host); a core
// stage 1 ms to a second; a database write 0.1 ms to a second (WAL, synchronous=NORMAL).
const prometheus::Histogram::BucketBoundaries kCallBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1,
                                                              0.25,  0.5,    1,     2.5,  5,     10,   30};
const prometheus::Histogram::BucketBoundaries kStageBuckets = {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05,
                                                               0.1,   0.25,   0.5,   1,    2.5};
const prometheus::Histogram::BucketBoundaries kWriteBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005,
                                                               0.01,   0.025,   0.05,   0.1,   0.25,   1};

constexpr char kOtherLabel[] = "other";

// The first `max_values` distinct values of a label keep their name; later ones become "other",
// so that no caller can grow the number of series without bound.
class BoundedLabel {
 public:
  explicit BoundedLabel(std::size_t max_values) : max_values_(max_values) {}

  std::string operator()(std::string_view value) {
    const std::lock_guard lock(mutex_);
    std::string text(value);
    if (seen_.count(text) != 0) return text;
    if (seen_.size() >= max_values_) return kOtherLabel;
    seen_.insert(text);
    return text;
  }

 private:
  const std::size_t max_values_;
  std::mutex mutex_;
  std::unordered_set<std::string> seen_;
};

double Seconds(double ms) { return ms / 1000.0; }

// The admission controller's state, read when scraped (server/admission.h stays free of metrics).
class AdmissionCollectable final : public prometheus::Collectable {
 public:
  explicit AdmissionCollectable(const AdmissionController& admission) : admission_(admission) {}

  std::vector<prometheus::MetricFamily> Collect() const override {
    const AdmissionOptions& options = admission_.options();
    return {
        Gauge("rivet_admission_in_flight",
              "Frame calls (Measure, Capture, Calibrate, GetOverlay) running now", admission_.in_flight()),
        Gauge("rivet_admission_queued", "Frame calls waiting for a slot now", admission_.queued()),
        Gauge("rivet_admission_max_in_flight", "Frame calls run at once at most (--threads)",
              options.max_in_flight),
        Gauge("rivet_admission_max_queued", "Frame calls that may wait at most (--queue)",
              options.max_queued)};
  }

 private:
  static prometheus::MetricFamily Gauge(const char* name, const char* help, double value) {
    prometheus::MetricFamily family;
    family.name = name;
    family.help = help;
    family.type = prometheus::MetricType::Gauge;
    prometheus::ClientMetric metric;
    metric.gauge.value = value;
    family.metric.push_back(metric);
    return family;
  }

  const AdmissionController& admission_;
};

}  // namespace

std::string CheckMetricsListen(const std::string& address) {
  if (address.empty()) return {};
  const std::string example = "; give an IP address and a port, e.g. 127.0.0.1:9464 or [::1]:9464";
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return "--metrics-listen '" + address + "' must be HOST:PORT with an explicit host" + example;
  }
  std::string host = address.substr(0, colon);
  const std::string port_text = address.substr(colon + 1);
  int port = 0;
  const auto [end, error] = std::from_chars(port_text.data(), port_text.data() + port_text.size(), port);
  if (error != std::errc() || end != port_text.data() + port_text.size() || port < 1 || port > 65535) {
    return "--metrics-listen '" + address + "': the port '" + port_text +
           "' must be a number from 1 to 65535";
  }
  // civetweb binds IP address literals only; a name would be taken for something else.
  unsigned char bytes[16];
  const bool ipv6 = host.size() > 2 && host.front() == '[' && host.back() == ']';
  if (ipv6) host = host.substr(1, host.size() - 2);
  if (inet_pton(ipv6 ? AF_INET6 : AF_INET, host.c_str(), bytes) != 1) {
    return "--metrics-listen '" + address + "': '" + host +
           "' is not an IPv4 address or a bracketed IPv6 address" + example;
  }
  return {};
}

const char* StatusCodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const auto index = static_cast<std::size_t>(code);
  return index < std::size(kNames) ? kNames[index] : "UNKNOWN";
}

struct ServerMetrics::Impl {
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  prometheus::Family<prometheus::Counter>& calls =
      prometheus::BuildCounter()
          .Name("grpc_server_handled_total")
          .Help("Calls completed, by service, method and status code")
          .Register(*registry);
  prometheus::Family<prometheus::Histogram>& call_seconds =
      prometheus::BuildHistogram()
          .Name("grpc_server_handling_seconds")
          .Help("Time from a call's start to its status, by service, method and status code (s)")
          .Register(*registry);
  prometheus::Family<prometheus::Histogram>& stage_seconds =
      prometheus::BuildHistogram()
          .Name("rivet_analysis_stage_seconds")
          .Help("Time of each stage of one frame's analysis: decode (server), then the core's stages (s)")
          .Register(*registry);
  prometheus::Family<prometheus::Counter>& frames =
      prometheus::BuildCounter()
          .Name("rivet_frames_measured_total")
          .Help("Frames the core measured, by device and verdict")
          .Register(*registry);
  prometheus::Family<prometheus::Gauge>& pattern_offset =
      prometheus::BuildGauge()
          .Name("rivet_pattern_offset_across_px")
          .Help(
              "Last fitted pattern offset across the projector azimuth against the calibration flat, by "
              "device "
              "and projector (px): the drift indicator to trend")
          .Register(*registry);
  prometheus::Family<prometheus::Gauge>& pattern_offset_time =
      prometheus::BuildGauge()
          .Name("rivet_pattern_offset_timestamp_seconds")
          .Help("When rivet_pattern_offset_across_px was last set, by device and projector (Unix time, s)")
          .Register(*registry);
  prometheus::Family<prometheus::Histogram>& write_seconds =
      prometheus::BuildHistogram()
          .Name("rivet_database_write_seconds")
          .Help("Time of one database write transaction, by operation (s)")
          .Register(*registry);
  BoundedLabel methods{kMaxMethodLabels};
  BoundedLabel devices{kMaxDeviceLabels};
  std::shared_ptr<AdmissionCollectable> admission;
  std::unique_ptr<prometheus::Exposer> exposer;
};

ServerMetrics::ServerMetrics() : impl_(std::make_unique<Impl>()) {
  prometheus::BuildGauge()
      .Name("rivet_build_info")
      .Help("The running software's version (value 1)")
      .Register(*impl_->registry)
      .Add({{"version", kSoftwareVersion}})
      .Set(1);
}

ServerMetrics::~ServerMetrics() = default;

void ServerMetrics::ObserveCall(std::string_view method, grpc::StatusCode code, double seconds) {
  // "/package.Service/Method" -> service and method labels, bounded together.
  const std::string bounded = impl_->methods(method);
  std::string service = bounded, name = bounded;
  if (const std::size_t slash = bounded.rfind('/'); slash != std::string::npos && slash > 0) {
    service = bounded.substr(bounded.front() == '/' ? 1 : 0, slash - (bounded.front() == '/' ? 1 : 0));
    name = bounded.substr(slash + 1);
  }
  const prometheus::Labels labels = {
      {"grpc_service", service}, {"grpc_method", name}, {"grpc_code", StatusCodeName(code)}};
  impl_->calls.Add(labels).Increment();
  impl_->call_seconds.Add(labels, kCallBuckets).Observe(seconds);
}

void ServerMetrics::ObserveDecode(double seconds) {
  impl_->stage_seconds.Add({{"stage", "decode"}}, kStageBuckets).Observe(seconds);
}

void ServerMetrics::ObserveMeasurement(const std::string& device_id, const core::MeasurementResult& result) {
  const core::StageTimes& times = result.times;
  for (const auto& [stage, ms] : {std::pair{"channels", times.channels_ms},
                                  {"crossings", times.crossings_ms},
                                  {"grid", times.grid_ms},
                                  {"heights", times.heights_ms},
                                  {"core_total", times.total_ms}}) {
    impl_->stage_seconds.Add({{"stage", stage}}, kStageBuckets).Observe(Seconds(ms));
  }
  const std::string device = impl_->devices(device_id);
  impl_->frames.Add({{"device", device}, {"verdict", core::VerdictName(result.verdict)}}).Increment();
  const double now_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  for (const core::ProjectorOutcome* projector : {&result.red, &result.blue}) {
    if (!projector->lattice_fitted) continue;
    const prometheus::Labels labels = {{"device", device},
                                       {"projector", projector == &result.red ? "red" : "blue"}};
    impl_->pattern_offset.Add(labels).Set(projector->pattern_offset_across_px);
    impl_->pattern_offset_time.Add(labels).Set(now_s);
  }
}

void ServerMetrics::ObserveDatabaseWrite(const char* operation, double seconds) {
  impl_->write_seconds.Add({{"operation", operation}}, kWriteBuckets).Observe(seconds);
}

void ServerMetrics::WatchAdmission(const AdmissionController& admission) {
  impl_->admission = std::make_shared<AdmissionCollectable>(admission);
  if (impl_->exposer) impl_->exposer->RegisterCollectable(impl_->admission);
}

void ServerMetrics::Serve(const std::string& address) {
  if (const std::string problem = CheckMetricsListen(address); !problem.empty()) {
    throw std::runtime_error(problem);
  }
  try {
    impl_->exposer = std::make_unique<prometheus::Exposer>(address, 2);
  } catch (const std::exception& error) {
    throw std::runtime_error("cannot serve metrics on --metrics-listen '" + address +
                             "' (address in use, or not an address of this host?): " + error.what());
  }
  impl_->exposer->RegisterCollectable(impl_->registry);
  if (impl_->admission) impl_->exposer->RegisterCollectable(impl_->admission);
}

std::string ServerMetrics::Text() const {
  std::vector<prometheus::MetricFamily> families = impl_->registry->Collect();
  if (impl_->admission) {
    for (prometheus::MetricFamily& family : impl_->admission->Collect())
      families.push_back(std::move(family));
  }
  return prometheus::TextSerializer().Serialize(families);
}

}  // namespace rivet::server
