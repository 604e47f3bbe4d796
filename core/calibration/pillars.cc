#include "core/calibration/pillars.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/calibration/lattice.h"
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

// The pillar under a shadow, from the shadow's ends along the lines that run along the
// azimuth (family b): on those rows the grid is bright everywhere but in the shadow, so each
// row's dark run has two sharp ends, unaffected by where the other lines fall. The end next to
// the pillar lies on the pillar's rim, u = c_u - s sqrt(r^2 - (v - c_v)^2) (s = +1 when the
// shadow runs towards -u), the far end on the same rim moved by the shadow vector d = -L az.
// Fits (c_u, c_v, d_u, d_v) by Gauss-Newton; false when too few rows cross the shadow.
bool FitPillarFromRows(const cv::Mat1f& channel, const LineFamilies& families, const cv::Rect& hole,
                       double sign, double radius_px, Eigen::Vector4d& fit) {
  struct End {
    double v, near, far;
  };
  std::vector<End> ends;
  const auto wrap = [](double t) { return t - std::floor(t + 0.5); };
  const double centre_u = hole.x + 0.5 * hole.width;
  const int margin = static_cast<int>(radius_px);
  for (int v = hole.y - margin / 2; v < hole.y + hole.height + margin / 2; ++v) {
    if (v < 0 || v >= channel.rows) continue;
    // Only the core of a family-b line (within 8 % of a period of its centre: inside the line
    // for both grids' widths, a quarter and a half of the period).
    const double psi = wrap(families.k_b.dot(Eigen::Vector2d(centre_u, v + 0.5)) - families.phase_b);
    if (std::abs(psi) > 0.08) continue;
    const int u0 = std::max(0, hole.x - margin),
              u1 = std::min(channel.cols - 1, hole.x + hole.width + margin);
    const float* row = channel.ptr<float>(v);
    std::vector<float> values(row + u0, row + u1 + 1);
    std::sort(values.begin(), values.end());
    const double bright = values[static_cast<std::size_t>(0.9 * static_cast<double>(values.size() - 1))];
    int darkest = hole.x;
    for (int u = hole.x; u < hole.x + hole.width; ++u)
      if (row[u] < row[darkest]) darkest = u;
    const double dark = row[darkest];
    if (bright - dark < 0.3 * bright) continue;  // this row does not cross the shadow
    const double half = 0.5 * (bright + dark);
    const auto crossing = [&](int direction) {
      int u = darkest;
      while (u + direction >= u0 && u + direction <= u1 && row[u + direction] < half) u += direction;
      if (u + direction < u0 || u + direction > u1) return std::nan("");
      const double inside = row[u], outside = row[u + direction];
      return u + 0.5 + direction * (half - inside) / std::max(outside - inside, 1e-9);
    };
    const double left = crossing(-1), right = crossing(+1);
    if (std::isnan(left) || std::isnan(right)) continue;
    ends.push_back({v + 0.5, sign > 0 ? right : left, sign > 0 ? left : right});
  }
  if (ends.size() < 4) return false;
  double mean_near = 0.0, mean_run = 0.0;
  for (const End& e : ends) {
    mean_near += e.near / static_cast<double>(ends.size());
    mean_run += std::abs(e.far - e.near) / static_cast<double>(ends.size());
  }
  fit =
      Eigen::Vector4d(mean_near + sign * 0.8 * radius_px, hole.y + 0.5 * hole.height, -sign * mean_run, 0.0);
  const auto rim = [&](double dy, double& h, double& dh) {
    h = std::sqrt(std::max(radius_px * radius_px - dy * dy, 1.0));
    dh = dy / h;  // d h / d (centre v)
  };
  for (int iteration = 0; iteration < 15; ++iteration) {
    Eigen::MatrixXd jacobian(2 * ends.size(), 4);
    Eigen::VectorXd residual(2 * ends.size());
    for (std::size_t k = 0; k < ends.size(); ++k) {
      double h = 0.0, dh = 0.0, h_far = 0.0, dh_far = 0.0;
      rim(ends[k].v - fit(1), h, dh);
      rim(ends[k].v - fit(1) - fit(3), h_far, dh_far);
      residual(2 * k) = ends[k].near - (fit(0) - sign * h);
      residual(2 * k + 1) = ends[k].far - (fit(0) + fit(2) - sign * h_far);
      jacobian.row(2 * k) << 1.0, -sign * dh, 0.0, 0.0;
      jacobian.row(2 * k + 1) << 1.0, -sign * dh_far, 1.0, -sign * dh_far;
    }
    const Eigen::Vector4d step = jacobian.colPivHouseholderQr().solve(residual);
    fit += step;
    fit(1) = std::clamp(fit(1), hole.y - radius_px, hole.y + hole.height + radius_px);
    fit(3) = std::clamp(fit(3), -radius_px, radius_px);
    if (step.norm() < 1e-4) break;
  }
  return true;
}

}  // namespace

