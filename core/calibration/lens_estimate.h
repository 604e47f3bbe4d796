#pragma once
// The camera lens's distortion (core/calibration/lens.h) from the calibration's flat frame.
//
// On the flat plate the crossings of each grid lie on a lattice, up to the lens. Across its
// grid's azimuth no height moves a crossing, so the plate's flatness and tilt do not enter
// there: each crossing's position across the azimuth is its grid's lattice (an origin and two
// steps: 3 unknowns per grid, affine in the indices) plus k times the across component of the
// radial field (x - c) |x - c|^2, which no lattice can absorb. Both grids share k (the camera's
// lens, seen through both); one robust (Tukey) linear fit over both gives it, with its standard
// uncertainty from the fit's covariance and the robust scatter. The model is linear in k to
// first order (the field taken at the sensor position instead of the ideal one: an error of
// order k^2 r^5, 1e-6 px at 0.1 %).
//
// The crossings are found as a measurement finds them (levels, seeds and refinement with the
// measurement's default stage options, on the flat analysis' provisional projector records),
// and indexed by the grid's lattice walk (core/grid/grid.h).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/image/frame.h"

namespace rivet::core {

struct LensOptions {
  bool estimate = true;     // false: the lens is taken as distortion-free (k = 0)
  int min_crossings = 200;  // indexed flat crossings over both grids
  int fit_passes = 6;       // robust (Tukey) passes
  // Refused beyond this radial shift at the frame's corner (a fraction of the radius): a
  // bi-telecentric lens has 0.02-0.1 %; 0.5 % means the lens or the flat plate is not what the
  // calibration assumes (a wrong lens, a plate that is not flat across the azimuth's normal).
  double max_corner_fraction = 0.005;
  std::string Check() const;
};

// One grid's indexed crossings on the flat frame, where the sensor sees them.
struct IndexedCrossings {
  Eigen::Vector2d across = Eigen::Vector2d(0.0, 1.0);  // unit, across the grid's azimuth
  std::vector<Eigen::Vector2d> sensor_px;
  std::vector<Eigen::Vector2i> index;  // the lattice indices (a, b) of each
};

// The crossings of one grid in a single-projector channel of the flat frame, indexed by the
// lattice walk (only those linked to the plate's largest component).
IndexedCrossings IndexFlatCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                    int width_px, int height_px);

// The fit above, centred on a width x height frame. Throws InvalidInputError when the grids
// have fewer than options.min_crossings crossings together, or the distortion at the corner
// exceeds options.max_corner_fraction.
LensDistortion FitLensDistortion(const std::vector<IndexedCrossings>& grids, int width_px, int height_px,
                                 const LensOptions& options);

// The frame as a distortion-free lens would show it (bilinear resampling of each plane).
ColourFrame UndistortFrame(const ColourFrame& frame, const LensDistortion& lens);

}  // namespace rivet::core
