#pragma once
// What the two methods of the crossed gauge R&R study share (internal to core/stats): the
// readings checked and arranged as a balanced p x k x n array, a component's shares, and the
// number of distinct categories. The ANOVA method (gauge_rr.h) and the AIAG average-and-range
// method (gauge_rr_range.h) both refuse the same unbalanced or malformed studies with the same
// words, and report ndc by the same rule.
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/stats/gauge_rr.h"

namespace rivet::core::internal {

// The readings as a dense p x k x n array, indices in the order of first appearance.
struct StudyCells {
  std::vector<std::string> parts, appraisers;
  std::vector<int> trials;    // sorted trial labels
  std::vector<double> value;  // [(i * k + j) * n + t]
  double at(int i, int j, int t) const {
    return value[(static_cast<std::size_t>(i) * appraisers.size() + j) * trials.size() + t];
  }
};

// Throws InvalidInputError naming the first problem: an empty name, a non-finite value, a
// duplicated reading, fewer than 2 parts, appraisers or trials, a missing cell.
StudyCells ArrangeCells(const std::vector<GaugeMeasurement>& measurements);

// A component of the given variance, its shares of the total variation `tv` (a standard
// deviation) and of the tolerance width in `options`.
GaugeComponent ComponentOf(double variance, double tv, const GaugeStudyOptions& options);

// What both methods conclude from GRR and PV: ndc = floor(ndc_factor PV / GRR), at least 1 (AIAG
// truncates; Minitab reports 1 when the parts fall in one category, with the reason), and the
// AIAG verdicts on %GRR of the total variation and of the tolerance.
struct GaugeJudgement {
  int ndc = 1;
  std::string ndc_note;  // why ndc was raised to 1; empty otherwise
  GaugeVerdict verdict = GaugeVerdict::kUnacceptable;
  std::optional<GaugeVerdict> verdict_tolerance;
};
GaugeJudgement JudgeGauge(const GaugeComponent& grr, const GaugeComponent& part,
                          const GaugeStudyOptions& options);

// Fills the judgement's fields of a result of either method.
template <typename Result>
void ApplyJudgement(Result& result, const GaugeStudyOptions& options) {
  GaugeJudgement judgement = JudgeGauge(result.grr, result.part, options);
  result.distinct_categories = judgement.ndc;
  result.distinct_categories_note = std::move(judgement.ndc_note);
  result.verdict = judgement.verdict;
  result.verdict_tolerance = judgement.verdict_tolerance;
}

}  // namespace rivet::core::internal
