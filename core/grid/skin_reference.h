#pragma once
// The skin reference: the displacement along the azimuth that the skin alone would give at any
// point, continued under the rivet head (DEVICE.md section 2: heights are relative to the skin
// surface continued under the rivet).
//
// The skin crossings' displacements from their nodes of the frame's lattice (grid.h: the lattice
// walk over the skin's links gives each its node, so they are unwrapped by construction) are
// fitted with a low-order surface s(u, v) by iteratively reweighted least squares with Tukey's
// biweight. A plane (order 1, the paper's fitted lines)
// cannot follow a 1 m fuselage; a quadratic (order 2, the default) follows a cylinder to well
// below a micrometre over the frame, and the robust weights keep glints and dust out.
#include <Eigen/Core>

#include <string>

#include "core/grid/grid.h"

namespace rivet::core {

struct SkinReference {
  int order = 2;
  Eigen::VectorXd coefficients;  // in the monomials of (u - u0) / scale, (v - v0) / scale
  Eigen::MatrixXd covariance;    // of the coefficients, px^2
  double u0 = 0.0, v0 = 0.0, scale = 1.0;
  double sigma_px = 0.0;  // robust scatter of the skin crossings about the surface
  int inliers = 0;

  double At(double u, double v) const;
  // Standard uncertainty of the fitted surface at (u, v), px.
  double StdAt(double u, double v) const;
};

// Fits the surface to the indexed skin points' displacements (GridPoint::displacement_px).
// Returns false with `why` when the frame's lattice was not fitted or too few skin crossings
// were indexed.
// Skin crossings closer than `head_margin_px` to the head's circle are left out: the dark
// countersink ring and the head's cast shadow reach into their profiles and pull them by up to
// a pixel, and they sit just where the surface is continued under the head.
bool FitSkinReference(ProjectorGrid& grid, int order, int min_points, SkinReference& reference,
                      std::string& why, double head_margin_px = 0.0);

}  // namespace rivet::core
