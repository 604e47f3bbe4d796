#pragma once
// Type 1 gauge study (VDA 5 / Bosch booklet 10 "procedure 1"; Minitab's "Type 1 Gage Study"):
// one reference part of known value x_m, measured repeatedly (Bosch and VDA ask for at least 25
// readings, 50 preferred) by one appraiser; it judges the gauge alone, its repeatability and its
// bias, against the tolerance width T = USL - LSL of the characteristic.
//
//   mean, s                 of the n readings (s the sample standard deviation, n - 1)
//   bias = mean - x_m,      t = bias / (s / sqrt(n)), two-sided p-value from t(n - 1): the bias
//                           is significant when p < bias_alpha (AIAG 4th ed. ch. III B "Bias")
//   Cg  = (K/100 T) / (L s)                    the spread of L s against K % of the tolerance
//   Cgk = (K/200 T - |bias|) / (L/2 s)         the same, the bias taken off half the band
//   %Var(repeatability) = K / Cg, %Var(repeatability and bias) = K / Cgk   (in %, as Minitab)
// with K = 20 % and L = 6 by default (the common VDA 5 / Bosch booklet 10 convention; some
// companies use K = 15 or L = 4). The gauge is capable when Cg and Cgk are both >= 1.33.
//
// Cgk goes negative when the bias exceeds K/200 T; it is reported as computed. A study whose
// readings are all equal (s = 0) is refused: the resolution is too coarse for the study.
//
// Resolution: the gauge's resolution (the smallest step its readings can show) against the
// tolerance, %RE = 100 resolution / T, adequate when at most 5 % (VDA 5, 2nd ed., 2011, and
// Bosch booklet 10: "resolution <= 5 % of T"; AIAG MSA 4th ed., ch. I section E, asks for a tenth
// of the tolerance or of the process variation, which 5 % of T satisfies). VDA 5 makes it a
// precondition of the study, so the result reports it beside Cg / Cgk; `capable` stays the
// verdict on Cg and Cgk alone. The resolution is the caller's to state (a digital gauge's display
// step; for this optical head, the step its reported heights are rounded to): unset, it is not
// checked, and the result says so rather than guess it from the readings.
#include <optional>
#include <string>
#include <vector>

namespace rivet::core {

struct Type1StudyOptions {
  double percent_of_tolerance = 20.0;   // K
  double sigma_multiplier = 6.0;        // L
  double capable_index = 1.33;          // Cg and Cgk at least this: capable
  double bias_alpha = 0.05;             // bias significant when its p-value is below this
  int minimum_readings = 25;            // fewer readings are refused (Bosch booklet 10: >= 25)
  double resolution = 0.0;              // the gauge's resolution, unit of the readings; <= 0: not checked
  double max_resolution_percent = 5.0;  // resolution at most this % of T: adequate (VDA 5)
  std::string Check() const;
};

// The readings' moments: what the study needs of them.
struct Type1Moments {
  int count = 0;
  double mean = 0.0;
  double stddev = 0.0;  // sample standard deviation (n - 1)
};

struct Type1StudyResult {
  Type1Moments readings;
  double reference = 0.0;
  double tolerance_width = 0.0;
  double bias = 0.0;
  double bias_t = 0.0;
  double bias_p = 1.0;  // two-sided
  bool bias_significant = false;
  double cg = 0.0;
  double cgk = 0.0;
  double percent_var_repeatability = 0.0;           // K / Cg
  double percent_var_repeatability_and_bias = 0.0;  // K / Cgk
  bool capable = false;                             // Cg and Cgk >= capable_index
  std::optional<double> percent_resolution;         // 100 resolution / T; unset: no resolution given
  std::optional<bool> resolution_adequate;          // percent_resolution <= max_resolution_percent
};

// The study from its readings (in the unit of `reference` and `tolerance_width`). Throws
// InvalidInputError: fewer than minimum_readings readings, a non-finite reading, a tolerance
// width <= 0, or readings without spread.
Type1StudyResult AnalyseType1Study(const std::vector<double>& readings, double reference,
                                   double tolerance_width, const Type1StudyOptions& options = {});

// The same from the readings' moments (a published example that prints only mean, s and n, or
// a caller that keeps running sums). Same refusals, minimum_readings applied to `moments.count`.
Type1StudyResult AnalyseType1Moments(const Type1Moments& moments, double reference, double tolerance_width,
                                     const Type1StudyOptions& options = {});

}  // namespace rivet::core
