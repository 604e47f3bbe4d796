#include "core/measurement.h"

#include "core/util/error.h"

namespace rivet::core {

const char* MethodName(Method method) { return method == Method::kPaper ? "paper" : "default"; }
const char* DecisionRuleName(DecisionRule rule) {
  return rule == DecisionRule::kIso14253 ? "iso14253" : "simple";
}
const char* VerdictName(Verdict verdict) {
  return verdict == Verdict::kPass ? "PASS" : verdict == Verdict::kFail ? "FAIL" : "INCONCLUSIVE";
}

const char* GridUseName(GridUse grids) {
  switch (grids) {
    case GridUse::kBoth: return "both";
    case GridUse::kRedOnly: return "red_only";
    case GridUse::kBlueOnly: return "blue_only";
    case GridUse::kNone: break;
  }
  return "none";
}

const char* HeadModelName(HeadModel model) {
  switch (model) {
    case HeadModel::kPlane: return "plane";
    case HeadModel::kPlaneDome: return "plane+dome";
    case HeadModel::kQuadratic: return "quadratic";
    case HeadModel::kNone: break;
  }
  return "none";
}

HeadModel ParseHeadModel(const std::string& text) {
  for (const HeadModel model :
       {HeadModel::kNone, HeadModel::kPlane, HeadModel::kPlaneDome, HeadModel::kQuadratic})
    if (text == HeadModelName(model)) return model;
  throw InvalidInputError("head model " + Quoted(text) + " must be none, plane, plane+dome or quadratic");
}

GridUse ParseGridUse(const std::string& text) {
  for (const GridUse grids : {GridUse::kNone, GridUse::kBoth, GridUse::kRedOnly, GridUse::kBlueOnly})
    if (text == GridUseName(grids)) return grids;
  throw InvalidInputError("grid use " + Quoted(text) + " must be none, both, red_only or blue_only");
}

Method ParseMethod(const std::string& text) {
  if (text == "paper") return Method::kPaper;
  if (text == "default") return Method::kDefault;
  throw InvalidInputError("method " + Quoted(text) + " must be paper or default");
}

DecisionRule ParseDecisionRule(const std::string& text) {
  if (text == "iso14253") return DecisionRule::kIso14253;
  if (text == "simple") return DecisionRule::kSimple;
  throw InvalidInputError("decision rule " + Quoted(text) + " must be iso14253 or simple");
}

}  // namespace rivet::core
