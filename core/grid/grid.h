#pragma once
// The grid of one projector in a frame (DEVICE.md section 5, step 3, and section 3):
//   - links: each crossing is linked to the crossings one calibrated lattice step away (along
//     either family, tolerance a few pixels), when the straight path between them is bright:
//     at most 10 % of its Bresenham pixels below the threshold (the paper's rule). The
//     threshold is `link_threshold_fraction` of the dimmer end's lit level (Crossing::level;
//     the calibration's lit level where unknown, which is the paper's fixed threshold): a line
//     between two crossings is as bright as they are, on a dark primer as on bare aluminium,
//     and across a reflectance boundary the path is judged by its darker side's level. The dark
//     countersink ring, shadows and a height step break links, so the head's crossings come
//     apart from the skin's even for a flush rivet;
//   - skin: the components that reach the grid's edge; rivet: the largest component near the
//     frame centre that does not (merged with the smaller pieces inside its circle);
//   - the frame's lattice (DEVICE.md section 5 step 3: the theoretical grid is rebuilt in every
//     frame from that frame's skin lines): where the pattern lies in the image is not a
//     calibrated constant (the projector-to-camera relation drifts with temperature, shocks and
//     service by micrometres to tens of micrometres), only the lattice's shape is. The skin
//     crossings get lattice indices by walking their links from one crossing; their positions
//     across the azimuth, which no height changes, then give the frame's origin and the across
//     components of the two lattice vectors (a small affine correction) by a robust linear fit.
//     Along the azimuth a drift cannot be told from the skin's stand-off: the skin reference
//     absorbs both. Each indexed skin crossing's displacement along the azimuth from its node
//     is what the skin reference fits;
//   - displacement along the azimuth: a height z shifts a crossing by z tan(theta) / p pixels
//     along the azimuth from its node. A crossing's candidate displacements are those along the
//     azimuth line through it that land within `across_tolerance_px` of a node of the frame's
//     lattice: with beta = 0 one per lattice period along the azimuth (the ambiguity), with
//     beta != 0 far fewer;
//   - crossings off their node across the azimuth: no height moves a crossing across the
//     azimuth, so within each component off the skin, walked over its links like the skin,
//     every crossing lies across the azimuth where the component's nodes lie. One that does not
//     (by more than `across_tolerance_px` from the component's median) was displaced by the
//     countersink ring or a shadow cutting one of its lines, typically at the head's rim where
//     it runs along the azimuth; its own node fails the candidate test and a node one or two
//     periods along the azimuth may pass it, a height wrong by whole wraps. It gets no
//     candidates (no height) and is counted in `mislocated_count`.
// Positions are continuous colour-pixel coordinates.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/crossings/crossings.h"
#include "core/grid/head_rim.h"

