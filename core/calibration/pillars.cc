#include "core/calibration/pillars.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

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

std::string PillarOptions::Check() const {
  if (!(max_target_offset_um > 0.0)) return "max target offset must be > 0";
  if (!(max_target_rotation_deg > 0.0 && max_target_rotation_deg < 45.0))
    return "max target rotation must be within (0, 45) deg: a quarter turn maps the lattice onto itself";
  if (min_pillars_per_channel < 4)
    return "min pillars per channel must be at least 4 (the lattice fit has 3 unknowns and needs its "
           "scatter)";
  if (!(full_scale_height_um > 0.0)) return "full-scale height must be > 0 um";
  if (!(max_pitch_height_error_um > 0.0)) return "largest height error from the pixel pitch must be > 0 um";
  return {};
}

PillarChannelShadows FindPillarShadows(const cv::Mat1f& channel, const cv::Mat1f& flat_channel,
                                       const LineFamilies& families, const cv::Size& cell_px, double radius_px,
                                       double shadow_area_guess_px2, double phi_hint_deg,
                                       const std::string& what) {
  PillarChannelShadows result;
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
    // A shadow at the grid's end (or the frame's) is counted as a pillar seen, not measured.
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
    // The near ends lie on the pillar's rim, so its centre is within a radius of the hole: a
    // fit that wandered further (a piece of a shadow split by the lit pillar top) failed.
    const cv::Rect2d reach(hole.x - radius_px, hole.y - radius_px, hole.width + 2.0 * radius_px,
                           hole.height + 2.0 * radius_px);
    if (!FitPillarFromRows(channel, families, hole, sign, radius_px, pillar) ||
        !reach.contains(cv::Point2d(pillar(0), pillar(1)))) {
      result.shadows.push_back(shadow);
      continue;
    }
    shadow.centroid_px = pillar.head<2>();
    shadow.vector_px = pillar.tail<2>();
    shadow.complete = true;
    result.shadows.push_back(shadow);
  }
  return result;
}

void SelectMeasurable(std::vector<PillarShadow>& shadows) {
  // Every pillar of a channel casts the same shadow: one whose shadow vector is off by more than
  // a quarter of the typical (complete) one's, or whose size is off by more than half, is a
  // fragment or not a pillar's. The size is the looser test: the max window erodes a shadow by
  // where the lines fall beside it, which spreads blue's sizes by about a third.
  std::vector<float> sizes, along_u, along_v;
  for (const PillarShadow& shadow : shadows) {
    if (!shadow.complete) continue;
    sizes.push_back(static_cast<float>(shadow.weight_sum));
    along_u.push_back(static_cast<float>(shadow.vector_px.x()));
    along_v.push_back(static_cast<float>(shadow.vector_px.y()));
  }
  const double typical_size = Median(sizes);
  const Eigen::Vector2d typical_vector(Median(along_u), Median(along_v));
  constexpr double kSameSize = 0.5, kSameVector = 0.25;
  for (PillarShadow& shadow : shadows) {
    shadow.measurable = shadow.complete &&
                        std::abs(shadow.weight_sum - typical_size) <= kSameSize * typical_size &&
                        (shadow.vector_px - typical_vector).norm() <= kSameVector * typical_vector.norm();
  }
}

namespace {

// The in-plane rotation of the target from the vectors between neighbouring pillars (about one
// pitch apart), modulo a quarter turn; 0 (the nominal placement) when no two are neighbours.
double TargetRotationRad(const std::vector<Eigen::Vector2d>& centres, double pitch_guess_px) {
  double sin_sum = 0.0, cos_sum = 0.0;
  for (const Eigen::Vector2d& a : centres) {
    for (const Eigen::Vector2d& b : centres) {
      const Eigen::Vector2d d = b - a;
      // 15 % of a pitch: far more than the pixel pitch's spread, far less than to a diagonal.
      if (std::abs(d.norm() - pitch_guess_px) < 0.15 * pitch_guess_px) {
        const double angle = 4.0 * std::atan2(d.y(), d.x());  // modulo a quarter turn
        sin_sum += std::sin(angle);
        cos_sum += std::cos(angle);
      }
    }
  }
  return sin_sum == 0.0 && cos_sum == 0.0 ? 0.0 : 0.25 * std::atan2(sin_sum, cos_sum);
}

std::string Signed(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%+.2f", value);
  return text;
}

// Of several measurable shadows of one channel at one pillar, only the largest stays measurable.
void KeepLargestPerPillar(std::vector<PillarShadow>& shadows) {
  std::map<PillarIndex, std::size_t> largest;
  for (std::size_t s = 0; s < shadows.size(); ++s) {
    PillarShadow& shadow = shadows[s];
    if (!shadow.measurable) continue;
    const auto it = largest.find(shadow.index);
    if (it == largest.end()) {
      largest[shadow.index] = s;
    } else if (shadows[it->second].weight_sum < shadow.weight_sum) {
      shadows[it->second].measurable = false;
      it->second = s;
    } else {
      shadow.measurable = false;
    }
  }
}

}  // namespace

