#include "core/stats/type1.h"

#include <cmath>

#include "core/stats/distributions.h"
#include "core/util/error.h"

namespace rivet::core {

std::string Type1StudyOptions::Check() const {
  if (!(percent_of_tolerance > 0.0 && percent_of_tolerance <= 100.0))
    return "percent_of_tolerance (K) must be in (0, 100] (default 20)";
  if (!(sigma_multiplier > 0.0)) return "sigma_multiplier (L) must be > 0 (default 6)";
  if (!(capable_index > 0.0)) return "capable_index must be > 0 (default 1.33)";
  if (!(bias_alpha > 0.0 && bias_alpha < 1.0)) return "bias_alpha must be in (0, 1) (default 0.05)";
  if (minimum_readings < 2) return "minimum_readings must be >= 2 (a standard deviation needs two readings)";
  if (!std::isfinite(resolution)) return "resolution must be a finite number (<= 0: not checked)";
  if (!(max_resolution_percent > 0.0 && max_resolution_percent <= 100.0))
    return "max_resolution_percent must be in (0, 100] (default 5, VDA 5)";
  return {};
}

Type1StudyResult AnalyseType1Moments(const Type1Moments& moments, double reference, double tolerance_width,
                                     const Type1StudyOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("type 1 study options: " + problem);
  if (moments.count < options.minimum_readings)
    throw InvalidInputError("a type 1 study needs at least " + std::to_string(options.minimum_readings) +
                            " readings of the reference, this one has " + std::to_string(moments.count));
  if (!std::isfinite(reference)) throw InvalidInputError("the reference value must be a finite number");
  if (!(tolerance_width > 0.0 && std::isfinite(tolerance_width)))
    throw InvalidInputError("the tolerance width (USL - LSL) must be > 0");
  if (!std::isfinite(moments.mean) || !std::isfinite(moments.stddev) || moments.stddev < 0.0)
    throw InvalidInputError("the readings' mean and standard deviation must be finite, the deviation >= 0");
  if (moments.stddev == 0.0)
    throw InvalidInputError(
        "all " + std::to_string(moments.count) +
        " readings are equal: no repeatability is visible at this resolution, so Cg and Cgk "
        "are undefined (the resolution should be at most 5 % of the tolerance)");

  Type1StudyResult r;
  r.readings = moments;
  r.reference = reference;
  r.tolerance_width = tolerance_width;
  r.bias = moments.mean - reference;
  r.bias_t = r.bias / (moments.stddev / std::sqrt(static_cast<double>(moments.count)));
  r.bias_p = StudentTTwoSidedProbability(r.bias_t, moments.count - 1);
  r.bias_significant = r.bias_p < options.bias_alpha;
  const double k = options.percent_of_tolerance, l = options.sigma_multiplier;
  r.cg = (k / 100.0 * tolerance_width) / (l * moments.stddev);
  r.cgk = (k / 200.0 * tolerance_width - std::fabs(r.bias)) / (l / 2.0 * moments.stddev);
  r.percent_var_repeatability = k / r.cg;
  r.percent_var_repeatability_and_bias = k / r.cgk;
  r.capable = r.cg >= options.capable_index && r.cgk >= options.capable_index;
  if (options.resolution > 0.0) {
    r.percent_resolution = 100.0 * options.resolution / tolerance_width;
    r.resolution_adequate = *r.percent_resolution <= options.max_resolution_percent;
  }
  return r;
}

Type1StudyResult AnalyseType1Study(const std::vector<double>& readings, double reference,
                                   double tolerance_width, const Type1StudyOptions& options) {
  Type1Moments moments;
  moments.count = static_cast<int>(readings.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < readings.size(); ++i) {
    if (!std::isfinite(readings[i]))
      throw InvalidInputError("reading " + std::to_string(i + 1) +
                              " of the type 1 study is not a finite number");
    sum += readings[i];
  }
  if (readings.size() >= 2) {
    moments.mean = sum / readings.size();
    double squares = 0.0;
    for (const double v : readings) squares += (v - moments.mean) * (v - moments.mean);
    moments.stddev = std::sqrt(squares / (readings.size() - 1));
  }
  return AnalyseType1Moments(moments, reference, tolerance_width, options);
}

}  // namespace rivet::core
