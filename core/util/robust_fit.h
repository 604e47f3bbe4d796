#pragma once
// Iteratively reweighted least squares with Tukey's biweight: each pass solves the weighted
// normal equations, estimates the residuals' scale from their median absolute deviation
// (sigma = 1.4826 MAD, at least `min_sigma`) and gives zero weight beyond 4.685 sigma. With
// one pass it is ordinary least squares (and still reports the robust scale). Used by every
// surface fit of the measurement (skin reference, head plane and quadratic).
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <vector>

namespace rivet::core {

struct RobustFit {
  Eigen::VectorXd solution;
  Eigen::VectorXd weights;  // after the last pass
  double sigma = 0.0;       // robust scale of the last pass's residuals
};

inline RobustFit FitTukey(const Eigen::MatrixXd& design, const Eigen::VectorXd& observed, int passes,
                          double min_sigma) {
  const long n = design.rows();
  RobustFit fit;
  fit.weights = Eigen::VectorXd::Ones(n);
  for (int pass = 0; pass < passes; ++pass) {
    const Eigen::MatrixXd weighted = fit.weights.asDiagonal() * design;
    fit.solution = (design.transpose() * weighted).ldlt().solve(weighted.transpose() * observed);
    const Eigen::VectorXd residual = observed - design * fit.solution;
    std::vector<double> absolute(residual.data(), residual.data() + n);
    for (double& r : absolute) r = std::abs(r);
    std::nth_element(absolute.begin(), absolute.begin() + n / 2, absolute.end());
    fit.sigma = std::max(min_sigma, 1.4826 * absolute[static_cast<std::size_t>(n / 2)]);
    for (long k = 0; k < n; ++k) {
      const double t = residual(k) / (4.685 * fit.sigma);
      fit.weights(k) = std::abs(t) < 1.0 ? (1.0 - t * t) * (1.0 - t * t) : 0.0;
    }
  }
  return fit;
}

}  // namespace rivet::core
