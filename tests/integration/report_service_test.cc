// rivetctl report against the real rivetd, as a quality engineer runs it: a simulated head is
// calibrated and measures four rivets of one part, each with its position on the part, through
// the client library; `rivetctl report` writes the page, and headless Chromium must show what
// the server stored: four rivets with their verdicts on the map and the run chart, the four
// worst rivets with their overlays (rivetd --archive-images), the device's control chart, the one
// calibration version.
#include <gtest/gtest.h>
#include <unistd.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <map>

#include "api/conversion.h"
#include "clients/cli/client.h"
#include "clients/report/page_probe.h"
#include "core/sim/calibration_set.h"
#include "tests/integration/chromium.h"
#include "tests/integration/server_process.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

using report::AttrOf;
using report::FieldText;
using report::SvgOf;
using report::TableOf;
using report::Tags;

// Names no other run against the same server uses (RIVET_TEST_ADDRESS: a shared server).
std::string Unique(const std::string& stem) {
  static const std::string run =
      std::to_string(::getpid()) + "-" +
      std::to_string(std::chrono::system_clock::now().time_since_epoch().count() % 1000000007);
  return stem + "-" + run;
}

const std::string& Part() {
  static const std::string part = Unique("P-REPORT");
  return part;
}

const std::string& Device() {
  static const std::string device = Unique("SIM-REPORT");
  return device;
}

struct PlannedRivet {
  const char* rivet_id;
  const char* preset;
  double x_mm, y_mm;
};

// Two passing heights, one far proud (FAIL), one sunk within tolerance.
constexpr PlannedRivet kRivets[] = {
    {"R01", "flush", 100.0, 50.0},
    {"R02", "nominal", 250.0, 50.0},
    {"R03", "proud_150", 100.0, 150.0},
    {"R04", "sunk_60", 250.0, 150.0},
};

std::string Name(rivet::v1::MeasurementResult::Verdict verdict) {
  return rivet::v1::MeasurementResult::Verdict_Name(verdict);
}

std::string Tail(const std::string& text) {
  return text.size() > 2000 ? text.substr(text.size() - 2000) : text;
}

void Calibrate(client::RivetClient& client) {
  const CalibrationFrames frames = RenderCalibrationFrames(sim::CalibrationSetSpec());
  rivet::v1::CalibrateRequest request;
  request.set_device_id(Device());
  request.set_pillars_image(std::string(frames.pillars_png.begin(), frames.pillars_png.end()));
  request.set_flat_image(std::string(frames.flat_png.begin(), frames.flat_png.end()));
  api::ToProto(frames.target, request.mutable_target());
  request.set_activate(true);
  rivet::v1::CalibrationRecord record;
  const grpc::Status status = client.calibrations().Calibrate(client.NewContext().get(), request, &record);
  ASSERT_TRUE(status.ok()) << status.error_message();
  ASSERT_EQ(record.version(), 1);
}

// Measures the planned rivets; returns each rivet's verdict as the server stored it.
std::map<std::string, std::string> MeasureRivets(client::RivetClient& client) {
  std::map<std::string, std::string> verdicts;
  for (const PlannedRivet& rivet : kRivets) {
    rivet::v1::MeasureRequest request;
    auto& context = *request.mutable_context();
    context.set_aircraft_serial(Unique("MSN"));
    context.set_part_number(Part());
    context.set_rivet_id(rivet.rivet_id);
    context.set_device_id(Device());
    context.set_request_id(Unique(std::string("report-test-") + rivet.rivet_id));
    context.set_part_x_mm(rivet.x_mm);
    context.set_part_y_mm(rivet.y_mm);
    const std::vector<std::uint8_t> frame = RenderPresetPng(rivet.preset);
    request.set_image(std::string(frame.begin(), frame.end()));
    request.mutable_options()->set_tolerance_um(100.0);
    request.set_simulated(true);
    rivet::v1::MeasureResponse response;
    const grpc::Status status = client.measurements().Measure(client.NewContext().get(), request, &response);
    EXPECT_TRUE(status.ok()) << rivet.rivet_id << ": " << status.error_message();
    verdicts[rivet.rivet_id] = Name(response.record().result().verdict());
  }
  return verdicts;
}

