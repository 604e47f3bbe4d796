#include "core/verify/device_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/util/error.h"

namespace rivet::core {
namespace {

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c);
  return text;
}

DeviceCheckFrame JudgeFrame(const MeasurementResult& result, const DeviceCheckOptions& options) {
  DeviceCheckFrame frame;
  frame.rivet_point_count = result.statistics.rivet_point_count;
  frame.skin_point_count = result.statistics.skin_point_count;
  if (!result.head_found) {
    frame.problem = "the plateau was not found" + (result.reason.empty() ? "" : " (" + result.reason + ")");
  } else if (result.grids != GridUse::kBoth) {
    frame.problem = std::string("not measured with both grids (") + GridUseName(result.grids) + ")";
  } else if (frame.rivet_point_count < options.min_rivet_points) {
    frame.problem = Format("%.0f points on the plateau, fewer than %.0f", frame.rivet_point_count,
                           options.min_rivet_points);
  } else if (frame.skin_point_count < options.min_skin_points) {
    frame.problem =
        Format("%.0f points on the flat, fewer than %.0f", frame.skin_point_count, options.min_skin_points);
  } else {
    frame.measured = true;
    frame.height_um = result.statistics.mean_height_um;
    frame.error_um = frame.height_um - options.certified_height_um;
  }
  return frame;
}

}  // namespace

std::string DeviceCheckOptions::Check() const {
  if (!(certified_height_um > 0.0 && std::isfinite(certified_height_um)))
    return "certified_height_um must be a positive number";
  if (!(certified_uncertainty_um >= 0.0 && std::isfinite(certified_uncertainty_um)))
    return "certified_uncertainty_um must be >= 0";
  if (!(mpe_um > 0.0 && std::isfinite(mpe_um))) return "mpe_um must be a positive number";
  if (certified_uncertainty_um >= mpe_um)
    return "certified_uncertainty_um must be below mpe_um: no indication could be proven within the MPE";
  if (!(max_repeatability_um >= 0.0 && std::isfinite(max_repeatability_um)))
    return "max_repeatability_um must be >= 0 (0: not judged)";
  if (min_rivet_points < 1 || min_skin_points < 3)
    return "min_rivet_points must be >= 1 and min_skin_points >= 3";
  return {};
}

DeviceCheckResult EvaluateDeviceCheck(const std::vector<MeasurementResult>& frames,
                                      const DeviceCheckOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) throw InvalidInputError(problem);
  if (frames.empty()) throw InvalidInputError("a device check needs at least one frame of the artefact");
  DeviceCheckResult check;
  check.frame_count = static_cast<int>(frames.size());
  for (const MeasurementResult& result : frames) check.frames.push_back(JudgeFrame(result, options));

  for (std::size_t i = 0; i < check.frames.size(); ++i) {
    if (!check.frames[i].measured) {
      check.reason = "frame " + std::to_string(i + 1) + ": " + check.frames[i].problem;
      return check;
    }
  }
  double sum = 0.0;
  for (const DeviceCheckFrame& frame : check.frames) {
    sum += frame.height_um;
    check.max_abs_error_um = std::max(check.max_abs_error_um, std::abs(frame.error_um));
  }
  const double n = static_cast<double>(check.frames.size());
  check.measured_height_um = sum / n;
  check.bias_um = check.measured_height_um - options.certified_height_um;
  if (check.frames.size() > 1) {
    double squares = 0.0;
    for (const DeviceCheckFrame& frame : check.frames)
      squares += (frame.height_um - check.measured_height_um) * (frame.height_um - check.measured_height_um);
    check.repeatability_um = std::sqrt(squares / (n - 1.0));
  }

  const double allowed_um = options.mpe_um - options.certified_uncertainty_um;
  if (check.max_abs_error_um > allowed_um) {
    check.reason = Format("error %.2f um exceeds the MPE %.2f um less the artefact's uncertainty",
                          check.max_abs_error_um, options.mpe_um) +
                   Format(" %.2f um (bias %+.2f um)", options.certified_uncertainty_um, check.bias_um);
  } else if (options.max_repeatability_um > 0.0 && check.frames.size() > 1 &&
             check.repeatability_um > options.max_repeatability_um) {
    check.reason =
        Format("repeatability %.2f um exceeds %.2f um", check.repeatability_um, options.max_repeatability_um);
  } else {
    check.passed = true;
    check.reason = Format("bias %+.2f um, largest error %.2f um within the MPE %.2f um", check.bias_um,
                          check.max_abs_error_um, options.mpe_um) +
                   Format(" less U %.2f um", options.certified_uncertainty_um);
  }
  return check;
}

}  // namespace rivet::core
