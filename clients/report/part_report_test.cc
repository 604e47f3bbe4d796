// The part report page, checked against the messages it was made from: every count on the page
// is recomputed here from the input, the charts' geometry follows the values, user text is
// escaped and nothing is fetched.
#include "clients/report/part_report.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <regex>
#include <string>
#include <vector>

#include "clients/report/control_chart_svg.h"
#include "clients/report/page_probe.h"
#include "clients/report/sample_report.h"
#include "core/stats/nelson_rules.h"

namespace rivet::report {
namespace {

using Verdict = rivet::v1::MeasurementResult::Verdict;

const char* Name(Verdict verdict) {
  switch (verdict) {
    case rivet::v1::MeasurementResult::PASS: return "PASS";
    case rivet::v1::MeasurementResult::FAIL: return "FAIL";
    case rivet::v1::MeasurementResult::INCONCLUSIVE: return "INCONCLUSIVE";
    default: return "UNSPECIFIED";
  }
}

TEST(PartReport, SummaryShowsTheStatisticsCounts) {
  const PartReportInput input = SamplePartReport();
  const std::string html = RenderPartReport(input);
  const auto& statistics = input.statistics;
  EXPECT_EQ(FieldText(html, "rivets_measured"), std::to_string(statistics.rivets_measured()));
  EXPECT_EQ(FieldText(html, "pass"), std::to_string(statistics.current().pass()));
  EXPECT_EQ(FieldText(html, "fail"), std::to_string(statistics.current().fail()));
  EXPECT_EQ(FieldText(html, "inconclusive"), std::to_string(statistics.current().inconclusive()));
  EXPECT_EQ(FieldText(html, "measurements"), std::to_string(input.measurements.size()));
  EXPECT_EQ(FieldText(html, "degraded_rivets"), std::to_string(statistics.degraded_rivets()));
  EXPECT_EQ(FieldText(html, "degraded_measurements"), std::to_string(statistics.degraded_measurements()));
  EXPECT_GT(statistics.degraded_measurements(), 0);  // the sample has some: a zero would prove nothing
  // The sample: 24 rivets, 20 passing now; 23 heights.
  EXPECT_EQ(FieldText(html, "rivets_measured"), "24");
  EXPECT_EQ(FieldText(html, "pass_rate"), "83.3 %");
  EXPECT_EQ(FieldText(html, "heights"), "23");
  char expected[64];
  std::snprintf(expected, sizeof(expected), "%.2f um", statistics.mean_height().mean_um());
  EXPECT_EQ(FieldText(html, "mean_um"), expected);
  std::snprintf(expected, sizeof(expected), "%.2f um", statistics.mean_height().stddev_um());
  EXPECT_EQ(FieldText(html, "stddev_um"), expected);
  const rivet::v1::Capability& capability = statistics.capability();
  ASSERT_TRUE(capability.has_pp() && capability.has_cp());
  for (const auto& [field, index] : {std::pair{"pp", &capability.pp()},
                                     {"ppk", &capability.ppk()},
                                     {"cp", &capability.cp()},
                                     {"cpk", &capability.cpk()}}) {
    std::snprintf(expected, sizeof(expected), "%.2f", index->value());
    EXPECT_EQ(FieldText(html, field), expected) << field;
  }
  // The two sigmas differ, so the page shows two different pairs, not one pair twice.
  EXPECT_NE(capability.pp().value(), capability.cp().value());
  EXPECT_NE(html.find("<table id=\"capability\">"), std::string::npos);
  EXPECT_NE(html.find("data-scope=\"part\""), std::string::npos);
  EXPECT_NE(html.find("id=\"part-number\">D5347001-200<"), std::string::npos);
}

TEST(PartReport, UnsetCapabilityAndNoRivetsAreNotApplicableNotZero) {
  PartReportInput input = SamplePartReport();
  input.statistics.mutable_capability()->clear_pp();
  input.statistics.mutable_capability()->clear_cpk();
  std::string html = RenderPartReport(input);
  EXPECT_EQ(FieldText(html, "pp"), "n/a");
  EXPECT_EQ(FieldText(html, "cpk"), "n/a");

  // Nothing measured at all: the page still renders, says so, and invents no chart.
  PartReportInput empty;
  empty.statistics.set_part_number("P-EMPTY");
  empty.statistics.set_tolerance_um(100.0);
  html = RenderPartReport(empty);
  EXPECT_EQ(FieldText(html, "pass_rate"), "n/a");
  EXPECT_EQ(FieldText(html, "mean_um"), "n/a");
  EXPECT_EQ(FieldText(html, "stddev_um"), "n/a");
  EXPECT_EQ(FieldText(html, "cp"), "n/a");
  EXPECT_TRUE(SvgOf(html, "histogram").empty());
  EXPECT_TRUE(SvgOf(html, "run-chart").empty());
  EXPECT_TRUE(SvgOf(html, "part-map").empty());
  EXPECT_NE(html.find("id=\"histogram-empty\""), std::string::npos);
  EXPECT_NE(html.find("id=\"run-chart-empty\""), std::string::npos);
}

TEST(PartReport, HistogramHasOneBarPerBinWithItsCountAndTheBand) {
  const PartReportInput input = SamplePartReport();
  const std::string svg = SvgOf(RenderPartReport(input), "histogram");
  const auto& histogram = input.statistics.histogram();
  const std::vector<std::string> bars = Tags(svg, "<rect class=\"bin\"");
  ASSERT_EQ(bars.size(), static_cast<std::size_t>(histogram.counts_size()));
  int total = 0;
  for (int bin = 0; bin < histogram.counts_size(); ++bin) {
    EXPECT_EQ(AttrOf(bars[bin], "data-count"), std::to_string(histogram.counts(bin))) << bin;
    EXPECT_DOUBLE_EQ(NumberAttr(bars[bin], "data-from-um"), histogram.edges_um(bin));
    total += histogram.counts(bin);
  }
  EXPECT_EQ(total + histogram.underflow() + histogram.overflow(), input.statistics.mean_height().count());
  // Bar heights are proportional to the counts; bars run left to right with the edges.
  int tallest = 0;
  for (int bin = 1; bin < histogram.counts_size(); ++bin) {
    if (histogram.counts(bin) > histogram.counts(tallest)) tallest = bin;
    EXPECT_GT(NumberAttr(bars[bin], "x"), NumberAttr(bars[bin - 1], "x"));
  }
  for (int bin = 0; bin < histogram.counts_size(); ++bin) {
    EXPECT_NEAR(NumberAttr(bars[bin], "height"),
                NumberAttr(bars[tallest], "height") * histogram.counts(bin) / histogram.counts(tallest), 0.2)
        << bin;
  }
  const std::vector<std::string> limits = Tags(svg, "<line class=\"tolerance-limit\"");
  ASSERT_EQ(limits.size(), 2u);
  EXPECT_EQ(AttrOf(limits[0], "data-um"), "-100");
  EXPECT_EQ(AttrOf(limits[1], "data-um"), "100");
  // -T and +T sit at a sixth and five sixths of the [-1.5 T, 1.5 T] axis.
  const double left = NumberAttr(bars.front(), "x");
  const double right = NumberAttr(bars.back(), "x") + NumberAttr(bars.back(), "width");
  EXPECT_NEAR(NumberAttr(limits[0], "x1"), left + (right - left) / 6, 1.0);
  EXPECT_NEAR(NumberAttr(limits[1], "x1"), left + (right - left) * 5 / 6, 1.0);
  EXPECT_EQ(Tags(svg, "<rect class=\"band\"").size(), 1u);
  EXPECT_EQ(AttrOf(Tags(svg, "<g class=\"underflow\"").at(0), "data-count"),
            std::to_string(histogram.underflow()));
  EXPECT_EQ(AttrOf(Tags(svg, "<g class=\"overflow\"").at(0), "data-count"),
            std::to_string(histogram.overflow()));
}

TEST(PartReport, RunChartHasOnePointPerMeasurementWithAHeadInTimeOrder) {
  PartReportInput input = SamplePartReport();
  // The renderer sorts by time itself: hand it the measurements newest first, as the API does.
  std::reverse(input.measurements.begin(), input.measurements.end());
  const std::string html = RenderPartReport(input);
  const std::string svg = SvgOf(html, "run-chart");
  std::map<std::string, int> expected;
  int without_head = 0;
  for (const auto& record : input.measurements) {
    if (HasHead(record.result())) {
      ++expected[Name(record.result().verdict())];
    } else {
      ++without_head;
    }
  }
  ASSERT_EQ(without_head, 1);
  const std::vector<std::string> points = Tags(svg, "<circle class=\"point\"");
  ASSERT_EQ(points.size(), input.measurements.size() - 1);
  std::map<std::string, int> shown;
  for (const std::string& point : points) ++shown[AttrOf(point, "data-verdict")];
  EXPECT_EQ(shown, expected);
  // The sample's re-measured rivet failed once and passes now: 3 FAIL points, 2 FAIL rivets.
  EXPECT_EQ(shown["FAIL"], 3);
  for (std::size_t i = 1; i < points.size(); ++i) {
    EXPECT_GT(NumberAttr(points[i], "cx"), NumberAttr(points[i - 1], "cx")) << i;
    // Higher heights are drawn higher (smaller y).
    if (NumberAttr(points[i], "data-height-um") > NumberAttr(points[i - 1], "data-height-um")) {
      EXPECT_LT(NumberAttr(points[i], "cy"), NumberAttr(points[i - 1], "cy")) << i;
    }
  }
  // The band: +T above the zero line, -T below it, symmetric.
  const std::vector<std::string> limits = Tags(svg, "<line class=\"tolerance-limit\"");
  ASSERT_EQ(limits.size(), 2u);
  const double zero_y = NumberAttr(Tags(svg, "<line class=\"zero\"").at(0), "y1");
  EXPECT_GT(NumberAttr(limits[0], "y1"), zero_y);  // -T
  EXPECT_LT(NumberAttr(limits[1], "y1"), zero_y);  // +T
  EXPECT_NEAR(NumberAttr(limits[0], "y1") - zero_y, zero_y - NumberAttr(limits[1], "y1"), 0.2);
  // A point beyond the band lies outside it.
  for (const std::string& point : points) {
    if (NumberAttr(point, "data-height-um") > 100.0) {
      EXPECT_LT(NumberAttr(point, "cy"), NumberAttr(limits[1], "y1"));
    }
  }
  EXPECT_NE(html.find("data-not-plotted=\"1\""), std::string::npos);
}

TEST(PartReport, PartMapHasOneMarkerPerPositionedRivetColouredByStatus) {
  const PartReportInput input = SamplePartReport();
  const std::string html = RenderPartReport(input);
  const std::string svg = SvgOf(html, "part-map");
  ASSERT_FALSE(svg.empty());
  std::map<std::string, const rivet::v1::RivetStatus*> positioned;
  std::map<std::string, int> expected;
  for (const auto& rivet : input.statistics.rivets()) {
    if (!rivet.has_part_x_mm()) continue;
    positioned[rivet.rivet_id()] = &rivet;
    ++expected[Name(rivet.verdict())];
  }
  ASSERT_EQ(positioned.size(), 22u);
  const std::vector<std::string> markers = Tags(svg, "<circle class=\"marker\"");
  ASSERT_EQ(markers.size(), positioned.size());
  std::map<std::string, int> shown;
  std::map<std::string, std::string> fill_of_status;
  for (const std::string& marker : markers) {
    const std::string status = AttrOf(marker, "data-status");
    const auto* rivet = positioned.at(AttrOf(marker, "data-rivet-id"));
    EXPECT_EQ(status, Name(rivet->verdict()));
    ++shown[status];
    // One colour per status, and different statuses differ.
    const auto [entry, added] = fill_of_status.emplace(status, AttrOf(marker, "fill"));
    EXPECT_EQ(entry->second, AttrOf(marker, "fill")) << status;
  }
  EXPECT_EQ(shown, expected);
  EXPECT_EQ(fill_of_status.size(), 3u);
  EXPECT_NE(fill_of_status["PASS"], fill_of_status["FAIL"]);
  EXPECT_NE(fill_of_status["FAIL"], fill_of_status["INCONCLUSIVE"]);
  // The legend counts what the map shows.
  for (const std::string& entry : Tags(svg, "<g class=\"legend-entry\"")) {
    EXPECT_EQ(AttrOf(entry, "data-count"), std::to_string(expected[AttrOf(entry, "data-status")]));
  }
  // Orientation: x to the right, y up, one scale. R0001 (50, 40), R0002 (150, 40), R0007 (50, 120).
  auto marker_of = [&](const std::string& id) {
    for (const std::string& marker : markers) {
      if (AttrOf(marker, "data-rivet-id") == id) return marker;
    }
    return std::string();
  };
  const double dx = NumberAttr(marker_of("R0002"), "cx") - NumberAttr(marker_of("R0001"), "cx");
  const double dy = NumberAttr(marker_of("R0001"), "cy") - NumberAttr(marker_of("R0007"), "cy");
  EXPECT_GT(dx, 0.0);
  EXPECT_NEAR(dy / dx, 80.0 / 100.0, 0.01);
  EXPECT_NE(html.find("data-unplaced=\"2\""), std::string::npos);
}

TEST(PartReport, NoPartMapWithoutCoordinates) {
  PartReportInput input = SamplePartReport();
  for (auto& rivet : *input.statistics.mutable_rivets()) {
    rivet.clear_part_x_mm();
    rivet.clear_part_y_mm();
  }
  const std::string html = RenderPartReport(input);
  EXPECT_EQ(html.find("part-map"), std::string::npos);
  EXPECT_EQ(html.find("class=\"marker\""), std::string::npos);
  // Only x is not a position either.
  input.statistics.mutable_rivets(0)->set_part_x_mm(10.0);
  EXPECT_EQ(RenderPartReport(input).find("part-map"), std::string::npos);
}

TEST(PartReport, WorstRivetsTableHasThumbnailsOrAPlaceholder) {
  PartReportInput input = SamplePartReport();
  input.thumbnails_png[input.statistics.worst_rivets(4).result_id()] = "GIF89a, not a PNG";
  input.statistics.mutable_worst_rivets(1)->set_degraded(true);
  const std::string table = TableOf(RenderPartReport(input), "worst-rivets");
  int degraded = 0;
  for (const auto& rivet : input.statistics.worst_rivets()) degraded += rivet.degraded() ? 1 : 0;
  EXPECT_EQ(Tags(table, "<div class=\"degraded\"").size(), static_cast<std::size_t>(degraded));
  const std::vector<std::string> rows = Tags(table, "<tr class=\"rivet\"");
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(input.statistics.worst_rivets_size()));
  for (int i = 0; i < input.statistics.worst_rivets_size(); ++i) {
    EXPECT_EQ(AttrOf(rows[i], "data-result-id"), input.statistics.worst_rivets(i).result_id());
    EXPECT_EQ(AttrOf(rows[i], "data-verdict"), Name(input.statistics.worst_rivets(i).verdict()));
  }
  // Three real PNGs, embedded whole; ranks 3 and 5 (one of them not a PNG) get the placeholder.
  const std::vector<std::string> images = Tags(table, "<img class=\"thumbnail\"");
  ASSERT_EQ(images.size(), 3u);
  const std::string& first_png = input.thumbnails_png.at(input.statistics.worst_rivets(0).result_id());
  EXPECT_EQ(AttrOf(images[0], "src"), "data:image/png;base64," + Base64(first_png));
  EXPECT_EQ(Tags(table, "<div class=\"thumbnail missing\"").size(), 2u);
  EXPECT_NE(table.find("no overlay: frame not archived"), std::string::npos);
  EXPECT_EQ(table.find("GIF89a"), std::string::npos);
}

TEST(PartReport, CalibrationsAndDevicesInvolved) {
  const PartReportInput input = SamplePartReport();
  const std::string html = RenderPartReport(input);
  const std::vector<std::string> rows = Tags(TableOf(html, "calibrations"), "<tr class=\"calibration\"");
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(input.statistics.by_calibration_size()));
  for (int i = 0; i < input.statistics.by_calibration_size(); ++i) {
    EXPECT_EQ(AttrOf(rows[i], "data-key"), input.statistics.by_calibration(i).key());
  }
  EXPECT_EQ(AttrOf(rows.at(0), "data-key"), "RH-0001 v1");
  const std::vector<std::string> degraded = Tags(TableOf(html, "devices"), "<td data-field=\"degraded\"");
  ASSERT_EQ(degraded.size(), static_cast<std::size_t>(input.statistics.by_device_size()));
  for (int i = 0; i < input.statistics.by_device_size(); ++i) {
    EXPECT_EQ(AttrOf(degraded[static_cast<std::size_t>(i)], "data-value"),
              std::to_string(input.statistics.by_device(i).degraded_measurements()));
  }
  EXPECT_EQ(input.statistics.by_device(1).degraded_measurements(), 2);  // RH-0002: the sample's two
  // RH-0001 v3 is a record no measurement used: not listed.
  EXPECT_EQ(html.find("RH-0001 v3"), std::string::npos);
  EXPECT_EQ(Tags(TableOf(html, "devices"), "<tr class=\"device\"").size(), 2u);