TEST(ReportAgainstRivetd, MeasuredRivetsRenderInChromium) {
  const std::filesystem::path chromium = FindChromium();
  ASSERT_FALSE(chromium.empty()) << "chromium is not on PATH: run `make deps` (docker/packages.txt lists it)";
  ServerProcess server({"--archive-images"});
  client::ClientOptions options;
  options.address = server.address();
  options.timeout_s = 120.0;  // a measurement or an overlay is seconds of work on a shared machine
  client::RivetClient client(options);
  ASSERT_NO_FATAL_FAILURE(Calibrate(client));
  const std::map<std::string, std::string> verdicts = MeasureRivets(client);
  ASSERT_EQ(verdicts.at("R03"), "FAIL");  // 150 um proud against +-100 um
  ASSERT_EQ(verdicts.at("R01"), "PASS");

  TempDir dir;
  const std::filesystem::path out = dir.path() / "report";
  const CommandResult run = RunCommand({(BinaryDir() / "rivetctl").string(), "--address", server.address(),
                                        "--timeout", "120", "report", Part(), "-o", out.string()},
                                       false);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output, (out / "index.html").string() + "\n");
  EXPECT_TRUE(std::filesystem::exists(out / "report.json"));

  HeadlessChromium browser(chromium);
  const BrowserRun dump = browser.DumpDom(out / "index.html");
  ASSERT_FALSE(dump.timed_out) << Tail(dump.log);
  ASSERT_EQ(dump.exit_code, 0) << Tail(dump.log);
  const std::string& dom = dump.stdout_text;
  EXPECT_EQ(FieldText(dom, "rivets_measured"), "4");
  EXPECT_EQ(FieldText(dom, "measurements"), "4");

  std::map<std::string, int> expected_by_verdict;
  for (const auto& [rivet_id, verdict] : verdicts) ++expected_by_verdict[verdict];
  // The map: each rivet's marker with its stored verdict.
  const std::vector<std::string> markers = Tags(SvgOf(dom, "part-map"), "<circle class=\"marker\"");
  ASSERT_EQ(markers.size(), 4u) << Tail(dom);
  for (const std::string& marker : markers) {
    EXPECT_EQ(AttrOf(marker, "data-status"), verdicts.at(AttrOf(marker, "data-rivet-id")));
  }
  // The run chart: one point per measurement with a head, by verdict.
  std::map<std::string, int> points_by_verdict;
  for (const std::string& point : Tags(SvgOf(dom, "run-chart"), "<circle class=\"point\"")) {
    ++points_by_verdict[AttrOf(point, "data-verdict")];
  }
  EXPECT_EQ(points_by_verdict, expected_by_verdict);
  // The histogram counts every rivet with a head, in a bin or beyond the axis.
  int binned = 0;
  for (const std::string& bar : Tags(SvgOf(dom, "histogram"), "<rect class=\"bin\"")) {
    binned += std::stoi(AttrOf(bar, "data-count"));
  }
  binned += std::stoi(AttrOf(Tags(SvgOf(dom, "histogram"), "<g class=\"underflow\"").at(0), "data-count"));
  binned += std::stoi(AttrOf(Tags(SvgOf(dom, "histogram"), "<g class=\"overflow\"").at(0), "data-count"));
  EXPECT_EQ(binned, 4);
  // Worst rivets, worst (the proud one) first, each with its archived overlay.
  const std::string worst = TableOf(dom, "worst-rivets");
  const std::vector<std::string> rows = Tags(worst, "<tr class=\"rivet\"");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(AttrOf(rows[0], "data-verdict"), "FAIL");
  // An external server (RIVET_TEST_ADDRESS) may not archive frames: then placeholders.
  const std::size_t thumbnails = Tags(worst, "<img class=\"thumbnail\"").size();
  EXPECT_EQ(thumbnails + Tags(worst, "<div class=\"thumbnail missing\"").size(), 4u);
  if (!server.external()) {
    EXPECT_EQ(thumbnails, 4u);
  }
  // The device's control chart on this part: its four results, with the server's limits. Each
  // rivet is on one aircraft only, so no rivet position is charted.
  const std::vector<std::string> charts =
      report::Elements(dom, "<figure class=\"control-chart\"", "</figure>");
  ASSERT_EQ(charts.size(), 1u) << Tail(dom);
  EXPECT_EQ(AttrOf(charts[0], "data-series"), "device " + Device());
  EXPECT_EQ(Tags(charts[0], "<circle class=\"chart-point\"").size(), 4u);
  EXPECT_EQ(Tags(charts[0], "<line class=\"control-limit\"").size(), 2u);
  // The one calibration version, with its record.
  const std::string calibrations = TableOf(dom, "calibrations");
  const std::vector<std::string> versions = Tags(calibrations, "<tr class=\"calibration\"");
  ASSERT_EQ(versions.size(), 1u);
  EXPECT_EQ(AttrOf(versions[0], "data-key"), Device() + " v1");
  EXPECT_EQ(calibrations.find("record not available"), std::string::npos);

  const std::filesystem::path png = BinaryDir().parent_path() / "report-server-screenshot.png";
  std::filesystem::remove(png);
  const BrowserRun shot = browser.Screenshot(out / "index.html", png, 1280, 2400);
  ASSERT_EQ(shot.exit_code, 0) << Tail(shot.log);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty());
  cv::Scalar mean, spread;
  cv::meanStdDev(picture, mean, spread);
  EXPECT_GT(spread[0] + spread[1] + spread[2], 30.0);
  std::printf("screenshot: %s\n", png.c_str());
}

}  // namespace
}  // namespace rivet::testing