TargetPlacement IdentifyPillars(const std::vector<std::vector<PillarShadow>*>& channels, const TargetSpec& target,
                                const Eigen::Vector2d& frame_centre_px, double pitch_guess_px,
                                double nominal_pixel_pitch_um) {
  std::vector<Eigen::Vector2d> anchors;
  std::size_t seen = 0;
  for (const std::vector<PillarShadow>* shadows : channels) {
    seen += shadows->size();
    for (const PillarShadow& shadow : *shadows)
      if (shadow.measurable) anchors.push_back(shadow.centroid_px);
  }
  if (anchors.empty()) {
    throw InvalidInputError("pillars not found: no complete pillar shadow in either channel of the pillar frame (" +
                            std::to_string(seen) +
                            " incomplete ones); check that the pillar target is under the grids and that the "
                            "frame is the pillar frame, not the flat one");
  }
  // Target coordinates (col, row) of a point: the nominal lattice about the frame centre,
  // rotated by the target's rotation; pillars sit at integers when the offset is zero.
  const double rotation = TargetRotationRad(anchors, pitch_guess_px);
  const Eigen::Rotation2Dd unrotate(-rotation);
  const Eigen::Vector2d centre_index(0.5 * (target.cols - 1), 0.5 * (target.rows - 1));
  const auto coordinates = [&](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return unrotate * (x - frame_centre_px) / pitch_guess_px + centre_index;
  };
  // The sub-pitch offset of the lattice: the circular mean of the anchors' fractional parts,
  // in (-0.5, 0.5] of a pitch per target axis; the target's centre is then the lattice point
  // nearest the frame centre.
  Eigen::Vector2d sin_sum = Eigen::Vector2d::Zero(), cos_sum = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& x : anchors) {
    const Eigen::Vector2d t = coordinates(x);
    for (int axis = 0; axis < 2; ++axis) {
      sin_sum(axis) += std::sin(2.0 * kPi * t(axis));
      cos_sum(axis) += std::cos(2.0 * kPi * t(axis));
    }
  }
  Eigen::Vector2d shift;
  for (int axis = 0; axis < 2; ++axis) shift(axis) = std::atan2(sin_sum(axis), cos_sum(axis)) / (2.0 * kPi);
  TargetPlacement placement;
  const Eigen::Vector2d offset_um =
      Eigen::Rotation2Dd(rotation) * shift * pitch_guess_px * nominal_pixel_pitch_um;
  placement.offset_u_um = offset_um.x();
  placement.offset_v_um = offset_um.y();
  placement.rotation_deg = rotation * kRadToDeg;
  for (std::vector<PillarShadow>* shadows : channels) {
    for (PillarShadow& shadow : *shadows) {
      const Eigen::Vector2d t = coordinates(shadow.centroid_px) - shift;
      shadow.index = {static_cast<int>(std::lround(t.y())), static_cast<int>(std::lround(t.x()))};
      shadow.identified = shadow.index.row >= 0 && shadow.index.row < target.rows && shadow.index.col >= 0 &&
                          shadow.index.col < target.cols;
    }
    KeepLargestPerPillar(*shadows);
  }
  return placement;
}

void CheckPlacement(const TargetPlacement& placement, const std::vector<const std::vector<PillarShadow>*>& channels,
                    const TargetSpec& target, const PillarOptions& options) {
  const std::string found = "the target's centre is found at (" + Signed(placement.offset_u_um / 1000.0) + ", " +
                            Signed(placement.offset_v_um / 1000.0) + ") mm from the frame centre, rotated " +
                            Signed(placement.rotation_deg) + " deg";
  if (std::abs(placement.offset_u_um) > options.max_target_offset_um ||
      std::abs(placement.offset_v_um) > options.max_target_offset_um ||
      std::abs(placement.rotation_deg) > options.max_target_rotation_deg) {
    throw InvalidInputError("pillar target placement: " + found + ", beyond the +-" +
                            Signed(options.max_target_offset_um / 1000.0).substr(1) + " mm and +-" +
                            Signed(options.max_target_rotation_deg).substr(1) +
                            " deg within which its pillars can be told apart; centre the target under the grids "
                            "(or check that the target spec's rows and cols are the target's)");
  }
  for (const std::vector<PillarShadow>* shadows : channels) {
    for (const PillarShadow& shadow : *shadows) {
      if (shadow.identified || !shadow.measurable) continue;
      throw InvalidInputError("pillar target: a pillar shadow lies at row " + std::to_string(shadow.index.row) +
                              ", col " + std::to_string(shadow.index.col) + ", outside the target spec's " +
                              std::to_string(target.rows) + " rows x " + std::to_string(target.cols) + " cols (" +
                              found + "); check the target spec's rows and cols");
    }
  }
}