  PartReportInput unknown = input;
  unknown.calibrations.clear();
  EXPECT_NE(TableOf(RenderPartReport(unknown), "calibrations").find("record not available"),
            std::string::npos);
}

TEST(PartReport, DevicesShowTheirInterimCheckStatus) {
  PartReportInput input = SamplePartReport();
  ASSERT_EQ(input.statistics.by_device_size(), 2);
  const std::string first = input.statistics.by_device(0).key(), second = input.statistics.by_device(1).key();
  // No status fetched (an older rivetd): n/a for both.
  for (const std::string& cell :
       Tags(TableOf(RenderPartReport(input), "devices"), "<td class=\"device-check\""))
    EXPECT_EQ(AttrOf(cell, "data-check"), "unknown");

  rivet::v1::DeviceCheckStatus verified;
  verified.set_device_id(first);
  verified.set_checks_required(true);
  verified.set_verified(true);
  verified.mutable_latest_check()->set_check_id(7);
  verified.mutable_latest_check()->set_passed(true);
  verified.mutable_latest_check()->set_bias_um(-0.03);
  verified.mutable_latest_check()->set_mpe_um(5.0);
  rivet::v1::DeviceCheckStatus failed;
  failed.set_device_id(second);
  failed.set_checks_required(true);
  failed.set_verified(false);
  failed.set_problem("device is not verified: its last interim check 8 FAILED <at> ...");
  input.device_checks = {{first, verified}, {second, failed}};
  const std::string devices = TableOf(RenderPartReport(input), "devices");
  const std::vector<std::string> cells = Tags(devices, "<td class=\"device-check\"");
  ASSERT_EQ(cells.size(), 2u);
  EXPECT_EQ(AttrOf(cells[0], "data-check"), "verified");
  EXPECT_EQ(AttrOf(cells[1], "data-check"), "not-verified");
  EXPECT_NE(devices.find("check 7 passed"), std::string::npos) << devices;
  EXPECT_NE(devices.find("NOT VERIFIED"), std::string::npos);
  EXPECT_NE(devices.find("check 8 FAILED &lt;at&gt;"), std::string::npos) << "escaped";

  input.device_checks[first].set_checks_required(false);
  EXPECT_EQ(AttrOf(Tags(TableOf(RenderPartReport(input), "devices"), "<td class=\"device-check\"").at(0),
                   "data-check"),
            "not-gated");
}

