#include <cmath>
#include <cstdio>
#include <string>

#include "core/height/height.h"
#include "core/measurement.h"

namespace rivet::core {
namespace {

GridUse GridsUsed(const MeasurementResult& result) {
  if (result.red.usable && result.blue.usable) return GridUse::kBoth;
  if (result.red.usable) return GridUse::kRedOnly;
  if (result.blue.usable) return GridUse::kBlueOnly;
  return GridUse::kNone;
}

}  // namespace

void Decide(const VerdictOptions& options, DecisionRule rule, MeasurementResult& result) {
  result.grids = GridsUsed(result);
  const auto inconclusive = [&](const std::string& reason) {
    result.verdict = Verdict::kInconclusive;
    result.reason = reason;
  };
  const HeadStatistics& s = result.statistics;
  if (result.grids == GridUse::kNone) {
    inconclusive(result.red.problem + "; " + result.blue.problem);
  } else if (result.grids == GridUse::kRedOnly) {
    char text[160];
    std::snprintf(text, sizeof(text),
                  "red grid only: its heights repeat every %.1f um and blue, which resolves that, is unusable: ",
                  options.red_wrap_um);
    inconclusive(text + result.blue.problem);
  } else if (!result.head_found) {
    inconclusive("no rivet head found in the frame");
  } else if (s.rivet_point_count < options.min_rivet_points) {
    inconclusive("too few rivet points (" + std::to_string(s.rivet_point_count) + ", need " +
                 std::to_string(options.min_rivet_points) + ")");
  } else if (result.grids == GridUse::kBoth && result.red.statistics.rivet_point_count >= 3 &&
             result.blue.statistics.rivet_point_count >= 3 &&
             std::abs(result.red_blue_difference_um) >
                 options.max_grid_disagreement_um + result.mean_uncertainty_um) {
    inconclusive("grids disagree: red head mean " + std::to_string(result.red.statistics.mean_height_um) +
                 " um, blue " + std::to_string(result.blue.statistics.mean_height_um) + " um");
  } else {
    const double worst = s.max_abs_height_um;
    // The points would pass, the fitted head's extreme (where no point was measured) would not.
    const auto unmeasured_extreme = [&](const char* points_inside) {
      char text[200];
      std::snprintf(text, sizeof(text),
                    "not decidable: every point is %s, but the fitted head reaches %.1f um where no point "
                    "was measured",
                    points_inside, result.head_model_max_abs_um);
      inconclusive(text);
    };
    if (rule == DecisionRule::kSimple && worst <= options.tolerance_um &&
        result.head_model_max_abs_um > options.tolerance_um) {
      unmeasured_extreme("within the tolerance");
    } else if (rule == DecisionRule::kSimple) {
      result.verdict = worst > options.tolerance_um ? Verdict::kFail : Verdict::kPass;
      result.reason = worst > options.tolerance_um ? "a verified point is out of tolerance" : "all points within tolerance";
    } else if (worst > options.tolerance_um + result.max_uncertainty_um) {
      result.verdict = Verdict::kFail;
      result.reason = "a verified point is out of tolerance by more than U";
    } else if (worst < options.tolerance_um - result.max_uncertainty_um &&
               result.head_model_max_abs_um >= options.tolerance_um - result.max_uncertainty_um) {
      unmeasured_extreme("inside the tolerance by more than U");
    } else if (worst < options.tolerance_um - result.max_uncertainty_um) {
      result.verdict = Verdict::kPass;
      result.reason = "all points inside the tolerance by more than U";
    } else {
      inconclusive("not decidable: the worst point is within U of the tolerance (ISO 14253-1)");
    }
  }
  if (result.verdict == Verdict::kInconclusive) return;
  if (result.grids == GridUse::kBlueOnly) result.reason += " (blue grid only: " + result.red.problem + ")";
}

}  // namespace rivet::core
