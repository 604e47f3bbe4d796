#pragma once
// Gauge repeatability and reproducibility, crossed design, the AIAG average-and-range (Xbar/R)
// method (AIAG, Measurement Systems Analysis Reference Manual, 4th ed., 2010, ch. III section B,
// "Average and Range Method", its GRR data collection sheet and report of the worked example). The same
// study and input as the ANOVA method (gauge_rr.h), reported beside it because it is what a
// quality engineer's spreadsheet and most supplier PPAP forms compute; it cannot separate the
// part x appraiser interaction (it is absorbed in EV and AV) and it wastes information, which is
// why AIAG prefers ANOVA. From p parts, k appraisers, n trials:
//     Rbar   = the mean over appraisers and parts of the range of each cell's n trials
//     Xdiff  = max - min of the k appraiser averages
//     Rp     = max - min of the p part averages (over appraisers and trials)
//     EV = Rbar K1,  AV = sqrt((Xdiff K2)^2 - EV^2 / (p n))  (0 when negative),
//     GRR = sqrt(EV^2 + AV^2),  PV = Rp K3,  TV = sqrt(GRR^2 + PV^2)
// as standard deviations, with %EV = 100 EV / TV and so on, study variation = multiplier x sd
// and % of tolerance as in gauge_rr.h, and ndc = floor(1.41 PV / GRR) by the same rule.
// The constants are K = 1 / d2 of the range of normal samples: K1 = 1 / d2(n) (the mean range of
// n readings, the many cell ranges averaged), K2 = 1 / d2*(k, 1) and K3 = 1 / d2*(p, 1) (one range
// of k, resp. p, averages: d2* for one subgroup, sqrt(E[W^2]), Duncan's Table D3 g = 1). AIAG
// tabulates them to 4 decimals (K1 0.8862, 0.5908 for 2, 3 trials; K2 0.7071, 0.5231 for 2, 3
// appraisers; K3 0.7071 ... 0.3146 for 2 ... 10 parts) and its examples compute with those; so
// does this method, computing d2 and d2*(m, 1) by numerical integration for any m (the test
// checks that they round to AIAG's table) and rounding K to 4 decimals as AIAG prints it.
#include <optional>
#include <string>
#include <vector>

#include "core/stats/gauge_rr.h"

namespace rivet::core {

// Moments of the range W of m independent standard normal readings (m >= 2): d2 = E[W],
// d3 = sd(W), and d2* for one subgroup, sqrt(E[W^2]) = sqrt(d2^2 + d3^2).
struct NormalRangeMoments {
  double d2 = 0.0;
  double d3 = 0.0;
  double d2_star_one = 0.0;
};
// Throws InvalidInputError when m < 2 or m > kMaxRangeSampleSize.
NormalRangeMoments RangeMomentsOfNormalSample(int m);
inline constexpr int kMaxRangeSampleSize = 100;

// AIAG's constants, 1 / d2 rounded to 4 decimals as the manual tabulates them.
double AiagK1(int trials);      // 1 / d2(trials)
double AiagK2(int appraisers);  // 1 / d2*(appraisers, 1)
double AiagK3(int parts);       // 1 / d2*(parts, 1)

// The range statistics of a study: what the method needs of the readings (a published example
// that prints only these, or a caller with its own data sheet, can start from them).
struct GaugeRangeStatistics {
  int parts = 0, appraisers = 0, trials = 0;
  double average_range = 0.0;                 // Rbar, unit of the values
  double appraiser_average_difference = 0.0;  // Xdiff
  double part_average_range = 0.0;            // Rp
};

struct GaugeRangeMethodResult {
  GaugeRangeStatistics statistics;
  std::vector<std::string> part_names;       // in the order of their first reading
  std::vector<std::string> appraiser_names;  // likewise
  std::vector<double> appraiser_averages;    // in the order of appraiser_names
  std::vector<double> part_averages;         // in the order of part_names
  double k1 = 0.0, k2 = 0.0, k3 = 0.0;       // the constants applied
  // The range chart's upper limit D4 Rbar, D4 = 1 + 3 d3(n) / d2(n); AIAG asks that a cell
  // whose range exceeds it be re-measured (or the appraiser retrained) before the study counts.
  double range_upper_limit = 0.0;
  int ranges_above_limit = 0;  // how many of the p k cell ranges exceed it (0 from statistics alone)

  GaugeComponent repeatability;    // EV
  GaugeComponent reproducibility;  // AV
  GaugeComponent grr;              // GRR
  GaugeComponent part;             // PV
  GaugeComponent total;            // TV
  int distinct_categories = 0;
  std::string distinct_categories_note;
  GaugeVerdict verdict = GaugeVerdict::kUnacceptable;
  std::optional<GaugeVerdict> verdict_tolerance;
};

// The study from its readings; the same refusals as AnalyseGaugeStudy (unbalanced, duplicated,
// non-finite, fewer than 2 levels, every cell range zero), and `options.interaction_pool_alpha`
// does not apply (the method has no interaction term).
GaugeRangeMethodResult AnalyseGaugeStudyRangeMethod(const std::vector<GaugeMeasurement>& measurements,
                                                    const GaugeStudyOptions& options = {});

// The same from the range statistics. Throws InvalidInputError on counts below 2, a negative or
// non-finite statistic, or a zero average range.
GaugeRangeMethodResult AnalyseGaugeRanges(const GaugeRangeStatistics& statistics,
                                          const GaugeStudyOptions& options = {});

}  // namespace rivet::core