// Each violation row names its rule by the one list of names, for all eight of Nelson's tests.
TEST(PartReport, ViolationRowsNameTheirRule) {
  PartReportInput input = SamplePartReport();
  ASSERT_FALSE(input.control_charts.empty());
  rivet::v1::ControlChart& chart = input.control_charts[0].chart;
  ASSERT_GT(chart.points_size(), 0);
  chart.clear_violations();
  for (int rule = 1; rule <= core::kNelsonRuleCount; ++rule) {
    rivet::v1::RuleViolation* v = chart.add_violations();
    v->set_rule(rule);
    v->add_result_ids(chart.points(0).result_id());
  }
  // The chart states its run lengths (Nelson's here): each name carries them.
  std::string html = RenderPartReport(input);
  for (int rule = 1; rule <= core::kNelsonRuleCount; ++rule) {
    EXPECT_NE(html.find("<td>" + std::to_string(rule) + ": " + AppliedRuleName(chart, rule) + "</td>"),
              std::string::npos)
        << rule;
  }
  EXPECT_NE(html.find("<td>7: 15 in a row within 1 sigma of the centre</td>"), std::string::npos);
  EXPECT_NE(html.find("<td>5: 2 of 3 in a row beyond 2 sigma on one side</td>"), std::string::npos);
  // An older rivetd's chart does not state its rules: it tested 1-4 at Nelson's lengths.
  chart.clear_rules();
  html = RenderPartReport(input);
  for (int rule = 1; rule <= core::kNelsonRuleCount; ++rule) {
    EXPECT_NE(
        html.find("<td>" + std::to_string(rule) + ": " + std::string(core::NelsonRuleName(rule)) + "</td>"),
        std::string::npos)
        << rule;
  }
  EXPECT_NE(html.find("<td>7: fifteen in a row within 1 sigma of the centre</td>"), std::string::npos);
}

