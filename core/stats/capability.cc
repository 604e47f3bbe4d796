#include "core/stats/capability.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdio>

#include "core/stats/distributions.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr double kD2SpanTwo = 1.128;  // E[range of 2 normal values] / sigma, as control_chart.h

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  for (const double v : values) sum += v;
  return values.empty() ? 0.0 : sum / static_cast<double>(values.size());
}

// Sum of squares about the mean (not sum x^2 - n m^2: no cancellation).
double SquaresAboutMean(const std::vector<double>& values) {
  const double mean = Mean(values);
  double squares = 0.0;
  for (const double v : values) squares += (v - mean) * (v - mean);
  return squares;
}

// c4(m) = sqrt(2 / (m - 1)) Gamma(m / 2) / Gamma((m - 1) / 2): E[s] / sigma for m normal values.
double C4(double m) {
  return std::sqrt(2.0 / (m - 1.0)) * std::exp(std::lgamma(m / 2.0) - std::lgamma((m - 1.0) / 2.0));
}

// log P(Z <= z) without underflow to -inf for a far tail (the A^2 sum would be infinite).
double LogNormalCdf(double z) { return std::log(std::max(StandardNormalCdf(z), DBL_MIN)); }

// D'Agostino & Stephens (1986), Table 4.9: P(A*^2 >= a) for the normal, both parameters estimated.
double AndersonDarlingPValue(double a) {
  double p = 0.0;
  if (a >= 0.6) {
    p = std::exp(1.2937 - 5.709 * a + 0.0186 * a * a);
  } else if (a >= 0.34) {
    p = std::exp(0.9177 - 4.279 * a - 1.38 * a * a);
  } else if (a >= 0.2) {
    p = 1.0 - std::exp(-8.318 + 42.796 * a - 59.938 * a * a);
  } else {
    p = 1.0 - std::exp(-13.436 + 101.14 * a - 223.73 * a * a);
  }
  return std::clamp(p, 0.0, 1.0);
}

// Index and its chi-square interval (Cp, Pp): the index scales as 1 / sigma.
IndexEstimate SpreadIndex(double width_um, double sigma_um, double nu, double alpha) {
  IndexEstimate index;
  if (!(sigma_um > 0.0) || !(nu >= 1.0)) return index;
  index.defined = true;
  index.value = width_um / (6.0 * sigma_um);
  index.lower = index.value * std::sqrt(ChiSquareQuantile(alpha / 2.0, nu) / nu);
  index.upper = index.value * std::sqrt(ChiSquareQuantile(1.0 - alpha / 2.0, nu) / nu);
  return index;
}

// Index and its Bissell interval (Cpk, Ppk).
IndexEstimate CentredIndex(const Capability& c, double sigma_um, double nu, double alpha) {
  IndexEstimate index;
  if (!(sigma_um > 0.0) || !(nu >= 1.0)) return index;
  index.defined = true;
  index.value = std::min(c.limits.upper_um - c.mean_um, c.mean_um - c.limits.lower_um) / (3.0 * sigma_um);
  const double n = c.sample_size;
  const double half = StandardNormalQuantile(1.0 - alpha / 2.0) *
                      std::sqrt(1.0 / (9.0 * n) + index.value * index.value / (2.0 * nu));
  index.lower = index.value - half;
  index.upper = index.value + half;
  return index;
}

double MovingRangeSigma(const std::vector<double>& values) {
  if (values.size() < 2) return 0.0;
  double sum = 0.0;
  for (std::size_t i = 1; i < values.size(); ++i) sum += std::fabs(values[i] - values[i - 1]);
  return sum / static_cast<double>(values.size() - 1) / kD2SpanTwo;
}

void CheckOptions(const CapabilityOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw InvalidInputError("capability options: " + problem);
  }
}

