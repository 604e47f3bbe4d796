#include "core/stats/gauge_rr_range.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/stats/gauge_study_cells.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// The integration grid: readings of a standard normal beyond +-kGridHalfWidth and ranges beyond
// kMaxRange contribute below 1e-15 to the moments for m <= kMaxRangeSampleSize; Simpson's rule
// at this step integrates the smooth integrands to ~1e-8 (d2(2) = 2 / sqrt(pi) to 1e-8), far
// below AIAG's 4 decimals, in a few milliseconds.
constexpr double kGridHalfWidth = 9.0;
constexpr double kMaxRange = 14.0;
constexpr double kGridStep = 0.05;
constexpr double kTableDecimals = 1e4;  // AIAG prints K to 4 decimals

double Simpson(const std::vector<double>& f, double h) {
  // f has an odd number of points.
  double sum = f.front() + f.back();
  for (std::size_t i = 1; i + 1 < f.size(); ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * f[i];
  return sum * h / 3.0;
}

double RoundToTable(double k) { return std::round(k * kTableDecimals) / kTableDecimals; }

}  // namespace

NormalRangeMoments RangeMomentsOfNormalSample(int m) {
  if (m < 2 || m > kMaxRangeSampleSize)
    throw InvalidInputError("the range of " + std::to_string(m) + " readings: m must be within 2.." +
                            std::to_string(kMaxRangeSampleSize));
  const int nx = 2 * static_cast<int>(std::lround(kGridHalfWidth / kGridStep)) + 1;
  const int nw = 2 * static_cast<int>(std::lround(kMaxRange / (2.0 * kGridStep))) + 1;
  // Phi and phi on x_i = -half + i h, extended by the largest range so Phi(x + w) is on the grid.
  std::vector<double> cdf(nx + nw), pdf(nx);
  for (int i = 0; i < nx + nw; ++i) {
    const double x = -kGridHalfWidth + i * kGridStep;
    cdf[i] = 0.5 * std::erfc(-x / std::numbers::sqrt2);
    if (i < nx) pdf[i] = std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi);
  }
  // P(W > w) = 1 - m int phi(x) (Phi(x + w) - Phi(x))^(m - 1) dx; E[W] = int P(W > w) dw and
  // E[W^2] = 2 int w P(W > w) dw.
  std::vector<double> survival(nw), inner(nx), weighted(nw);
  for (int j = 0; j < nw; ++j) {
    for (int i = 0; i < nx; ++i) inner[i] = pdf[i] * std::pow(cdf[i + j] - cdf[i], m - 1);
    survival[j] = std::max(0.0, 1.0 - m * Simpson(inner, kGridStep));
    weighted[j] = 2.0 * j * kGridStep * survival[j];
  }
  NormalRangeMoments moments;
  moments.d2 = Simpson(survival, kGridStep);
  const double second = Simpson(weighted, kGridStep);
  moments.d2_star_one = std::sqrt(second);
  moments.d3 = std::sqrt(std::max(0.0, second - moments.d2 * moments.d2));
  return moments;
}

double AiagK1(int trials) { return RoundToTable(1.0 / RangeMomentsOfNormalSample(trials).d2); }
double AiagK2(int appraisers) {
  return RoundToTable(1.0 / RangeMomentsOfNormalSample(appraisers).d2_star_one);
}
double AiagK3(int parts) { return RoundToTable(1.0 / RangeMomentsOfNormalSample(parts).d2_star_one); }

