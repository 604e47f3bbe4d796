#pragma once
// Individuals and moving-range (I-MR) control chart, and Nelson's tests 1 to 4 (Nelson, "The
// Shewhart control chart - tests for special causes", J. Quality Technology 16(4), 1984; not the
// Western Electric rules of the Statistical Quality Control Handbook, 1956, whose rules 2-4 are
// zone rules: 2 of 3 beyond 2 sigma, 4 of 5 beyond 1 sigma, 8 on one side;
// Montgomery, Introduction to Statistical Quality Control, section "Control charts for
// individual measurements").
//
// For one value per sample (a rivet position's mean height across aircraft serials, or a
// device's results over time), in time order x_1 .. x_m:
//   MR_i   = |x_i - x_{i-1}|                      (i = 2 .. m: the moving range of span 2)
//   centre = mean of the baseline points, MRbar = mean of the baseline's moving ranges
//   sigma  = MRbar / d2, d2 = 1.128 (span 2)
//   I chart:  UCL/LCL = centre +- 3 sigma
//   MR chart: centre MRbar, UCL = D4 MRbar = 3.267 MRbar, LCL = 0
// The baseline is the first N points (Phase I; all points when fewer exist, flagged), or a
// frozen baseline given by the caller (centre and sigma of an earlier, approved period): then
// MRbar = d2 sigma. Phase I points a quality engineer found an assignable cause for
// (`assignable_causes`) are left out of the centre and of MRbar: every moving range with such a
// point at either end is dropped, since a special cause inflates both ranges it takes part in
// (Montgomery, section 6.3: limits revised once the out-of-control points with an assignable
// cause are removed). The baseline must keep two points in a row. Sigma from the moving range rather than the
// sample standard deviation because a trend or a shift inflates s but hardly the point-to-point ranges
// (Nelson 1982).
//
// The rules (Nelson's tests 1 to 8), tested on every point (not only after the baseline), each
// against the centre line and sigma; "beyond k sigma" is strictly beyond, "within 1 sigma" is
// |x - centre| <= sigma, so that 7 and 8 are complementary:
//   1  one point beyond centre +- 3 sigma                 (strictly beyond)
//   2  nine points in a row on the same side of the centre (a point on the centre breaks it)
//   3  six points in a row steadily increasing or decreasing (six points, five steps; a tie
//      breaks the run)
//   4  fourteen points in a row alternating up and down    (fourteen points, thirteen steps)
//   5  two of three points in a row beyond 2 sigma, on the same side
//   6  four of five points in a row beyond 1 sigma, on the same side
//   7  fifteen points in a row within 1 sigma (either side: stratification, or limits too wide)
//   8  eight points in a row beyond 1 sigma, either side (none within 1 sigma: a mixture)
// The run lengths are options. A violation is reported once per maximal run that reaches the
// length, with the indices (0-based, into the caller's series) of every point of the run, so
// that a run of 12 on one side is one rule-2 violation of 12 points, not four overlapping ones;
// a rule-1 violation is the one point. For 5 and 6 a run is every group of 2 (4) points beyond
// the zone on one side that lie within 3 (5) consecutive points; groups that share a point make
// one violation, from its first such point to its last, every point between included.
// The caller maps indices to result ids. The rules' names are in nelson_rules.h.
//
// Which rules run is an option, `enabled_rules`: 1 to 4 by default, the set many plants use and
// the one rivetd has always answered; 5 to 8 are there to be switched on (AIAG and Minitab leave
// all eight available). Each rule added raises the false-alarm rate of a process in control, and
// 7 fires when the variation has dropped (or the limits are too wide), a reason to recompute the
// limits rather than a defect.
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/stats/nelson_rules.h"

namespace rivet::core {

// A baseline approved earlier, frozen: its centre and sigma, in the unit of the values.
struct FrozenBaseline {
  double centre = 0.0;
  double sigma = 0.0;  // > 0
};

struct ControlChartOptions {
  int baseline_count = 20;                     // the first N points set the limits (>= 2)
  std::optional<FrozenBaseline> frozen;        // when set, the limits come from it, not the data
  double sigma_multiplier = 3.0;               // limits at centre +- this x sigma (rule 1)
  double d2 = 1.128;                           // E[range of 2 normal values] / sigma
  double d4 = 3.267;                           // MR chart UCL = d4 MRbar
  int rule2_run = 9;                           // points on one side
  int rule3_run = 6;                           // points steadily increasing or decreasing
  int rule4_run = 14;                          // points alternating up and down
  int rule5_points = 2, rule5_window = 3;      // points beyond 2 sigma on one side, within a window
  int rule6_points = 4, rule6_window = 5;      // points beyond 1 sigma on one side, within a window
  int rule7_run = 15;                          // points within 1 sigma
  int rule8_run = 8;                           // points beyond 1 sigma, either side
  std::set<int> enabled_rules = {1, 2, 3, 4};  // the rules tested, each 1 .. 8
  // Phase I: indices (0-based) of points with an assignable cause, left out of the baseline's
  // centre and of every moving range they take part in (still charted and tested). Indices
  // beyond the baseline change nothing; ignored with a frozen baseline.
  std::set<int> assignable_causes;
  std::string Check() const;       // every option: "" or what is wrong
  std::string CheckRules() const;  // the rules' options alone, each problem naming its field
};

struct RuleViolation {
  int rule = 0;              // 1 .. 8
  std::vector<int> indices;  // the points that make it, ascending
};

struct ControlLimits {
  double centre = 0.0;
  double sigma = 0.0;
  double lcl = 0.0, ucl = 0.0;  // centre -+ sigma_multiplier sigma
};

struct IndividualsChart {
  ControlLimits individuals;
  double mr_centre = 0.0;                 // MRbar
  double mr_ucl = 0.0;                    // d4 MRbar (LCL 0)
  int baseline_points = 0;                // points the limits came from (0 with a frozen baseline)
  bool baseline_complete = false;         // the first N points existed (or the baseline was frozen)
  int baseline_span = 0;                  // the first points the baseline was drawn from
  std::vector<int> baseline_excluded;     // of those, the ones left out (an assignable cause)
  int baseline_moving_ranges = 0;         // moving ranges MRbar came from
  std::vector<double> moving_ranges;      // [i - 1] = |x_i - x_{i-1}|, m - 1 of them
  std::vector<int> moving_range_beyond;   // indices i of the points whose MR_i exceeds mr_ucl
  std::vector<RuleViolation> violations;  // ordered by first index, then rule
};

// The chart of a series in time order. Throws InvalidInputError: fewer than 2 values, a
// non-finite value, a baseline without spread (all its moving ranges 0), a frozen sigma <= 0.
IndividualsChart BuildIndividualsChart(const std::vector<double>& values,
                                       const ControlChartOptions& options = {});

// The enabled rules alone, against given limits (sigma > 0).
std::vector<RuleViolation> FindRuleViolations(const std::vector<double>& values, const ControlLimits& limits,
                                              const ControlChartOptions& options = {});

}  // namespace rivet::core
