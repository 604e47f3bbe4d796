#include "core/calibration/lattice.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "core/util/angles.h"
#include "core/util/error.h"

namespace rivet::core {
namespace {

// The Hann-windowed, mean-free channel inside a window: what every DFT below transforms.
struct WindowedSignal {
  cv::Mat1f values;
  int x0 = 0, y0 = 0;

  WindowedSignal(const cv::Mat1f& channel, const cv::Rect& window) : x0(window.x), y0(window.y) {
    cv::Mat1f patch = channel(window).clone();
    patch -= cv::mean(patch)[0];
    cv::Mat1f hann;
    cv::createHanningWindow(hann, patch.size(), CV_32F);
    values = patch.mul(hann);
  }

  // DFT at a continuous frequency (cycles per pixel), pixel centres at continuous x + 0.5.
  std::complex<double> At(const Eigen::Vector2d& k) const {
    const int cols = values.cols, rows = values.rows;
    std::vector<float> cos_x(static_cast<std::size_t>(cols)), sin_x(static_cast<std::size_t>(cols));
    for (int x = 0; x < cols; ++x) {
      const double angle = -2.0 * std::numbers::pi * k.x() * (x0 + x + 0.5);
      cos_x[static_cast<std::size_t>(x)] = static_cast<float>(std::cos(angle));
      sin_x[static_cast<std::size_t>(x)] = static_cast<float>(std::sin(angle));
    }
    std::complex<double> total = 0.0;
    for (int y = 0; y < rows; ++y) {
      const float* g = values.ptr<float>(y);
      float re = 0.0f, im = 0.0f;
      for (int x = 0; x < cols; ++x) {
        re += g[x] * cos_x[static_cast<std::size_t>(x)];
        im += g[x] * sin_x[static_cast<std::size_t>(x)];
      }
      total +=
          std::complex<double>(re, im) * std::polar(1.0, -2.0 * std::numbers::pi * k.y() * (y0 + y + 0.5));
    }
    return total;
  }
};

// Maximises |DFT| around `k` with parabolic steps on a shrinking 3 x 3 stencil.
Eigen::Vector2d RefinePeak(const WindowedSignal& signal, Eigen::Vector2d k) {
  double h = 0.5 / std::max(signal.values.cols, signal.values.rows);
  for (int iteration = 0; iteration < 7; ++iteration) {
    Eigen::Matrix<double, 9, 6> design;
    Eigen::Matrix<double, 9, 1> log_magnitude;
    int row = 0;
    for (int j = -1; j <= 1; ++j) {
      for (int i = -1; i <= 1; ++i) {
        const double dx = i * h, dy = j * h;
        design.row(row) << 1.0, dx, dy, dx * dx, dy * dy, dx * dy;
        log_magnitude(row) = std::log(std::abs(signal.At(k + Eigen::Vector2d(dx, dy))) + 1e-30);
        ++row;
      }
    }
    const Eigen::Matrix<double, 6, 1> c = design.colPivHouseholderQr().solve(log_magnitude);
    Eigen::Matrix2d hessian;
    hessian << 2.0 * c(3), c(5), c(5), 2.0 * c(4);
    Eigen::Vector2d step = Eigen::Vector2d::Zero();
    if (hessian.determinant() > 0.0 && hessian.trace() < 0.0) {
      step = -hessian.inverse() * Eigen::Vector2d(c(1), c(2));
    } else {
      step = Eigen::Vector2d(c(1), c(2)).normalized() * h;  // not yet concave: climb
    }
    for (int axis = 0; axis < 2; ++axis) step(axis) = std::clamp(step(axis), -1.5 * h, 1.5 * h);
    k += step;
    if (step.norm() < 0.25 * h) h *= 0.4;
  }
  return k;
}

double PhaseOf(const WindowedSignal& signal, const Eigen::Vector2d& k) {
  return -std::arg(signal.At(k)) / (2.0 * std::numbers::pi);
}

struct Peak {
  Eigen::Vector2d k;
  double magnitude;
};

// The two strongest, non-parallel peaks of the windowed spectrum, with the noise floor.
void CoarsePeaks(const cv::Mat1f& channel, const cv::Rect& window, Peak& first, Peak& second, double& floor) {
  const cv::Rect crop(window.x + std::max(0, (window.width - 1024) / 2),
                      window.y + std::max(0, (window.height - 1024) / 2), std::min(window.width, 1024),
                      std::min(window.height, 1024));
  cv::Mat1f patch = channel(crop).clone();
  patch -= cv::mean(patch)[0];
  cv::Mat1f hann;
  cv::createHanningWindow(hann, patch.size(), CV_32F);
  patch = patch.mul(hann);
  const int n_cols = cv::getOptimalDFTSize(2 * patch.cols), n_rows = cv::getOptimalDFTSize(2 * patch.rows);
  cv::Mat1f padded = cv::Mat1f::zeros(n_rows, n_cols);
  patch.copyTo(padded(cv::Rect(0, 0, patch.cols, patch.rows)));
  cv::Mat spectrum;
  cv::dft(padded, spectrum, cv::DFT_COMPLEX_OUTPUT);
  std::vector<Peak> candidates;
  std::vector<double> magnitudes;
  for (int r = 0; r < n_rows; ++r) {
    const double fy = (r <= n_rows / 2 ? r : r - n_rows) / static_cast<double>(n_rows);
    if (fy < 0.0) continue;  // half plane: the spectrum of a real image is symmetric
    for (int c = 0; c < n_cols; ++c) {
      const double fx = (c <= n_cols / 2 ? c : c - n_cols) / static_cast<double>(n_cols);
      const double f = std::hypot(fx, fy);
      if (f < 1.0 / 120.0 || f > 1.0 / 6.0) continue;
      const cv::Vec2f z = spectrum.at<cv::Vec2f>(r, c);
      const double magnitude = std::hypot(z[0], z[1]);
      magnitudes.push_back(magnitude);
      candidates.push_back({Eigen::Vector2d(fx, fy), magnitude});
    }
  }
  if (candidates.empty()) {
    throw InvalidInputError("grid window is too small for a spectrum");
  }
  std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<long>(magnitudes.size() / 2),
                   magnitudes.end());
  floor = magnitudes[magnitudes.size() / 2] + 1e-12;
  first = *std::max_element(candidates.begin(), candidates.end(),
                            [](const Peak& a, const Peak& b) { return a.magnitude < b.magnitude; });
  second = {Eigen::Vector2d::Zero(), -1.0};
  for (const Peak& peak : candidates) {
    const double cosine = std::abs(peak.k.normalized().dot(first.k.normalized()));
    if (cosine < std::cos(core::RadiansFromDegrees(30.0)) && peak.magnitude > second.magnitude) second = peak;
  }
}

}  // namespace

