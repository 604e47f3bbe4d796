#include "core/stats/gauge_rr.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/stats/distributions.h"
#include "core/stats/gauge_study_cells.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

struct SumsOfSquares {
  double part = 0.0, appraiser = 0.0, interaction = 0.0, error = 0.0, total = 0.0, grand_mean = 0.0;
};

SumsOfSquares ComputeSums(const internal::StudyCells& cells) {
  const int p = static_cast<int>(cells.parts.size()), k = static_cast<int>(cells.appraisers.size()),
            n = static_cast<int>(cells.trials.size());
  double sum = 0.0;
  for (const double v : cells.value) sum += v;
  SumsOfSquares s;
  s.grand_mean = sum / cells.value.size();
  std::vector<double> part_mean(p, 0.0), appraiser_mean(k, 0.0);
  for (int i = 0; i < p; ++i)
    for (int j = 0; j < k; ++j) {
      double cell_sum = 0.0;
      for (int t = 0; t < n; ++t) cell_sum += cells.at(i, j, t);
      const double cell_mean = cell_sum / n;
      part_mean[i] += cell_sum / (k * n);
      appraiser_mean[j] += cell_sum / (p * n);
      for (int t = 0; t < n; ++t) {
        const double v = cells.at(i, j, t);
        s.error += (v - cell_mean) * (v - cell_mean);
        s.total += (v - s.grand_mean) * (v - s.grand_mean);
      }
    }
  for (const double m : part_mean) s.part += k * n * (m - s.grand_mean) * (m - s.grand_mean);
  for (const double m : appraiser_mean) s.appraiser += p * n * (m - s.grand_mean) * (m - s.grand_mean);
  // By difference, as AIAG and Minitab define it; clamp the rounding residue of an additive study.
  s.interaction = std::max(0.0, s.total - s.part - s.appraiser - s.error);
  return s;
}

AnovaRow Row(double ss, int df) { return {df, ss, df > 0 ? ss / df : 0.0, std::nullopt, std::nullopt}; }

void Test(AnovaRow& row, const AnovaRow& against) {
  // An error term of exactly zero gives F = inf (p = 0) for any nonzero effect, 0/0 gives no test.
  if (against.ms > 0.0) {
    row.f = row.ms / against.ms;
  } else {
    row.f = row.ms > 0.0 ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
  }
  row.p = FUpperTailProbability(*row.f, row.df, against.df);
}

AnovaTable FullTable(const SumsOfSquares& s, int p, int k, int n) {
  AnovaTable table;
  table.has_interaction = true;
  table.part = Row(s.part, p - 1);
  table.appraiser = Row(s.appraiser, k - 1);
  table.interaction = Row(s.interaction, (p - 1) * (k - 1));
  table.repeatability = Row(s.error, p * k * (n - 1));
  table.total = Row(s.total, p * k * n - 1);
  table.total.ms = 0.0;
  Test(table.interaction, table.repeatability);
  Test(table.part, table.interaction);
  Test(table.appraiser, table.interaction);
  return table;
}

AnovaTable PooledTable(const AnovaTable& full) {
  AnovaTable table = full;
  table.has_interaction = false;
  table.repeatability =
      Row(full.interaction.ss + full.repeatability.ss, full.interaction.df + full.repeatability.df);
  table.interaction = AnovaRow{};
  table.part.f.reset();
  table.appraiser.f.reset();
  Test(table.part, table.repeatability);
  Test(table.appraiser, table.repeatability);
  return table;
}

}  // namespace

