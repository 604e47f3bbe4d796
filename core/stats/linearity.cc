#include "core/stats/linearity.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/stats/distributions.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// The readings grouped by reference, in increasing order; refuses what the study cannot use.
std::map<double, std::vector<double>> ByReference(const std::vector<LinearityReading>& readings,
                                                  const LinearityStudyOptions& options) {
  std::map<double, std::vector<double>> groups;
  for (std::size_t i = 0; i < readings.size(); ++i) {
    if (!std::isfinite(readings[i].reference) || !std::isfinite(readings[i].value))
      throw InvalidInputError("reading " + std::to_string(i + 1) + " of the linearity study is not finite");
    groups[readings[i].reference].push_back(readings[i].value);
  }
  if (static_cast<int>(groups.size()) < options.minimum_references)
    throw InvalidInputError("a linearity study needs at least " + std::to_string(options.minimum_references) +
                            " reference values (AIAG: 5 across the operating range), this one has " +
                            std::to_string(groups.size()));
  for (const auto& [reference, values] : groups)
    if (static_cast<int>(values.size()) < options.minimum_readings_per_reference)
      throw InvalidInputError("reference " + std::to_string(reference) + " has " +
                              std::to_string(values.size()) + " reading(s); each needs at least " +
                              std::to_string(options.minimum_readings_per_reference));
  return groups;
}

ReferenceBias BiasOf(double reference, const std::vector<double>& values,
                     const LinearityStudyOptions& options) {
  ReferenceBias b;
  b.reference = reference;
  b.count = static_cast<int>(values.size());
  for (const double v : values) b.mean_bias += (v - reference) / b.count;
  double squares = 0.0;
  for (const double v : values) squares += (v - reference - b.mean_bias) * (v - reference - b.mean_bias);
  b.stddev = std::sqrt(squares / (b.count - 1));
  if (b.stddev > 0.0) {
    b.t = b.mean_bias / (b.stddev / std::sqrt(static_cast<double>(b.count)));
    b.p = StudentTTwoSidedProbability(b.t, b.count - 1);
  }
  if (options.process_variation > 0.0)
    b.percent_bias = 100.0 * std::fabs(b.mean_bias) / options.process_variation;
  return b;
}

LinearityCoefficient Coefficient(double value, double standard_error, int df, double t_critical) {
  LinearityCoefficient c;
  c.value = value;
  c.standard_error = standard_error;
  c.t = value / standard_error;
  c.p = StudentTTwoSidedProbability(c.t, df);
  c.lower = value - t_critical * standard_error;
  c.upper = value + t_critical * standard_error;
  return c;
}

// Whether 0 lies within b + a x -/+ ts sqrt(1/n + (x - xbar)^2 / s_xx) for every x in [lo, hi]:
// q(x) = (b + a x)^2 - ts^2 (1/n + (x - xbar)^2 / s_xx) <= 0 there. q is quadratic, so its
// maximum over the range is at an end or, when q is concave, at its vertex. (The ends alone do
// not decide it: the band is narrowest at xbar.)
bool ZeroWithinBand(double a, double b, double ts, double n, double x_mean, double s_xx, double lo,
                    double hi) {
  const double c = ts * ts;
  const auto q = [&](double x) {
    return (b + a * x) * (b + a * x) - c * (1.0 / n + (x - x_mean) * (x - x_mean) / s_xx);
  };
  double worst = std::max(q(lo), q(hi));
  const double leading = a * a - c / s_xx, linear = 2.0 * a * b + 2.0 * c * x_mean / s_xx;
  if (leading < 0.0) {
    const double vertex = -linear / (2.0 * leading);
    if (vertex > lo && vertex < hi) worst = std::max(worst, q(vertex));
  }
  return worst <= 0.0;
}

}  // namespace

std::string LinearityStudyOptions::Check() const {
  if (!(alpha > 0.0 && alpha < 1.0)) return "alpha must be in (0, 1) (default 0.05)";
  if (!std::isfinite(process_variation)) return "process_variation must be finite (<= 0: not given)";
  if (minimum_readings_per_reference < 2) return "minimum_readings_per_reference must be >= 2";
  if (minimum_references < 3)
    return "minimum_references must be >= 3 (a line through 2 points tests nothing)";
  return {};
}

LinearityStudyResult AnalyseLinearityStudy(const std::vector<LinearityReading>& readings,
                                           const LinearityStudyOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("linearity study options: " + problem);
  const std::map<double, std::vector<double>> groups = ByReference(readings, options);
  LinearityStudyResult r;
  double sum_x = 0.0, sum_y = 0.0;
  for (const auto& [reference, values] : groups) {
    r.references.push_back(BiasOf(reference, values, options));
    r.readings += static_cast<int>(values.size());
    for (const double v : values) {
      sum_x += reference;
      sum_y += v - reference;
    }
  }
  const double n = r.readings, x_mean = sum_x / n, y_mean = sum_y / n;
  double s_xx = 0.0, s_xy = 0.0, s_yy = 0.0;
  for (const LinearityReading& reading : readings) {
    const double dx = reading.reference - x_mean, dy = reading.value - reading.reference - y_mean;
    s_xx += dx * dx;
    s_xy += dx * dy;
    s_yy += dy * dy;
  }
  const double a = s_xy / s_xx, b = y_mean - a * x_mean;
  const double residual_ss = std::max(0.0, s_yy - a * s_xy);
  if (!(residual_ss > 0.0))
    throw InvalidInputError(
        "every bias lies exactly on a line: no repeatability is visible, the tests are undefined");
  const int df = r.readings - 2;
  r.mean_bias = y_mean;
  r.residual_sd = std::sqrt(residual_ss / df);
  r.r_squared = s_yy > 0.0 ? a * s_xy / s_yy : 0.0;
  r.t_critical = StudentTQuantile(1.0 - options.alpha / 2.0, df);
  r.slope = Coefficient(a, r.residual_sd / std::sqrt(s_xx), df, r.t_critical);
  r.intercept = Coefficient(b, r.residual_sd * std::sqrt(1.0 / n + x_mean * x_mean / s_xx), df, r.t_critical);
  r.slope_significant = r.slope.p < options.alpha;
  r.intercept_significant = r.intercept.p < options.alpha;

  const auto band = [&](double x0, double& lower, double& upper) {
    const double half =
        r.t_critical * r.residual_sd * std::sqrt(1.0 / n + (x0 - x_mean) * (x0 - x_mean) / s_xx);
    lower = b + a * x0 - half;
    upper = b + a * x0 + half;
  };
  band(groups.begin()->first, r.band_lower_at_min, r.band_upper_at_min);
  band(groups.rbegin()->first, r.band_lower_at_max, r.band_upper_at_max);
  r.bias_zero_within_band = ZeroWithinBand(a, b, r.t_critical * r.residual_sd, n, x_mean, s_xx,
                                           groups.begin()->first, groups.rbegin()->first);
  if (options.process_variation > 0.0) {
    r.linearity = std::fabs(a) * options.process_variation;
    r.percent_linearity = 100.0 * std::fabs(a);
  }
  r.acceptable = r.bias_zero_within_band && !r.slope_significant && !r.intercept_significant;
  return r;
}

}  // namespace rivet::core
