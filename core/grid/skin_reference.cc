#include "core/grid/skin_reference.h"

#include "core/util/robust_fit.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rivet::core {
namespace {

Eigen::VectorXd Monomials(int order, double x, double y) {
  if (order == 1) return (Eigen::VectorXd(3) << 1.0, x, y).finished();
  return (Eigen::VectorXd(6) << 1.0, x, y, x * x, x * y, y * y).finished();
}

}  // namespace

double SkinReference::At(double u, double v) const {
  return Monomials(order, (u - u0) / scale, (v - v0) / scale).dot(coefficients);
}

double SkinReference::StdAt(double u, double v) const {
  const Eigen::VectorXd m = Monomials(order, (u - u0) / scale, (v - v0) / scale);
  return std::sqrt(std::max(0.0, m.dot(covariance * m)));
}

bool FitSkinReference(ProjectorGrid& grid, int order, int min_points, SkinReference& reference,
                      std::string& why, double head_margin_px) {
  if (!grid.lattice.fitted) {
    why = grid.lattice.problem.empty() ? "the frame's lattice was not fitted" : grid.lattice.problem;
    return false;
  }
  // The skin crossings the lattice walk reached carry their displacement from their node.
  std::vector<int> unwrapped;
  const HeadCircle& head = grid.head;
  const double keep_out_px = head.radius_px + head_margin_px;
  for (int i = 0; i < static_cast<int>(grid.points.size()); ++i) {
    const GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    if (p.cls != PointClass::kSkin || !p.indexed) continue;
    if (head.found &&
        std::hypot(p.crossing.u_px - head.centre_u_px, p.crossing.v_px - head.centre_v_px) < keep_out_px)
      continue;
    unwrapped.push_back(i);
  }
  const int terms = order == 1 ? 3 : 6;
  if (static_cast<int>(unwrapped.size()) < std::max(min_points, 3 * terms)) {
    why = "too few skin points to fit a reference (" + std::to_string(unwrapped.size()) +
          " unwrapped skin crossings)";
    return false;
  }
  reference.order = order;
  double su = 0.0, sv = 0.0;
  for (const int i : unwrapped) {
    su += grid.points[static_cast<std::size_t>(i)].crossing.u_px;
    sv += grid.points[static_cast<std::size_t>(i)].crossing.v_px;
  }
  reference.u0 = su / unwrapped.size();
  reference.v0 = sv / unwrapped.size();
  reference.scale = 1000.0;
  const long m = static_cast<long>(unwrapped.size());
  Eigen::MatrixXd design(m, terms);
  Eigen::VectorXd observed(m);
  for (long k = 0; k < m; ++k) {
    const GridPoint& p = grid.points[static_cast<std::size_t>(unwrapped[static_cast<std::size_t>(k)])];
    design.row(k) = Monomials(order, (p.crossing.u_px - reference.u0) / reference.scale,
                              (p.crossing.v_px - reference.v0) / reference.scale)
                        .transpose();
    observed(k) = p.displacement_px;
  }
  const RobustFit fit = FitTukey(design, observed, 8, 1e-4);
  const Eigen::VectorXd& solution = fit.solution;
  const Eigen::VectorXd& weights = fit.weights;
  const double sigma = fit.sigma;
  reference.coefficients = solution;
  const Eigen::MatrixXd weighted = weights.asDiagonal() * design;
  reference.covariance =
      (design.transpose() * weighted).ldlt().solve(Eigen::MatrixXd::Identity(terms, terms)) * sigma * sigma;
  reference.sigma_px = sigma;
  reference.inliers = static_cast<int>((weights.array() > 0.0).count());
  return true;
}

}  // namespace rivet::core
