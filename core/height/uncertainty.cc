#include <algorithm>
#include <cmath>

#include "core/height/height.h"
#include "core/measurement.h"
#include "core/util/angles.h"

namespace rivet::core {

double HeightScaleRelativeStd(const Calibration& calibration, const ProjectorCalibration& projector) {
  // h = shift p / tan(theta): u(h) / h = hypot(u(p) / p, u(theta) / (sin theta cos theta)).
  const double theta = core::RadiansFromDegrees(projector.theta_deg.value);
  const double u_theta = core::RadiansFromDegrees(std::max(0.0, projector.theta_deg.uncertainty));
  const double u_pitch =
      std::max(0.0, calibration.pixel_pitch_um.uncertainty) / calibration.pixel_pitch_um.value;
  return std::hypot(u_pitch, u_theta / (std::sin(theta) * std::cos(theta)));
}

void ExpandUncertainty(const UncertaintyInputs& inputs, MeasurementResult& result) {
  const double n = std::max(1, inputs.point_count);
  const double mean_scale = std::abs(result.statistics.mean_height_um) * inputs.relative_scale_std;
  const double max_scale = result.statistics.max_abs_height_um * inputs.relative_scale_std;
  const double s = inputs.point_sigma_um, r = inputs.reference_std_um;
  // The head figure's own uncertainty where its fit gives one (coverage, scatter, model, centre), else
  // the scatter of a plain mean of the points.
  const double m = inputs.mean_std_um >= 0.0 ? inputs.mean_std_um : s / std::sqrt(n);
  result.mean_uncertainty_um = 2.0 * std::sqrt(m * m + r * r + mean_scale * mean_scale);
  result.max_uncertainty_um = 2.0 * std::sqrt(s * s + r * r + max_scale * max_scale);
}

}  // namespace rivet::core
