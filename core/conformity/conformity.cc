#include "core/conformity/conformity.h"

namespace rivet::core {

const char* ConformityName(Conformity conformity) {
  switch (conformity) {
    case Conformity::kPass: return "PASS";
    case Conformity::kFail: return "FAIL";
    case Conformity::kIndeterminate: return "INDETERMINATE";
  }
  return "?";
}

Conformity Judge(double value_um, const Limits& limits, double expanded_uncertainty_um, DecisionRule rule) {
  const double u = rule == DecisionRule::kSimple ? 0.0 : expanded_uncertainty_um;
  const bool has_lower = limits.lower_um.has_value();
  const double lower = limits.lower_um.value_or(0.0);
  if (rule == DecisionRule::kSimple) {
    return (!has_lower || value_um >= lower) && value_um <= limits.upper_um ? Conformity::kPass
                                                                            : Conformity::kFail;
  }
  if ((has_lower && value_um < lower - u) || value_um > limits.upper_um + u) return Conformity::kFail;
  if ((!has_lower || value_um > lower + u) && value_um < limits.upper_um - u) return Conformity::kPass;
  return Conformity::kIndeterminate;
}

Conformity VerdictConformity(Verdict verdict) {
  switch (verdict) {
    case Verdict::kPass: return Conformity::kPass;
    case Verdict::kFail: return Conformity::kFail;
    case Verdict::kInconclusive: return Conformity::kIndeterminate;
  }
  return Conformity::kIndeterminate;
}

bool ValueDecidesVerdict(Verdict verdict, double max_abs_height_um, double tolerance_um,
                         double max_uncertainty_um, DecisionRule rule) {
  return Judge(max_abs_height_um, {std::nullopt, tolerance_um}, max_uncertainty_um, rule) ==
         VerdictConformity(verdict);
}

}  // namespace rivet::core
