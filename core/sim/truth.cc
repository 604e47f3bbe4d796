#include "core/sim/truth.h"
#include "core/util/angles.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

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
  double head_x = surface.head_x_um(), head_y = surface.head_y_um();
  surface.ImageOfObject(head_x, head_y);  // where the lens shows the head's centre
  truth.head_centre_u_px = head_x / p;
  truth.head_centre_v_px = head_y / p;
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
  double x = u_px * pixel_pitch_um, y = v_px * pixel_pitch_um;
  surface.ObjectOfImage(x, y);
  return surface.At(x, y).height_rel_um;
}

Region TrueRegion(const SurfaceModel& surface, double pixel_pitch_um, double u_px, double v_px) {
  double x = u_px * pixel_pitch_um, y = v_px * pixel_pitch_um;
  surface.ObjectOfImage(x, y);
  return surface.At(x, y).region;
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

std::vector<TrueCrossing> TrueSkinCrossings(const Scene& scene, bool red) {
  const SurfaceModel surface(scene);
  const ProjectorTruth& projector = red ? scene.device.red : scene.device.blue;
  const double p = scene.device.pixel_pitch_um;
  const double centre_x = 0.5 * scene.device.width_px * p, centre_y = 0.5 * scene.device.height_px * p;
  const double theta = core::RadiansFromDegrees(projector.theta_deg),
               phi = core::RadiansFromDegrees(projector.phi_deg);
  const double beta = core::RadiansFromDegrees(projector.beta_deg);
  // a = (X - C) . e1, b = (X - C) . e2 (DEVICE.md section 2); reticle (ar, br) = R(-beta)(a, b) - offset.
  const double e1x = std::cos(theta) * std::cos(phi), e1y = std::cos(theta) * std::sin(phi),
               e1z = -std::sin(theta);
  const double e2x = -std::sin(phi), e2y = std::cos(phi);
  const double determinant = e1x * e2y - e1y * e2x;
  const double half = 0.5 * (projector.line_count - 1);
  std::vector<TrueCrossing> crossings;
  for (int i = 0; i < projector.line_count; ++i) {
    for (int j = 0; j < projector.line_count; ++j) {
      const double ar = (i - half) * projector.period_um + projector.offset_a_um;
      const double br = (j - half) * projector.period_um + projector.offset_b_um;
      const double a = std::cos(beta) * ar - std::sin(beta) * br,
                   b = std::sin(beta) * ar + std::cos(beta) * br;
      double z = 0.0, x = centre_x, y = centre_y;
      for (int iteration = 0; iteration < 6; ++iteration) {
        const double ra = a - z * e1z;  // (x - cx) e1x + (y - cy) e1y
        x = centre_x + (ra * e2y - b * e1y) / determinant;
        y = centre_y + (e1x * b - e2x * ra) / determinant;
        z = surface.SkinZ(x, y);
      }
      const double u = x / p, v = y / p;
      if (u < 0 || v < 0 || u >= scene.device.width_px || v >= scene.device.height_px) continue;
      if (surface.At(x, y).region != Region::kSkin) continue;
      crossings.push_back({u, v, i, j});
    }
  }
  return crossings;
}

std::vector<PillarVisibility> TruePillarVisibility(const Scene& scene, bool red) {
  std::vector<PillarVisibility> result;
  if (!scene.pillars.present) return result;
  const SurfaceModel surface(scene);
  const ProjectorTruth& projector = red ? scene.device.red : scene.device.blue;
  const double theta = core::RadiansFromDegrees(projector.theta_deg),
               phi = core::RadiansFromDegrees(projector.phi_deg),
               beta = core::RadiansFromDegrees(projector.beta_deg);
  // DEVICE.md section 2, as the renderer: (a, b) = (X . e1, X . e2) about the frame centre,
  // rotated by beta, less the reticle's offset.
  const double e1[3] = {std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi), -std::sin(theta)};
  const double e2[2] = {-std::sin(phi), std::cos(phi)};
  const double p = scene.device.pixel_pitch_um;
  const double width = scene.device.width_px * p, height = scene.device.height_px * p;
  const double cx = 0.5 * width, cy = 0.5 * height;
  const double half_extent =
      0.5 * (projector.line_count - 1) * projector.period_um + 0.5 * projector.line_width_um;
  const double shadow_length = scene.pillars.height_um * std::tan(theta);
  const double radius = surface.pillar_radius_um();
  const auto& centres = surface.pillar_centres_um();
  constexpr int kRimSamples = 360;
  for (std::size_t k = 0; k < centres.size(); ++k) {
    PillarVisibility visibility;
    visibility.row = static_cast<int>(k) / scene.pillars.cols;
    visibility.col = static_cast<int>(k) % scene.pillars.cols;
    visibility.grid_margin_um = visibility.frame_margin_um = 1e30;
    const auto [px, py] = centres[k];
    const double base = surface.SkinZ(px, py);
    for (int sample = 0; sample < kRimSamples; ++sample) {
      const double angle = 2.0 * std::numbers::pi * sample / kRimSamples;
      const double x = px + radius * std::cos(angle), y = py + radius * std::sin(angle);
      for (const double z : {base, base + scene.pillars.height_um}) {
        const double a = (x - cx) * e1[0] + (y - cy) * e1[1] + z * e1[2];
        const double b = (x - cx) * e2[0] + (y - cy) * e2[1];
        const double ar = std::cos(beta) * a + std::sin(beta) * b - projector.offset_a_um;
        const double br = -std::sin(beta) * a + std::cos(beta) * b - projector.offset_b_um;
        visibility.grid_margin_um =
            std::min({visibility.grid_margin_um, half_extent - std::abs(ar), half_extent - std::abs(br)});
      }
      // On the plate: the rim and the rim moved along -azimuth by the shadow's length.
      for (const double along : {0.0, shadow_length}) {
        const double sx = x - along * std::cos(phi), sy = y - along * std::sin(phi);
        visibility.frame_margin_um = std::min({visibility.frame_margin_um, sx, width - sx, sy, height - sy});
      }
    }
    result.push_back(visibility);
  }
  return result;
}

}  // namespace rivet::sim
