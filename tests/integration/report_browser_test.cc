// The part report in a real browser: the synthetic part's page is loaded by headless Chromium,
// whose DOM must hold the charts and tables with the counts of the input (the page parsed as
// intended, nothing dropped or re-nested), and whose screenshot must show them painted. The
// screenshot is kept in the build tree for people: build/<preset>/report-screenshot.png.
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <map>
#include <set>

#include "clients/report/page_probe.h"
#include "clients/report/part_report.h"
#include "clients/report/sample_report.h"
#include "tests/integration/chromium.h"

namespace rivet::testing {
namespace {

using report::AttrOf;
using report::FieldText;
using report::SvgOf;
using report::TableOf;
using report::Tags;

constexpr int kScreenshotWidthPx = 1280;
constexpr int kScreenshotHeightPx = 3600;  // down to the control charts

std::filesystem::path BuildDir() { return BinaryDir().parent_path(); }

std::filesystem::path WritePage(const std::filesystem::path& dir, const std::string& html) {
  std::filesystem::path page = dir / "index.html";
  std::ofstream(page, std::ios::binary) << html;
  return page;
}

const char* Name(rivet::v1::MeasurementResult::Verdict verdict) {
  return rivet::v1::MeasurementResult::Verdict_Name(verdict).c_str();
}

std::string Tail(const std::string& text) {
  return text.size() > 2000 ? text.substr(text.size() - 2000) : text;
}

// Pixels within a few levels of an sRGB colour (#rrggbb).
int CountColour(const cv::Mat& bgr, int rgb) {
  const cv::Scalar colour((rgb & 0xff), (rgb >> 8) & 0xff, (rgb >> 16) & 0xff);
  cv::Mat mask;
  cv::inRange(bgr, colour - cv::Scalar::all(6), colour + cv::Scalar::all(6), mask);
  return cv::countNonZero(mask);
}

class ReportInBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::filesystem::path binary = FindChromium();
    ASSERT_FALSE(binary.empty())
        << "chromium is not on PATH: run `make deps` (docker/packages.txt lists it); "
           "this test needs a real browser and is never skipped";
    browser_ = std::make_unique<HeadlessChromium>(binary);
  }

  TempDir dir_;
  std::unique_ptr<HeadlessChromium> browser_;
};

TEST_F(ReportInBrowser, DomHoldsTheChartsWithTheExpectedCounts) {
  const report::PartReportInput input = report::SamplePartReport();
  const std::filesystem::path page = WritePage(dir_.path(), report::RenderPartReport(input));
  const BrowserRun run = browser_->DumpDom(page);
  ASSERT_FALSE(run.timed_out) << Tail(run.log);
  ASSERT_EQ(run.exit_code, 0) << Tail(run.log);
  const std::string& dom = run.stdout_text;
  ASSERT_NE(dom.find("<svg id=\"histogram\""), std::string::npos) << Tail(dom);

  // Histogram: one bar per bin, in order, with the statistics' counts.
  const auto& histogram = input.statistics.histogram();
  const std::vector<std::string> bars = Tags(SvgOf(dom, "histogram"), "<rect class=\"bin\"");
  ASSERT_EQ(bars.size(), static_cast<std::size_t>(histogram.counts_size()));
  for (int bin = 0; bin < histogram.counts_size(); ++bin) {
    EXPECT_EQ(AttrOf(bars[bin], "data-count"), std::to_string(histogram.counts(bin))) << bin;
  }
  EXPECT_EQ(Tags(SvgOf(dom, "histogram"), "<line class=\"tolerance-limit\"").size(), 2u);

  // Run chart: one point per measurement with a head, by verdict.
  std::map<std::string, int> expected_points, shown_points;
  for (const auto& record : input.measurements) {
    if (report::HasHead(record.result())) ++expected_points[Name(record.result().verdict())];
  }
  for (const std::string& point : Tags(SvgOf(dom, "run-chart"), "<circle class=\"point\"")) {
    ++shown_points[AttrOf(point, "data-verdict")];
  }
  EXPECT_EQ(shown_points, expected_points);
  EXPECT_EQ(shown_points["PASS"] + shown_points["FAIL"] + shown_points["INCONCLUSIVE"], 24);

  // Part map: one marker per positioned rivet, by status, and a legend that agrees.
  std::map<std::string, int> expected_markers, shown_markers, legend;
  for (const auto& rivet : input.statistics.rivets()) {
    if (rivet.has_part_x_mm() && rivet.has_part_y_mm()) ++expected_markers[Name(rivet.verdict())];
  }
  const std::string map = SvgOf(dom, "part-map");
  for (const std::string& marker : Tags(map, "<circle class=\"marker\""))
    ++shown_markers[AttrOf(marker, "data-status")];
  for (const std::string& entry : Tags(map, "<g class=\"legend-entry\"")) {
    legend[AttrOf(entry, "data-status")] = std::stoi(AttrOf(entry, "data-count"));
  }
  EXPECT_EQ(shown_markers, expected_markers);
  EXPECT_EQ(legend, expected_markers);

  // Tables: worst rivets with 3 thumbnails and 2 placeholders; the summary's counts.
  const std::string worst = TableOf(dom, "worst-rivets");
  EXPECT_EQ(Tags(worst, "<tr class=\"rivet\"").size(),
            static_cast<std::size_t>(input.statistics.worst_rivets_size()));
  EXPECT_EQ(Tags(worst, "<img class=\"thumbnail\"").size(), 3u);
  EXPECT_EQ(Tags(worst, "<div class=\"thumbnail missing\"").size(), 2u);
  EXPECT_EQ(FieldText(dom, "rivets_measured"), std::to_string(input.statistics.rivets_measured()));
  EXPECT_EQ(FieldText(dom, "pass"), std::to_string(input.statistics.current().pass()));
  EXPECT_EQ(FieldText(dom, "fail"), std::to_string(input.statistics.current().fail()));
  EXPECT_EQ(Tags(TableOf(dom, "calibrations"), "<tr class=\"calibration\"").size(), 3u);
  EXPECT_EQ(dom.find("<script"), std::string::npos);
}

