#include "core/stats/distributions.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

namespace rivet::core {

double FUpperTailProbability(double f, int df1, int df2) {
  if (df1 < 1 || df2 < 1 || std::isnan(f) || f < 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(f)) return 0.0;
  const boost::math::fisher_f distribution(df1, df2);
  return boost::math::cdf(boost::math::complement(distribution, f));
}

double StudentTTwoSidedProbability(double t, int df) {
  if (df < 1 || std::isnan(t)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(t)) return 0.0;
  const boost::math::students_t distribution(df);
  return 2.0 * boost::math::cdf(boost::math::complement(distribution, std::fabs(t)));
}

double ChiSquareQuantile(double p, double df) {
  if (!(df > 0.0) || !(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::quantile(boost::math::chi_squared(df), p);
}

double FQuantile(double p, double df1, double df2) {
  if (!(df1 > 0.0) || !(df2 > 0.0) || !(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  if (std::isinf(df2)) return boost::math::quantile(boost::math::chi_squared(df1), p) / df1;
  return boost::math::quantile(boost::math::fisher_f(df1, df2), p);
}

double StudentTQuantile(double p, double df) {
  if (!(df > 0.0) || !(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::quantile(boost::math::students_t(df), p);
}

double StandardNormalCdf(double z) {
  if (std::isnan(z)) return z;
  if (std::isinf(z)) return z > 0.0 ? 1.0 : 0.0;
  return boost::math::cdf(boost::math::normal(), z);
}

double StandardNormalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return boost::math::quantile(boost::math::normal(), p);
}

}  // namespace rivet::core
