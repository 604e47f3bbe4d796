#pragma once
// The covariance of a circle's centre, for both head circles (the crossings' and the rim's):
// Gauss-Newton's (J^T W J)^-1 s^2 at the fitted circle, with J the Jacobian of the geometric
// residuals |x - c| - r in (c, r) and s^2 their weighted mean square over (sum of weights - 3)
// degrees of freedom. Points at the centre carry no direction and are skipped.
#include <Eigen/Dense>

#include <optional>
#include <vector>

namespace rivet::core {

// `weights` empty: every point weighs 1. None where the centre is undetermined (fewer than 3
// degrees of freedom, or a singular normal matrix).
inline std::optional<Eigen::Matrix2d> CircleCentreCovariance(const std::vector<Eigen::Vector2d>& points,
                                                             const std::vector<double>& weights,
                                                             const Eigen::Vector2d& centre, double radius) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  double weighted_squares = 0.0, weight_sum = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double w = weights.empty() ? 1.0 : weights[k];
    const Eigen::Vector2d d = points[k] - centre;
    const double distance = d.norm();
    if (w <= 0.0) continue;
    weight_sum += w;
    if (!(distance > 0.0)) continue;
    const Eigen::Vector3d jacobian(-d.x() / distance, -d.y() / distance, -1.0);
    normal += w * jacobian * jacobian.transpose();
    weighted_squares += w * (distance - radius) * (distance - radius);
  }
  if (!(weight_sum > 3.0)) return std::nullopt;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
  if (!lu.isInvertible()) return std::nullopt;
  return Eigen::Matrix2d(weighted_squares / (weight_sum - 3.0) * lu.inverse().topLeftCorner<2, 2>());
}

}  // namespace rivet::core
