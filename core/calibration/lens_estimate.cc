#include "core/calibration/lens_estimate.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

#include "core/crossings/crossings.h"
#include "core/crossings/levels.h"
#include "core/grid/grid.h"
#include "core/util/error.h"
#include "core/util/robust_fit.h"

namespace rivet::core {

std::string LensOptions::Check() const {
  if (min_crossings < 20) return "the lens fit's minimum crossings must be at least 20";
  if (fit_passes < 1) return "the lens fit needs at least one pass";
  if (!(max_corner_fraction > 0.0 && max_corner_fraction < 0.05))
    return "the lens's largest distortion at the corner must be within (0, 5 %)";
  return {};
}

IndexedCrossings IndexFlatCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                    int width_px, int height_px) {
  const LocalLevels levels = EstimateLocalLevels(channel, projector, LevelOptions{});
  const std::vector<Crossing> crossings =
      RefineCrossings(channel, projector, DetectCrossingSeeds(channel, projector, levels), levels);
  const ProjectorGrid grid = BuildGrid(channel, projector, crossings, width_px, height_px);
  IndexedCrossings indexed;
  indexed.across = Eigen::Vector2d(-grid.azimuth.y(), grid.azimuth.x());
  for (const GridPoint& point : grid.points) {
    if (!point.indexed) continue;
    indexed.sensor_px.emplace_back(point.crossing.u_px, point.crossing.v_px);
    indexed.index.emplace_back(point.index_a, point.index_b);
  }
  return indexed;
}

LensDistortion FitLensDistortion(const std::vector<IndexedCrossings>& grids, int width_px, int height_px,
                                 const LensOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("lens options: " + problem);
  LensDistortion lens = NoDistortion(width_px, height_px);
  const Eigen::Vector2d centre(lens.centre_u_px, lens.centre_v_px);
  // k is fitted as the shift at the corner relative to its radius (k R^2), for a design of
  // columns of order 1.
  const double corner_px2 = centre.squaredNorm();
  long rows = 0;
  for (const IndexedCrossings& grid : grids) rows += static_cast<long>(grid.sensor_px.size());
  if (rows < options.min_crossings) {
    throw InvalidInputError("too few crossings on the flat frame to estimate the lens's distortion (" +
                            std::to_string(rows) + " indexed, need " + std::to_string(options.min_crossings) +
                            "): acquire the flat frame again with both grids in focus");
  }
  const long unknowns = 3 * static_cast<long>(grids.size()) + 1;
  Eigen::MatrixXd design = Eigen::MatrixXd::Zero(rows, unknowns);
  Eigen::VectorXd observed(rows);
  long row = 0;
  for (std::size_t g = 0; g < grids.size(); ++g) {
    const IndexedCrossings& grid = grids[g];
    const long column = 3 * static_cast<long>(g);
    for (std::size_t k = 0; k < grid.sensor_px.size(); ++k, ++row) {
      const Eigen::Vector2d d = grid.sensor_px[k] - centre;
      design(row, column) = 1.0;
      design(row, column + 1) = grid.index[k].x();
      design(row, column + 2) = grid.index[k].y();
      design(row, unknowns - 1) = d.dot(grid.across) * d.squaredNorm() / corner_px2;
      observed(row) = grid.sensor_px[k].dot(grid.across);
    }
  }
  const RobustFit fit = FitTukey(design, observed, options.fit_passes, 1e-4);
  const Eigen::MatrixXd normal = design.transpose() * fit.weights.asDiagonal() * design;
  const Eigen::MatrixXd covariance = normal.inverse() * fit.sigma * fit.sigma;
  const double corner_fraction = fit.solution(unknowns - 1);
  if (!std::isfinite(corner_fraction) || std::abs(corner_fraction) > options.max_corner_fraction) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "the flat frame shows a lens distortion of %.3g %% at the frame's corner, more than the "
                  "%.3g %% a bi-telecentric lens has: check the lens, and that the flat frame is of a flat "
                  "plate",
                  100.0 * corner_fraction, 100.0 * options.max_corner_fraction);
    throw InvalidInputError(text);
  }
  lens.k_per_px2 = corner_fraction / corner_px2;
  lens.k_uncertainty_per_px2 = std::sqrt(covariance(unknowns - 1, unknowns - 1)) / corner_px2;
  lens.flat_crossings = static_cast<int>(rows);
  lens.residual_across_px = fit.sigma;
  return lens;
}

ColourFrame UndistortFrame(const ColourFrame& frame, const LensDistortion& lens) {
  if (lens.identity()) return frame;
  // Each ideal pixel (centre at index + 0.5 in continuous coordinates) reads the sensor where
  // the lens shows it.
  cv::Mat1f map_u(frame.red.size()), map_v(frame.red.size());
  for (int v = 0; v < map_u.rows; ++v) {
    for (int u = 0; u < map_u.cols; ++u) {
      const Eigen::Vector2d seen = lens.Sensor(Eigen::Vector2d(u + 0.5, v + 0.5));
      map_u(v, u) = static_cast<float>(seen.x() - 0.5);
      map_v(v, u) = static_cast<float>(seen.y() - 0.5);
    }
  }
  ColourFrame ideal = frame;
  for (auto [source, target] : {std::pair{&frame.red, &ideal.red}, std::pair{&frame.green, &ideal.green},
                                std::pair{&frame.blue, &ideal.blue}}) {
    cv::Mat1f resampled;
    cv::remap(*source, resampled, map_u, map_v, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
    *target = resampled;
  }
  return ideal;
}

}  // namespace rivet::core
