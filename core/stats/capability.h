#pragma once
// Process capability and performance of one characteristic against its specification limits,
// named and computed as AIAG (SPC manual, 2nd ed., 2005) and ISO 22514-2 do:
//
//   Pp  = (USL - LSL) / (6 sigma_overall)     Ppk = min(USL - mean, mean - LSL) / (3 sigma_overall)
//   Cp  = (USL - LSL) / (6 sigma_within)      Cpk = min(USL - mean, mean - LSL) / (3 sigma_within)
//
// sigma_overall is the sample standard deviation of every value (n - 1 degrees of freedom).
// sigma_within is the short-term sigma, what the process does without shifts and drifts:
//   - moving range (individual values in production order): MRbar / d2, d2 = 1.128 (span 2);
//     nu = n - 1 degrees of freedom (Minitab: k - span + 1)
//   - pooled (values in subgroups, e.g. the rivets of one aircraft's part): Sp / c4(d + 1),
//     Sp = sqrt(sum over subgroups of sum (x - subgroup mean)^2 / d), d = sum (n_i - 1)
//     (Minitab's default, with its unbiasing constant); nu = d.
// A process that drifts has sigma_within < sigma_overall, hence Cp > Pp: the drift is what an
// engineer could remove.
//
// Confidence intervals, two-sided, at `confidence_level`:
//   Cp, Pp   chi-square: index * sqrt(chi2(alpha/2; nu) / nu) .. index * sqrt(chi2(1 - alpha/2; nu) / nu)
//   Cpk, Ppk Bissell (1990): index -+ z(1 - alpha/2) sqrt(1 / (9 n) + index^2 / (2 nu))
// (Montgomery, Introduction to Statistical Quality Control 6th ed., eqs. 8.19 and 8.25 with
// nu = n - 1; Minitab's "Methods and formulas" with nu of the within sigma.)
//
// The indices assume normally distributed values; the Anderson-Darling test (statistic A^2,
// p-value from A*^2 = A^2 (1 + 0.75 / n + 2.25 / n^2) by the piecewise formulas of D'Agostino &
// Stephens, Goodness-of-Fit Techniques, 1986, Table 4.9, as Minitab and IMSL) says whether they
// mean anything: `meaningful` is false when normality is rejected at `normality_alpha`, or when
// it cannot be tested (fewer than kMinimumNormalityValues values).
#include <string>
#include <vector>

namespace rivet::core {

struct SpecificationLimits {
  double lower_um = 0.0, upper_um = 0.0;  // LSL < USL
};

struct CapabilityOptions {
  double confidence_level = 0.95;  // of every interval, within (0, 1)
  double normality_alpha = 0.05;   // the Anderson-Darling test's level, within (0, 1)
  std::string Check() const;       // empty when valid
};

struct IndexEstimate {
  bool defined = false;                          // false: no spread, or too few values (see Capability::note)
  double value = 0.0, lower = 0.0, upper = 0.0;  // dimensionless; the interval at confidence_level
};

struct AndersonDarling {
  static constexpr int kMinimumNormalityValues = 8;  // Stephens' approximations hold from n = 8
  bool defined = false;
  double a_squared = 0.0;           // A^2, estimated mean and sigma
  double a_squared_adjusted = 0.0;  // A*^2 = A^2 (1 + 0.75 / n + 2.25 / n^2)
  double p_value = 0.0;             // in [0, 1]
};

enum class WithinSigmaMethod { kMovingRange, kPooledSubgroups };
const char* WithinSigmaMethodName(WithinSigmaMethod method);  // "moving range", "pooled subgroups"

struct Capability {
  SpecificationLimits limits;
  int sample_size = 0;
  int subgroup_count = 0;  // pooled: subgroups with >= 2 values; moving range: 0
  double confidence_level = 0.95;
  double mean_um = 0.0;
  double overall_sigma_um = 0.0;  // sample standard deviation
  double within_sigma_um = 0.0;
  WithinSigmaMethod within_method = WithinSigmaMethod::kMovingRange;
  double within_degrees_of_freedom = 0.0;
  IndexEstimate pp, ppk, cp, cpk;
  AndersonDarling normality;
  bool normality_rejected = false;  // p < normality_alpha
  bool meaningful = false;          // indices defined, normality tested and not rejected
  std::string note;                 // why the indices are undefined or not meaningful; empty otherwise
};

// Anderson-Darling test of normality with mean and sigma estimated from `values`.
AndersonDarling TestNormality(const std::vector<double>& values_um);

// Individual values in production order: the within sigma from the moving range.
Capability AnalyseCapability(const std::vector<double>& values_in_order_um, const SpecificationLimits& limits,
                             const CapabilityOptions& options = {});

// Values in subgroups (each in production order): pooled within sigma when at least two
// subgroups have two or more values; otherwise the moving range of all values, in order.
Capability AnalyseCapabilityInSubgroups(const std::vector<std::vector<double>>& subgroups_um,
                                        const SpecificationLimits& limits,
                                        const CapabilityOptions& options = {});

}  // namespace rivet::core
