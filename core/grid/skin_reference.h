#pragma once
// The skin reference: the displacement along the azimuth that the skin alone would give at any
// point, continued under the rivet head (DEVICE.md section 2: heights are relative to the skin
// surface continued under the rivet).
//
// The skin crossings' candidate displacements are unwrapped over the grid's links (breadth
// first from a well-linked crossing near the head: each neighbour takes the candidate nearest to
// the crossing it was reached from), then a low-order surface s(u, v) is fitted by iteratively
// reweighted least squares with Tukey's biweight. A plane (order 1, the paper's fitted lines)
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

// Unwraps the skin points' displacements (stored in GridPoint::displacement_px) and fits the
// surface. Returns false with `why` when too few skin crossings can be unwrapped.
bool FitSkinReference(ProjectorGrid& grid, int order, int min_points, SkinReference& reference,
                      std::string& why);

}  // namespace rivet::core
