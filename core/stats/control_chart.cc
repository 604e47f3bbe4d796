#include "core/stats/control_chart.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/util/error.h"

namespace rivet::core {
namespace {

int Sign(double v) { return (v > 0.0) - (v < 0.0); }

// Reports every maximal run of consecutive points i with key(i) != 0 and key(i) == key(i - 1)
// (the same side, the same direction) whose point count reaches `run`. `first_point_offset`
// adds the points before the first keyed one that belong to the run (a step key at i covers
// points i - 1 and i).
void FindRuns(int count, int run, int first_point_offset, int rule, const std::function<int(int)>& key,
              std::vector<RuleViolation>& out) {
  int start = -1, current = 0;
  const auto close = [&](int end) {  // keys start .. end - 1
    if (current == 0 || start < 0) return;
    const int first_point = start - first_point_offset;
    if (end - first_point < run) return;
    RuleViolation v;
    v.rule = rule;
    for (int i = first_point; i < end; ++i) v.indices.push_back(i);
    out.push_back(std::move(v));
  };
  for (int i = first_point_offset; i < count; ++i) {
    const int k = key(i);
    if (k != 0 && k == current) continue;
    close(i);
    current = k;
    start = i;
  }
  close(count);
}

// Rules 5 and 6: every group of `points` consecutive beyond-points (beyond[i]) whose span is at
// most `window` points; groups that share a point merge into one violation, first to last point.
void FindGroupsInWindow(const std::vector<bool>& beyond, int points, int window, int rule,
                        std::vector<RuleViolation>& out) {
  std::vector<int> at;
  for (int i = 0; i < static_cast<int>(beyond.size()); ++i)
    if (beyond[i]) at.push_back(i);
  int first = -1, last = -1;
  const auto close = [&] {
    if (first < 0) return;
    RuleViolation v;
    v.rule = rule;
    for (int i = first; i <= last; ++i) v.indices.push_back(i);
    out.push_back(std::move(v));
  };
  for (int j = points - 1; j < static_cast<int>(at.size()); ++j) {
    const int group_first = at[j - points + 1], group_last = at[j];
    if (group_last - group_first + 1 > window) continue;
    if (first >= 0 && group_first <= last) {
      last = group_last;
      continue;
    }
    close();
    first = group_first;
    last = group_last;
  }
  close();
}

// Rules 5 and 6 on each side of the centre: points strictly beyond centre +- sigmas x sigma.
void FindZoneGroups(const std::vector<double>& values, const ControlLimits& limits, double sigmas, int points,
                    int window, int rule, std::vector<RuleViolation>& out) {
  for (const int side : {1, -1}) {
    std::vector<bool> beyond;
    for (const double x : values) beyond.push_back(side * (x - limits.centre) > sigmas * limits.sigma);
    FindGroupsInWindow(beyond, points, window, rule, out);
  }
}

bool WithinOneSigma(double x, const ControlLimits& limits) {
  return std::fabs(x - limits.centre) <= limits.sigma;
}

bool Enabled(const ControlChartOptions& options, int rule) { return options.enabled_rules.count(rule) == 1; }

// Phase I: the centre from the first baseline_count points less those with an assignable
// cause, and MRbar (returned) from the moving ranges between two such points in a row.
double EstimateBaseline(const std::vector<double>& values, const ControlChartOptions& options,
                        IndividualsChart& chart) {
  const int n = std::min(options.baseline_count, static_cast<int>(values.size()));
  const auto counted = [&](int i) { return options.assignable_causes.count(i) == 0; };
  double sum = 0.0, mr_sum = 0.0;
  int points = 0, ranges = 0;
  for (int i = 0; i < n; ++i) {
    if (!counted(i)) {
      chart.baseline_excluded.push_back(i);
      continue;
    }
    sum += values[i];
    ++points;
    if (i > 0 && counted(i - 1)) {
      mr_sum += chart.moving_ranges[i - 1];
      ++ranges;
    }
  }
  chart.baseline_span = n;
  chart.baseline_points = points;
  chart.baseline_moving_ranges = ranges;
  chart.baseline_complete = n == options.baseline_count;
  if (ranges == 0)
    throw InvalidInputError("the baseline's " + std::to_string(n) + " points less the " +
                            std::to_string(chart.baseline_excluded.size()) +
                            " with an assignable cause leave no two in a row: no moving range to estimate "
                            "sigma from");
  const double mr_bar = mr_sum / ranges;
  if (!(mr_bar > 0.0))
    throw InvalidInputError("the " + std::to_string(points) +
                            " baseline values are all equal: their moving range is 0, so sigma cannot be "
                            "estimated (a frozen baseline, or more resolution, is needed)");
  chart.individuals.centre = sum / points;
  chart.individuals.sigma = mr_bar / options.d2;
  return mr_bar;
}

}  // namespace

std::string ControlChartOptions::Check() const {
  if (baseline_count < 2) return "baseline_count must be >= 2 (a moving range needs two points)";
  if (frozen && !(frozen->sigma > 0.0 && std::isfinite(frozen->sigma) && std::isfinite(frozen->centre)))
    return "a frozen baseline needs a finite centre and a sigma > 0";
  if (!(sigma_multiplier > 0.0)) return "sigma_multiplier must be > 0 (default 3)";
  if (!(d2 > 0.0) || !(d4 > 0.0)) return "d2 and d4 must be > 0 (1.128 and 3.267 for a span of 2)";
  return CheckRules();
}

std::string ControlChartOptions::CheckRules() const {
  // Each bound once, named by its field (the API's NelsonRules uses the same names).
  const auto at_least = [](const char* name, int value, int minimum, const char* why) {
    return value >= minimum ? std::string()
                            : std::string(name) + " " + std::to_string(value) +
                                  " must be >= " + std::to_string(minimum) + " (" + why + ")";
  };
  for (const std::string& problem :
       {at_least("rule2_run", rule2_run, 2, "a run is two points or more; Nelson's 9"),
        at_least("rule3_run", rule3_run, 3, "a trend is two steps or more; Nelson's 6"),
        at_least("rule4_run", rule4_run, 3, "an alternation is two steps or more; Nelson's 14"),
        at_least("rule5_points", rule5_points, 1, "Nelson's 2"),
        at_least("rule5_window", rule5_window, rule5_points, "the window holds the points; Nelson's 3"),
        at_least("rule6_points", rule6_points, 1, "Nelson's 4"),
        at_least("rule6_window", rule6_window, rule6_points, "the window holds the points; Nelson's 5"),
        at_least("rule7_run", rule7_run, 2, "a run is two points or more; Nelson's 15"),
        at_least("rule8_run", rule8_run, 2, "a run is two points or more; Nelson's 8")})
    if (!problem.empty()) return problem;
  for (const int rule : enabled_rules)
    if (rule < 1 || rule > kNelsonRuleCount)
      return "enabled rule " + std::to_string(rule) + " is not one of Nelson's tests 1 .. 8";
  return {};
}

std::vector<RuleViolation> FindRuleViolations(const std::vector<double>& values, const ControlLimits& limits,
                                              const ControlChartOptions& options) {
  std::vector<RuleViolation> found;
  const int m = static_cast<int>(values.size());
  if (Enabled(options, 1))
    for (int i = 0; i < m; ++i)
      if (values[i] > limits.ucl || values[i] < limits.lcl) found.push_back({1, {i}});
  // Rule 2: the side of each point; rule 3: the direction of each step; rule 4: a step whose
  // direction is opposite to the previous step's, keyed so that alternation reads as "equal".
  if (Enabled(options, 2))
    FindRuns(
        m, options.rule2_run, 0, 2, [&](int i) { return Sign(values[i] - limits.centre); }, found);
  if (Enabled(options, 3))
    FindRuns(
        m, options.rule3_run, 1, 3, [&](int i) { return Sign(values[i] - values[i - 1]); }, found);
  if (Enabled(options, 4))
    FindRuns(
        m, options.rule4_run, 1, 4,
        [&](int i) {
          const int step = Sign(values[i] - values[i - 1]);
          return (i % 2 == 0) ? step : -step;  // alternating steps map to one constant key
        },
        found);
  if (Enabled(options, 5))
    FindZoneGroups(values, limits, 2.0, options.rule5_points, options.rule5_window, 5, found);
  if (Enabled(options, 6))
    FindZoneGroups(values, limits, 1.0, options.rule6_points, options.rule6_window, 6, found);
  // Rules 7 and 8: a run of points within (beyond) 1 sigma, whichever side; 0 breaks a run.
  if (Enabled(options, 7))
    FindRuns(
        m, options.rule7_run, 0, 7, [&](int i) { return WithinOneSigma(values[i], limits) ? 1 : 0; }, found);
  if (Enabled(options, 8))
    FindRuns(
        m, options.rule8_run, 0, 8, [&](int i) { return WithinOneSigma(values[i], limits) ? 0 : 1; }, found);
  std::stable_sort(found.begin(), found.end(), [](const RuleViolation& a, const RuleViolation& b) {
    return a.indices.front() != b.indices.front() ? a.indices.front() < b.indices.front() : a.rule < b.rule;
  });
  return found;
}

IndividualsChart BuildIndividualsChart(const std::vector<double>& values,
                                       const ControlChartOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("control chart options: " + problem);
  if (values.size() < 2)
    throw InvalidInputError("an individuals chart needs at least 2 values, this series has " +
                            std::to_string(values.size()));
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!std::isfinite(values[i]))
      throw InvalidInputError("value " + std::to_string(i + 1) + " of the series is not a finite number");

  IndividualsChart chart;
  const int m = static_cast<int>(values.size());
  for (int i = 1; i < m; ++i) chart.moving_ranges.push_back(std::fabs(values[i] - values[i - 1]));

  double mr_bar = 0.0;
  if (options.frozen) {
    chart.individuals.centre = options.frozen->centre;
    chart.individuals.sigma = options.frozen->sigma;
    mr_bar = options.d2 * options.frozen->sigma;
    chart.baseline_complete = true;
  } else {
    mr_bar = EstimateBaseline(values, options, chart);
  }
  chart.individuals.lcl = chart.individuals.centre - options.sigma_multiplier * chart.individuals.sigma;
  chart.individuals.ucl = chart.individuals.centre + options.sigma_multiplier * chart.individuals.sigma;
  chart.mr_centre = mr_bar;
  chart.mr_ucl = options.d4 * mr_bar;
  for (int i = 1; i < m; ++i)
    if (chart.moving_ranges[i - 1] > chart.mr_ucl) chart.moving_range_beyond.push_back(i);
  chart.violations = FindRuleViolations(values, chart.individuals, options);
  return chart;
}

}  // namespace rivet::core