// A point with an assignable cause is ringed, out of the baseline, and the caption counts it.
TEST(PartReport, AssignableCausesAreRingedAndCounted) {
  PartReportInput input = SamplePartReport();
  ASSERT_FALSE(input.control_charts.empty());
  rivet::v1::ControlChart& chart = input.control_charts[0].chart;
  ASSERT_GT(chart.points_size(), 2);
  EXPECT_EQ(Tags(RenderPartReport(input), "<circle class=\"assignable-cause\"").size(), 0u);
  rivet::v1::ChartPoint& point = *chart.mutable_points(1);
  point.mutable_assignable_cause()->set_flagged(true);
  point.mutable_assignable_cause()->set_reason("worn <nosepiece>");
  point.set_baseline(false);
  chart.set_baseline_points(chart.baseline_points() - 1);
  chart.set_baseline_excluded(1);
  const std::string html = RenderPartReport(input);
  const std::vector<std::string> rings = Tags(html, "<circle class=\"assignable-cause\"");
  ASSERT_EQ(rings.size(), 1u);
  EXPECT_EQ(AttrOf(rings[0], "data-result-id"), point.result_id());
  const std::vector<std::string> points = Tags(html, "<circle class=\"chart-point\"");
  ASSERT_GT(points.size(), 1u);
  EXPECT_EQ(AttrOf(points[1], "data-assignable-cause"), "true");
  EXPECT_EQ(AttrOf(points[1], "data-baseline"), "false");
  EXPECT_EQ(AttrOf(points[0], "data-assignable-cause"), "false");
  EXPECT_NE(html.find(" less 1 with an assignable cause (ringed)"), std::string::npos);
  EXPECT_NE(html.find("assignable cause: worn &lt;nosepiece&gt;"), std::string::npos) << "escaped";
}