// Everything but the within sigma, which the caller has set with its method and df.
void Complete(Capability& c, const std::vector<double>& values, const CapabilityOptions& options) {
  c.confidence_level = options.confidence_level;
  c.sample_size = static_cast<int>(values.size());
  c.mean_um = Mean(values);
  if (values.size() >= 2) c.overall_sigma_um = std::sqrt(SquaresAboutMean(values) / (values.size() - 1.0));
  c.normality = TestNormality(values);
  c.normality_rejected = c.normality.defined && c.normality.p_value < options.normality_alpha;
  const double width_um = c.limits.upper_um - c.limits.lower_um;
  if (!std::isfinite(width_um) || !(width_um > 0.0)) {
    c.note = "no specification band (the upper limit must exceed the lower)";
    return;
  }
  const double alpha = 1.0 - options.confidence_level, overall_nu = c.sample_size - 1.0;
  c.pp = SpreadIndex(width_um, c.overall_sigma_um, overall_nu, alpha);
  c.ppk = CentredIndex(c, c.overall_sigma_um, overall_nu, alpha);
  c.cp = SpreadIndex(width_um, c.within_sigma_um, c.within_degrees_of_freedom, alpha);
  c.cpk = CentredIndex(c, c.within_sigma_um, c.within_degrees_of_freedom, alpha);
  if (!c.pp.defined || !c.cp.defined) {
    c.note = c.sample_size < 2 ? "fewer than 2 values" : "no spread: every value alike";
  } else if (!c.normality.defined) {
    c.note = "normality not tested (fewer than " + std::to_string(AndersonDarling::kMinimumNormalityValues) +
             " values): the indices assume a normal distribution";
  } else if (c.normality_rejected) {
    char alpha_text[32];
    std::snprintf(alpha_text, sizeof(alpha_text), "%g", options.normality_alpha);
    c.note = std::string("normality rejected (Anderson-Darling p < ") + alpha_text +
             "): the indices do not estimate the fraction out of tolerance";
  }
  c.meaningful = c.pp.defined && c.cp.defined && c.normality.defined && !c.normality_rejected;
}

}  // namespace

std::string CapabilityOptions::Check() const {
  if (!(confidence_level > 0.0 && confidence_level < 1.0)) return "confidence_level must be within (0, 1)";
  if (!(normality_alpha > 0.0 && normality_alpha < 1.0)) return "normality_alpha must be within (0, 1)";
  return {};
}

const char* WithinSigmaMethodName(WithinSigmaMethod method) {
  return method == WithinSigmaMethod::kPooledSubgroups ? "pooled subgroups" : "moving range";
}

AndersonDarling TestNormality(const std::vector<double>& values_um) {
  AndersonDarling test;
  const std::size_t size = values_um.size();
  if (size < static_cast<std::size_t>(AndersonDarling::kMinimumNormalityValues)) return test;
  const double n = static_cast<double>(size);
  const double mean = Mean(values_um), sigma = std::sqrt(SquaresAboutMean(values_um) / (n - 1.0));
  if (!(sigma > 0.0)) return test;
  std::vector<double> z;
  z.reserve(size);
  for (const double v : values_um) z.push_back((v - mean) / sigma);
  std::sort(z.begin(), z.end());
  double sum = 0.0;
  for (std::size_t i = 0; i < size; ++i) {
    // ln(1 - Phi(z)) = ln Phi(-z): the upper tail without cancellation.
    sum += (2.0 * static_cast<double>(i) + 1.0) * (LogNormalCdf(z[i]) + LogNormalCdf(-z[size - 1 - i]));
  }
  test.defined = true;
  test.a_squared = -n - sum / n;
  test.a_squared_adjusted = test.a_squared * (1.0 + 0.75 / n + 2.25 / (n * n));
  test.p_value = AndersonDarlingPValue(test.a_squared_adjusted);
  return test;
}

Capability AnalyseCapability(const std::vector<double>& values_in_order_um, const SpecificationLimits& limits,
                             const CapabilityOptions& options) {
  CheckOptions(options);
  Capability c;
  c.limits = limits;
  c.within_method = WithinSigmaMethod::kMovingRange;
  c.within_sigma_um = MovingRangeSigma(values_in_order_um);
  c.within_degrees_of_freedom = static_cast<double>(values_in_order_um.size()) - 1.0;
  Complete(c, values_in_order_um, options);
  return c;
}

Capability AnalyseCapabilityInSubgroups(const std::vector<std::vector<double>>& subgroups_um,
                                        const SpecificationLimits& limits, const CapabilityOptions& options) {
  CheckOptions(options);
  std::vector<double> all;
  double squares = 0.0, df = 0.0;
  int pooled = 0;
  for (const std::vector<double>& subgroup : subgroups_um) {
    all.insert(all.end(), subgroup.begin(), subgroup.end());
    if (subgroup.size() < 2) continue;
    squares += SquaresAboutMean(subgroup);
    df += static_cast<double>(subgroup.size()) - 1.0;
    ++pooled;
  }
  if (pooled < 2) return AnalyseCapability(all, limits, options);  // no subgroups to speak of
  Capability c;
  c.limits = limits;
  c.within_method = WithinSigmaMethod::kPooledSubgroups;
  c.subgroup_count = pooled;
  c.within_sigma_um = std::sqrt(squares / df) / C4(df + 1.0);
  c.within_degrees_of_freedom = df;
  Complete(c, all, options);
  return c;
}

}  // namespace rivet::core
