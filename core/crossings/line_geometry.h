#pragma once
// A projector's two line families on the image, from its calibrated flat-plate lattice: the
// lattice vectors A (between crossings along the first family's index) and B give the lines'
// normals and spacings as the rows of [A B]^-1.
#include <Eigen/Dense>

#include "core/calibration/calibration.h"

namespace rivet::core {

struct LineGeometry {
  Eigen::Vector2d normal_a, normal_b;     // unit normals of the two line families
  double period_a = 0.0, period_b = 0.0;  // line spacing along each normal, px
  double width_a = 0.0, width_b = 0.0;    // line widths across the lines, px

  explicit LineGeometry(const ProjectorCalibration& projector) {
    Eigen::Matrix2d lattice;
    lattice << projector.lattice_a_px[0], projector.lattice_b_px[0], projector.lattice_a_px[1],
        projector.lattice_b_px[1];
    const Eigen::Matrix2d k = lattice.inverse();  // rows: k_a, k_b
    normal_a = k.row(0).transpose().normalized();
    normal_b = k.row(1).transpose().normalized();
    period_a = 1.0 / k.row(0).norm();
    period_b = 1.0 / k.row(1).norm();
    width_a = projector.line_width_a_px;
    width_b = projector.line_width_b_px;
  }

  // Fraction of the area the lines cover: each family's duty cycle, their union.
  double LitAreaFraction() const {
    const double fa = std::clamp(width_a / period_a, 0.0, 1.0), fb = std::clamp(width_b / period_b, 0.0, 1.0);
    return fa + fb - fa * fb;
  }
};

}  // namespace rivet::core
