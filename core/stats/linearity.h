#pragma once
// Gauge linearity and bias study (AIAG, Measurement Systems Analysis Reference Manual, 4th ed.,
// 2010, ch. III section B, "Guidelines for Determining Linearity"; Minitab's "Gage Linearity and
// Bias Study"): g reference parts of certified values x_i spanning the operating range, each
// measured m_i >= 2 times by one appraiser. Every reading's bias y = reading - x is regressed on
// the reference by least squares, y = b + a x, over all N = sum m_i readings:
//     a = S_xy / S_xx, b = ybar - a xbar, s = sqrt(sum (y - b - a x)^2 / (N - 2)),
//     se(a) = s / sqrt(S_xx), se(b) = s sqrt(1 / N + xbar^2 / S_xx),
//     t_a = a / se(a), t_b = b / se(b), two-sided p from t(N - 2), and their CIs,
//     the band b + a x0 -/+ t(1 - alpha/2; N - 2) s sqrt(1 / N + (x0 - xbar)^2 / S_xx).
// AIAG accepts the gauge's linearity when the "bias = 0" line lies within that band over the
// operating range, taken as the smallest to the largest reference (tested exactly, not at
// sampled points): `bias_zero_within_band`. It is equivalent to neither t test
// alone; the manual also asks for both a = 0 and b = 0 not to be rejected (`slope_significant`,
// `intercept_significant`). With a process variation PV (6 sigma of the process, or the tolerance
// width; optional), Minitab's figures follow: linearity = |a| PV, %linearity = 100 |a|, and per
// reference %bias = 100 |bias| / PV. Per reference the mean bias is also tested against zero
// with its own readings' t (AIAG's bias study, independent sample method, on each reference).
//
// Trade-offs: ordinary least squares on every reading (not on the g means) is what AIAG and
// Minitab compute; it weights references by their trial counts. Non-constant repeatability
// across the range violates its assumption; the per-reference standard deviations are reported
// so that it can be seen.
#include <optional>
#include <string>
#include <vector>

namespace rivet::core {

// One reading of a reference part of certified value `reference` (both in the caller's unit).
struct LinearityReading {
  double reference = 0.0;
  double value = 0.0;
};

struct LinearityStudyOptions {
  double alpha = 0.05;                     // two-sided level of the tests, the CIs and the band
  double process_variation = 0.0;          // PV for linearity and %bias; <= 0: not given
  int minimum_readings_per_reference = 2;  // fewer are refused
  int minimum_references = 3;              // AIAG: at least 5; a line through 2 tests nothing
  std::string Check() const;
};

struct ReferenceBias {
  double reference = 0.0;
  int count = 0;
  double mean_bias = 0.0;
  double stddev = 0.0;                 // of the readings (n - 1)
  double t = 0.0;                      // mean_bias / (stddev / sqrt(count)); 0 when stddev is 0
  double p = 1.0;                      // two-sided, from t(count - 1)
  std::optional<double> percent_bias;  // 100 |mean_bias| / PV
};

struct LinearityCoefficient {
  double value = 0.0;
  double standard_error = 0.0;
  double t = 0.0;
  double p = 1.0;                   // two-sided, t(N - 2)
  double lower = 0.0, upper = 0.0;  // the (1 - alpha) CI
};

struct LinearityStudyResult {
  std::vector<ReferenceBias> references;  // by increasing reference
  int readings = 0;                       // N
  double mean_bias = 0.0;                 // over all readings
  LinearityCoefficient slope;             // a, bias per unit of reference (dimensionless)
  LinearityCoefficient intercept;         // b, the unit of the values
  double residual_sd = 0.0;               // s
  double r_squared = 0.0;
  double t_critical = 0.0;             // t(1 - alpha/2; N - 2)
  bool slope_significant = false;      // p(a) < alpha
  bool intercept_significant = false;  // p(b) < alpha
  // The band at the smallest and largest reference, and whether bias 0 lies inside it at both.
  double band_lower_at_min = 0.0, band_upper_at_min = 0.0;
  double band_lower_at_max = 0.0, band_upper_at_max = 0.0;
  bool bias_zero_within_band = false;
  std::optional<double> linearity;          // |a| PV
  std::optional<double> percent_linearity;  // 100 |a|, reported with PV as Minitab does
  bool acceptable = false;                  // bias_zero_within_band and neither coefficient significant
};

// Throws InvalidInputError naming what to fix: bad options, a non-finite value, fewer references
// than minimum_references, a reference with fewer than minimum_readings_per_reference readings,
// or residuals of exactly zero (s = 0: the line's tests are undefined).
LinearityStudyResult AnalyseLinearityStudy(const std::vector<LinearityReading>& readings,
                                           const LinearityStudyOptions& options = {});

}  // namespace rivet::core
