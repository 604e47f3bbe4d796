#include "core/overlay/overlay.h"

#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <string>

namespace rivet::core {
namespace {

const cv::Scalar kSkin(60, 200, 60), kRivet(40, 40, 230), kBeyond(230, 120, 30), kRejected(150, 150, 150);
const cv::Scalar kArrow(0, 220, 255), kCircle(200, 200, 200), kText(255, 255, 255);

std::string Format(const char* pattern, double value) {
  char text[96];
  std::snprintf(text, sizeof(text), pattern, value);
  return text;
}

}  // namespace

cv::Mat DrawOverlay(const ColourFrame& frame, const MeasurementResult& result) {
  // The frame dimmed, so that the marks stand out.
  cv::Mat planes[3] = {frame.blue, frame.green, frame.red};
  cv::Mat colour;
  cv::merge(planes, 3, colour);
  colour.convertTo(colour, CV_8UC3, 255.0 * 0.6);
  const auto at = [](double u, double v) { return cv::Point2d(u, v); };
  if (result.head_found) {
    cv::circle(colour, at(result.head_centre_u_px, result.head_centre_v_px),
               static_cast<int>(0.5 * result.head_diameter_px), kCircle, 1, cv::LINE_AA);
  }
  for (const MeasuredPoint& p : result.points) {
    const cv::Point2d measured = at(p.u_px, p.v_px);
    if (!p.on_rivet) {
      cv::circle(colour, measured, 2, kSkin, cv::FILLED, cv::LINE_AA);
      continue;
    }
    if (p.rejected) {
      cv::drawMarker(colour, measured, kRejected, cv::MARKER_CROSS, 6, 1, cv::LINE_AA);
      continue;
    }
    cv::arrowedLine(colour, at(p.theoretical_u_px, p.theoretical_v_px), measured, kArrow, 1, cv::LINE_AA, 0,
                    0.2);
    cv::circle(colour, measured, 3, p.out_of_tolerance ? kBeyond : kRivet, cv::FILLED, cv::LINE_AA);
  }
  // Legend.
  const std::vector<std::pair<std::string, cv::Scalar>> lines = {
      {std::string(VerdictName(result.verdict)) + " (" + MethodName(result.method) + ", " +
           DecisionRuleName(result.decision_rule) + ")",
       result.verdict == Verdict::kPass   ? kSkin
       : result.verdict == Verdict::kFail ? kBeyond
                                          : kArrow},
      {result.reason, kText},
      {Format("mean %.1f um", result.statistics.mean_height_um) +
           Format(" (U %.1f)", result.mean_uncertainty_um) +
           Format(", max |h| %.1f um", result.statistics.max_abs_height_um) +
           Format(" (U %.1f)", result.max_uncertainty_um),
       kText},
      {Format("beyond %.0f um: ", result.tolerance_um) +
           Format("%.1f %%", result.statistics.out_of_tolerance_pct) +
           Format(", tilt %.2f deg", result.statistics.head_tilt_deg),
       kText},
      {Format("rivet points %.0f", result.statistics.rivet_point_count) +
           Format(", skin points %.0f", result.statistics.skin_point_count),
       kText},
      {"green skin, red rivet, blue beyond tolerance, grey rejected", kText},
  };
  cv::rectangle(colour, cv::Rect(8, 8, 900, 28 * static_cast<int>(lines.size()) + 12), cv::Scalar(0, 0, 0),
                cv::FILLED);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    cv::putText(colour, lines[k].first, cv::Point(18, 36 + 28 * static_cast<int>(k)),
                cv::FONT_HERSHEY_SIMPLEX, 0.7, lines[k].second, 1, cv::LINE_AA);
  }
  return colour;
}

}  // namespace rivet::core
