#include "core/stats/gauge_study_cells.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/util/error.h"

namespace rivet::core::internal {
namespace {

int IndexOf(std::vector<std::string>& names, std::map<std::string, int>& index, const std::string& name) {
  const auto [it, inserted] = index.emplace(name, static_cast<int>(names.size()));
  if (inserted) names.push_back(name);
  return it->second;
}

}  // namespace

StudyCells ArrangeCells(const std::vector<GaugeMeasurement>& measurements) {
  StudyCells cells;
  std::map<std::string, int> part_index, appraiser_index;
  std::set<int> trial_labels;
  std::map<std::tuple<int, int, int>, double> readings;
  for (std::size_t r = 0; r < measurements.size(); ++r) {
    const GaugeMeasurement& m = measurements[r];
    if (m.part.empty() || m.appraiser.empty())
      throw InvalidInputError("reading " + std::to_string(r + 1) + " has an empty part or appraiser name");
    if (!std::isfinite(m.value))
      throw InvalidInputError("reading of part '" + m.part + "', appraiser '" + m.appraiser + "', trial " +
                              std::to_string(m.trial) + " is not a finite number");
    const int i = IndexOf(cells.parts, part_index, m.part);
    const int j = IndexOf(cells.appraisers, appraiser_index, m.appraiser);
    trial_labels.insert(m.trial);
    if (!readings.emplace(std::make_tuple(i, j, m.trial), m.value).second)
      throw InvalidInputError("part '" + m.part + "', appraiser '" + m.appraiser + "', trial " +
                              std::to_string(m.trial) +
                              " is read twice: each cell of the study takes one reading");
  }
  cells.trials.assign(trial_labels.begin(), trial_labels.end());
  const auto need = [](std::size_t have, const char* what) {
    if (have < 2)
      throw InvalidInputError(std::string("a crossed gauge study needs at least 2 ") + what +
                              ", this one has " + std::to_string(have));
  };
  need(cells.parts.size(), "parts");
  need(cells.appraisers.size(), "appraisers");
  need(cells.trials.size(), "trials");

  const std::size_t expected = cells.parts.size() * cells.appraisers.size() * cells.trials.size();
  if (readings.size() != expected) {
    // Name the first missing cell and how many there are: the design must be balanced.
    for (std::size_t i = 0; i < cells.parts.size(); ++i)
      for (std::size_t j = 0; j < cells.appraisers.size(); ++j)
        for (const int t : cells.trials)
          if (!readings.count(std::make_tuple(static_cast<int>(i), static_cast<int>(j), t))) {
            std::ostringstream message;
            message << "part '" << cells.parts[i] << "', appraiser '" << cells.appraisers[j] << "', trial "
                    << t << " is missing (" << expected - readings.size() << " of " << expected
                    << " cells missing): the ANOVA method needs every part read by every appraiser in every "
                       "trial ("
                    << cells.parts.size() << " parts x " << cells.appraisers.size() << " appraisers x "
                    << cells.trials.size() << " trials)";
            throw InvalidInputError(message.str());
          }
  }
  cells.value.resize(expected);
  for (const auto& [key, value] : readings) {
    const auto [i, j, trial] = key;
    const int t = static_cast<int>(std::lower_bound(cells.trials.begin(), cells.trials.end(), trial) -
                                   cells.trials.begin());
    cells.value[(static_cast<std::size_t>(i) * cells.appraisers.size() + j) * cells.trials.size() + t] =
        value;
  }
  return cells;
}

GaugeComponent ComponentOf(double variance, double tv, const GaugeStudyOptions& options) {
  GaugeComponent c;
  c.variance = variance;
  c.sd = std::sqrt(variance);
  c.study_variation = options.study_variation_multiplier * c.sd;
  c.percent_total_variation = 100.0 * c.sd / tv;
  c.percent_contribution = 100.0 * variance / (tv * tv);
  if (options.tolerance_width > 0.0)
    c.percent_tolerance = 100.0 * c.study_variation / options.tolerance_width;
  return c;
}

GaugeJudgement JudgeGauge(const GaugeComponent& grr, const GaugeComponent& part,
                          const GaugeStudyOptions& options) {
  // AIAG truncates; below 1 (no part variation at all, or less than the gauge's) the gauge still
  // sorts the parts into one category, which is what Minitab reports: 1, with the reason.
  const int ndc = static_cast<int>(std::floor(options.ndc_factor * part.sd / grr.sd));
  GaugeJudgement judgement;
  judgement.ndc = std::max(ndc, 1);
  if (!(part.sd > 0.0)) {
    judgement.ndc_note =
        "no part variation (PV = 0): the parts cannot be told apart; ndc reported as 1, its minimum";
  } else if (ndc < 1) {
    judgement.ndc_note = "1.41 PV / GRR below 1: ndc reported as 1, its minimum";
  }
  judgement.verdict = GaugeVerdictFor(grr.percent_total_variation, options);
  if (grr.percent_tolerance) judgement.verdict_tolerance = GaugeVerdictFor(*grr.percent_tolerance, options);
  return judgement;
}

}  // namespace rivet::core::internal