namespace rivet::core {

enum class PointClass { kUnknown = 0, kSkin = 1, kRivet = 2 };

struct GridOptions {
  double link_tolerance_px = 3.0;         // |offset - lattice step| for a link
  double max_dark_fraction = 0.10;        // the paper's Bresenham rule
  double link_threshold_fraction = 0.75;  // of the dimmer end's lit level (the paper's 75 %)
  // The default method's crossings (those that carry their level) are linked by the band rule:
  // each step of the path is the mean across the line's middle, this many pixels each side
  // (0: the paper's one-pixel rule for them too), dark below this fraction of the dimmer end's
  // level. Bare brushed metal darkens single pixels of a line far below 0.75 of its level; the
  // band's mean averages the streaks that cross it. The fraction must keep the countersink ring
  // dark on the darkest skin: at 0.3 of the calibration plate's paint the ring reflects half of
  // the skin, and at 0.5 links crossed it (the head merged into red's skin).
  int link_band_half_width_px = 3;
  double link_band_threshold_fraction = 0.65;
  double across_tolerance_px = 0.35;  // of a candidate node, across the azimuth
  // ... or this many times the skin crossings' own robust scatter across the azimuth about the
  // frame's lattice, where that is larger: bare brushed metal moves a line's edges by 0.2 to
  // 0.3 px (streaks along the line), and a fixed 0.35 px then refuses a quarter of the crossings
  // that lie on their node. On paint the scatter is 0.02 to 0.05 px and the fixed value holds.
  double across_tolerance_sigmas = 3.0;
  double max_displacement_px = 150.0;  // stand-off plus rivet height, in pixels along the azimuth
  double centre_search_px = 400.0;     // the head's centre lies this close to the frame centre
  // A head component reaches at most this far from its centroid: an 8 mm head (DEVICE.md) is
  // 406 px in radius at 9.86 um/px. A larger one is a piece of skin cut off by broken links.
  double max_head_radius_px = 500.0;
  int min_lattice_points = 30;  // indexed skin crossings to fit the frame's lattice
  // Largest correction of a lattice vector's across-azimuth component, relative to its length:
  // beyond it the pattern no longer has the calibrated shape (a lens refocused, a reticle
  // swapped) and the device must be recalibrated.
  double max_lattice_correction = 0.01;
  int lattice_fit_passes = 6;  // robust (Tukey) passes of the lattice fit
  // Components off the skin with at least this many crossings are walked to find the crossings
  // that lie off their node across the azimuth; smaller pieces keep every candidate (their
  // points must pass the verification against their few neighbours).
  int min_walk_points = 6;
  RimOptions rim;  // the head's circle from its rim in the image (core/grid/head_rim.h)
  std::string Check() const;
};

struct GridPoint {
  Crossing crossing;
  PointClass cls = PointClass::kUnknown;
  int component = -1;
  std::vector<int> neighbours;        // linked crossings (indices into the grid's points)
  std::vector<double> candidates_px;  // displacements along +azimuth that land on a node
  double displacement_px = 0.0;       // skin: from its node of the frame's lattice; rivet: chosen later
  bool indexed = false;               // skin: reached by the lattice walk, indices below valid
  bool mislocated = false;            // off the skin: off its node across the azimuth, no candidates
  int index_a = 0, index_b = 0;       // its node O + index_a A + index_b B of the frame's lattice
};

// The lattice of one projector in one frame (continuous colour-pixel coordinates of crossings).
struct FrameLattice {
  bool fitted = false;  // false: the calibration's origin and vectors, and `problem` says why
  std::string problem;
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // one node
  Eigen::Vector2d step_a = Eigen::Vector2d::Zero(), step_b = Eigen::Vector2d::Zero();
  double offset_across_px = 0.0;  // origin relative to the calibration's, across the azimuth, reduced
  double sigma_across_px = 0.0;   // robust scatter of the skin crossings about it, across
  int points = 0;                 // indexed skin crossings it was fitted on
};

struct HeadCircle {
  bool found = false;
  double centre_u_px = 0.0;
  double centre_v_px = 0.0;
  double radius_px = 0.0;
  // The centre's covariance (px^2) from the rim points' scatter about the circle: each sector's
  // outermost crossing lies inside the rim by a different part of a lattice step, so where
  // sectors are missing (a shadow, a hidden stretch) the centre is less certain. A tilted head's
  // area mean moves with its centre, so the head figure's uncertainty takes this in.
  Eigen::Matrix2d centre_covariance_px2 = Eigen::Matrix2d::Zero();
  // From the rim in the image (core/grid/head_rim.h), on this many rays; false: from the
  // crossings alone (no ring found: filled by paint or sealant, or as dark as the skin).
  bool from_rim = false;
  int rim_edge_count = 0;
};

struct ProjectorGrid {
  std::vector<GridPoint> points;
  HeadCircle head;
  Eigen::Vector2d azimuth = Eigen::Vector2d(1.0, 0.0);  // unit, image plane
  int skin_count = 0;
  int rivet_count = 0;
  int skin_component = -1;
  int head_component = -1;
  double min_step_px = 0.0;  // the shorter lattice step
  int mislocated_count = 0;  // crossings off the skin whose candidates were removed (off their node)
  FrameLattice lattice;
};

// One head circle for several grids of the same frame: through the outermost head crossing of
// each sector over all grids (a shadow that hides one grid's crossings near the rim rarely
// hides the other's), robustly refitted, then refined from the rim in `channels` (none: not
// refined). Sets it on every grid and classifies their points again.
void FuseHeadCircle(const std::vector<ProjectorGrid*>& grids, const std::vector<RimChannel>& channels = {},
                    const RimOptions& rim = {});

// Links, classifies, fits the frame's lattice and lists candidate displacements. The Bresenham
// rule reads `channel` where the crossings are seen; then every crossing is taken to where a
// distortion-free lens would show it (`lens`, the calibration's: core/calibration/lens.h), and
// the grid's points, its head circle and its lattice are of that ideal image.
ProjectorGrid BuildGrid(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                        const std::vector<Crossing>& crossings, int width_px, int height_px,
                        const GridOptions& options = {}, const LensDistortion& lens = {});

// The stage of BuildGrid that fits the frame's lattice on the classified skin crossings (and
// sets their indices and displacements). Exposed for tests.
FrameLattice FitFrameLattice(ProjectorGrid& grid, const ProjectorCalibration& projector,
                             const GridOptions& options);

}  // namespace rivet::core
