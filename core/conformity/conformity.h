#pragma once
// The decision rule of a measured value against its specification limits, in one place: the
// exports give each characteristic the status this answers for its value, and count the
// statuses (NumberOutOfTolerance, fail and indeterminate counts) with it, so that a consumer that
// re-judges the exported values by the rule finds every status and count.
//
//   iso14253  ISO 14253-1 (2017), guard bands of the expanded uncertainty U (k = 2) at each limit:
//             PASS when lower + U < value < upper - U (conformity proven),
//             FAIL when value < lower - U or value > upper + U (non-conformity proven),
//             otherwise INDETERMINATE (within U of a limit)
//   simple    PASS when lower <= value <= upper, otherwise FAIL (U is not considered)
//
// The measuring head judges each rivet on its worst verified point, max |h|, against the
// one-sided band 0 .. T (core/height/verdict.cc decides its verdict with Judge below);
// a rivet can also be INCONCLUSIVE for what no single value shows (one grid, too few points, the
// grids disagreeing, the fitted head reaching beyond where a point was measured): its exported
// characteristic then carries no judged value (ValueDecidesVerdict below is false).
#include <optional>
#include <string>

#include "core/measurement.h"

namespace rivet::core {

enum class Conformity { kPass, kFail, kIndeterminate };
const char* ConformityName(Conformity conformity);  // "PASS", "FAIL", "INDETERMINATE"

// No lower limit: a one-sided band, as 0 .. T for max |h| (0 is where |h| ends, not a limit to
// judge against: no guard band there).
struct Limits {
  std::optional<double> lower_um;
  double upper_um = 0.0;
};

Conformity Judge(double value_um, const Limits& limits, double expanded_uncertainty_um, DecisionRule rule);

// A verdict as the conformity it states (INCONCLUSIVE: INDETERMINATE).
Conformity VerdictConformity(Verdict verdict);

// True when Judge of the worst point (max |h| against 0 .. tolerance with the worst point's U)
// gives the measurement's verdict: the value alone decided it. False for a verdict of
// INCONCLUSIVE for another reason than the value (listed above).
bool ValueDecidesVerdict(Verdict verdict, double max_abs_height_um, double tolerance_um,
                         double max_uncertainty_um, DecisionRule rule);

}  // namespace rivet::core