// Each device's interim checks are charted (bias) beside its status, points named by check.
TEST(PartReport, InterimCheckChartsSitBesideTheDevices) {
  PartReportInput input = SamplePartReport();
  ControlChartPanel panel{"interim checks of device RH-9 (bias)", "checks RH-9", {}};
  for (const double bias : {0.2, -0.1, 0.3}) {
    rivet::v1::ChartPoint* point = panel.chart.add_points();
    point->set_check_id(panel.chart.points_size() + 40);
    point->set_value_um(bias);
  }
  panel.chart.set_ucl_um(1.0);
  panel.chart.set_lcl_um(-1.0);
  rivet::v1::RuleViolation* v = panel.chart.add_violations();
  v->set_rule(1);
  v->add_check_ids(43);
  input.device_check_charts.push_back(panel);
  const std::string html = RenderPartReport(input);
  const std::size_t devices = html.find("<table id=\"devices\">");
  const std::size_t figure = html.find("<figure class=\"control-chart\" data-series=\"checks RH-9\"");
  ASSERT_NE(devices, std::string::npos);
  ASSERT_NE(figure, std::string::npos);
  EXPECT_GT(figure, devices);
  const std::string chart = html.substr(figure, html.find("</figure>", figure) - figure);
  EXPECT_NE(chart.find("bias (measured - certified), um"), std::string::npos);
  EXPECT_EQ(AttrOf(Tags(chart, "<circle class=\"chart-point\"").at(2), "data-result-id"), "check 43");
  EXPECT_NE(chart.find("<td class=\"ids\">check 43</td>"), std::string::npos) << chart;
}

