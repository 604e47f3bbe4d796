#include "clients/cli/chart_command.h"

#include <google/protobuf/util/time_util.h>

#include <cstdio>
#include <set>

#include "api/conversion.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/table.h"
#include "core/stats/nelson_rules.h"

namespace rivet::client {

namespace v1 = rivet::v1;

void AddChartFlags(CLI::App& command, ChartFlags& flags) {
  const char* group = "Control chart (--chart)";
  command.add_flag("--chart", flags.chart, "print the I-MR control chart instead of the statistics")
      ->group(group);
  command.add_option("--rivet", flags.rivet, "chart this rivet position of PART across aircraft")
      ->group(group);
  command.add_option("--baseline", flags.baseline_count, "limits from the first N points (default 20)")
      ->group(group);
  command.add_option("--frozen-centre-um", flags.frozen_centre_um, "a frozen baseline's centre line, um")
      ->group(group);
  command.add_option("--frozen-sigma-um", flags.frozen_sigma_um, "a frozen baseline's sigma, um")
      ->group(group);
}

namespace {

// The name of each rule the violations name, once, in rule order.
std::string RuleNames(const v1::ControlChart& c) {
  std::set<int> rules;
  for (const v1::RuleViolation& v : c.violations()) rules.insert(v.rule());
  std::string text;
  for (const int rule : rules)
    text += "  rule " + std::to_string(rule) + ": " + std::string(core::NelsonRuleName(rule)) + "\n";
  return text;
}

}  // namespace

std::string ControlChartText(const v1::ControlChart& c, const std::string& title) {
  char line[512];
  std::snprintf(line, sizeof(line),
                "control chart of %s: %d points\n"
                "individuals: centre %.3f um, sigma %.3f um, LCL %.3f um, UCL %.3f um\n"
                "moving range: centre %.3f um, UCL %.3f um\n",
                title.c_str(), c.points_size(), c.centre_um(), c.sigma_um(), c.lcl_um(), c.ucl_um(),
                c.mr_centre_um(), c.mr_ucl_um());
  std::string text = line;
  if (c.frozen()) {
    text += "limits from a frozen baseline\n";
  } else {
    std::snprintf(line, sizeof(line), "limits from the first %d points%s\n", c.baseline_points(),
                  c.baseline_complete() ? "" : " (fewer than the baseline asks for: provisional)");
    text += line;
  }
  Table points(
      {"#", "measured_at", "serial", "part", "rivet", "device", "value_um", "MR_um", "rules", "result_id"});
  int index = 0;
  for (const v1::ChartPoint& p : c.points()) {
    std::string rules;
    for (const int rule : p.rules()) rules += (rules.empty() ? "" : ",") + std::to_string(rule);
    if (p.moving_range_beyond()) rules += rules.empty() ? "MR" : ",MR";
    points.Add({std::to_string(++index), google::protobuf::util::TimeUtil::ToString(p.measured_at()),
                p.aircraft_serial(), p.part_number(), p.rivet_id(), p.device_id(), Fixed(p.value_um(), 3),
                p.has_moving_range_um() ? Fixed(p.moving_range_um(), 3) : "-", rules.empty() ? "-" : rules,
                p.result_id()});
  }
  text += "\n" + points.Text();
  text += "\nrule violations: " + std::to_string(c.violations_size()) + "\n";
  for (const v1::RuleViolation& v : c.violations()) {
    std::string ids;
    for (const std::string& id : v.result_ids()) ids += (ids.empty() ? "" : " ") + id;
    text += "  rule " + std::to_string(v.rule()) + " (" + std::to_string(v.result_ids_size()) +
            " points): " + ids + "\n";
  }
  text += RuleNames(c);
  text += "results left out: " + std::to_string(c.excluded_size()) + "\n";
  for (const v1::ExcludedResult& e : c.excluded()) {
    text += "  " + e.result_id() + " " + v1::ExclusionReason_Name(e.reason()) + " (" + e.aircraft_serial() +
            " " + e.rivet_id() + ")\n";
  }
  return text;
}

int RunChart(RivetClient& client, const std::string& part_number, const std::string& device_id,
             const ChartFlags& flags, bool json) {
  v1::GetControlChartRequest request;
  request.set_part_number(part_number);
  request.set_rivet_id(flags.rivet);
  request.set_device_id(device_id);
  request.set_baseline_count(flags.baseline_count);
  if (flags.frozen_centre_um) request.set_frozen_centre_um(*flags.frozen_centre_um);
  if (flags.frozen_sigma_um) request.set_frozen_sigma_um(*flags.frozen_sigma_um);
  v1::ControlChart chart;
  const grpc::Status status = client.statistics().GetControlChart(client.NewContext().get(), request, &chart);
  if (!status.ok()) return ReportStatus(status, "stats --chart");
  const std::string title =
      flags.rivet.empty() ? "device " + device_id + (part_number.empty() ? "" : " on part " + part_number)
                          : "rivet " + flags.rivet + " of part " + part_number +
                                (device_id.empty() ? "" : " by device " + device_id);
  std::printf("%s",
              json ? (api::ToJson(chart, true) + "\n").c_str() : ControlChartText(chart, title).c_str());
  return kExitOk;
}

}  // namespace rivet::client
