#include "core/calibration/lens.h"

namespace rivet::core {

Eigen::Vector2d LensDistortion::Sensor(const Eigen::Vector2d& ideal_px) const {
  if (identity()) return ideal_px;
  const Eigen::Vector2d centre(centre_u_px, centre_v_px);
  const Eigen::Vector2d d = ideal_px - centre;
  return centre + d * (1.0 + k_per_px2 * d.squaredNorm());
}

Eigen::Vector2d LensDistortion::Ideal(const Eigen::Vector2d& sensor_px) const {
  if (identity()) return sensor_px;
  const Eigen::Vector2d centre(centre_u_px, centre_v_px);
  const Eigen::Vector2d seen = sensor_px - centre;
  Eigen::Vector2d d = seen;
  for (int iteration = 0; iteration < 3; ++iteration) d = seen / (1.0 + k_per_px2 * d.squaredNorm());
  return centre + d;
}

LensDistortion NoDistortion(int width_px, int height_px) {
  LensDistortion lens;
  lens.centre_u_px = 0.5 * width_px;
  lens.centre_v_px = 0.5 * height_px;
  return lens;
}

}  // namespace rivet::core
