#pragma once
// The grid of one projector in a frame (DEVICE.md section 5, step 3, and section 3):
//   - links: each crossing is linked to the crossings one calibrated lattice step away (along
//     either family, tolerance a few pixels), when the straight path between them is bright:
//     at most 10 % of its Bresenham pixels below the threshold (the paper's rule). The dark
//     countersink ring, shadows and a height step break links, so the head's crossings come
//     apart from the skin's even for a flush rivet;
//   - skin: the components that reach the grid's edge; rivet: the largest component near the
//     frame centre that does not (merged with the smaller pieces inside its circle);
//   - displacement along the azimuth: a height z shifts a crossing by z tan(theta) / p pixels
//     along the azimuth from its flat-plate node. A crossing's candidate displacements are those
//     along the azimuth line through it that land within `across_tolerance_px` of a node: with
//     beta = 0 one per lattice period along the azimuth (the ambiguity), with beta != 0 far fewer.
// Positions are continuous colour-pixel coordinates.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/crossings/crossings.h"

namespace rivet::core {

enum class PointClass { kUnknown = 0, kSkin = 1, kRivet = 2 };

struct GridOptions {
  double link_tolerance_px = 3.0;      // |offset - lattice step| for a link
  double max_dark_fraction = 0.10;     // the paper's Bresenham rule
  double across_tolerance_px = 0.35;   // of a candidate node, across the azimuth
  double max_displacement_px = 150.0;  // stand-off plus rivet height, in pixels along the azimuth
  double centre_search_px = 400.0;     // the head's centre lies this close to the frame centre
  std::string Check() const;
};

struct GridPoint {
  Crossing crossing;
  PointClass cls = PointClass::kUnknown;
  int component = -1;
  std::vector<int> neighbours;        // linked crossings (indices into the grid's points)
  std::vector<double> candidates_px;  // displacements along +azimuth that land on a node
  double displacement_px = 0.0;       // the chosen one (skin: unwrapped; rivet: see height/)
};

struct HeadCircle {
  bool found = false;
  double centre_u_px = 0.0;
  double centre_v_px = 0.0;
  double radius_px = 0.0;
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
};

// One head circle for several grids of the same frame: through the outermost head crossing of
// each sector over all grids (a shadow that hides one grid's crossings near the rim rarely
// hides the other's), robustly refitted. Sets it on every grid and classifies their points again.
void FuseHeadCircle(const std::vector<ProjectorGrid*>& grids);

// Links, classifies and lists candidate displacements. `binary_source` is the channel the
// Bresenham rule reads (thresholded at the calibration's threshold).
ProjectorGrid BuildGrid(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                        const std::vector<Crossing>& crossings, int width_px, int height_px,
                        const GridOptions& options = {});

}  // namespace rivet::core