PillarLatticeFit FitPillarLattice(const std::vector<PillarShadow>& shadows, double phi_hint_deg,
                                  int min_pillars) {
  // Similarity fit over the measurable shadows, c = o + col P + row R90 P, on the centres'
  // coordinate along the azimuth only: across it, how far the max window erodes the shadow
  // depends on where the lines fall beside it (up to a line gap), along it it does not. The
  // unknowns are o . azimuth and P; the shadow farthest off the others, when beyond 3.5 robust
  // sigmas (and 0.2 px: a centre is not known better than that), is dropped and the fit repeated.
  constexpr double kOutlierSigmas = 3.5, kOutlierFloorPx = 0.2;
  PillarLatticeFit fit;
  const Eigen::Vector2d along(std::cos(phi_hint_deg / kRadToDeg), std::sin(phi_hint_deg / kRadToDeg));
  std::vector<bool> used(shadows.size());
  for (std::size_t s = 0; s < shadows.size(); ++s) used[s] = shadows[s].measurable && shadows[s].identified;
  Eigen::Vector3d solution = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  double residual_rms = 0.0;
  bool solved = false;
  for (int round = 0;; ++round) {
    const int n = static_cast<int>(std::count(used.begin(), used.end(), true));
    if (n < min_pillars) break;
    Eigen::MatrixXd design(n, 3);
    Eigen::VectorXd observed(n);
    int k = 0;
    for (std::size_t s = 0; s < shadows.size(); ++s) {
      if (!used[s]) continue;
      const double i = shadows[s].index.col, j = shadows[s].index.row;
      // (i P + j R90 P) . along = P_x (i a_x + j a_y) + P_y (i a_y - j a_x)
      design.row(k) << 1.0, i * along.x() + j * along.y(), i * along.y() - j * along.x();
      observed(k) = shadows[s].centroid_px.dot(along);
      ++k;
    }
    // Pillars all on one row, column or diagonal leave the pitch vector undetermined.
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
    if (qr.rank() < 3) break;
    solution = qr.solve(observed);
    const Eigen::VectorXd residual = observed - design * solution;
    const double sigma2 = residual.squaredNorm() / std::max(1, n - 3);
    covariance = (design.transpose() * design).inverse() * sigma2;
    residual_rms = std::sqrt(residual.squaredNorm() / n);
    solved = true;
    std::vector<double> magnitudes(residual.data(), residual.data() + n);
    for (double& m : magnitudes) m = std::abs(m);
    std::vector<double> sorted = magnitudes;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double limit = std::max(kOutlierFloorPx, kOutlierSigmas * 1.4826 * sorted[sorted.size() / 2]);
    // Drop the worst only, then refit: one gross outlier inflates every residual of the fit it
    // spoils, so dropping all beyond the limit at once would drop good pillars with it.
    const auto worst = std::max_element(magnitudes.begin(), magnitudes.end());
    if (*worst <= limit || n - 1 < min_pillars) break;
    k = 0;
    for (std::size_t s = 0; s < shadows.size(); ++s) {
      if (!used[s]) continue;
      if (k++ == worst - magnitudes.begin()) used[s] = false;
    }
  }
  for (std::size_t s = 0; s < shadows.size(); ++s)
    if (used[s]) fit.used.push_back(shadows[s].index);
  std::sort(fit.used.begin(), fit.used.end());
  fit.pillars = static_cast<int>(fit.used.size());
  if (!solved) return fit;
  const Eigen::Vector2d pitch(solution(1), solution(2));
  const Eigen::Vector2d pitch_across(-pitch.y(), pitch.x());
  // The origin across the azimuth is not fitted: take it from the mean of the centres.
  Eigen::Vector2d origin_mean = Eigen::Vector2d::Zero();
  for (std::size_t s = 0; s < shadows.size(); ++s) {
    if (!used[s]) continue;
    origin_mean += (shadows[s].centroid_px - shadows[s].index.col * pitch - shadows[s].index.row * pitch_across) /
                   static_cast<double>(fit.pillars);
  }
  const Eigen::Vector2d across(-along.y(), along.x());
  fit.fitted = true;
  fit.origin_px = solution(0) * along + origin_mean.dot(across) * across;
  fit.pitch_vector_px = pitch;
  fit.pitch_px = pitch.norm();
  const Eigen::Vector2d direction = pitch / fit.pitch_px;
  fit.pitch_px_uncertainty = std::sqrt(direction.transpose() * covariance.block<2, 2>(1, 1) * direction);
  fit.residual_px = residual_rms;
  return fit;
}

int PillarsSeen(const std::vector<PillarShadow>& shadows) {
  std::set<PillarIndex> seen;
  for (const PillarShadow& shadow : shadows)
    if (shadow.identified) seen.insert(shadow.index);
  return static_cast<int>(seen.size());
}

ShadowAngleEstimates ShadowAngles(const std::vector<PillarShadow>& shadows, const TargetSpec& target,
                                  double pixel_pitch_um, double phi_hint_deg) {
  std::vector<double> phis, thetas;
  for (const PillarShadow& shadow : shadows) {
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
  return {mean_and_error(phis), mean_and_error(thetas)};
}

}  // namespace rivet::core