// Each chart states the tests it applied and their run lengths, as the server answered them.
TEST(PartReport, ChartsStateTheRulesApplied) {
  PartReportInput input = SamplePartReport();
  ASSERT_FALSE(input.control_charts.empty());
  std::string html = RenderPartReport(input);
  EXPECT_EQ(AttrOf(Tags(html, "<figure class=\"control-chart\"").at(0), "data-rules-applied"), "1,2,3,4");
  EXPECT_NE(html.find("Nelson tests applied: 1 (one point beyond 3 sigma), 2 (9 in a row on one side of the "
                      "centre), 3 (6 in a row steadily rising or falling), 4 (14 in a row alternating up "
                      "and down)."),
            std::string::npos);
  rivet::v1::NelsonRules& rules = *input.control_charts[0].chart.mutable_rules();
  rules.clear_enabled();
  for (const int rule : {1, 5, 8}) rules.add_enabled(rule);
  rules.set_rule5_points(3);
  rules.set_rule5_window(4);
  rules.set_rule8_run(6);
  html = RenderPartReport(input);
  EXPECT_EQ(AttrOf(Tags(html, "<figure class=\"control-chart\"").at(0), "data-rules-applied"), "1,5,8");
  EXPECT_NE(html.find("Nelson tests applied: 1 (one point beyond 3 sigma), 5 (3 of 4 in a row beyond 2 sigma "
                      "on one side), 8 (6 in a row beyond 1 sigma, either side)."),
            std::string::npos)
      << html.substr(html.find("rules-applied"), 300);
}

