#pragma once
// Gauge repeatability and reproducibility, type 2 study, crossed design, ANOVA method
// (AIAG, Measurement Systems Analysis Reference Manual, 4th ed., 2010, ch. III section B,
// "Analysis of Variance (ANOVA) Method"; Montgomery, Introduction to Statistical Quality
// Control, section "Gauge and measurement system capability studies").
//
// The study: p parts, each measured n times (trials) by each of k appraisers (for this head:
// heads or re-positionings), every part by every appraiser (crossed), the same n everywhere
// (balanced). The model is the two-way random-effects model with interaction
//     y_ijk = mu + P_i + A_j + (PA)_ij + E_ijk,
// and the two-way ANOVA table splits the total sum of squares into part, appraiser, part x
// appraiser interaction and repeatability (error, "equipment"):
//     SS_P = k n sum_i (ybar_i.. - ybar)^2            df p - 1
//     SS_A = p n sum_j (ybar_.j. - ybar)^2            df k - 1
//     SS_E = sum_ijk (y_ijk - ybar_ij.)^2             df p k (n - 1)
//     SS_PA = SS_T - SS_P - SS_A - SS_E               df (p - 1)(k - 1)
// With random factors the expected mean squares are E[MS_E] = s2_E, E[MS_PA] = s2_E + n s2_PA,
// E[MS_A] = s2_E + n s2_PA + p n s2_A, E[MS_P] = s2_E + n s2_PA + k n s2_P, so the interaction
// is tested against MS_E and the main effects against MS_PA (as Minitab prints them; the AIAG
// manual's own table divides all three by MS_E - only the F and p columns of the main effects
// differ, the variance components do not).
//
// When the interaction's p-value exceeds `interaction_pool_alpha` (0.25 by default, as AIAG and
// Minitab before release 19 do; Minitab 19 and later use 0.05), it is pooled into the error: the
// table is recomputed without it, MS_E' = (SS_PA + SS_E) / (df_PA + df_E), and the main effects
// are tested against MS_E'. The variance components are then (negative estimates set to zero, as
// AIAG and Minitab do)
//     s2_E  = MS_E                      repeatability, EV
//     s2_PA = (MS_PA - MS_E) / n        interaction (zero when pooled)
//     s2_A  = (MS_A - MS_PA) / (p n)    appraiser (MS_E' in place of MS_PA when pooled)
//     s2_P  = (MS_P - MS_PA) / (k n)    part, PV (likewise)
// and AV = sqrt(s2_A + s2_PA) (reproducibility), GRR = sqrt(EV^2 + AV^2), TV = sqrt(GRR^2 + PV^2).
// Each component is reported as a standard deviation, its study variation (multiplier x sd; 6 by
// default as AIAG 4th ed. and Minitab, 5.15 in older editions), % of total variation (sd / TV,
// the AIAG %EV, %AV, %GRR, %PV), % contribution (variance / TV^2) and % of the tolerance
// (study variation / tolerance width, when a width is given). The number of distinct categories
// is ndc = floor(1.41 PV / GRR) (AIAG: truncated, not rounded), at least 1 (as Minitab: with no
// part variation the parts fall in one category; distinct_categories_note says so). The verdict
// on %GRR (of the total variation, and separately of the tolerance): below 10 % acceptable, 10 %
// to 30 % conditionally acceptable, above 30 % unacceptable (AIAG 4th ed., ch. II section D).
//
// Confidence intervals (two-sided, `confidence_level`, 95 % by default) by the modified
// large-sample (MLS) method of Burdick, Borror and Montgomery, Design and Analysis of Gauge R&R
// Studies (ASA-SIAM, 2005), ch. 3 (and their review, J. Quality Technology 35 (2003) 342-354),
// from the final table's mean squares S_P, S_A, S_T (the term the parts are tested against: the
// interaction, or the pooled error), S_E and their degrees of freedom n_P, n_A, n_T, n_E. With
// G_i = 1 - 1 / F(1 - a/2; n_i, inf) and H_i = 1 / F(a/2; n_i, inf) - 1 (F(q; ., .) the q quantile):
//   s2_E exactly: [(1 - G_E) S_E, (1 + H_E) S_E]          (with interaction; pooled, S_E is S_T)
//   a sum of mean squares, gamma = sum c_i S_i (c_i > 0): GRR^2 = (S_A + c_T S_T + c_E S_E) / (p n)
//   and TV^2, the Graybill-Wang bounds gamma -/+ sqrt(sum (G_i | H_i)^2 c_i^2 S_i^2)
//   PV^2 = (S_P - S_T) / (k n), a difference: the bounds with the cross terms G_PT, H_PT
//   PV^2 / GRR^2, a ratio: L = p (1 - G_P)(S_P - F1 S_T) / (k (1 - G_P) F3 S_A + k c_T S_T + k c_E S_E),
//   U likewise with 1 + H_P, F2, F4 (F1, F2 = F(1 - a/2 | a/2; n_P, n_T), F3, F4 = F(.; n_P, n_A))
// where c_T = p - 1, c_E = p (n - 1) with the interaction and c_T = p n - 1, c_E = 0 pooled.
// %GRR = 100 sqrt(1 / (1 + PV^2 / GRR^2)) and 1.41 PV / GRR are monotone in that ratio, so its
// bounds give theirs. Lower bounds below zero are reported as zero. The intervals are of the
// model's parameters; the data-dependent pooling decision is not accounted for. The pooled case
// uses the same formulas with the pooled error as S_T (the no-interaction model's mean squares);
// those constants were checked by the coverage test (gauge_rr_intervals_test.cc), not against a
// printed no-interaction table.
//
// Trade-offs: the ANOVA method needs a balanced design, which is why a missing or duplicated
// cell is refused rather than estimated (REML would take unbalanced data but is not what AIAG
// or the quality engineer's spreadsheet computes). The total variation comes from the parts in
// the study, so %GRR of TV is only meaningful when the parts span the production range; %GRR of
// the tolerance does not depend on that choice.
#include <optional>
#include <string>
#include <vector>