std::complex<double> WindowedDft(const cv::Mat1f& channel, const cv::Rect& window, const Eigen::Vector2d& k) {
  return WindowedSignal(channel, window).At(k);
}

double PaperThreshold(const cv::Mat1f& channel) {
  std::vector<float> values(channel.begin(), channel.end());
  const auto quartile = values.begin() + static_cast<long>(0.75 * static_cast<double>(values.size()));
  std::nth_element(values.begin(), quartile, values.end());
  double sum = 0.0;
  for (auto it = quartile; it != values.end(); ++it) sum += *it;
  return 0.75 * sum / static_cast<double>(values.end() - quartile);
}

cv::Rect GridWindow(const cv::Mat1f& channel, double margin_px, const std::string& what) {
  const double threshold = PaperThreshold(channel);
  cv::Mat1f bright;
  cv::threshold(channel, bright, threshold, 1.0, cv::THRESH_BINARY);
  // The fraction of bright pixels in a window larger than any lattice cell: the grid's support.
  cv::Mat1f density;
  cv::boxFilter(bright, density, CV_32F, cv::Size(81, 81));
  cv::Mat1b support = density > 0.2f;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(support, labels, stats, centroids, 8, CV_32S);
  int best = -1, best_area = 0;
  for (int label = 1; label < count; ++label) {
    if (stats.at<int>(label, cv::CC_STAT_AREA) > best_area) {
      best_area = stats.at<int>(label, cv::CC_STAT_AREA);
      best = label;
    }
  }
  if (best < 0 || best_area < 0.04 * channel.total()) {
    throw InvalidInputError("no grid in the " + what + ": the bright grid pattern covers " +
                            std::to_string(100.0 * best_area / channel.total()).substr(0, 4) +
                            " % of the frame (expected most of it); check the projector and the exposure");
  }
  cv::Rect box(stats.at<int>(best, cv::CC_STAT_LEFT), stats.at<int>(best, cv::CC_STAT_TOP),
               stats.at<int>(best, cv::CC_STAT_WIDTH), stats.at<int>(best, cv::CC_STAT_HEIGHT));
  const cv::Mat1b inside = labels == best;
  const auto shrink = [](cv::Rect r, int by) {
    return cv::Rect(r.x + by, r.y + by, r.width - 2 * by, r.height - 2 * by);
  };
  box = shrink(box, static_cast<int>(margin_px));
  // A rotated grid's bounding box holds dark corners: shrink until the window is inside.
  while (box.width > 128 && box.height > 128 &&
         cv::countNonZero(inside(box)) < 0.998 * static_cast<double>(box.area())) {
    box = shrink(box, 4);
  }
  if (box.width <= 128 || box.height <= 128) {
    throw InvalidInputError("the grid in the " + what + " is too small or too broken to calibrate from");
  }
  return box;
}

