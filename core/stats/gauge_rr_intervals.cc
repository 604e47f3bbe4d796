// The MLS confidence intervals of the crossed gauge study (gauge_rr.h gives the method and its
// source: Burdick, Borror and Montgomery 2005, ch. 3).
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/stats/distributions.h"
#include "core/stats/gauge_rr.h"

namespace rivet::core {
namespace {

constexpr double kInfiniteDf = std::numeric_limits<double>::infinity();

// A mean square and its degrees of freedom, with its MLS constants at level alpha.
struct MeanSquare {
  double s = 0.0;
  double df = 0.0;
  double g = 0.0;  // 1 - 1 / F(1 - a/2; df, inf)
  double h = 0.0;  // 1 / F(a/2; df, inf) - 1
};

MeanSquare Square(const AnovaRow& row, double alpha) {
  MeanSquare m;
  m.s = row.ms;
  m.df = row.df;
  m.g = 1.0 - 1.0 / FQuantile(1.0 - alpha / 2.0, m.df, kInfiniteDf);
  m.h = 1.0 / FQuantile(alpha / 2.0, m.df, kInfiniteDf) - 1.0;
  return m;
}

// The terms of the study: parts, appraisers, the term the parts are tested against (T: the
// interaction, or the pooled error) and the error (absent when pooled).
struct Terms {
  MeanSquare part, appraiser, against, error;
  bool has_error = false;
  double p = 0.0, k = 0.0, n = 0.0;
  double c_against = 0.0, c_error = 0.0;  // of S_T and S_E in p n GRR^2
};

Terms TermsOf(const GaugeStudyResult& study, double alpha) {
  const AnovaTable& table = study.final_table();
  Terms t;
  t.p = study.parts;
  t.k = study.appraisers;
  t.n = study.trials;
  t.part = Square(table.part, alpha);
  t.appraiser = Square(table.appraiser, alpha);
  t.has_error = !study.interaction_pooled;
  if (t.has_error) {
    t.against = Square(table.interaction, alpha);
    t.error = Square(table.repeatability, alpha);
    t.c_against = t.p - 1.0;
    t.c_error = t.p * (t.n - 1.0);
  } else {
    t.against = Square(table.repeatability, alpha);
    t.c_against = t.p * t.n - 1.0;
  }
  return t;
}

struct Weighted {
  const MeanSquare* square;
  double c;
};

// Graybill and Wang's bounds of sum c_i S_i / divisor, every c_i >= 0.
ConfidenceInterval SumInterval(const std::vector<Weighted>& terms, double divisor, double estimate) {
  double gamma = 0.0, lower = 0.0, upper = 0.0;
  for (const Weighted& w : terms) {
    const double cs = w.c * w.square->s;
    gamma += cs;
    lower += w.square->g * w.square->g * cs * cs;
    upper += w.square->h * w.square->h * cs * cs;
  }
  gamma /= divisor;
  return {estimate, std::max(0.0, gamma - std::sqrt(lower) / divisor), gamma + std::sqrt(upper) / divisor};
}

// (S_P - S_T) / divisor, the MLS bounds of a difference with its cross terms.
ConfidenceInterval DifferenceInterval(const MeanSquare& a, const MeanSquare& b, double divisor, double alpha,
                                      double estimate) {
  const double f1 = FQuantile(1.0 - alpha / 2.0, a.df, b.df), f2 = FQuantile(alpha / 2.0, a.df, b.df);
  const double g_ab = ((f1 - 1.0) * (f1 - 1.0) - a.g * a.g * f1 * f1 - b.h * b.h) / f1;
  const double h_ab = ((1.0 - f2) * (1.0 - f2) - a.h * a.h * f2 * f2 - b.g * b.g) / f2;
  const double v_lower = a.g * a.g * a.s * a.s + b.h * b.h * b.s * b.s + g_ab * a.s * b.s;
  const double v_upper = a.h * a.h * a.s * a.s + b.g * b.g * b.s * b.s + h_ab * a.s * b.s;
  const double gamma = (a.s - b.s) / divisor;
  return {estimate, std::max(0.0, gamma - std::sqrt(std::max(0.0, v_lower)) / divisor),
          gamma + std::sqrt(std::max(0.0, v_upper)) / divisor};
}

// PV^2 / GRR^2, the MLS bounds of the ratio.
ConfidenceInterval RatioInterval(const Terms& t, double alpha) {
  const double f1 = FQuantile(1.0 - alpha / 2.0, t.part.df, t.against.df);
  const double f2 = FQuantile(alpha / 2.0, t.part.df, t.against.df);
  const double f3 = FQuantile(1.0 - alpha / 2.0, t.part.df, t.appraiser.df);
  const double f4 = FQuantile(alpha / 2.0, t.part.df, t.appraiser.df);
  const double rest = t.k * t.c_against * t.against.s + (t.has_error ? t.k * t.c_error * t.error.s : 0.0);
  const double lg = 1.0 - t.part.g, uh = 1.0 + t.part.h;
  ConfidenceInterval ratio;
  ratio.lower =
      std::max(0.0, t.p * lg * (t.part.s - f1 * t.against.s) / (t.k * lg * f3 * t.appraiser.s + rest));
  ratio.upper =
      std::max(0.0, t.p * uh * (t.part.s - f2 * t.against.s) / (t.k * uh * f4 * t.appraiser.s + rest));
  return ratio;
}

}  // namespace

GaugeStudyIntervals MlsIntervals(const GaugeStudyResult& study, double confidence_level, double ndc_factor) {
  const double alpha = 1.0 - confidence_level;
  const Terms t = TermsOf(study, alpha);
  GaugeStudyIntervals out;
  out.confidence_level = confidence_level;
  const MeanSquare& error = t.has_error ? t.error : t.against;
  out.repeatability_variance = {study.repeatability.variance, (1.0 - error.g) * error.s,
                                (1.0 + error.h) * error.s};
  std::vector<Weighted> grr = {{&t.appraiser, 1.0}, {&t.against, t.c_against}};
  std::vector<Weighted> total = {{&t.part, t.p}, {&t.appraiser, t.k}};
  if (t.has_error) {
    grr.push_back({&t.error, t.c_error});
    total.push_back({&t.against, t.p * t.k - t.p - t.k});
    total.push_back({&t.error, t.p * t.k * (t.n - 1.0)});
  } else {
    total.push_back({&t.against, t.p * t.k * t.n - t.p - t.k});
  }
  out.grr_variance = SumInterval(grr, t.p * t.n, study.grr.variance);
  out.total_variance = SumInterval(total, t.p * t.k * t.n, study.total.variance);
  out.part_variance = DifferenceInterval(t.part, t.against, t.k * t.n, alpha, study.part.variance);

  // %GRR and ndc are monotone in PV^2 / GRR^2: %GRR falls, ndc rises with it.
  const ConfidenceInterval ratio = RatioInterval(t, alpha);
  const auto percent = [](double r) { return 100.0 / std::sqrt(1.0 + r); };
  out.percent_grr = {study.grr.percent_total_variation, percent(ratio.upper), percent(ratio.lower)};
  out.ndc_ratio = {ndc_factor * study.part.sd / study.grr.sd, ndc_factor * std::sqrt(ratio.lower),
                   ndc_factor * std::sqrt(ratio.upper)};
  return out;
}

}  // namespace rivet::core
