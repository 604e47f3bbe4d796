#pragma once
// Ground truth of a simulated scene: what a perfect measurement would report.
//   - the height of every point relative to the skin continued under the head (zero on skin);
//   - a region mask (skin / ring / head / pillar) at colour-pixel resolution;
//   - the per-rivet truth of the paper's Table 1: area-mean head height, maximum absolute
//     height, percentage of head area beyond the tolerance, and the expected verdict.
// Image positions are continuous colour-pixel coordinates: x = u p, y = v p, so the centre of
// pixel (u, v) is at (u + 0.5, v + 0.5).
#include <opencv2/core.hpp>

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "core/sim/scene.h"
#include "core/sim/surface.h"

namespace rivet::sim {

struct RivetTruth {
  bool has_rivet = false;
  double mean_height_um = 0.0;
  double max_abs_height_um = 0.0;
  double out_of_tolerance_pct = 0.0;
  double tolerance_um = 100.0;
  std::string expected_verdict = "PASS";  // FAIL when any head area is beyond the tolerance
  double head_centre_u_px = 0.0;
  double head_centre_v_px = 0.0;
  double head_diameter_px = 0.0;
};

// Integrates over the head disc on a square grid of `step_um`.
RivetTruth ComputeRivetTruth(const Scene& scene, double step_um = 5.0);

// Height relative to the skin at continuous colour-pixel coordinates (u, v).
double TrueHeightUm(const SurfaceModel& surface, double pixel_pitch_um, double u_px, double v_px);
Region TrueRegion(const SurfaceModel& surface, double pixel_pitch_um, double u_px, double v_px);

// Region of each colour pixel's centre, values of Region (0 skin, 1 ring, 2 head, 3 pillar).
cv::Mat1b RegionMask(const Scene& scene);

nlohmann::json TruthToJson(const Scene& scene, const RivetTruth& truth);

// The true crossings of one projector's grid (red or blue) on the skin of a scene, where they
// fall inside the frame and on skin, in continuous colour-pixel coordinates (the skin's height
// at each crossing solved by fixed-point iteration).
struct TrueCrossing {
  double u_px = 0.0;
  double v_px = 0.0;
  int index_a = 0;  // line indices of the two families, 0 .. line_count - 1
  int index_b = 0;
};
std::vector<TrueCrossing> TrueSkinCrossings(const Scene& scene, bool red);

// Where each pillar of a calibration target falls against one projector's grid (red or blue)
// and the frame, for tests of the calibration. A pillar blocks the rays its cylinder (base to
// top) intercepts; in the projector plane those fill the hull of its base and top discs, on the
// plate its shadow. grid_margin_um: the least distance of that hull to the grid's outer edge, in
// the projector plane (< 0: the grid's end cuts the shadow or the lit top); frame_margin_um: the
// least distance of the pillar and its shadow to the frame's edge, on the object (< 0: cut).
// Row-major, as the target's pillars.
struct PillarVisibility {
  int row = 0;
  int col = 0;
  double grid_margin_um = 0.0;
  double frame_margin_um = 0.0;
};
std::vector<PillarVisibility> TruePillarVisibility(const Scene& scene, bool red);

}  // namespace rivet::sim