std::string GaugeStudyOptions::Check() const {
  if (!(interaction_pool_alpha >= 0.0 && interaction_pool_alpha <= 1.0))
    return "interaction_pool_alpha must be in [0, 1] (1 never pools the interaction, 0 always does)";
  if (!(study_variation_multiplier > 0.0)) return "study_variation_multiplier must be > 0 (6 or 5.15)";
  if (!std::isfinite(tolerance_width)) return "tolerance_width must be finite (<= 0: no tolerance)";
  if (!(acceptable_percent > 0.0 && unacceptable_percent >= acceptable_percent))
    return "the %GRR thresholds must satisfy 0 < acceptable_percent <= unacceptable_percent";
  if (!(ndc_factor > 0.0)) return "ndc_factor must be > 0 (AIAG: 1.41)";
  if (!(confidence_level > 0.0 && confidence_level < 1.0))
    return "confidence_level must be in (0, 1) (default 0.95)";
  return {};
}

const char* GaugeVerdictName(GaugeVerdict verdict) {
  switch (verdict) {
    case GaugeVerdict::kAcceptable: return "ACCEPTABLE";
    case GaugeVerdict::kConditional: return "CONDITIONAL";
    case GaugeVerdict::kUnacceptable: return "UNACCEPTABLE";
  }
  return "UNACCEPTABLE";
}

GaugeVerdict GaugeVerdictFor(double percent_grr, const GaugeStudyOptions& options) {
  if (percent_grr < options.acceptable_percent) return GaugeVerdict::kAcceptable;
  if (percent_grr <= options.unacceptable_percent) return GaugeVerdict::kConditional;
  return GaugeVerdict::kUnacceptable;
}

GaugeStudyResult AnalyseGaugeStudy(const std::vector<GaugeMeasurement>& measurements,
                                   const GaugeStudyOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("gauge study options: " + problem);
  const internal::StudyCells cells = internal::ArrangeCells(measurements);
  const int p = static_cast<int>(cells.parts.size()), k = static_cast<int>(cells.appraisers.size()),
            n = static_cast<int>(cells.trials.size());
  const SumsOfSquares sums = ComputeSums(cells);
  if (!(sums.error > 0.0))
    throw InvalidInputError(
        "every trial of every part and appraiser reads the same: no repeatability is visible at "
        "this resolution, so EV, GRR and ndc are undefined (AIAG asks for a resolution of at most "
        "a tenth of the process variation)");

  GaugeStudyResult result;
  result.parts = p;
  result.appraisers = k;
  result.trials = n;
  result.part_names = cells.parts;
  result.appraiser_names = cells.appraisers;
  result.grand_mean = sums.grand_mean;
  result.with_interaction = FullTable(sums, p, k, n);
  const AnovaRow& inter = result.with_interaction.interaction;
  result.interaction_pooled =
      inter.p.has_value() && !std::isnan(*inter.p) && *inter.p > options.interaction_pool_alpha;
  if (result.interaction_pooled) result.without_interaction = PooledTable(result.with_interaction);

  const AnovaTable& table = result.final_table();
  const double ms_e = table.repeatability.ms;
  // The term the main effects are tested against: the interaction, or the pooled error.
  const double ms_against = result.interaction_pooled ? ms_e : table.interaction.ms;
  const double var_e = ms_e;
  const double var_pa = result.interaction_pooled ? 0.0 : std::max(0.0, (table.interaction.ms - ms_e) / n);
  const double var_a = std::max(0.0, (table.appraiser.ms - ms_against) / (p * n));
  const double var_p = std::max(0.0, (table.part.ms - ms_against) / (k * n));
  const double var_grr = var_e + var_a + var_pa;
  const double tv = std::sqrt(var_grr + var_p);

  result.repeatability = internal::ComponentOf(var_e, tv, options);
  result.appraiser = internal::ComponentOf(var_a, tv, options);
  result.interaction = internal::ComponentOf(var_pa, tv, options);
  result.reproducibility = internal::ComponentOf(var_a + var_pa, tv, options);
  result.grr = internal::ComponentOf(var_grr, tv, options);
  result.part = internal::ComponentOf(var_p, tv, options);
  result.total = internal::ComponentOf(var_grr + var_p, tv, options);

  internal::ApplyJudgement(result, options);
  result.intervals = MlsIntervals(result, options.confidence_level, options.ndc_factor);
  return result;
}

}  // namespace rivet::core
