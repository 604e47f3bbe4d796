#include "server/metrics.h"

#include <gtest/gtest.h>

#include <string>

namespace rivet::server {
namespace {

TEST(CheckMetricsListen, TakesAnIpAddressAndAPortOnly) {
  for (const char* good :
       {"", "127.0.0.1:9464", "[::1]:9464", "0.0.0.0:9464", "10.1.2.3:1", "127.0.0.1:65535"}) {
    EXPECT_EQ(CheckMetricsListen(good), "") << good;
  }
  for (const char* bad : {"9464", ":9464", "127.0.0.1", "127.0.0.1:", "127.0.0.1:0", "127.0.0.1:65536",
                          "127.0.0.1:94x4", "localhost:9464", "::1:9464", "[::1:9464", "300.0.0.1:9464"}) {
    const std::string problem = CheckMetricsListen(bad);
    EXPECT_NE(problem.find("--metrics-listen"), std::string::npos) << bad << ": " << problem;
  }
}

TEST(ServerMetrics, DeviceLabelsAreBoundedWithAnOtherBucket) {
  ServerMetrics metrics;
  core::MeasurementResult result;
  result.verdict = core::Verdict::kPass;
  result.red.lattice_fitted = true;
  result.red.pattern_offset_across_px = 0.25;
  const std::size_t devices = kMaxDeviceLabels + 6;
  for (std::size_t i = 0; i < devices; ++i) metrics.ObserveMeasurement("RH-" + std::to_string(i), result);
  metrics.ObserveMeasurement("RH-0", result);  // seen before: keeps its label
  const std::string text = metrics.Text();
  const auto count = [&](const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("rivet_frames_measured_total{"), kMaxDeviceLabels + 1) << text;
  EXPECT_NE(text.find(R"(rivet_frames_measured_total{device="other",verdict="PASS"} 6)"), std::string::npos);
  EXPECT_NE(text.find(R"(rivet_frames_measured_total{device="RH-0",verdict="PASS"} 2)"), std::string::npos);
  EXPECT_EQ(count("rivet_pattern_offset_across_px{"), kMaxDeviceLabels + 1);
  EXPECT_EQ(text.find(R"(projector="blue")"), std::string::npos) << "blue's lattice was not fitted";
}

TEST(ServerMetrics, CallsAreCountedByServiceMethodAndCodeName) {
  ServerMetrics metrics;
  metrics.ObserveCall("/rivet.v1.MeasurementService/Measure", grpc::StatusCode::RESOURCE_EXHAUSTED, 0.002);
  const std::string text = metrics.Text();
  EXPECT_NE(text.find(R"(grpc_server_handled_total{grpc_code="RESOURCE_EXHAUSTED",grpc_method="Measure",)"
                      R"(grpc_service="rivet.v1.MeasurementService"} 1)"),
            std::string::npos)
      << text;
}

}  // namespace
}  // namespace rivet::server