PillarChannelResult AnalysePillarChannel(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                         const LineFamilies& families, const cv::Size& cell_px,
                                         double pitch_guess_px, double radius_px,
                                         double shadow_area_guess_px2, double phi_hint_deg,
                                         const std::string& what) {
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
                 stats.at<int>(label, cv::CC_STAT_WIDTH) + 2 * pad,
                 stats.at<int>(label, cv::CC_STAT_HEIGHT) + 2 * pad);
    PillarShadow shadow;
    shadow.centroid_px =
        Eigen::Vector2d(centroids.at<double>(label, 0) + 0.5, centroids.at<double>(label, 1) + 0.5);
    // A shadow at the grid's end is counted as a pillar seen, not measured.
    if ((box & cv::Rect(0, 0, channel.cols, channel.rows)) != box ||
        cv::countNonZero(support(box)) < box.area()) {
      result.shadows.push_back(shadow);
      continue;
    }
    // Local lit level: the window's pixels away from this shadow.
    cv::Mat1b near;
    cv::dilate(labels(box) == label, near,
               cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * pad + 1, 2 * pad + 1)));
    std::vector<float> ring;
    for (int v = 0; v < box.height; ++v)
      for (int u = 0; u < box.width; ++u)
        if (!near(v, u)) ring.push_back(lit(box.y + v, box.x + u));
    const double local_lit = ring.empty() ? lit_level : Median(ring);
    if (!(local_lit > 0.0)) continue;
    Eigen::Vector2d first = Eigen::Vector2d::Zero();
    for (int v = 0; v < box.height; ++v) {
      for (int u = 0; u < box.width; ++u) {
        const double w = std::clamp(1.0 - lit(box.y + v, box.x + u) / local_lit, 0.0, 1.0);
        result.weight(box.y + v, box.x + u) = static_cast<float>(w);
        const Eigen::Vector2d x(box.x + u + 0.5, box.y + v + 0.5);
        shadow.weight_sum += w;
        first += w * x;
      }
    }
    if (shadow.weight_sum < 0.1 * eroded_area_guess) continue;
    shadow.centroid_px = first / shadow.weight_sum;
    // The pillar itself, from the shadow's ends on the family-b rows; a shadow whose rows
    // cannot be fitted is seen but not measured.
    const cv::Rect hole(stats.at<int>(label, cv::CC_STAT_LEFT), stats.at<int>(label, cv::CC_STAT_TOP),
                        stats.at<int>(label, cv::CC_STAT_WIDTH), stats.at<int>(label, cv::CC_STAT_HEIGHT));
    Eigen::Vector4d pillar;
    const double sign = std::cos(phi_hint_deg / kRadToDeg) >= 0.0 ? 1.0 : -1.0;
    if (!FitPillarFromRows(channel, families, hole, sign, radius_px, pillar)) {
      result.shadows.push_back(shadow);
      continue;
    }
    shadow.centroid_px = pillar.head<2>();
    shadow.vector_px = pillar.tail<2>();
    shadow.measurable = true;
    result.shadows.push_back(shadow);
  }
  const auto measurable = std::count_if(result.shadows.begin(), result.shadows.end(),
                                        [](const PillarShadow& s) { return s.measurable; });
  if (measurable < 4) {
    throw InvalidInputError(
        "pillars not found in the " + what + " of the pillar frame: " + std::to_string(measurable) +
        " measurable pillar shadows (need at least 4); check the target and its placement");
  }

  // Lattice indices: relative to the shadow nearest the middle of all, in the rotation of the
  // neighbour vectors.
  Eigen::Vector2d middle = Eigen::Vector2d::Zero();
  for (const PillarShadow& s : result.shadows)
    middle += s.centroid_px / static_cast<double>(result.shadows.size());
  const auto reference =
      std::min_element(result.shadows.begin(), result.shadows.end(), [&](const auto& a, const auto& b) {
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
    const Eigen::Vector2i index(static_cast<int>(std::round(grid.x())),
                                static_cast<int>(std::round(grid.y())));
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
  // Similarity fit over the measurable shadows, c = o + i P + j R90 P, on the centroids'
  // coordinate along the azimuth only: across it, how far the max window erodes the shadow
  // depends on where the lines fall beside it (up to a line gap), along it it does not. The
  // unknowns are o . azimuth and P; a shadow far off the others (3.5 robust sigmas) is dropped
  // and the fit repeated.
  const Eigen::Vector2d along(std::cos(phi_hint_deg / kRadToDeg), std::sin(phi_hint_deg / kRadToDeg));
  std::vector<bool> used(result.shadows.size());
  for (std::size_t s = 0; s < result.shadows.size(); ++s) used[s] = result.shadows[s].measurable;
  Eigen::Vector3d solution = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  for (int round = 0; round < 3; ++round) {
    const int n = static_cast<int>(std::count(used.begin(), used.end(), true));
    if (n < 4) break;
    Eigen::MatrixXd design(n, 3);
    Eigen::VectorXd observed(n);
    int k = 0;
    for (std::size_t s = 0; s < result.shadows.size(); ++s) {
      if (!used[s]) continue;
      const double i = indices[s].x(), j = indices[s].y();
      // (i P + j R90 P) . along = P_x (i a_x + j a_y) + P_y (i a_y - j a_x)
      design.row(k) << 1.0, i * along.x() + j * along.y(), i * along.y() - j * along.x();
      observed(k) = result.shadows[s].centroid_px.dot(along);
      ++k;
    }
    solution = design.colPivHouseholderQr().solve(observed);
    const Eigen::VectorXd residual = observed - design * solution;
    const double sigma2 = residual.squaredNorm() / std::max(1, n - 3);
    covariance = (design.transpose() * design).inverse() * sigma2;
    std::vector<double> magnitudes(residual.data(), residual.data() + n);
    for (double& m : magnitudes) m = std::abs(m);
    std::vector<double> sorted = magnitudes;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = std::max(0.2, 3.5 * 1.4826 * sorted[sorted.size() / 2]);
    bool dropped = false;
    k = 0;
    for (std::size_t s = 0; s < result.shadows.size(); ++s) {
      if (!used[s]) continue;
      if (magnitudes[static_cast<std::size_t>(k)] > limit) {
        used[s] = false;
        dropped = true;
      }
      ++k;
    }
    if (!dropped) break;
  }
  // The origin across the azimuth is not fitted: take it from the mean of the centroids.
  Eigen::Vector2d origin_across = Eigen::Vector2d::Zero();
  {
    const Eigen::Vector2d pitch(solution(1), solution(2));
    const Eigen::Vector2d pitch_across(-pitch.y(), pitch.x());
    int n = 0;
    for (std::size_t s = 0; s < result.shadows.size(); ++s) {
      if (!used[s]) continue;
      origin_across += result.shadows[s].centroid_px - indices[s].x() * pitch - indices[s].y() * pitch_across;
      ++n;
    }
    origin_across /= std::max(1, n);
  }
  const Eigen::Vector2d across(-along.y(), along.x());
  const Eigen::Vector2d fitted_origin = solution(0) * along + origin_across.dot(across) * across;
  const Eigen::Vector2d pitch(solution(1), solution(2));
  result.indices = indices;
  result.origin_px = fitted_origin;
  result.pitch_vector_px = pitch;
  result.pitch_px = pitch.norm();
  const Eigen::Vector2d direction = pitch / result.pitch_px;
  result.pitch_px_uncertainty = std::sqrt(direction.transpose() * covariance.block<2, 2>(1, 1) * direction);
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

void ShadowAngles(PillarChannelResult& result, const TargetSpec& target, double pixel_pitch_um,
                  double phi_hint_deg) {
  std::vector<double> phis, thetas;
  for (const PillarShadow& shadow : result.shadows) {
    if (!shadow.measurable) continue;
    // The shadow runs along -azimuth: the azimuth is the direction of -d, |d| = H tan(theta) / p.
    const double azimuth = std::atan2(-shadow.vector_px.y(), -shadow.vector_px.x()) * kRadToDeg;
    phis.push_back(phi_hint_deg + std::remainder(azimuth - phi_hint_deg, 360.0));
    thetas.push_back(std::atan(shadow.vector_px.norm() * pixel_pitch_um / target.pillar_height_um) *
                     kRadToDeg);
  }
  const auto mean_and_error = [](const std::vector<double>& v) {
    Estimate estimate;
    if (v.empty()) return estimate;
    double sum = 0.0, sum_sq = 0.0;
    for (const double x : v) sum += x;
    estimate.value = sum / static_cast<double>(v.size());
    for (const double x : v) sum_sq += (x - estimate.value) * (x - estimate.value);
    estimate.uncertainty =
        v.size() > 1 ? std::sqrt(sum_sq / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()))
                     : -1.0;
    return estimate;
  };
  result.phi_deg = mean_and_error(phis);
  result.theta_deg = mean_and_error(thetas);
}

}  // namespace rivet::core
