#pragma once
// The pillar target (DEVICE.md section 4): each pillar of height H and diameter D casts, in
// each projector's channel, a shadow from its base along -azimuth of length L = H tan(theta).
// The visible shadow is the disc swept over L minus the disc itself (the lit pillar top).
//
// The target is placed by hand and is larger than the red grid (6 columns 3 mm apart span
// 15 mm, the red grid about 14.2 mm along its azimuth), so outer pillars are routinely outside a
// grid or on its edge. The calibration therefore works from the pillars it can see, in stages:
//
//   1. FindPillarShadows, per channel. A linear filter cannot tell shadow from grid here: on a
//      pillar top the grid is shifted by L, and any window straddling the top's rim sees one
//      line too many or too few. So:
//        - finding the shadows: lit(x) = max of the channel over 0.8 of a family-b period
//          across the lines that run along the azimuth (family b), which is bright wherever
//          light falls, whatever the shift; shadows are the unlit holes in the grid's support
//          (from the flat frame);
//        - a shadow is complete when it and a margin around it lie inside that support and the
//          frame: a shadow cut by the grid's edge is seen (it names a pillar) but not measured;
//        - measuring a complete one: a model of the frame about the pillar, fitted to every
//          pixel there: the plate shows the grid (its line families and widths known), the
//          shadow (the disc swept along the shadow vector d = -L azimuth, less the disc) is dark
//          and the pillar top shows the grid moved by d; the gains of plate and top and the dark
//          level are solved linearly, the pillar centre and d by a coarse search and
//          Gauss-Newton. Every edge that any line of either family crosses informs the fit.
//          (Until issue 22 the centre came from the shadow's ends on the rows of the family-b
//          lines only: one or two lines cross a blue shadow, about 6 rows, which left the centre
//          across the azimuth and hence along it ill-determined; 9 to 16 of 23 blue pillars then
//          failed that fit or gave a wrong d and were dropped as out of shape.) A fitted shadow
//          that, with a margin, leaves the grid's support is cut by its edge, not measured.
//   2. SelectMeasurable, per channel: every pillar of a channel casts the same shadow, so a
//      complete one whose size is off (a fragment, a shadow crossed by dust or the paint
//      boundary, a dust blob) is not measured.
//   3. IdentifyPillars, from both channels together: which (row, col) of the target each seen
//      pillar is. The spec gives the pitch and the counts; the placement (offset, rotation) is
//      unknown but small. The rotation comes from the neighbour vectors (modulo a quarter
//      turn), the lattice's sub-pitch offset from the circular mean of the pillars' target
//      coordinates, and the whole-pitch offset from the target's centre being nearest the
//      frame centre: unique while the offset stays below half a pitch on each axis, so a
//      placement found beyond the envelope of PillarOptions is refused rather than guessed.
//      Of several measurable pieces at one pillar only the largest is kept.
//   4. FitPillarLattice, per channel: a similarity c = o + col P + row R90 P over the measured
//      centres, fitted on their coordinate along the azimuth only (across it the max window's
//      erosion depends on where the lines fall beside the shadow), robust to outliers; the
//      pixel pitch is p = pitch / |P|, its uncertainty from the fit's covariance.
//   5. ShadowAngles: d gives phi and theta = atan(|d| p / H), the paper's baseline, reported
//      beside the flat-frame estimate (which is the one used: it does not depend on the
//      pillar height's tolerance).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/calibration/lattice.h"

