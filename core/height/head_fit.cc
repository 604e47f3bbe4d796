#include <Eigen/Dense>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "core/height/height.h"
#include "core/util/angles.h"
#include "core/util/robust_fit.h"

namespace rivet::core {
namespace {

// One model fitted: its area mean over the unit disc and that mean's standard uncertainty from
// the weighted normal equations' inverse.
struct ModelFit {
  bool ok = false;
  double mean_um = 0.0, mean_std_um = 0.0, sigma_um = 0.0, dome_um = 0.0, dome_t = 0.0;
  Eigen::Vector2d slope_um_per_px = Eigen::Vector2d::Zero();  // the plane's gradient
  double max_abs_um = 0.0;                                    // the model's largest |h| over the disc
};

// The largest |a + b x + c y + d (x^2 + y^2)| over the unit disc: on the rim (sampled each
// degree), or at the dome's apex where that lies inside.
double MaxAbsOverDisc(const Eigen::VectorXd& solution) {
  const double a = solution(0), b = solution(1), c = solution(2), d = solution.size() > 3 ? solution(3) : 0.0;
  double worst = 0.0;
  for (int k = 0; k < 360; ++k) {
    const double t = core::RadiansFromDegrees(k);
    worst = std::max(worst, std::abs(a + b * std::cos(t) + c * std::sin(t) + d));
  }
  if (d != 0.0) {
    const double x = -b / (2.0 * d), y = -c / (2.0 * d);
    if (x * x + y * y < 1.0) worst = std::max(worst, std::abs(a + b * x + c * y + d * (x * x + y * y)));
  }
  return worst;
}

ModelFit FitModel(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector2d& centre, double radius_px,
                  bool dome, const HeadFitOptions& options) {
  const long n = static_cast<long>(points.size());
  const int unknowns = dome ? 4 : 3;
  ModelFit model;
  if (n < options.min_points || n <= unknowns) return model;
  Eigen::MatrixXd design(n, unknowns);
  Eigen::VectorXd observed(n);
  for (long k = 0; k < n; ++k) {
    const double x = (points[k].x() - centre.x()) / radius_px, y = (points[k].y() - centre.y()) / radius_px;
    design(k, 0) = 1.0;
    design(k, 1) = x;
    design(k, 2) = y;
    if (dome) design(k, 3) = x * x + y * y;
    observed(k) = points[k].z();
  }
  const RobustFit fit = FitTukey(design, observed, options.robust_passes, options.min_sigma_um);
  const Eigen::MatrixXd normal = design.transpose() * fit.weights.asDiagonal() * design;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(normal);
  if (!lu.isInvertible()) return model;  // the points on one line: no plane through them
  const Eigen::MatrixXd inverse = lu.inverse();
  Eigen::VectorXd gradient = Eigen::VectorXd::Zero(unknowns);
  gradient(0) = 1.0;
  if (dome) gradient(3) = 0.5;  // mean of x^2 + y^2 over the unit disc
  const double variance_factor = fit.sigma * fit.sigma * options.correlated_points;
  model.ok = true;
  model.sigma_um = fit.sigma;
  model.mean_um = gradient.dot(fit.solution);
  model.mean_std_um = std::sqrt(variance_factor * gradient.dot(inverse * gradient));
  model.slope_um_per_px = Eigen::Vector2d(fit.solution(1), fit.solution(2)) / radius_px;
  model.max_abs_um = MaxAbsOverDisc(fit.solution);
  if (dome) {
    model.dome_um = -fit.solution(3);
    const double dome_std = std::sqrt(variance_factor * inverse(3, 3));
    model.dome_t = dome_std > 0.0 ? std::abs(fit.solution(3)) / dome_std : 0.0;
  }
  return model;
}

// Fraction of the disc's equal-area cells (rings of equal area, times sectors) holding a point.
double Coverage(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector2d& centre, double radius_px,
                const HeadFitOptions& options) {
  const int cells = options.coverage_rings * options.coverage_sectors;
  std::vector<bool> held(static_cast<std::size_t>(cells), false);
  for (const Eigen::Vector3d& p : points) {
    const double x = (p.x() - centre.x()) / radius_px, y = (p.y() - centre.y()) / radius_px;
    const double r2 = x * x + y * y;
    if (r2 >= 1.0) continue;
    const int ring = std::min(options.coverage_rings - 1, static_cast<int>(r2 * options.coverage_rings));
    const double turn = (std::atan2(y, x) + std::numbers::pi) / (2.0 * std::numbers::pi);
    const int sector =
        std::min(options.coverage_sectors - 1, static_cast<int>(turn * options.coverage_sectors));
    held[static_cast<std::size_t>(ring * options.coverage_sectors + sector)] = true;
  }
  int count = 0;
  for (const bool h : held) count += h ? 1 : 0;
  return static_cast<double>(count) / cells;
}

// A tilted head's area mean is its value at the disc's centre: the centre's uncertainty moves it
// by the slope times the displacement.
double CentreTermUm(const ModelFit& model, const HeadCircle& circle) {
  const double variance = model.slope_um_per_px.dot(circle.centre_covariance_px2 * model.slope_um_per_px);
  return std::sqrt(std::max(0.0, variance));
}

}  // namespace

std::string HeadFitOptions::Check() const {
  if (min_points < 5) return "minimum points must be >= 5";
  if (!(dome_min_t >= 0.0)) return "dome significance must be >= 0 standard errors";
  if (robust_passes < 1) return "robust passes must be >= 1";
  if (!(min_sigma_um > 0.0)) return "minimum scatter must be > 0 um";
  if (!(correlated_points >= 1.0)) return "correlated points must be >= 1";
  if (coverage_rings < 1 || coverage_sectors < 1) return "coverage cells must be >= 1 ring x 1 sector";
  return "";
}

HeadFit FitHead(const std::vector<Eigen::Vector3d>& points, const HeadCircle& circle,
                const HeadFitOptions& options) {
  HeadFit head;
  const double radius_px = circle.radius_px;
  const Eigen::Vector2d centre(circle.centre_u_px, circle.centre_v_px);
  if (!circle.found || !(radius_px > 0.0)) return head;
  const ModelFit plane = FitModel(points, centre, radius_px, false, options);
  if (!plane.ok) return head;
  const ModelFit dome = FitModel(points, centre, radius_px, true, options);
  head.coverage = Coverage(points, centre, radius_px, options);
  if (dome.ok && dome.dome_t >= options.dome_min_t) {
    head.model = HeadModel::kPlaneDome;
    head.mean_um = dome.mean_um;
    head.mean_std_um = std::hypot(dome.mean_std_um, CentreTermUm(dome, circle));
    head.sigma_um = dome.sigma_um;
    head.dome_um = dome.dome_um;
    head.max_abs_um = dome.max_abs_um;
    return head;
  }
  head.model = HeadModel::kPlane;
  head.mean_um = plane.mean_um;
  head.sigma_um = plane.sigma_um;
  head.max_abs_um = plane.max_abs_um;
  // The dome the plane leaves out, as a rectangular type B term.
  const double model_um = dome.ok ? std::abs(dome.mean_um - plane.mean_um) / std::sqrt(3.0) : 0.0;
  head.mean_std_um = std::hypot(std::hypot(plane.mean_std_um, model_um), CentreTermUm(plane, circle));
  return head;
}

}  // namespace rivet::core