LineFamilies RefineLineFamilies(const cv::Mat1f& channel, const cv::Rect& window, const LineFamilies& start) {
  const WindowedSignal signal(channel, window);
  LineFamilies families = start;
  families.window = window;
  families.k_a = RefinePeak(signal, start.k_a);
  families.k_b = RefinePeak(signal, start.k_b);
  families.phase_a = PhaseOf(signal, families.k_a);
  families.phase_b = PhaseOf(signal, families.k_b);
  return families;
}

LineFamilies EstimateLineFamilies(const cv::Mat1f& channel, const cv::Rect& window, double phi_hint_deg,
                                  const std::string& what) {
  Peak first, second;
  double floor = 0.0;
  CoarsePeaks(channel, window, first, second, floor);
  if (first.magnitude < 20.0 * floor || second.magnitude < 8.0 * floor) {
    throw InvalidInputError(
        "no grid in the " + what + ": no two line families in its spectrum (peak / floor " +
        std::to_string(first.magnitude / floor) + ", " + std::to_string(second.magnitude / floor) + ")");
  }
  const Eigen::Vector2d azimuth(std::cos(core::RadiansFromDegrees(phi_hint_deg)),
                                std::sin(core::RadiansFromDegrees(phi_hint_deg)));
  const Eigen::Vector2d across(-azimuth.y(), azimuth.x());
  LineFamilies start;
  const bool first_is_a =
      std::abs(first.k.normalized().dot(azimuth)) > std::abs(second.k.normalized().dot(azimuth));
  start.k_a = first_is_a ? first.k : second.k;
  start.k_b = first_is_a ? second.k : first.k;
  start.snr_a = (first_is_a ? first.magnitude : second.magnitude) / floor;
  start.snr_b = (first_is_a ? second.magnitude : first.magnitude) / floor;
  if (start.k_a.dot(azimuth) < 0.0) start.k_a = -start.k_a;
  if (start.k_b.dot(across) < 0.0) start.k_b = -start.k_b;
  return RefineLineFamilies(channel, window, start);
}

GridAngles AnglesFromFamilies(const LineFamilies& families, double phi_hint_deg) {
  Eigen::Matrix2d k;
  k.row(0) = families.k_a.transpose();
  k.row(1) = families.k_b.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(k.transpose() * k);
  const double lambda_min = solver.eigenvalues()(0), lambda_max = solver.eigenvalues()(1);
  Eigen::Vector2d azimuth = solver.eigenvectors().col(0);
  const Eigen::Vector2d hint(std::cos(core::RadiansFromDegrees(phi_hint_deg)),
                             std::sin(core::RadiansFromDegrees(phi_hint_deg)));
  if (azimuth.dot(hint) < 0.0) azimuth = -azimuth;
  GridAngles angles;
  const double cos_theta = std::sqrt(lambda_min / lambda_max);
  angles.theta_deg = core::DegreesFromRadians(std::acos(cos_theta));
  // Reported within half a turn of the hint, so that 180 deg does not come out as -180.
  const double phi = core::DegreesFromRadians(std::atan2(azimuth.y(), azimuth.x()));
  angles.phi_deg = phi_hint_deg + std::remainder(phi - phi_hint_deg, 360.0);
  angles.pitch_over_period = std::sqrt(lambda_max);
  Eigen::Matrix2d rotation_phi;
  rotation_phi << azimuth.x(), -azimuth.y(), azimuth.y(), azimuth.x();
  const Eigen::Matrix2d rotation_beta =
      k * rotation_phi * Eigen::Vector2d(1.0 / cos_theta, 1.0).asDiagonal() / angles.pitch_over_period;
  angles.beta_deg = core::DegreesFromRadians(std::atan2(rotation_beta(0, 1), rotation_beta(0, 0)));
  return angles;
}

