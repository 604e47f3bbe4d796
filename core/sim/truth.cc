#include "core/sim/truth.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace rivet::sim {

RivetTruth ComputeRivetTruth(const Scene& scene, double step_um) {
  RivetTruth truth;
  truth.tolerance_um = scene.tolerance_um;
  const SurfaceModel surface(scene);
  if (!surface.has_head()) {
    return truth;
  }
  truth.has_rivet = true;
  const double p = scene.device.pixel_pitch_um;
  const double radius = surface.head_radius_um();
  truth.head_centre_u_px = surface.head_x_um() / p;
  truth.head_centre_v_px = surface.head_y_um() / p;
  truth.head_diameter_px = 2.0 * radius / p;
  double sum = 0.0, max_abs = 0.0;
  long count = 0, beyond = 0;
  const int steps = static_cast<int>(std::ceil(radius / step_um));
  for (int iy = -steps; iy <= steps; ++iy) {
    for (int ix = -steps; ix <= steps; ++ix) {
      const double dx = (ix + 0.5) * step_um, dy = (iy + 0.5) * step_um;
      if (dx * dx + dy * dy >= radius * radius) continue;
      const SurfacePoint point = surface.At(surface.head_x_um() + dx, surface.head_y_um() + dy);
      sum += point.height_rel_um;
      max_abs = std::max(max_abs, std::abs(point.height_rel_um));
      beyond += std::abs(point.height_rel_um) > scene.tolerance_um ? 1 : 0;
      ++count;
    }
  }
  truth.mean_height_um = sum / static_cast<double>(count);
  truth.max_abs_height_um = max_abs;
  truth.out_of_tolerance_pct = 100.0 * static_cast<double>(beyond) / static_cast<double>(count);
  truth.expected_verdict = beyond > 0 ? "FAIL" : "PASS";
  return truth;
}

double TrueHeightUm(const SurfaceModel& surface, double pixel_pitch_um, double u_px, double v_px) {
  return surface.At(u_px * pixel_pitch_um, v_px * pixel_pitch_um).height_rel_um;
}

Region TrueRegion(const SurfaceModel& surface, double pixel_pitch_um, double u_px, double v_px) {
  return surface.At(u_px * pixel_pitch_um, v_px * pixel_pitch_um).region;
}

cv::Mat1b RegionMask(const Scene& scene) {
  const SurfaceModel surface(scene);
  const double p = scene.device.pixel_pitch_um;
  cv::Mat1b mask(scene.device.height_px, scene.device.width_px);
  for (int v = 0; v < mask.rows; ++v) {
    for (int u = 0; u < mask.cols; ++u) {
      mask(v, u) = static_cast<std::uint8_t>(TrueRegion(surface, p, u + 0.5, v + 0.5));
    }
  }
  return mask;
}

nlohmann::json TruthToJson(const Scene& scene, const RivetTruth& truth) {
  nlohmann::json j = {
      {"scene", scene.name},
      {"seed", scene.seed},
      {"hasRivet", truth.has_rivet},
      {"toleranceUm", truth.tolerance_um},
  };
  if (truth.has_rivet) {
    j["meanHeightUm"] = truth.mean_height_um;
    j["maxAbsHeightUm"] = truth.max_abs_height_um;
    j["outOfTolerancePct"] = truth.out_of_tolerance_pct;
    j["expectedVerdict"] = truth.expected_verdict;
    j["headCentreUPx"] = truth.head_centre_u_px;
    j["headCentreVPx"] = truth.head_centre_v_px;
    j["headDiameterPx"] = truth.head_diameter_px;
  }
  j["sceneDescription"] = SceneToJson(scene);
  return j;
}

}  // namespace rivet::sim