// The control charts as the browser parsed them: per chart its centre line and limits at the
// server's values, one point per chart point, exactly the points of the rule violations flagged,
// and one violation row per violation. The sample's chart of R0005 must show rules 1 and 2.
TEST_F(ReportInBrowser, ControlChartsShowLimitsCentreLineAndFlaggedPoints) {
  const report::PartReportInput input = report::SamplePartReport();
  ASSERT_EQ(input.control_charts.size(), 3u);  // RH-0001, RH-0002, rivet R0005
  const BrowserRun run = browser_->DumpDom(WritePage(dir_.path(), report::RenderPartReport(input)));
  ASSERT_FALSE(run.timed_out) << Tail(run.log);
  ASSERT_EQ(run.exit_code, 0) << Tail(run.log);
  const std::vector<std::string> figures =
      report::Elements(run.stdout_text, "<figure class=\"control-chart\"", "</figure>");
  ASSERT_EQ(figures.size(), input.control_charts.size()) << Tail(run.stdout_text);
  int flagged_total = 0;
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const report::ControlChartPanel& panel = input.control_charts[i];
    const rivet::v1::ControlChart& chart = panel.chart;
    const std::string& figure = figures[i];
    EXPECT_EQ(AttrOf(figure, "data-series"), panel.series);
    const std::vector<std::string> centre = Tags(figure, "<line class=\"centre-line\"");
    ASSERT_EQ(centre.size(), 1u) << panel.series;
    EXPECT_NEAR(report::NumberAttr(centre[0], "data-um"), chart.centre_um(), 1e-6);
    std::map<std::string, double> limits;
    for (const std::string& limit : Tags(figure, "<line class=\"control-limit\"")) {
      limits[AttrOf(limit, "data-limit")] = report::NumberAttr(limit, "data-um");
    }
    ASSERT_EQ(limits.size(), 2u) << panel.series;
    EXPECT_NEAR(limits["UCL"], chart.ucl_um(), 1e-6);
    EXPECT_NEAR(limits["LCL"], chart.lcl_um(), 1e-6);
    // Points in chart order; flagged exactly when a violation names them.
    std::set<std::string> violating;
    for (const auto& violation : chart.violations())
      violating.insert(violation.result_ids().begin(), violation.result_ids().end());
    const std::vector<std::string> points = Tags(figure, "<circle class=\"chart-point\"");
    ASSERT_EQ(points.size(), static_cast<std::size_t>(chart.points_size())) << panel.series;
    for (int p = 0; p < chart.points_size(); ++p) {
      EXPECT_EQ(AttrOf(points[p], "data-result-id"), chart.points(p).result_id());
      const bool flagged = AttrOf(points[p], "data-flagged") == "true";
      EXPECT_EQ(flagged, violating.count(chart.points(p).result_id()) == 1) << panel.series << " point " << p;
      flagged_total += flagged;
    }
    EXPECT_EQ(Tags(figure, "<tr class=\"violation\"").size(),
              static_cast<std::size_t>(chart.violations_size()));
  }
  // R0005: rule 2 over the last nine points, rule 1 on the last one.
  const std::vector<std::string> rows = Tags(figures[2], "<tr class=\"violation\"");
  std::map<std::string, std::string> points_by_rule;
  for (const std::string& row : rows) points_by_rule[AttrOf(row, "data-rule")] = AttrOf(row, "data-points");
  EXPECT_EQ(points_by_rule, (std::map<std::string, std::string>{{"1", "1"}, {"2", "9"}}));
  EXPECT_EQ(flagged_total, 9);
  const std::vector<std::string> r5 = Tags(figures[2], "<circle class=\"chart-point\"");
  EXPECT_EQ(AttrOf(r5.back(), "data-rules"), "1,2");
}