TEST(PartReport, EscapesEveryUserText) {
  PartReportInput input = SamplePartReport();
  const std::string attack = "<script>alert('x')</script>";
  input.statistics.set_part_number("P&<b>\"1\"");
  for (auto* rivets : {input.statistics.mutable_rivets(), input.statistics.mutable_worst_rivets()}) {
    for (auto& rivet : *rivets) {
      rivet.set_rivet_id(attack);
      rivet.set_aircraft_serial("\"><img src=x onerror=alert(1)>");
      rivet.set_reason(attack);
    }
  }
  for (auto& record : input.measurements) record.mutable_context()->set_rivet_id(attack);
  input.scope = attack;
  input.missing_thumbnail_note = attack;
  input.statistics.mutable_by_device(0)->set_key(attack);
  const std::string html = RenderPartReport(input);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<img src=x"), std::string::npos);
  EXPECT_EQ(html.find("<b>"), std::string::npos);
  EXPECT_NE(html.find("&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("P&amp;&lt;b&gt;&quot;1&quot;"), std::string::npos);
  // Escaped inside attribute values too: the marker's data-rivet-id cannot close its quote.
  const std::vector<std::string> markers = Tags(SvgOf(html, "part-map"), "<circle class=\"marker\"");
  ASSERT_FALSE(markers.empty());
  EXPECT_EQ(AttrOf(markers[0], "data-rivet-id"), "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt;");
}

TEST(PartReport, FetchesNothing) {
  const std::string html = RenderPartReport(SamplePartReport());
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("url("), std::string::npos);
  // Every src is an embedded picture.
  for (const std::string& tag : Tags(html, "<img"))
    EXPECT_EQ(AttrOf(tag, "src").rfind("data:image/png;base64,", 0), 0u);
  EXPECT_EQ(std::regex_search(html, std::regex(" (src|href)=\"(?!data:)")), false);
  EXPECT_NE(html.find("@media print"), std::string::npos);
}

TEST(PartReport, Base64AndTime) {
  EXPECT_EQ(Base64(""), "");
  EXPECT_EQ(Base64("f"), "Zg==");
  EXPECT_EQ(Base64("fo"), "Zm8=");
  EXPECT_EQ(Base64("foo"), "Zm9v");
  EXPECT_EQ(Base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(Base64(std::string("\xff\x00\x80", 3)), "/wCA");
  google::protobuf::Timestamp time;
  time.set_seconds(1796889600);
  time.set_nanos(999000000);
  EXPECT_EQ(FormatTime(time), "2026-12-10 08:00:00Z");
}

}  // namespace
}  // namespace rivet::report