namespace rivet::core {

// What the calibration accepts of a hand-placed target, and what it needs of it.
struct PillarOptions {
  // Limits of the placement found, about the frame centre (per image axis) and in rotation. The
  // operator is asked for +-1 mm and +-5 deg (docs/calibration.md); the limits sit beyond that
  // so that a placement at the envelope's edge is not refused for the error of its coarse
  // estimate (made at the nominal pixel pitch), and short of where the identification becomes
  // ambiguous (half a pitch, 1.5 mm for the default target; a quarter turn's half, 45 deg).
  double max_target_offset_um = 1250.0;
  double max_target_rotation_deg = 10.0;
  // A channel's lattice fit has three unknowns (the origin along the azimuth and the two
  // components of the pitch vector); one more pillar gives its scatter, hence its uncertainty.
  int min_pillars_per_channel = 4;
  // What the measurement needs of the pixel pitch: every height is shift x p / tan(theta), so a
  // relative error of p is the same relative error of every height, largest at the largest
  // height measured. The calibration is refused only when the pitch's standard uncertainty (k = 1)
  // would cause more than `max_pitch_height_error_um` at `full_scale_height_um`: 0.25 um at
  // 300 um (DEVICE.md: heads from -300 to +300 um) is 0.083 %, so that at k = 2 the pitch takes
  // at most half of the 1 um accuracy goal of a head's mean (docs/calibration.md).
  double full_scale_height_um = 300.0;
  double max_pitch_height_error_um = 0.25;
  // The model fit of a pillar's shadow (FitShadowModel): the width of the soft edges of the
  // model's shadow, disc and lines, about the optics' blur (DEVICE.md: about 1 px) combined with
  // the pixel's own width; and how far from its first guess (from the unlit hole, whose extent
  // across the azimuth depends on where the lines fall, by up to about half a line gap) the
  // pillar centre is searched, on a coarse grid of `shadow_search_step_px`, before the fit.
  double shadow_edge_sigma_px = 1.0;
  double shadow_search_px = 15.0;
  double shadow_search_step_px = 3.0;
  // Pixels the model does not explain (dust, glitter, a paint boundary) are dropped beyond this
  // many robust sigmas of the fit's residuals, and the fit repeated without them.
  double shadow_outlier_sigmas = 4.0;
  // A fitted shadow within this of the grid's end (a few edge widths) is cut by it.
  double shadow_support_margin_px = 3.0;
  // The largest relative standard uncertainty of p accepted, from the two above.
  double MaxRelativePitchUncertainty() const { return max_pitch_height_error_um / full_scale_height_um; }
  // Empty when valid.
  std::string Check() const;
};

// The grid of one projector as it falls on the plate of the pillar frame: the line families
// (their phases measured on the pillar frame itself: the pillar plate need not lie where the
// flat plate did) and the widths of the lines across them, from the flat frame.
struct ProjectedGrid {
  LineFamilies families;
  double width_a_px = 0.0;
  double width_b_px = 0.0;
  // 1 on a line (either family), 0 between them, with edges of `sigma_px`.
  double Brightness(const Eigen::Vector2d& x_px, double sigma_px) const;
};

// Why a shadow is not measured, in the order of the stages (a later stage is a later reason).
enum class ShadowRejection {
  kNone = 0,
  kCutByGridEdge,  // it, or a margin about it, leaves the grid's support or the frame
  kNotFitted,      // the model fit failed or wandered off the hole
  kOutOfShape,     // its shadow vector or size is off the channel's typical one
  kDuplicate,      // a larger measurable shadow lies at the same pillar
};

struct PillarShadow {
  // The pillar centre when the shadow was measured, else the centroid of its hole.
  Eigen::Vector2d centroid_px = Eigen::Vector2d::Zero();
  double weight_sum = 0.0;  // ~ shadow area in px^2
  // The shadow vector d = -L azimuth (px), from the fit of the shadow's ends.
  Eigen::Vector2d vector_px = Eigen::Vector2d::Zero();
  bool complete = false;    // wholly inside the grid and the frame, and its ends fitted
  bool measurable = false;  // complete, of the channel's typical size, the largest at its pillar
  bool identified = false;  // `index` names a pillar of the target (IdentifyPillars)
  ShadowRejection rejection = ShadowRejection::kNone;  // why it is not measurable
  PillarIndex index;
};

// Stage 1: the shadows of one single-projector (crosstalk-corrected) channel, and the shadow
// weight map (for crosstalk estimation and inspection). `cell_px` is the lattice cell (from the
// flat frame): its height sets the max window and its size the box that finds the grid's support
// on `flat_channel` (the same channel of the flat frame); `shadow_guess_px` is the shadow vector
// the flat frame's angles and the nominal pixel pitch predict, the model fit's start. Throws
// InvalidInputError when the channel shows no grid.
struct PillarChannelShadows {
  std::vector<PillarShadow> shadows;
  cv::Mat1f weight;
};
PillarChannelShadows FindPillarShadows(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                       const ProjectedGrid& grid, const cv::Size& cell_px, double radius_px,
                                       double shadow_area_guess_px2, const Eigen::Vector2d& shadow_guess_px,
                                       const PillarOptions& options, const std::string& what);

// Stage 2: marks the complete shadows of a channel that are measured (of the typical size).
void SelectMeasurable(std::vector<PillarShadow>& shadows);

// Stage 3: the target's placement and the (row, col) of every shadow of both channels. The
// measurable shadows' pillar centres anchor it; `frame_centre_px` is where the target's centre
// is nominally placed, `pitch_guess_px` the pillar pitch at the nominal pixel pitch. A shadow
// whose index falls outside the target is left unidentified (and out of the lattice fits). Of
// several measurable shadows of one channel at one pillar only the largest stays measurable.
// Throws InvalidInputError "pillars not found" when no shadow is measurable.
struct TargetPlacement {
  double offset_u_um = 0.0;  // target centre relative to the frame centre, at the nominal pitch
  double offset_v_um = 0.0;
  double rotation_deg = 0.0;
};
TargetPlacement IdentifyPillars(const std::vector<std::vector<PillarShadow>*>& channels,
                                const TargetSpec& target, const Eigen::Vector2d& frame_centre_px,
                                double pitch_guess_px, double nominal_pixel_pitch_um);

// Refuses (InvalidInputError, naming the placement found) a placement beyond the limits of
// `options`, where a pillar's index could be off by a whole pitch, and a measurable shadow
// outside the target (a spec with too few rows or columns). Called once the pixel pitch is
// known to be measurable, so that a target mostly outside the grids is told so first.
void CheckPlacement(const TargetPlacement& placement,
                    const std::vector<const std::vector<PillarShadow>*>& channels, const TargetSpec& target,
                    const PillarOptions& options);

// Stage 4: the pillar lattice of one channel from its measurable shadows (their indices set).
struct PillarLatticeFit {
  bool fitted = false;                                  // false when too few pillars or all on one line
  int pillars = 0;                                      // pillars in the final fit (after dropping outliers)
  std::vector<PillarIndex> used;                        // sorted
  Eigen::Vector2d origin_px = Eigen::Vector2d::Zero();  // fitted centre of pillar (0, 0)
  Eigen::Vector2d pitch_vector_px = Eigen::Vector2d::Zero();  // step of one column
  double pitch_px = 0.0;                                      // |pitch vector|
  // The standard uncertainty of pitch_px: from the fit's scatter (with `degrees_of_freedom`,
  // pillars less 3), widened by the Student factor t_0.975(dof) / 1.96 so that, as for a known
  // sigma, twice it covers 95 %: with 7 degrees of freedom the scatter alone covered 91 %.
  double pitch_px_uncertainty = 0.0;
  int degrees_of_freedom = 0;
  double residual_px = 0.0;  // RMS residual along the azimuth
};
// `min_pillars` (>= 4) is the fewest pillars the fit accepts; `phi_hint_deg` is the direction
// along which the centres are fitted.
PillarLatticeFit FitPillarLattice(const std::vector<PillarShadow>& shadows, double phi_hint_deg,
                                  int min_pillars);

// Stage 5: theta and phi from the measured shadows, once the pixel pitch is known.
struct ShadowAngleEstimates {
  Estimate phi_deg;
  Estimate theta_deg;
};
ShadowAngleEstimates ShadowAngles(const std::vector<PillarShadow>& shadows, const TargetSpec& target,
                                  double pixel_pitch_um, double phi_hint_deg);

// t_0.975(dof) / z_0.975: how much wider than the scatter a standard uncertainty from
// `degrees_of_freedom` must be for twice it to cover 95 % (infinite below 1).
double StudentFactor(int degrees_of_freedom);

// Distinct pillars a channel shows a shadow of, complete or not.
int PillarsSeen(const std::vector<PillarShadow>& shadows);

}  // namespace rivet::core
