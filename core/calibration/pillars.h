#pragma once
// The pillar target (DEVICE.md section 4): each pillar of height H and diameter D casts, in
// each projector's channel, a shadow from its base along -azimuth of length L = H tan(theta).
// The visible shadow is the disc swept over L minus the disc itself (the lit pillar top).
//
// A linear filter cannot tell shadow from grid here: on a pillar top the grid is shifted by L,
// and any window straddling the top's rim sees one line too many or too few. So, per channel:
//   - finding the shadows: lit(x) = max of the channel over 0.8 of a family-b period across
//     the lines that run along the azimuth (family b), which is bright wherever light falls,
//     whatever the shift; shadows are the unlit holes in the grid's support (from the flat frame);
//   - measuring them: on the rows of the family-b lines the grid is bright everywhere but in
//     the shadow, so each row's dark run has two sharp ends, which do not depend on where the
//     other lines fall. The near ends lie on the pillar's rim, the far ends on that rim moved by
//     the shadow vector d = -L azimuth; a fit of both arcs gives the pillar centre and d;
//   - the lattice of the pillar centres (a similarity: one pitch vector, fitted along the
//     azimuth, robust to outliers) gives the pixel pitch p = pitch / |pitch vector|;
//   - d gives phi and theta = atan(|d| p / H): the paper's baseline, reported beside the
//     flat-frame estimate (few rows cross each blue shadow, so blue's is the weaker).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/calibration/lattice.h"

namespace rivet::core {

struct PillarShadow {
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  double weight_sum = 0.0;  // ~ shadow area in px^2
  // The shadow vector d = -L azimuth (px), from the fit of the shadow's ends.
  Eigen::Vector2d vector_px = Eigen::Vector2d::Zero();
  bool measurable = false;  // wholly inside the grid: used for the lattice and the angles
};

struct PillarChannelResult {
  std::vector<PillarShadow> shadows;
  int lattice_points = 0;                // distinct lattice positions found
  std::vector<Eigen::Vector2i> indices;  // lattice index of each shadow, relative to a reference
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();        // fitted position of index (0, 0)
  Eigen::Vector2d pitch_vector_px = Eigen::Vector2d::Zero();  // fitted step of the first index
  double pitch_px = 0.0;                                      // |pitch vector|
  double pitch_px_uncertainty = 0.0;
  double rotation_deg = 0.0;
  Estimate phi_deg;
  Estimate theta_deg;
  cv::Mat1f weight;  // the shadow weight map (for crosstalk estimation and inspection)
};

// Finds the shadows in one single-projector (crosstalk-corrected) channel and fits the pillar
// lattice. `cell_px` is the lattice cell (from the flat frame): its height sets the max window
// and its size the box that finds the grid's support on the flat frame;
// `pitch_guess_px` the pillar pitch at the nominal pixel pitch; `phi_hint_deg` resolves the
// shadow axis' half-turn ambiguity and is the direction along which centroids are fitted.
// `flat_channel` (the same channel of the flat frame) tells where the grid falls on the plate.
PillarChannelResult AnalysePillarChannel(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                         const LineFamilies& families, const cv::Size& cell_px,
                                         double pitch_guess_px, double radius_px,
                                         double shadow_area_guess_px2, double phi_hint_deg,
                                         const std::string& what);

// Pillars seen in either channel: the blue lattice indices are carried into the red ones'
// frame (the two shadow lattices differ by less than half a pitch plus whole pitches).
int PillarsSeenInEither(const PillarChannelResult& red, const PillarChannelResult& blue);

// Theta and phi from the shadows, once the pixel pitch is known.
void ShadowAngles(PillarChannelResult& result, const TargetSpec& target, double pixel_pitch_um,
                  double phi_hint_deg);

}  // namespace rivet::core
