#include "core/calibration/pillars.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kSmoothSigmaPx = 2.0;

double Median(std::vector<float> values) {
  if (values.empty()) return 0.0;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(values.size() / 2), values.end());
  return values[values.size() / 2];
}


// Local mean over one lattice cell, and its lit level (the upper part of its histogram).
cv::Mat1f CellMean(const cv::Mat1f& channel, const cv::Size& cell_px, double& lit_level) {
  cv::Mat1f mean;
  cv::boxFilter(channel, mean, CV_32F, cell_px, cv::Point(-1, -1), true, cv::BORDER_REFLECT);
  cv::GaussianBlur(mean, mean, cv::Size(0, 0), kSmoothSigmaPx);
  std::vector<float> values(mean.begin(), mean.end());
  std::nth_element(values.begin(), values.begin() + static_cast<long>(0.8 * values.size()), values.end());
  lit_level = values[static_cast<std::size_t>(0.8 * values.size())];
  return mean;
}

}  // namespace

PillarChannelResult AnalysePillarChannel(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                         const cv::Size& cell_px, double pitch_guess_px,
                                         double shadow_area_guess_px2, const std::string& what) {
  PillarChannelResult result;
  // Where the grid falls on the plate, from the flat frame (no pillars, so a mean is fine).
  double flat_lit_level = 0.0;
  const cv::Mat1f flat_mean = CellMean(flat_channel, cell_px, flat_lit_level);
  cv::Mat1b support;
  cv::erode(flat_mean > 0.75 * flat_lit_level, support, cv::Mat(), cv::Point(-1, -1), 2);
  // Phase-free lit level: the maximum over one family-b period across the azimuth, lightly
  // smoothed first so that single noisy pixels do not decide it.
  // The window must bridge the dark gap between family-b lines (at most 3/4 of a period here)
  // yet stay shorter than the shadow's width (the pillar diameter), or the shadow erodes away.
  const int window = static_cast<int>(std::ceil(0.8 * cell_px.height)) | 1;
  result.erosion_px = window / 2;
  cv::Mat1f smoothed, lit;
  cv::GaussianBlur(channel, smoothed, cv::Size(0, 0), 1.0);
  cv::dilate(smoothed, lit, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, window)));
  std::vector<float> values;
  for (int v = 0; v < lit.rows; ++v)
    for (int u = 0; u < lit.cols; ++u)
      if (support(v, u)) values.push_back(lit(v, u));
  if (values.size() < 1000) throw InvalidInputError("no grid in the " + what + " of the pillar frame");
  const double lit_level = Median(values);
  if (!(lit_level > 0.0)) throw InvalidInputError("no grid in the " + what + " of the pillar frame");
  const cv::Mat1b holes = support & (lit < 0.5 * lit_level);

  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(holes, labels, stats, centroids, 8, CV_32S);
  // The eroded shadow keeps its length but loses 2e of its width.
  const double eroded_area_guess = shadow_area_guess_px2 * 0.5;
  result.weight = cv::Mat1f::zeros(channel.size());
  for (int label = 1; label < count; ++label) {
    const double area = stats.at<int>(label, cv::CC_STAT_AREA);
    if (area < 0.1 * eroded_area_guess || area > 5.0 * eroded_area_guess) continue;
    const int pad = 6;  // the lit-map edges are as sharp as the optics: a few pixels suffice
    cv::Rect box(stats.at<int>(label, cv::CC_STAT_LEFT) - pad, stats.at<int>(label, cv::CC_STAT_TOP) - pad,
                 stats.at<int>(label, cv::CC_STAT_WIDTH) + 2 * pad, stats.at<int>(label, cv::CC_STAT_HEIGHT) + 2 * pad);
    PillarShadow shadow;
    shadow.centroid_px = Eigen::Vector2d(centroids.at<double>(label, 0) + 0.5, centroids.at<double>(label, 1) + 0.5);
    // A shadow at the grid's end is counted as a pillar seen, not measured.
    if ((box & cv::Rect(0, 0, channel.cols, channel.rows)) != box || cv::countNonZero(support(box)) < box.area()) {
      result.shadows.push_back(shadow);
      continue;
    }
    // Local lit level: the window's pixels away from this shadow.
    cv::Mat1b near;
    cv::dilate(labels(box) == label, near, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * pad + 1, 2 * pad + 1)));
    std::vector<float> ring;
    for (int v = 0; v < box.height; ++v)
      for (int u = 0; u < box.width; ++u)
        if (!near(v, u)) ring.push_back(lit(box.y + v, box.x + u));
    const double local_lit = ring.empty() ? lit_level : Median(ring);
    if (!(local_lit > 0.0)) continue;
    Eigen::Vector2d first = Eigen::Vector2d::Zero();
    Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        const double w = std::clamp(1.0 - lit(box.y + v, box.x + u) / local_lit, 0.0, 1.0);
        result.weight(box.y + v, box.x + u) = static_cast<float>(w);
        const Eigen::Vector2d x(box.x + u + 0.5, box.y + v + 0.5);
        shadow.weight_sum += w;
        first += w * x;
        second += w * x * x.transpose();
      }
    }
    if (shadow.weight_sum < 0.1 * eroded_area_guess) continue;
    shadow.centroid_px = first / shadow.weight_sum;
    shadow.covariance_px2 = second / shadow.weight_sum - shadow.centroid_px * shadow.centroid_px.transpose();
    shadow.measurable = true;
    result.shadows.push_back(shadow);
  }
  const auto measurable = std::count_if(result.shadows.begin(), result.shadows.end(),
                                        [](const PillarShadow& s) { return s.measurable; });
  if (measurable < 4) {
    throw InvalidInputError("pillars not found in the " + what + " of the pillar frame: " +
                            std::to_string(measurable) +
                            " measurable pillar shadows (need at least 4); check the target and its placement");
  }

  // Lattice indices: relative to the shadow nearest the middle of all, in the rotation of the
  // neighbour vectors.
  Eigen::Vector2d middle = Eigen::Vector2d::Zero();
  for (const PillarShadow& s : result.shadows) middle += s.centroid_px / static_cast<double>(result.shadows.size());
  const auto reference = std::min_element(result.shadows.begin(), result.shadows.end(), [&](const auto& a, const auto& b) {
    return (a.centroid_px - middle).norm() < (b.centroid_px - middle).norm();
  });
  double sin_sum = 0.0, cos_sum = 0.0;
  for (const PillarShadow& a : result.shadows) {
    for (const PillarShadow& b : result.shadows) {
      const Eigen::Vector2d d = b.centroid_px - a.centroid_px;
      if (std::abs(d.norm() - pitch_guess_px) < 0.15 * pitch_guess_px) {
        const double angle = 4.0 * std::atan2(d.y(), d.x());  // modulo a quarter turn
        sin_sum += std::sin(angle);
        cos_sum += std::cos(angle);
      }
    }
  }
  const double rotation = 0.25 * std::atan2(sin_sum, cos_sum);
  const Eigen::Rotation2Dd unrotate(-rotation);
  std::map<std::pair<int, int>, int> seen;
  std::vector<Eigen::Vector2i> indices;
  for (const PillarShadow& s : result.shadows) {
    const Eigen::Vector2d grid = unrotate * (s.centroid_px - reference->centroid_px) / pitch_guess_px;
    const Eigen::Vector2i index(static_cast<int>(std::round(grid.x())), static_cast<int>(std::round(grid.y())));
    indices.push_back(index);
    ++seen[{index.x(), index.y()}];
  }
  result.lattice_points = static_cast<int>(seen.size());
  // Every pillar of a channel casts the same shadow: one whose size is off (a fragment, a
  // shadow crossed by dust or by the paint boundary) is seen but not measured, and of several
  // pieces at one lattice position only the largest is measured.
  std::vector<float> sizes;
  for (const PillarShadow& shadow : result.shadows)
    if (shadow.measurable) sizes.push_back(static_cast<float>(shadow.weight_sum));
  const double typical_size = Median(sizes);
  std::map<std::pair<int, int>, std::size_t> largest;
  for (std::size_t s = 0; s < result.shadows.size(); ++s) {
    PillarShadow& shadow = result.shadows[s];
    if (!shadow.measurable) continue;
    if (std::abs(shadow.weight_sum - typical_size) > 0.25 * typical_size) {
      shadow.measurable = false;
      continue;
    }
    const std::pair<int, int> key{indices[s].x(), indices[s].y()};
    const auto it = largest.find(key);
    if (it == largest.end()) {
      largest[key] = s;
    } else if (result.shadows[it->second].weight_sum < shadow.weight_sum) {
      result.shadows[it->second].measurable = false;
      it->second = s;
    } else {
      shadow.measurable = false;
    }
  }
  // Similarity fit over the measurable shadows: c = o + i P + j R90 P, unknowns (o, P). A
  // shadow disturbed by dust or a glint is dropped when its residual is far beyond the others'
  // (3.5 robust sigmas), and the fit repeated.
  std::vector<bool> used(result.shadows.size());
  for (std::size_t s = 0; s < result.shadows.size(); ++s) used[s] = result.shadows[s].measurable;
  Eigen::Vector4d solution = Eigen::Vector4d::Zero();
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Identity();
  for (int round = 0; round < 3; ++round) {
    const int n = static_cast<int>(std::count(used.begin(), used.end(), true));
    if (n < 4) break;
    Eigen::MatrixXd design(2 * n, 4);
    Eigen::VectorXd observed(2 * n);
    int k = 0;
    for (std::size_t s = 0; s < result.shadows.size(); ++s) {
      if (!used[s]) continue;
      const double i = indices[s].x(), j = indices[s].y();
      design.row(2 * k) << 1.0, 0.0, i, -j;
      design.row(2 * k + 1) << 0.0, 1.0, j, i;
      observed.segment<2>(2 * k) = result.shadows[s].centroid_px;
      ++k;
    }
    solution = design.colPivHouseholderQr().solve(observed);
    const Eigen::VectorXd residual = observed - design * solution;
    const double sigma2 = residual.squaredNorm() / std::max(1, 2 * n - 4);
    covariance = (design.transpose() * design).inverse() * sigma2;
    std::vector<double> norms;
    for (int q = 0; q < n; ++q) norms.push_back(residual.segment<2>(2 * q).norm());
    std::vector<double> sorted = norms;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = std::max(0.3, 3.5 * 1.4826 * sorted[sorted.size() / 2]);
    bool dropped = false;
    k = 0;
    for (std::size_t s = 0; s < result.shadows.size(); ++s) {
      if (!used[s]) continue;
      if (norms[static_cast<std::size_t>(k)] > limit) {
        used[s] = false;
        dropped = true;
      }
      ++k;
    }
    if (!dropped) break;
  }
  const Eigen::Vector2d pitch(solution(2), solution(3));
  result.indices = indices;
  result.origin_px = solution.head<2>();
  result.pitch_vector_px = pitch;
  result.pitch_px = pitch.norm();
  const Eigen::Vector2d direction = pitch / result.pitch_px;
  result.pitch_px_uncertainty = std::sqrt(direction.transpose() * covariance.block<2, 2>(2, 2) * direction);
  result.rotation_deg = std::atan2(pitch.y(), pitch.x()) * kRadToDeg;
  return result;
}

