#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

#include "core/height/height.h"
#include "core/util/angles.h"
#include "core/util/robust_fit.h"

namespace rivet::core {

void AssignHeights(GridHeights& heights, double pixel_pitch_um, double theta_deg,
                   const std::function<double(const GridPoint&)>& target_um) {
  heights.um_per_px = pixel_pitch_um / std::tan(core::RadiansFromDegrees(theta_deg));
  const ProjectorGrid& grid = *heights.grid;
  heights.height_um.assign(grid.points.size(), 0.0);
  for (std::size_t i = 0; i < grid.points.size(); ++i) {
    const GridPoint& p = grid.points[i];
    const double reference = heights.reference->At(p.crossing.u_px, p.crossing.v_px);
    if (p.cls == PointClass::kSkin) {
      heights.height_um[i] = (p.displacement_px - reference) * heights.um_per_px;
    } else if (p.cls == PointClass::kRivet && !p.candidates_px.empty()) {
      const double target = target_um(p);
      double best = 0.0, best_distance = 1e300;
      for (const double s : p.candidates_px) {
        const double h = (s - reference) * heights.um_per_px;
        if (std::abs(h - target) < best_distance) {
          best_distance = std::abs(h - target);
          best = h;
        }
      }
      heights.height_um[i] = best;
    }
  }
}

Plane FitPlane(const std::vector<Eigen::Vector3d>& points, bool robust) {
  Plane plane;
  if (points.size() < 3) return plane;
  for (const auto& p : points) {
    plane.u0 += p.x() / points.size();
    plane.v0 += p.y() / points.size();
  }
  const long n = static_cast<long>(points.size());
  Eigen::MatrixXd design(n, 3);
  Eigen::VectorXd observed(n);
  for (long k = 0; k < n; ++k) {
    design.row(k) << 1.0, points[k].x() - plane.u0, points[k].y() - plane.v0;
    observed(k) = points[k].z();
  }
  const RobustFit fit = FitTukey(design, observed, robust ? 6 : 1, 1e-3);
  plane.sigma = fit.sigma;
  plane.a = fit.solution(0);
  plane.b = fit.solution(1);
  plane.c = fit.solution(2);
  plane.ok = true;
  return plane;
}

}  // namespace rivet::core
