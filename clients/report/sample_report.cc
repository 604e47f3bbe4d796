#include "clients/report/sample_report.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <vector>

#include "api/capability_conversion.h"
#include "api/chart_conversion.h"
#include "core/stats/capability.h"
#include "core/stats/control_chart.h"

namespace rivet::report {
namespace {

using rivet::v1::MeasurementRecord;
using rivet::v1::MeasurementResult;

constexpr double kToleranceUm = 100.0;
constexpr int kHistogramBins = 20;
constexpr int kWorstCount = 5;
constexpr std::int64_t kFirstMeasurementS = 1796889600;  // 2026-12-10 08:00:00 UTC
constexpr std::int64_t kMeasurementSpacingS = 360;       // 6 min
constexpr const char* kPart = "D5347001-200";
constexpr const char* kSerial = "MSN0421";

struct SampleMeasurement {
  int rivet;                        // 1..24
  std::optional<double> height_um;  // none: no head found
};

// In measurement order; rivet 3 is measured again at the end, after rework.
std::vector<SampleMeasurement> Measurements() {
  const std::vector<std::optional<double>> heights_um = {12, -25, 130,          41,  -8, 55,  140,  -62,
                                                         5,  33,  88,           -15, 70, -40, -120, 22,
                                                         -3, 60,  std::nullopt, -77, 15, 47,  -30,  9};
  std::vector<SampleMeasurement> measurements;
  for (std::size_t i = 0; i < heights_um.size(); ++i) {
    measurements.push_back({static_cast<int>(i) + 1, heights_um[i]});
  }
  measurements.push_back({3, 18.0});
  return measurements;
}

// The worst head point lies 12 um beyond the mean; FAIL beyond T + 10 um, INCONCLUSIVE within
// 10 um of T (the uncertainty straddles the limit), else PASS.
MeasurementResult::Verdict VerdictOf(const std::optional<double>& height_um) {
  if (!height_um) return MeasurementResult::INCONCLUSIVE;
  const double max_abs_um = std::abs(*height_um) + 12.0;
  if (max_abs_um > kToleranceUm + 10.0) return MeasurementResult::FAIL;
  if (max_abs_um >= kToleranceUm - 10.0) return MeasurementResult::INCONCLUSIVE;
  return MeasurementResult::PASS;
}

std::string RivetId(int rivet) {
  char id[16];
  std::snprintf(id, sizeof(id), "R%04d", rivet);
  return id;
}

// Devices and calibration versions by measurement index: RH-0001 v1, then v2, then RH-0002 v1.
std::pair<std::string, int> CalibrationOf(std::size_t index) {
  if (index < 10) return {"RH-0001", 1};
  if (index < 18) return {"RH-0001", 2};
  return {"RH-0002", 1};
}

MeasurementRecord MakeRecord(std::size_t index, const SampleMeasurement& sample) {
  MeasurementRecord record;
  record.set_result_id("result-" + std::to_string(index + 1));
  record.mutable_created_at()->set_seconds(kFirstMeasurementS +
                                           static_cast<std::int64_t>(index) * kMeasurementSpacingS);
  auto& context = *record.mutable_context();
  context.set_aircraft_program("A350");
  context.set_aircraft_serial(kSerial);
  context.set_part_number(kPart);
  context.set_rivet_id(RivetId(sample.rivet));
  const auto [device, version] = CalibrationOf(index);
  context.set_device_id(device);
  // A 6 x 4 grid, 100 mm by 80 mm apart; the last two rivets were measured without a position.
  if (sample.rivet <= 22) {
    context.set_part_x_mm(50.0 + 100.0 * ((sample.rivet - 1) % 6));
    const int row = (sample.rivet - 1) / 6;  // whole rows of 6
    context.set_part_y_mm(40.0 + 80.0 * row);
  }
  record.set_calibration_version(version);
  record.set_software_version("0.1.0");
  record.set_image_archived(true);
  auto& result = *record.mutable_result();
  result.set_verdict(VerdictOf(sample.height_um));
  result.set_tolerance_um(kToleranceUm);
  result.set_mean_uncertainty_um(3.0);
  if (sample.height_um) {
    result.set_mean_height_um(*sample.height_um);
    result.set_max_abs_height_um(std::abs(*sample.height_um) + 12.0);
    result.set_out_of_tolerance_pct(std::max(0.0, std::abs(*sample.height_um) + 12.0 - kToleranceUm) / 2.0);
    result.set_rivet_point_count(400);
    result.set_head_found(true);
    result.set_reason(result.verdict() == MeasurementResult::PASS ? "within tolerance"
                      : result.verdict() == MeasurementResult::FAIL
                          ? "head points beyond the tolerance by more than their uncertainty"
                          : "the tolerance lies within the uncertainty of the worst point");
  } else {
    result.set_reason("no rivet head found");
  }
  result.set_skin_point_count(900);
  // Two of RH-0002's measurements on the red grid alone.
  const bool red_only = index == 19 || index == 22;
  result.set_grids(red_only ? MeasurementResult::RED_ONLY : MeasurementResult::BOTH_GRIDS);
  result.set_degraded(red_only);
  return record;
}

void Count(MeasurementResult::Verdict verdict, rivet::v1::VerdictCounts* counts) {
  if (verdict == MeasurementResult::PASS) counts->set_pass(counts->pass() + 1);
  if (verdict == MeasurementResult::FAIL) counts->set_fail(counts->fail() + 1);
  if (verdict == MeasurementResult::INCONCLUSIVE) counts->set_inconclusive(counts->inconclusive() + 1);
}

// Type-7 percentile of sorted values.
double Percentile(const std::vector<double>& sorted, double fraction) {
  const double position = fraction * (sorted.size() - 1);
  const std::size_t below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (position - below) * (sorted[above] - sorted[below]);
}

void Summarise(std::vector<double> heights_um, rivet::v1::HeightSummary* summary) {
  summary->set_count(static_cast<int>(heights_um.size()));
  if (heights_um.empty()) return;
  std::sort(heights_um.begin(), heights_um.end());
  double sum = 0.0;
  for (const double h : heights_um) sum += h;
  const double mean = sum / heights_um.size();
  double squares = 0.0;
  for (const double h : heights_um) squares += (h - mean) * (h - mean);
  summary->set_mean_um(mean);
  summary->set_stddev_um(heights_um.size() > 1 ? std::sqrt(squares / (heights_um.size() - 1)) : 0.0);
  summary->set_min_um(heights_um.front());
  summary->set_max_um(heights_um.back());
  summary->set_p05_um(Percentile(heights_um, 0.05));
  summary->set_p50_um(Percentile(heights_um, 0.50));
  summary->set_p95_um(Percentile(heights_um, 0.95));
}

void FillHistogram(const std::vector<double>& heights_um, rivet::v1::Histogram* histogram) {
  const double lo_um = -1.5 * kToleranceUm;
  const double width_um = 3.0 * kToleranceUm / kHistogramBins;
  for (int edge = 0; edge <= kHistogramBins; ++edge) histogram->add_edges_um(lo_um + edge * width_um);
  std::vector<int> counts(kHistogramBins, 0);
  for (const double h : heights_um) {
    const int bin = static_cast<int>(std::floor((h - lo_um) / width_um));
    if (bin < 0) {
      histogram->set_underflow(histogram->underflow() + 1);
    } else if (bin >= kHistogramBins) {
      histogram->set_overflow(histogram->overflow() + 1);
    } else {
      ++counts[bin];
    }
  }
  for (const int count : counts) histogram->add_counts(count);
}

rivet::v1::RivetStatus StatusOf(const MeasurementRecord& record) {
  rivet::v1::RivetStatus status;
  status.set_aircraft_serial(record.context().aircraft_serial());
  status.set_rivet_id(record.context().rivet_id());
  status.set_result_id(record.result_id());
  *status.mutable_measured_at() = record.created_at();
  status.set_verdict(record.result().verdict());
  status.set_reason(record.result().reason());
  status.set_mean_height_um(record.result().mean_height_um());
  status.set_max_abs_height_um(record.result().max_abs_height_um());
  status.set_mean_uncertainty_um(record.result().mean_uncertainty_um());
  status.set_out_of_tolerance_pct(record.result().out_of_tolerance_pct());
  status.set_tolerance_um(record.result().tolerance_um());
  status.set_device_id(record.context().device_id());
  status.set_calibration_version(record.calibration_version());
  if (record.context().has_part_x_mm()) status.set_part_x_mm(record.context().part_x_mm());
  if (record.context().has_part_y_mm()) status.set_part_y_mm(record.context().part_y_mm());
  status.set_grids(record.result().grids());
  status.set_degraded(record.result().degraded());
  return status;
}

void AddBreakdowns(const std::vector<MeasurementRecord>& records, rivet::v1::PartStatistics* statistics) {
  std::map<std::string, std::vector<const MeasurementRecord*>> by_calibration, by_device;
  for (const MeasurementRecord& record : records) {
    by_calibration[record.context().device_id() + " v" + std::to_string(record.calibration_version())]
        .push_back(&record);
    by_device[record.context().device_id()].push_back(&record);
  }
  auto add = [](const auto& groups, auto* breakdowns) {
    for (const auto& [key, members] : groups) {
      auto& breakdown = *breakdowns->Add();
      breakdown.set_key(key);
      std::vector<double> heights_um;
      for (const MeasurementRecord* record : members) {
        Count(record->result().verdict(), breakdown.mutable_measurements());
        breakdown.set_degraded_measurements(breakdown.degraded_measurements() + record->result().degraded());
        if (HasHead(record->result())) heights_um.push_back(record->result().mean_height_um());
      }
      Summarise(heights_um, breakdown.mutable_mean_height());
    }
  };
  add(by_calibration, statistics->mutable_by_calibration());
  add(by_device, statistics->mutable_by_device());
}

rivet::v1::PartStatistics StatisticsOf(const std::vector<MeasurementRecord>& records) {
  rivet::v1::PartStatistics statistics;
  statistics.set_part_number(kPart);
  statistics.set_tolerance_um(kToleranceUm);
  std::map<std::string, const MeasurementRecord*> latest;  // by rivet id: one serial only
  for (const MeasurementRecord& record : records) {
    Count(record.result().verdict(), statistics.mutable_all_measurements());
    statistics.set_degraded_measurements(statistics.degraded_measurements() + record.result().degraded());
    latest[record.context().rivet_id()] = &record;  // in time order: the last one wins
  }
  statistics.set_rivets_measured(static_cast<int>(latest.size()));
  std::vector<double> heights_um;
  for (const auto& [rivet_id, record] : latest) {
    Count(record->result().verdict(), statistics.mutable_current());
    statistics.set_degraded_rivets(statistics.degraded_rivets() + record->result().degraded());
    *statistics.add_rivets() = StatusOf(*record);
    if (HasHead(record->result())) heights_um.push_back(record->result().mean_height_um());
  }
  Summarise(heights_um, statistics.mutable_mean_height());
  // One serial: the moving range of the rivets, here in rivet id order (the synthetic part's).
  api::ToProto(core::AnalyseCapability(heights_um, {-kToleranceUm, kToleranceUm}),
               statistics.mutable_capability());
  FillHistogram(heights_um, statistics.mutable_histogram());
  std::vector<rivet::v1::RivetStatus> worst(statistics.rivets().begin(), statistics.rivets().end());
  std::stable_sort(worst.begin(), worst.end(), [](const auto& a, const auto& b) {
    return a.max_abs_height_um() > b.max_abs_height_um();
  });
  for (int i = 0; i < kWorstCount; ++i) *statistics.add_worst_rivets() = worst[i];
  AddBreakdowns(records, &statistics);
  statistics.set_out_of_tolerance_points_pct(1.7);
  return statistics;
}

rivet::v1::CalibrationRecord Calibration(const std::string& device, int version, bool active) {
  rivet::v1::CalibrationRecord record;
  record.set_device_id(device);
  record.set_version(version);
  record.mutable_created_at()->set_seconds(kFirstMeasurementS - 86400 + std::int64_t{3600} * version);
  record.set_active(active);
  record.set_software_version("0.1.0");
  record.mutable_pixel_pitch_um()->set_value(7.5 + 0.01 * version);
  return record;
}

// A small stand-in for the Figure-10 overlay: grey frame, a head circle, a few arrows.
std::string ThumbnailPng(int seed) {
  cv::Mat picture(120, 200, CV_8UC3, cv::Scalar(70, 70, 70));
  cv::circle(picture, {100, 60}, 38, cv::Scalar(200, 200, 200), 2);
  for (int i = 0; i < 6; ++i) {
    const cv::Point from(40 + 24 * i, 20 + 8 * ((i + seed) % 3));
    cv::arrowedLine(picture, from, from + cv::Point(6, 10 + 3 * seed), cv::Scalar(0, 0, 255), 1);
  }
  std::vector<unsigned char> png;
  cv::imencode(".png", picture, png);
  return std::string(png.begin(), png.end());
}

// A chart of `points` (identity and value filled in, in order), its limits and rules from the
// core's chart, as rivetd's GetControlChart answers.
ControlChartPanel Chart(const std::string& title, const std::string& series,
                        std::vector<rivet::v1::ChartPoint> points, int baseline_count) {
  ControlChartPanel panel{title, series, {}};
  std::vector<double> values;
  for (rivet::v1::ChartPoint& point : points) {
    values.push_back(point.value_um());
    *panel.chart.add_points() = std::move(point);
  }
  core::ControlChartOptions options;
  options.baseline_count = baseline_count;
  api::ToProto(core::BuildIndividualsChart(values, options), &panel.chart);
  api::ToProto(options, panel.chart.mutable_rules());
  return panel;
}

// Each device's measurements with a head, in measurement order.
std::vector<ControlChartPanel> DeviceCharts(const std::vector<MeasurementRecord>& records) {
  std::map<std::string, std::vector<rivet::v1::ChartPoint>> by_device;
  std::map<std::string, std::vector<rivet::v1::ExcludedResult>> excluded;
  for (const MeasurementRecord& record : records) {
    if (!HasHead(record.result()) || record.result().degraded()) {
      rivet::v1::ExcludedResult& left_out = excluded[record.context().device_id()].emplace_back();
      left_out.set_result_id(record.result_id());
      left_out.set_reason(HasHead(record.result()) ? rivet::v1::DEGRADED : rivet::v1::NO_HEIGHT);
      left_out.set_rivet_id(record.context().rivet_id());
      left_out.set_aircraft_serial(record.context().aircraft_serial());
      continue;
    }
    rivet::v1::ChartPoint point;
    point.set_result_id(record.result_id());
    *point.mutable_measured_at() = record.created_at();
    point.set_aircraft_serial(record.context().aircraft_serial());
    point.set_part_number(record.context().part_number());
    point.set_rivet_id(record.context().rivet_id());
    point.set_device_id(record.context().device_id());
    point.set_calibration_version(record.calibration_version());
    point.set_value_um(record.result().mean_height_um());
    by_device[record.context().device_id()].push_back(point);
  }
  std::vector<ControlChartPanel> panels;
  for (auto& [device, points] : by_device) {
    panels.push_back(Chart("device " + device, "device " + device, std::move(points), 20));
    for (const rivet::v1::ExcludedResult& left_out : excluded[device])
      *panels.back().chart.add_excluded() = left_out;
  }
  return panels;
}

// Rivet R0005 on 19 other aircraft: in control for ten, then nine in a row above the centre
// (rule 2), the last of them beyond 3 sigma (rule 1).
ControlChartPanel PositionChart() {
  const std::vector<double> heights_um = {10.2, 8.9,  11.5, 9.4,  10.8, 9.1,  10.4, 11.0, 9.6, 9.7,
                                          12.0, 12.4, 11.8, 12.9, 12.2, 13.1, 12.6, 12.8, 19.5};
  std::vector<rivet::v1::ChartPoint> points;
  for (std::size_t i = 0; i < heights_um.size(); ++i) {
    rivet::v1::ChartPoint point;
    point.set_result_id("r5-" + std::to_string(i + 1));
    point.mutable_measured_at()->set_seconds(kFirstMeasurementS -
                                             static_cast<std::int64_t>(heights_um.size() - i) * 86400);
    point.set_aircraft_serial("MSN" + std::to_string(400 + i));
    point.set_part_number(kPart);
    point.set_rivet_id(RivetId(5));
    point.set_device_id("RH-0001");
    point.set_calibration_version(1);
    point.set_value_um(heights_um[i]);
    points.push_back(point);
  }
  return Chart("rivet " + RivetId(5) + " across aircraft", "rivet " + RivetId(5), std::move(points), 10);
}

}  // namespace

PartReportInput SamplePartReport(bool thumbnails) {
  PartReportInput input;
  const std::vector<SampleMeasurement> samples = Measurements();
  for (std::size_t i = 0; i < samples.size(); ++i) input.measurements.push_back(MakeRecord(i, samples[i]));
  input.statistics = StatisticsOf(input.measurements);
  input.calibrations = {Calibration("RH-0001", 1, false), Calibration("RH-0001", 2, false),
                        Calibration("RH-0001", 3, true), Calibration("RH-0002", 1, true)};
  if (thumbnails) {
    // Worst rivets 1, 2 and 4 have an archived frame; 3 and 5 do not.
    for (const int rank : {0, 1, 3}) {
      input.thumbnails_png[input.statistics.worst_rivets(rank).result_id()] = ThumbnailPng(rank);
    }
  }
  input.control_charts = DeviceCharts(input.measurements);
  input.control_charts.push_back(PositionChart());
  input.scope = std::string("aircraft serial ") + kSerial;
  input.generated_at.set_seconds(kFirstMeasurementS + std::int64_t{2} * 86400);
  input.server_version = "0.1.0";
  return input;
}

}  // namespace rivet::report