void LatticeFromFamilies(const LineFamilies& families, Eigen::Vector2d& lattice_a, Eigen::Vector2d& lattice_b,
                         Eigen::Vector2d& origin) {
  Eigen::Matrix2d k;
  k.row(0) = families.k_a.transpose();
  k.row(1) = families.k_b.transpose();
  const Eigen::Matrix2d lattice = k.inverse();
  lattice_a = lattice.col(0);
  lattice_b = lattice.col(1);
  const Eigen::Vector2d centre(families.window.x + 0.5 * families.window.width,
                               families.window.y + 0.5 * families.window.height);
  // Crossing indices nearest the centre: k . x - phase = n.
  const Eigen::Vector2d index = k * centre - Eigen::Vector2d(families.phase_a, families.phase_b);
  origin = lattice * (Eigen::Vector2d(std::round(index.x()), std::round(index.y())) +
                      Eigen::Vector2d(families.phase_a, families.phase_b));
}

void LineWidthsPx(const cv::Mat1f& channel, const LineFamilies& families, double& width_a_px,
                  double& width_b_px) {
  constexpr int kBins = 120;
  std::vector<double> sum_a(kBins, 0.0), sum_b(kBins, 0.0);
  std::vector<int> count_a(kBins, 0), count_b(kBins, 0);
  const cv::Rect w = families.window;
  const auto wrap = [](double t) { return t - std::floor(t + 0.5); };  // to [-0.5, 0.5)
  for (int v = w.y; v < w.y + w.height; ++v) {
    const float* row = channel.ptr<float>(v);
    for (int u = w.x; u < w.x + w.width; ++u) {
      const Eigen::Vector2d x(u + 0.5, v + 0.5);
      const double psi_a = wrap(families.k_a.dot(x) - families.phase_a);
      const double psi_b = wrap(families.k_b.dot(x) - families.phase_b);
      const int bin_a = std::clamp(static_cast<int>((psi_a + 0.5) * kBins), 0, kBins - 1);
      const int bin_b = std::clamp(static_cast<int>((psi_b + 0.5) * kBins), 0, kBins - 1);
      if (std::abs(psi_b) > 0.4) {
        sum_a[static_cast<std::size_t>(bin_a)] += row[u];
        ++count_a[static_cast<std::size_t>(bin_a)];
      }
      if (std::abs(psi_a) > 0.4) {
        sum_b[static_cast<std::size_t>(bin_b)] += row[u];
        ++count_b[static_cast<std::size_t>(bin_b)];
      }
    }
  }
  const auto width_fraction = [&](const std::vector<double>& sum, const std::vector<int>& count) {
    std::vector<double> profile(kBins);
    for (int i = 0; i < kBins; ++i)
      profile[static_cast<std::size_t>(i)] =
          count[static_cast<std::size_t>(i)] > 0
              ? sum[static_cast<std::size_t>(i)] / count[static_cast<std::size_t>(i)]
              : 0.0;
    const double high = *std::max_element(profile.begin(), profile.end());
    const double low = *std::min_element(profile.begin(), profile.end());
    const double half = 0.5 * (high + low);
    // Walk out from the line centre (psi = 0, the middle bin) to the half level on each side.
    const auto edge = [&](int direction) {
      int i = kBins / 2;
      while (i + direction >= 0 && i + direction < kBins &&
             profile[static_cast<std::size_t>(i + direction)] >= half)
        i += direction;
      const double inside = profile[static_cast<std::size_t>(i)];
      const double outside = (i + direction >= 0 && i + direction < kBins)
                                 ? profile[static_cast<std::size_t>(i + direction)]
                                 : low;
      const double t = (inside - half) / std::max(inside - outside, 1e-12);
      return ((i + 0.5 + direction * t) / kBins) - 0.5;
    };
    return edge(+1) - edge(-1);
  };
  width_a_px = width_fraction(sum_a, count_a) / families.k_a.norm();
  width_b_px = width_fraction(sum_b, count_b) / families.k_b.norm();
}

}  // namespace rivet::core
