#pragma once
// The camera lens's radial distortion (issue 22). A bi-telecentric lens is nearly orthographic,
// but not exactly: its makers state 0.02-0.1 % of radial distortion at the frame's corner. The
// shift it causes grows as the cube of the distance from the optical axis, and along the
// projectors' azimuth a shift reads as height (9.86 um per px at 45 deg): at 0.1 %, a head 3 mm
// off the centre along u was read 0.7 um off (docs/measurement.md). The skin's quadratic
// reference absorbs most of the cubic field over the frame, but not its residue at the head.
//
// The model is the one-term radial model of a lens about its axis, in colour pixels:
//   sensor = c + (ideal - c) (1 + k |ideal - c|^2),
// with c the frame's centre (the optical axis of a telecentric head lies there within tens of
// pixels; an axis off the centre by o changes the field by quadratic terms of order k r^2 o,
// which the skin's quadratic reference absorbs: see docs/measurement.md for the figures with an
// axis 60 px off and a second radial term). k is estimated at calibration from the flat frame's
// crossings across the azimuth, where no height moves them (core/calibration/lens_estimate.h);
// the measurement then takes every crossing to its ideal position after linking, and the
// calibration is computed on the ideal images, so that the pixel pitch, the lattices and the
// angles are those of an undistorted camera.
#include <Eigen/Core>

namespace rivet::core {

struct LensDistortion {
  double k_per_px2 = 0.0;               // 0: distortion-free (records before schema version 3)
  double k_uncertainty_per_px2 = -1.0;  // standard uncertainty (k = 1); < 0: not estimated
  // The distortion's centre, continuous colour-pixel coordinates (the frame's centre).
  double centre_u_px = 0.0;
  double centre_v_px = 0.0;
  // What it was estimated from: flat-frame crossings of both grids, and their robust scatter
  // across the azimuth about the fitted lattices after the fit (px).
  int flat_crossings = 0;
  double residual_across_px = 0.0;

  bool identity() const { return k_per_px2 == 0.0; }
  // The radial shift as a fraction of the radius at `radius_px` from the centre (k r^2).
  double RadialFraction(double radius_px) const { return k_per_px2 * radius_px * radius_px; }
  // Where the lens shows an ideal point, and which ideal point a sensor position shows
  // (fixed-point iteration: three steps leave an error of order (k r^2)^4 r).
  Eigen::Vector2d Sensor(const Eigen::Vector2d& ideal_px) const;
  Eigen::Vector2d Ideal(const Eigen::Vector2d& sensor_px) const;
};

// A distortion-free lens centred on a width x height frame.
LensDistortion NoDistortion(int width_px, int height_px);

}  // namespace rivet::core
