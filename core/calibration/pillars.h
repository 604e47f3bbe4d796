#pragma once
// The pillar target (DEVICE.md section 4): each pillar of height H and diameter D casts, in
// each projector's channel, a shadow from its base along -azimuth of length L = H tan(theta).
// The visible shadow is the disc swept over L minus the disc itself (the lit pillar top).
//
// A linear filter cannot tell shadow from grid here: on a pillar top the grid is shifted by L,
// and any window straddling the top's rim sees one line too many or too few. A maximum over a
// short window across the lines that run along the azimuth (family b) does not care about that
// shift: wherever light falls, some line pixel is inside the window. So, per channel:
//   - lit(x) = max of the channel over a window of one family-b period across those lines,
//     and the shadow weight w = 1 - lit / (local lit level): the shadow eroded by e = half the
//     window across the azimuth, its extent along the azimuth untouched;
//   - the lattice of the shadows' weighted centroids (a similarity: one pitch vector) gives the
//     pixel pitch p = pitch / |pitch vector|, since every shadow of a channel has the same shape
//     and offset from its pillar;
//   - along the shadow's axis (the principal axis nearest the nominal azimuth) its half-level
//     length l = L - (r - sqrt(r^2 - e^2)) gives theta = atan(L p / H), and the axis phi: the
//     paper's baseline, reported beside the flat-frame estimate.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"

namespace rivet::core {

struct PillarShadow {
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  Eigen::Matrix2d covariance_px2 = Eigen::Matrix2d::Zero();
  double weight_sum = 0.0;                                   // ~ shadow area in px^2
  bool measurable = false;  // wholly inside the grid: used for the lattice and the angles
};

struct PillarChannelResult {
  std::vector<PillarShadow> shadows;
  int lattice_points = 0;        // distinct lattice positions found
  std::vector<Eigen::Vector2i> indices;  // lattice index of each shadow, relative to a reference
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();        // fitted position of index (0, 0)
  Eigen::Vector2d pitch_vector_px = Eigen::Vector2d::Zero();  // fitted step of the first index
  double pitch_px = 0.0;         // |pitch vector|
  double pitch_px_uncertainty = 0.0;
  double rotation_deg = 0.0;
  Estimate phi_deg;
  Estimate theta_deg;
  cv::Mat1f weight;  // the shadow weight map (for crosstalk estimation and inspection)
  int erosion_px = 0;  // e: half the max window across the azimuth
};

// Finds the shadows in one single-projector (crosstalk-corrected) channel and fits the pillar
// lattice. `cell_px` is the lattice cell (from the flat frame): its height sets the max window
// and its size the box that finds the grid's support on the flat frame;
// `pitch_guess_px` the pillar pitch at the nominal pixel pitch; `phi_hint_deg` resolves the
// shadow axis' half-turn ambiguity.
// `flat_channel` (the same channel of the flat frame) tells where the grid falls on the plate.
PillarChannelResult AnalysePillarChannel(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                         const cv::Size& cell_px, double pitch_guess_px,
                                         double shadow_area_guess_px2, const std::string& what);

// Pillars seen in either channel: the blue lattice indices are carried into the red ones'
// frame (the two shadow lattices differ by less than half a pitch plus whole pitches).
int PillarsSeenInEither(const PillarChannelResult& red, const PillarChannelResult& blue);

// Theta and phi from the shadows, once the pixel pitch is known.
void ShadowAngles(PillarChannelResult& result, const TargetSpec& target, double pixel_pitch_um, double phi_hint_deg);

}  // namespace rivet::core