TEST_F(ReportInBrowser, ScreenshotShowsThePaintedCharts) {
  const report::PartReportInput input = report::SamplePartReport();
  const std::string html = report::RenderPartReport(input);
  const std::filesystem::path page = WritePage(dir_.path(), html);
  const std::filesystem::path png = BuildDir() / "report-screenshot.png";
  std::filesystem::remove(png);
  const BrowserRun run = browser_->Screenshot(page, png, kScreenshotWidthPx, kScreenshotHeightPx);
  ASSERT_FALSE(run.timed_out) << Tail(run.log);
  ASSERT_EQ(run.exit_code, 0) << Tail(run.log);
  // The page beside its picture, for whoever looks at the screenshot.
  std::ofstream(BuildDir() / "report-sample.html", std::ios::binary) << html;

  ASSERT_TRUE(std::filesystem::exists(png)) << Tail(run.log);
  EXPECT_GT(std::filesystem::file_size(png), 20000u);
  const cv::Mat picture = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(picture.empty()) << png << " is not a PNG";
  EXPECT_EQ(picture.cols, kScreenshotWidthPx);
  EXPECT_EQ(picture.rows, kScreenshotHeightPx);
  cv::Scalar mean, spread;
  cv::meanStdDev(picture, mean, spread);
  EXPECT_GT(spread[0] + spread[1] + spread[2], 30.0) << "the screenshot is (nearly) one flat colour";
  // Painted, not just present: the histogram's bars, the FAIL red and the PASS green cover
  // areas of the page (bars, markers, points, badges).
  EXPECT_GT(CountColour(picture, 0x3f6ea6), 2000) << "no histogram bars painted";
  EXPECT_GT(CountColour(picture, 0xc62828), 300) << "no FAIL red painted";
  EXPECT_GT(CountColour(picture, 0x1b7f3b), 1000) << "no PASS green painted";
  // The control charts' limits (dashed purple) and their flagged points (red, above).
  EXPECT_GT(CountColour(picture, 0x8e24aa), 1500) << "no control limits painted";
  std::printf("screenshot: %s\n", png.c_str());
}

// The time limit holds even for a browser that never answers, and takes its children with it.
TEST(HeadlessChromiumRun, KillsABrowserThatHangs) {
  TempDir dir;
  const std::filesystem::path fake = dir.path() / "chromium";
  std::ofstream(fake) << "#!/bin/sh\nsleep 30 &\necho started\nsleep 30\n";
  std::filesystem::permissions(fake, std::filesystem::perms::owner_all);
  HeadlessChromium browser(fake);
  const auto start = std::chrono::steady_clock::now();
  const BrowserRun run = browser.DumpDom(dir.path() / "page.html", std::chrono::seconds(1));
  EXPECT_TRUE(run.timed_out);
  EXPECT_EQ(run.stdout_text, "started\n");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));
}

}  // namespace
}  // namespace rivet::testing
