#pragma once
// The names of Nelson's eight tests for special causes (Nelson, J. Quality Technology 16(4),
// 1984), with their default run lengths (ControlChartOptions in control_chart.h): the one place
// they are written, for the core, the CLI and the part report. Header-only, so that a client that
// renders the API's rule numbers need not link the statistics.
#include <string>
#include <string_view>

namespace rivet::core {

inline constexpr int kNelsonRuleCount = 8;

constexpr std::string_view NelsonRuleName(int rule) {
  switch (rule) {
    case 1: return "one point beyond 3 sigma";
    case 2: return "nine in a row on one side of the centre";
    case 3: return "six in a row steadily rising or falling";
    case 4: return "fourteen in a row alternating up and down";
    case 5: return "two of three in a row beyond 2 sigma on one side";
    case 6: return "four of five in a row beyond 1 sigma on one side";
    case 7: return "fifteen in a row within 1 sigma of the centre";
    case 8: return "eight in a row beyond 1 sigma, either side";
    default: return "unknown rule";
  }
}

// The rule's name at the run lengths applied, in digits: `run` points (rules 2, 3, 4, 7, 8) or
// `run` of `window` points (5, 6); rule 1 has none. A chart whose lengths were chosen must not be
// labelled with Nelson's.
inline std::string NelsonRuleName(int rule, int run, int window) {
  const std::string n = std::to_string(run), of = n + " of " + std::to_string(window);
  switch (rule) {
    case 2: return n + " in a row on one side of the centre";
    case 3: return n + " in a row steadily rising or falling";
    case 4: return n + " in a row alternating up and down";
    case 5: return of + " in a row beyond 2 sigma on one side";
    case 6: return of + " in a row beyond 1 sigma on one side";
    case 7: return n + " in a row within 1 sigma of the centre";
    case 8: return n + " in a row beyond 1 sigma, either side";
    default: return std::string(NelsonRuleName(rule));
  }
}

}  // namespace rivet::core