int PillarsSeenInEither(const PillarChannelResult& red, const PillarChannelResult& blue) {
  const Eigen::Vector2d step = red.pitch_vector_px;
  const Eigen::Vector2d across(-step.y(), step.x());
  const Eigen::Vector2d offset = blue.origin_px - red.origin_px;
  const Eigen::Vector2i shift(static_cast<int>(std::round(offset.dot(step) / step.squaredNorm())),
                              static_cast<int>(std::round(offset.dot(across) / across.squaredNorm())));
  std::map<std::pair<int, int>, int> seen;
  for (const Eigen::Vector2i& index : red.indices) ++seen[{index.x(), index.y()}];
  for (const Eigen::Vector2i& index : blue.indices) ++seen[{index.x() + shift.x(), index.y() + shift.y()}];
  return static_cast<int>(seen.size());
}

void ShadowAngles(PillarChannelResult& result, const TargetSpec& target, double pixel_pitch_um, double phi_hint_deg) {
  const double radius_px = 0.5 * target.pillar_diameter_um / pixel_pitch_um;
  const double e = std::min<double>(result.erosion_px, radius_px);
  const double length_correction = radius_px - std::sqrt(radius_px * radius_px - e * e);
  const Eigen::Vector2d hint(std::cos(phi_hint_deg / kRadToDeg), std::sin(phi_hint_deg / kRadToDeg));
  std::vector<double> phis, thetas;
  for (const PillarShadow& shadow : result.shadows) {
    if (!shadow.measurable) continue;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(shadow.covariance_px2);
    // The shadow is symmetric about its azimuth axis: the principal axis nearest the hint.
    Eigen::Vector2d azimuth = std::abs(solver.eigenvectors().col(0).dot(hint)) > std::abs(solver.eigenvectors().col(1).dot(hint))
                                  ? solver.eigenvectors().col(0)
                                  : solver.eigenvectors().col(1);
    if (azimuth.dot(hint) < 0.0) azimuth = -azimuth;
    // Half-level length along the axis through the centroid, from bilinear samples of w.
    const auto w_at = [&](double s) {
      const Eigen::Vector2d x = shadow.centroid_px + s * azimuth - Eigen::Vector2d(0.5, 0.5);
      const int u = static_cast<int>(std::floor(x.x())), v = static_cast<int>(std::floor(x.y()));
      if (u < 0 || v < 0 || u + 1 >= result.weight.cols || v + 1 >= result.weight.rows) return 0.0;
      const double fu = x.x() - u, fv = x.y() - v;
      return (1 - fv) * ((1 - fu) * result.weight(v, u) + fu * result.weight(v, u + 1)) +
             fv * ((1 - fu) * result.weight(v + 1, u) + fu * result.weight(v + 1, u + 1));
    };
    const auto half_crossing = [&](double direction) {
      double s = 0.0;
      while (w_at(s + 0.25 * direction) >= 0.5 && std::abs(s) < 10.0 * radius_px) s += 0.25 * direction;
      const double inside = w_at(s), outside = w_at(s + 0.25 * direction);
      return s + 0.25 * direction * (inside - 0.5) / std::max(inside - outside, 1e-9);
    };
    if (w_at(0.0) < 0.5) continue;
    const double length = half_crossing(1.0) - half_crossing(-1.0) + length_correction;
    // Relative to the hint, so that shadows either side of +-180 deg average correctly.
    const double offset = std::atan2(hint.x() * azimuth.y() - hint.y() * azimuth.x(), hint.dot(azimuth));
    phis.push_back(phi_hint_deg + offset * kRadToDeg);
    thetas.push_back(std::atan(length * pixel_pitch_um / target.pillar_height_um) * kRadToDeg);
  }
  const auto mean_and_error = [](const std::vector<double>& v) {
    Estimate estimate;
    if (v.empty()) return estimate;
    double sum = 0.0, sum_sq = 0.0;
    for (const double x : v) sum += x;
    estimate.value = sum / static_cast<double>(v.size());
    for (const double x : v) sum_sq += (x - estimate.value) * (x - estimate.value);
    estimate.uncertainty =
        v.size() > 1 ? std::sqrt(sum_sq / static_cast<double>(v.size() - 1) / static_cast<double>(v.size())) : -1.0;
    return estimate;
  };
  result.phi_deg = mean_and_error(phis);
  result.theta_deg = mean_and_error(thetas);
}

}  // namespace rivet::core
