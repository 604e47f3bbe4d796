#pragma once
// The frames of the head-coverage check (issue 22): rivets on skins tilted up to 3 deg with heads
// tilted up to 1 deg against the skin, each measured whole and again with a sector of its head
// hidden, as a shadow, a blur streak or a saturated glint hides it. The head's figures must not
// move by more than their stated uncertainty when points go missing unevenly: every point that
// remains is the same, only where the points fall changes. Shared by eval_coverage (every scene
// and sector) and core_head_coverage_test (a subset), so both measure the same frames.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/image/frame.h"
#include "core/sim/scene.h"

namespace rivet::testing {

// A rivet whose figures should not depend on where its points fall.
inline std::vector<sim::Scene> CoverageScenes() {
  struct Placement {
    double skin_tilt_deg, skin_azimuth_deg, head_tilt_deg, head_azimuth_deg, height_um, dome_um;
  };
  const std::vector<Placement> placements = {
      {0.0, 0.0, 0.0, 0.0, 40.0, 0.0},     {3.0, 120.0, 0.0, 0.0, 40.0, 0.0},
      {3.0, 30.0, 1.0, 210.0, -60.0, 0.0}, {2.5, 300.0, 1.0, 75.0, 25.0, 0.0},
      {1.5, 200.0, 1.0, 160.0, 80.0, 4.0}, {3.0, 0.0, 1.0, 0.0, -20.0, 0.0},
      {3.0, 250.0, 0.5, 340.0, 60.0, 8.0},
  };
  std::vector<sim::Scene> scenes;
  for (std::size_t i = 0; i < placements.size(); ++i) {
    const Placement& p = placements[i];
    sim::Scene scene = sim::PresetScene("nominal");
    scene.seed = 7100 + i;
    scene.skin.tilt_deg = p.skin_tilt_deg;
    scene.skin.tilt_azimuth_deg = p.skin_azimuth_deg;
    scene.rivet.tilt_deg = p.head_tilt_deg;
    scene.rivet.tilt_azimuth_deg = p.head_azimuth_deg;
    scene.rivet.height_um = p.height_um;
    scene.rivet.dome_um = p.dome_um;
    char name[160];
    std::snprintf(name, sizeof name, "skin %.1f deg @%.0f, head %.1f deg @%.0f, %+.0f um, dome %.0f um",
                  p.skin_tilt_deg, p.skin_azimuth_deg, p.head_tilt_deg, p.head_azimuth_deg, p.height_um,
                  p.dome_um);
    scene.name = name;
    scenes.push_back(scene);
  }
  return scenes;
}

// A sector of the head hidden: from `start_deg` (image angle, from +u towards +v) over
// `extent_deg`, everything inside the head's circle and its ring.
struct HeadCut {
  double start_deg = 0.0;
  double extent_deg = 0.0;
  std::string Name() const {
    return extent_deg <= 0.0 ? std::string("whole")
                             : std::to_string(static_cast<int>(extent_deg)) + " deg from " +
                                   std::to_string(static_cast<int>(start_deg)) + " deg";
  }
};

inline std::vector<HeadCut> CoverageCuts() {
  std::vector<HeadCut> cuts;
  for (const double start : {0.0, 90.0, 180.0, 270.0}) cuts.push_back({start, 90.0});
  for (const double start : {45.0, 135.0, 225.0, 315.0}) cuts.push_back({start, 180.0});
  return cuts;
}

// Darkens the cut's sector of the head, of radius `radius_px` about (centre_u_px, centre_v_px)
// (the truth's circle plus its ring), in every channel: no crossing is found there.
inline void HideHeadSector(core::ColourFrame& frame, double centre_u_px, double centre_v_px, double radius_px,
                           const HeadCut& cut) {
  if (cut.extent_deg <= 0.0) return;
  for (cv::Mat1f* channel : {&frame.red, &frame.green, &frame.blue}) {
    for (int v = 0; v < channel->rows; ++v) {
      for (int u = 0; u < channel->cols; ++u) {
        const double du = u + 0.5 - centre_u_px, dv = v + 0.5 - centre_v_px;
        if (du * du + dv * dv > radius_px * radius_px) continue;
        double angle = std::atan2(dv, du) * 180.0 / std::numbers::pi - cut.start_deg;
        angle -= 360.0 * std::floor(angle / 360.0);
        if (angle < cut.extent_deg) (*channel)(v, u) = 0.0f;
      }
    }
  }
}

}  // namespace rivet::testing