namespace rivet::core {

// One reading of the study. The unit of `value` is the caller's (um for rivet heights); every
// result below is in that unit. Parts and appraisers are named by any non-empty string, trials
// by any integer; each (part, appraiser, trial) must occur exactly once.
struct GaugeMeasurement {
  std::string part;
  std::string appraiser;
  int trial = 0;
  double value = 0.0;
};

struct GaugeStudyOptions {
  double interaction_pool_alpha = 0.25;     // pool the interaction when its p-value is above this (1: never)
  double study_variation_multiplier = 6.0;  // sd -> study variation (6: 99.73 %, 5.15: 99 %)
  double tolerance_width = 0.0;             // USL - LSL in the unit of the values; <= 0: none
  double acceptable_percent = 10.0;         // %GRR below this: acceptable
  double unacceptable_percent = 30.0;       // %GRR above this: unacceptable
  double ndc_factor = 1.41;                 // ndc = floor(ndc_factor PV / GRR), AIAG's sqrt(2)
  double confidence_level = 0.95;           // of the MLS intervals, in (0, 1)
  std::string Check() const;
};

enum class GaugeVerdict { kAcceptable, kConditional, kUnacceptable };
const char* GaugeVerdictName(GaugeVerdict verdict);  // "ACCEPTABLE", "CONDITIONAL", "UNACCEPTABLE"
// The AIAG rule on a %GRR: < acceptable_percent, up to unacceptable_percent, above.
GaugeVerdict GaugeVerdictFor(double percent_grr, const GaugeStudyOptions& options);

// One line of an ANOVA table; `f` and `p` are empty for the repeatability and total lines.
struct AnovaRow {
  int df = 0;
  double ss = 0.0;
  double ms = 0.0;  // ss / df (0 for the total line)
  std::optional<double> f;
  std::optional<double> p;
};

struct AnovaTable {
  bool has_interaction = true;  // false: the table after pooling the interaction into the error
  AnovaRow part;
  AnovaRow appraiser;
  AnovaRow interaction;    // all zero when !has_interaction
  AnovaRow repeatability;  // the error term (pooled when !has_interaction)
  AnovaRow total;
};

struct GaugeComponent {
  double variance = 0.0;
  double sd = 0.0;
  double study_variation = 0.0;             // study_variation_multiplier x sd
  double percent_total_variation = 0.0;     // 100 sd / TV: AIAG's %EV, %AV, %GRR, %PV
  double percent_contribution = 0.0;        // 100 variance / TV^2
  std::optional<double> percent_tolerance;  // 100 study_variation / tolerance width
};

// A two-sided confidence interval and the point estimate it is about.
struct ConfidenceInterval {
  double estimate = 0.0;
  double lower = 0.0;
  double upper = 0.0;
};

// The MLS intervals of a study (variances in the unit of the values squared).
struct GaugeStudyIntervals {
  double confidence_level = 0.0;
  ConfidenceInterval repeatability_variance;  // EV^2 (exact, chi-square)
  ConfidenceInterval part_variance;           // PV^2
  ConfidenceInterval grr_variance;            // GRR^2
  ConfidenceInterval total_variance;          // TV^2
  ConfidenceInterval percent_grr;             // %GRR of the total variation, 100 GRR / TV
  ConfidenceInterval ndc_ratio;               // ndc_factor PV / GRR before truncation
};

struct GaugeStudyResult {
  int parts = 0, appraisers = 0, trials = 0;
  std::vector<std::string> part_names;       // in the order of their first reading
  std::vector<std::string> appraiser_names;  // likewise
  double grand_mean = 0.0;

  AnovaTable with_interaction;                    // always computed
  std::optional<AnovaTable> without_interaction;  // present when the interaction was pooled
  bool interaction_pooled = false;
  const AnovaTable& final_table() const {
    return interaction_pooled ? *without_interaction : with_interaction;
  }

  GaugeComponent repeatability;    // EV
  GaugeComponent appraiser;        // the appraiser main effect alone
  GaugeComponent interaction;      // part x appraiser (zero when pooled)
  GaugeComponent reproducibility;  // AV: appraiser and interaction
  GaugeComponent grr;              // GRR
  GaugeComponent part;             // PV
  GaugeComponent total;            // TV

  int distinct_categories = 0;                         // ndc, at least 1
  std::string distinct_categories_note;                // why ndc is 1 when it was raised to 1; else empty
  GaugeVerdict verdict = GaugeVerdict::kUnacceptable;  // on %GRR of the total variation
  std::optional<GaugeVerdict> verdict_tolerance;       // on %GRR of the tolerance, when given
  GaugeStudyIntervals intervals;                       // MLS, at options.confidence_level
};

// The study from its readings. Throws InvalidInputError (core/util/error.h) naming what to fix:
// fewer than 2 parts, appraisers or trials, an empty name, a non-finite value, a duplicated
// reading, a missing (part, appraiser, trial) cell, or readings without any repeatability
// variation (every trial of every cell equal: the gauge's resolution is too coarse for a study).
GaugeStudyResult AnalyseGaugeStudy(const std::vector<GaugeMeasurement>& measurements,
                                   const GaugeStudyOptions& options = {});

// The MLS intervals of a study's final table (see above); AnalyseGaugeStudy fills
// result.intervals with them. `confidence_level` in (0, 1).
GaugeStudyIntervals MlsIntervals(const GaugeStudyResult& study, double confidence_level, double ndc_factor);

}  // namespace rivet::core