GaugeRangeMethodResult AnalyseGaugeRanges(const GaugeRangeStatistics& s, const GaugeStudyOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("gauge study options: " + problem);
  if (s.parts < 2 || s.appraisers < 2 || s.trials < 2)
    throw InvalidInputError("a crossed gauge study needs at least 2 parts, 2 appraisers and 2 trials");
  for (const double statistic : {s.average_range, s.appraiser_average_difference, s.part_average_range})
    if (!std::isfinite(statistic) || statistic < 0.0)
      throw InvalidInputError("the range statistics must be finite and >= 0");
  if (!(s.average_range > 0.0))
    throw InvalidInputError(
        "every cell's trials read the same (average range 0): no repeatability is visible at this "
        "resolution, so EV, GRR and ndc are undefined");
  GaugeRangeMethodResult result;
  result.statistics = s;
  result.k1 = AiagK1(s.trials);
  result.k2 = AiagK2(s.appraisers);
  result.k3 = AiagK3(s.parts);
  const NormalRangeMoments trial_range = RangeMomentsOfNormalSample(s.trials);
  result.range_upper_limit = (1.0 + 3.0 * trial_range.d3 / trial_range.d2) * s.average_range;

  const double ev = s.average_range * result.k1;
  const double xdiff_k2 = s.appraiser_average_difference * result.k2;
  // The appraiser averages' range carries EV / sqrt(p n) of repeatability: take it off (AIAG).
  const double av2 = std::max(0.0, xdiff_k2 * xdiff_k2 - ev * ev / (s.parts * s.trials));
  const double pv = s.part_average_range * result.k3;
  const double grr2 = ev * ev + av2;
  const double tv = std::sqrt(grr2 + pv * pv);
  result.repeatability = internal::ComponentOf(ev * ev, tv, options);
  result.reproducibility = internal::ComponentOf(av2, tv, options);
  result.grr = internal::ComponentOf(grr2, tv, options);
  result.part = internal::ComponentOf(pv * pv, tv, options);
  result.total = internal::ComponentOf(grr2 + pv * pv, tv, options);
  internal::ApplyJudgement(result, options);
  return result;
}

namespace {

struct CellRanges {
  GaugeRangeStatistics statistics;
  std::vector<double> appraiser_averages, part_averages, ranges;
};

CellRanges RangesOf(const internal::StudyCells& cells) {
  const int p = static_cast<int>(cells.parts.size()), k = static_cast<int>(cells.appraisers.size()),
            n = static_cast<int>(cells.trials.size());
  CellRanges r;
  r.appraiser_averages.assign(k, 0.0);
  r.part_averages.assign(p, 0.0);
  double range_sum = 0.0;
  for (int i = 0; i < p; ++i)
    for (int j = 0; j < k; ++j) {
      double lo = cells.at(i, j, 0), hi = lo, sum = 0.0;
      for (int t = 0; t < n; ++t) {
        lo = std::min(lo, cells.at(i, j, t));
        hi = std::max(hi, cells.at(i, j, t));
        sum += cells.at(i, j, t);
      }
      r.ranges.push_back(hi - lo);
      range_sum += hi - lo;
      r.appraiser_averages[j] += sum / (p * n);
      r.part_averages[i] += sum / (k * n);
    }
  const auto spread = [](const std::vector<double>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return *hi - *lo;
  };
  r.statistics = {p, k, n, range_sum / (p * k), spread(r.appraiser_averages), spread(r.part_averages)};
  return r;
}

}  // namespace

GaugeRangeMethodResult AnalyseGaugeStudyRangeMethod(const std::vector<GaugeMeasurement>& measurements,
                                                    const GaugeStudyOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("gauge study options: " + problem);
  const internal::StudyCells cells = internal::ArrangeCells(measurements);
  const CellRanges ranges = RangesOf(cells);
  GaugeRangeMethodResult result = AnalyseGaugeRanges(ranges.statistics, options);
  result.part_names = cells.parts;
  result.appraiser_names = cells.appraisers;
  result.appraiser_averages = ranges.appraiser_averages;
  result.part_averages = ranges.part_averages;
  result.ranges_above_limit = static_cast<int>(std::count_if(
      ranges.ranges.begin(), ranges.ranges.end(), [&](double r) { return r > result.range_upper_limit; }));
  return result;
}

}  // namespace rivet::core
