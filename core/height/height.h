#pragma once
// The stages of a measurement after the grids (DEVICE.md sections 3 and 5, steps 4 and 5), each
// a function that can be run and tested alone:
//   - heights: every grid point's height, skin points their residual about the skin reference,
//     rivet points the candidate (one per lattice period along the azimuth, or fewer with beta)
//     nearest a target height;
//   - fusion: blue alone takes one head height modulo its wrap (a circular mean), the cast
//     shadow decides blue's own wrap near +-268 um, then every red point takes the candidate
//     nearest blue's head plane (blue resolves red's wrap, red gives the precision);
//   - verification: an out-of-tolerance point needs a linked neighbour that is out too (the
//     paper's rule); the default method also rejects a point far from its neighbours' median;
//   - uncertainty: expanded (k = 2) uncertainty of the mean and of the worst point, from the
//     head points' scatter, the skin reference's uncertainty under the head and the
//     calibration's height scale (p and theta) of the grids that gave the points;
//   - verdict: simple comparison or ISO 14253-1 against the tolerance, INCONCLUSIVE on too
//     little evidence or grids that disagree.
#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/grid/grid.h"
#include "core/grid/skin_reference.h"

namespace rivet::core {

struct MeasuredPoint;
struct MeasurementResult;
struct ProjectorOutcome;
enum class DecisionRule;

// One projector's grid as the height stages see it.
struct GridHeights {
  int projector = 0;  // 0 red, 1 blue
  const ProjectorGrid* grid = nullptr;
  const SkinReference* reference = nullptr;
  double um_per_px = 0.0;         // height of one pixel of displacement: p / tan(theta)
  std::vector<double> height_um;  // per grid point (skin: residual; rivet: chosen candidate)
};

// Sets um_per_px from the pixel pitch and theta, and every point's height: skin points their
// residual, rivet points with candidates the one nearest `target_um(point)`.
void AssignHeights(GridHeights& heights, double pixel_pitch_um, double theta_deg,
                   const std::function<double(const GridPoint&)>& target_um);

struct FusionOptions {
  // Blue's mean head height beyond this fraction of its wrap is checked against the shadow.
  double shadow_check_fraction = 0.35;
  double countersink_ring_um = 150.0;  // the widest countersink ring (DEVICE.md): the proud band starts beyond it
  double sunk_band_start_px = 4.0;     // the sunk head's shadow band starts this far inside the rim
  double lit_reference_margin_px = 30.0;  // lit skin sampled this far beyond the shadows' reach
  std::string Check() const;
};

// What the shadow test reads: the blue channel, and the better head circle (red's denser
// crossings give the better rim).
struct ShadowEvidence {
  const cv::Mat1f* blue_channel = nullptr;
  HeadCircle head;
  double blue_across_period_px = 0.0;
  double blue_fallback_lit_level = 0.0;  // when no lit skin can be sampled around the head
};

// The height at which a projector's candidates repeat when beta = 0: its lattice step along the
// azimuth as a height, |A . azimuth| p / tan(theta) (133.9 um red, 267.8 um blue).
double WrapHeightUm(const ProjectorCalibration& projector, double pixel_pitch_um);

// Blue alone: every rivet point's candidate nearest one head height (circular mean modulo the
// wrap), and the shadow's choice of sign beyond `shadow_check_fraction` of the wrap. `blue` must
// hold a usable grid; `wrap_um` is blue's lattice period along the azimuth in um.
void ResolveBlueHeights(GridHeights& blue, double pixel_pitch_um, double theta_deg, double wrap_um,
                        const ShadowEvidence* shadow, const FusionOptions& options);

// Red: every rivet point's candidate nearest blue's robust head plane (when blue gives one),
// otherwise nearest zero. Returns whether blue's plane was used.
bool ResolveRedHeights(GridHeights& red, const GridHeights* blue, double pixel_pitch_um, double theta_deg);

struct VerificationOptions {
  double tolerance_um = 100.0;
  bool reject_far_from_neighbours = true;  // the default method's false-measurement test
  double max_neighbour_deviation_um = 20.0;
  std::string Check() const;
};

// The points of one grid, verified, appended to `points`; the accepted rivet points' (u, v, h)
// appended to `accepted`. Returns the number of skin points appended.
int VerifyPoints(const GridHeights& heights, const VerificationOptions& options, std::vector<MeasuredPoint>& points,
                 std::vector<Eigen::Vector3d>& accepted);

// Least-squares plane h = a + b (u - u0) + c (v - v0) through (u, v, h), robust (Tukey) or not.
struct Plane {
  double a = 0.0, b = 0.0, c = 0.0, u0 = 0.0, v0 = 0.0, sigma = 0.0;
  bool ok = false;
  double At(double u, double v) const { return a + b * (u - u0) + c * (v - v0); }
};
Plane FitPlane(const std::vector<Eigen::Vector3d>& points, bool robust);

// Robust quadratic over the head disc, its area mean (holes left by shadows and rejected
// points would bias a plain mean on a tilted head) and the points' scatter about it.
bool DiscMean(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector2d& centre, double radius_px,
              double& mean_um, double* sigma_um = nullptr);

struct UncertaintyInputs {
  double point_sigma_um = 0.0;      // scatter of the head points about the head surface
  int point_count = 0;              // accepted rivet points
  double reference_std_um = 0.0;    // skin reference's standard uncertainty under the head
  double relative_scale_std = 0.0;  // of the height scale p / tan(theta), relative
};

// The height scale's relative standard uncertainty of one projector: u(p)/p and theta's term.
double HeightScaleRelativeStd(const Calibration& calibration, const ProjectorCalibration& projector);

// Sets result.mean_uncertainty_um and max_uncertainty_um (k = 2) from the inputs and the
// result's mean and maximum heights.
void ExpandUncertainty(const UncertaintyInputs& inputs, MeasurementResult& result);

struct VerdictOptions {
  double tolerance_um = 100.0;
  int min_rivet_points = 20;
  double max_grid_disagreement_um = 10.0;
  double red_wrap_um = 0.0;  // red's period of ambiguity along the azimuth (for the message)
};

// The verdict and its reason from the result's statistics (both projectors' outcomes, head,
// uncertainty), and the degraded single-grid case noted in result.grids. Red alone never
// decides: its heights repeat every red_wrap_um (133.9 um at beta = 0), so a head read as
// -68 um may stand 200 um proud; blue, which resolves that, is what red-only lacks. Blue alone
// decides, degraded (its own wrap is resolved by the cast shadow, as when both grids are used).
void Decide(const VerdictOptions& options, DecisionRule rule, MeasurementResult& result);

}  // namespace rivet::core
