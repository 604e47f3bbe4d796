#pragma once
// Tolerance statistics of one aircraft part, from its stored measurements (pure C++; the
// repository supplies the rows).
//
// A rivet is identified by (aircraft serial, rivet id). Its current status is its latest
// measurement: a rivet re-measured after rework counts once, with the new result. The
// "current" figures are over rivets; the "all" counts are over every measurement.
//
// Process capability (core/stats/capability.h: Pp / Ppk from the overall sigma, Cp / Cpk from the
// within sigma, intervals, Anderson-Darling) is of mean heights against the two-sided band
// [-tolerance, +tolerance], in production order (time of measurement):
//   part            the rivets' current mean heights; subgroups are the aircraft serials (one
//                   part of one aircraft, riveted together), so the within sigma is pooled
//                   within aircraft when two or more have two or more rivets, else the moving
//                   range of all rivets in the order measured
//   rivet position  one rivet id across aircraft: each serial's current mean height, in the
//                   order measured, moving range (positions on two or more aircraft)
//   device          every measurement of the head on the part, in order, moving range
// Rivets whose verdict is
// INCONCLUSIVE for lack of a head (no rivet points) are counted, but their heights are not
// used in the height figures. Percentiles interpolate linearly between order statistics
// (type 7 of Hyndman & Fan, the default of R and NumPy).
//
// A degraded result is one measured on one grid only (red or blue alone, the other unusable):
// its heights stand, but without the red/blue cross-check. They are counted per rivet (current),
// over all measurements and per breakdown, so that a device that loses a grid shows.
#include <string>
#include <vector>

#include "core/stats/capability.h"
#include "core/stats/measurement_summary.h"

namespace rivet::core {

// A rivet whose frame showed no head has no height to speak of; it still counts as measured.
bool HasHeight(const MeasurementSummary& m);
// Later in time; of two at the same microsecond the larger result id, so that the answer does
// not depend on the order of the input (the rule "a rivet's current status is its latest").
bool IsLater(const MeasurementSummary& a, const MeasurementSummary& b);

struct PartStatisticsOptions {
  // Band for Cp / Cpk and the histogram, um; <= 0: the tolerance of the latest measurement.
  double tolerance_um = 0.0;
  // The API's documented ranges (statistics.proto): a larger answer would only be a larger
  // message, and the bounds are what a client may rely on.
  static constexpr int kMaxHistogramBins = 200;
  static constexpr int kMaxWorstCount = 1000;
  int histogram_bins = 20;  // over [-1.5 T, +1.5 T], plus an under- and an overflow count; 1..200
  int worst_count = 10;     // rivets with the largest |max height| first; 0..1000
  CapabilityOptions capability;
  std::string Check() const;
};

struct VerdictCounts {
  int pass = 0, fail = 0, inconclusive = 0;
  int total() const { return pass + fail + inconclusive; }
};

struct HeightSummary {
  int count = 0;
  double mean_um = 0.0, stddev_um = 0.0, min_um = 0.0, max_um = 0.0;
  double p05_um = 0.0, p50_um = 0.0, p95_um = 0.0;
};

struct Histogram {
  std::vector<double> edges_um;  // bins + 1 edges
  std::vector<int> counts;       // bins
  int underflow = 0, overflow = 0;
};

struct Breakdown {  // one calibration version or one device
  std::string key;  // "RH-0001 v3" or "RH-0001"
  VerdictCounts measurements;
  HeightSummary mean_height;  // over its measurements' mean heights
  int degraded_measurements = 0;
  Capability capability;  // of its measurements' mean heights (device breakdowns only)
};

struct PositionCapability {  // one rivet position across aircraft
  std::string rivet_id;
  Capability capability;
};

struct PartStatistics {
  std::string part_number;
  double tolerance_um = 0.0;
  int rivets_measured = 0;
  VerdictCounts current;                     // per rivet, latest measurement
  VerdictCounts all;                         // every measurement
  int degraded_rivets = 0;                   // rivets whose latest measurement is degraded
  int degraded_measurements = 0;             // every degraded measurement
  HeightSummary mean_height;                 // of the rivets' current mean heights
  double out_of_tolerance_points_pct = 0.0;  // current rivets' points beyond tolerance, % of their points
  Capability capability;                     // of the rivets' current mean heights
  Histogram histogram;
  std::vector<MeasurementSummary> rivets;             // current status per rivet, by serial then rivet id
  std::vector<MeasurementSummary> worst;              // up to worst_count of `rivets`
  std::vector<Breakdown> by_calibration;              // sorted by device, then version (v2 before v10)
  std::vector<Breakdown> by_device;                   // sorted by key, each with its capability
  std::vector<PositionCapability> by_rivet_position;  // rivet ids on >= 2 aircraft, by rivet id
};

// `measurements`: one part's rows, any order. Throws std::invalid_argument for bad options.
PartStatistics ComputePartStatistics(const std::string& part_number,
                                     const std::vector<MeasurementSummary>& measurements,
                                     const PartStatisticsOptions& options);

}  // namespace rivet::core
