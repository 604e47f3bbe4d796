#include "core/grid/head_rim.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

#include "core/grid/grid.h"
#include "core/util/circle_fit.h"
#include "core/util/select.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace rivet::core {
namespace {

constexpr int kSpreadSectors = 12;  // RimOptions::min_sectors counts these

// The bilinear sample at crossing coordinates (x, y) where its four pixels are known to lie in
// the image (InsideImage), without checks: the rays wholly inside take it directly, Sample after
// the check. fx, fy >= 0 there, so a plain truncation is the floor (std::floor without SSE4.1
// takes a correction for negative values more).
double SampleInside(const RimChannel& channel, double x, double y) {
  const cv::Mat1f& image = *channel.image;
#if defined(__SSE2__)
  // x and y in the two lanes of one register (SSE2: every x86-64), the two rows' pairs likewise:
  // each lane's operations are the scalar ones below, in the same order, so the value is the
  // same to the bit, in fewer instructions (the loop's cost).
  const __m128d f = _mm_add_pd(_mm_sub_pd(_mm_set_pd(y, x), _mm_set1_pd(0.5)), _mm_set1_pd(channel.phase_px));
  const __m128i i0 = _mm_cvttpd_epi32(f);
  const int x0 = _mm_cvtsi128_si32(i0), y0 = _mm_cvtsi128_si32(_mm_shuffle_epi32(i0, 1));
  const __m128d a = _mm_sub_pd(f, _mm_cvtepi32_pd(i0));  // (ax, ay)
  const __m128d b = _mm_sub_pd(_mm_set1_pd(1.0), a);     // (1 - ax, 1 - ay)
  const __m128d wx = _mm_unpacklo_pd(b, a), wy = _mm_unpackhi_pd(b, a);
  const auto pair = [&](int row) {  // (p[x0], p[x0 + 1]) of the row, as doubles
    const float* p = image.ptr<float>(row) + x0;
    return _mm_cvtps_pd(_mm_castsi128_ps(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p))));
  };
  const __m128d top = _mm_mul_pd(wx, pair(y0)), bottom = _mm_mul_pd(wx, pair(y0 + 1));
  const __m128d rows = _mm_mul_pd(wy, _mm_add_pd(_mm_unpacklo_pd(top, bottom), _mm_unpackhi_pd(top, bottom)));
  return _mm_cvtsd_f64(_mm_add_sd(rows, _mm_unpackhi_pd(rows, rows)));
#else
  const double fx = x - 0.5 + channel.phase_px, fy = y - 0.5 + channel.phase_px;
  const int x0 = static_cast<int>(fx), y0 = static_cast<int>(fy);
  const double ax = fx - x0, ay = fy - y0;
  const float* row0 = image.ptr<float>(y0);
  const float* row1 = image.ptr<float>(y0 + 1);
  return (1.0 - ay) * ((1.0 - ax) * row0[x0] + ax * row0[x0 + 1]) +
         ay * ((1.0 - ax) * row1[x0] + ax * row1[x0 + 1]);
#endif
}

// Whether Sample at (x, y) reads inside the image (its floors compared as doubles: no integer
// overflow far outside, and false for NaN).
bool InsideImage(const RimChannel& channel, double x, double y) {
  const cv::Mat1f& image = *channel.image;
  const double x0 = std::floor(x - 0.5 + channel.phase_px), y0 = std::floor(y - 0.5 + channel.phase_px);
  return x0 >= 0.0 && y0 >= 0.0 && x0 + 1.0 < image.cols && y0 + 1.0 < image.rows;
}

// Bilinear sample at crossing coordinates (x, y); NaN outside the image.
double Sample(const RimChannel& channel, double x, double y) {
  return InsideImage(channel, x, y) ? SampleInside(channel, x, y) : std::nan("");
}

// The nearest rank of the q-quantile of `count` values.
std::size_t QuantileRank(std::size_t count, double q) {
  return static_cast<std::size_t>(std::lround(q * static_cast<double>(count - 1)));
}

// Rank k of `values` (no NaN, k < size); the default arc's (the third largest of 13) inlined.
double RankValue(std::span<const double> values, std::size_t k) {
  if (values.size() >= 3 && k == values.size() - 3) return KthLargest<3>(values);
  std::vector<double> scratch;  // allocated only for a rank far from both ends
  return NthValue<double>(values, k, scratch);
}

// The q-quantile of `values` (no NaN), the nearest rank; `values` are left as they are.
double Quantile(std::span<const double> values, double q) {
  return values.empty() ? std::nan("") : RankValue(values, QuantileRank(values.size(), q));
}

// The radii along a ray where its profile is sampled: `samples` of them from `first_radius_px`
// about the centre, RimOptions::radial_step_px apart.
struct RayWindow {
  double centre_u_px, centre_v_px, first_radius_px;
  int samples;
};

// The arc's samples at each radius: `arc_sample_spacing_px` apart over both half lengths.
int ArcSampleCount(const RimOptions& options) {
  const int half_count =
      std::max(2, static_cast<int>(std::ceil(options.arc_half_length_px / options.arc_sample_spacing_px)));
  return 2 * half_count + 1;
}

// The arc's sample directions about one ray, spaced `arc_sample_spacing_px` apart on the circle
// of the window's middle radius (computed once per ray: the trigonometry would cost more than
// the samples), into `directions` (ArcSampleCount of them).
void ArcDirections(double angle_rad, double radius_px, const RimOptions& options,
                   std::span<Eigen::Vector2d> directions) {
  const int half_count = static_cast<int>(directions.size()) / 2;
  const double half_angle = options.arc_half_length_px / std::max(radius_px, 1.0);
  for (int m = -half_count; m <= half_count; ++m) {
    const double a = angle_rad + half_angle * m / half_count;
    directions[static_cast<std::size_t>(m + half_count)] = Eigen::Vector2d(std::cos(a), std::sin(a));
  }
}

// The radius of the window's sample j.
double WindowRadius(const RayWindow& window, int j, const RimOptions& options) {
  return window.first_radius_px + j * options.radial_step_px;
}

// Whether every sample of the ray's window reads inside the image. A sample's pixel index is
// monotonic in the radius along each direction (each operation on the way is), so the first and
// last radii bound it exactly.
bool WindowInside(const RimChannel& channel, const RayWindow& window,
                  std::span<const Eigen::Vector2d> directions, const RimOptions& options) {
  for (const int j : {0, window.samples - 1}) {
    const double r = WindowRadius(window, j, options);
    for (const Eigen::Vector2d& d : directions)
      if (!InsideImage(channel, window.centre_u_px + r * d.x(), window.centre_v_px + r * d.y())) return false;
  }
  return true;
}

// The arc percentile of the samples in `arc` that are not NaN (off the image), or NaN where
// half of them or more are.
double ArcValue(std::span<double> arc, const RimOptions& options) {
  const auto kept = static_cast<std::size_t>(
      std::remove_if(arc.begin(), arc.end(), [](double v) { return std::isnan(v); }) - arc.begin());
  if (2 * kept <= arc.size()) return std::nan("");
  return RankValue(arc.first(kept), QuantileRank(kept, options.arc_percentile));
}

// The profile of a window that lies in the image: no sample is off it, so the rank is the
// same at every radius (a NaN in the image itself still goes the general way).
void InsideArcProfile(const RimChannel& channel, const RayWindow& window,
                      std::span<const Eigen::Vector2d> directions, const RimOptions& options,
                      std::span<double> arc, std::span<double> profile) {
  const std::size_t rank = QuantileRank(directions.size(), options.arc_percentile);
  for (int j = 0; j < window.samples; ++j) {
    const double r = WindowRadius(window, j, options);
    bool any_nan = false;
    for (std::size_t m = 0; m < directions.size(); ++m) {
      const double x = window.centre_u_px + r * directions[m].x(),
                   y = window.centre_v_px + r * directions[m].y();
      arc[m] = SampleInside(channel, x, y);
      any_nan |= std::isnan(arc[m]);
    }
    profile[static_cast<std::size_t>(j)] = any_nan ? ArcValue(arc, options) : RankValue(arc, rank);
  }
}

// One ray's profile in one channel: at each radius, the arc percentile of its samples. `arc`:
// room for a sample in each direction.
void ArcProfile(const RimChannel& channel, const RayWindow& window,
                std::span<const Eigen::Vector2d> directions, const RimOptions& options, std::span<double> arc,
                std::span<double> profile) {
  if (WindowInside(channel, window, directions, options))
    return InsideArcProfile(channel, window, directions, options, arc, profile);
  for (int j = 0; j < window.samples; ++j) {
    const double r = WindowRadius(window, j, options);
    for (std::size_t m = 0; m < directions.size(); ++m)
      arc[m] = Sample(channel, window.centre_u_px + r * directions[m].x(),
                      window.centre_v_px + r * directions[m].y());
    profile[static_cast<std::size_t>(j)] = ArcValue(arc, options);
  }
}

// The level of the head inside the ring along one profile: the median of the stretch
// `level_reach_px` long that ends `level_gap_px` inside index `floor`. `stretch`: scratch.
double InsideLevel(std::span<const double> profile, int floor, const RimOptions& options,
                   std::vector<double>& stretch) {
  const int gap = static_cast<int>(std::lround(options.level_gap_px / options.radial_step_px));
  const int reach = static_cast<int>(std::lround(options.level_reach_px / options.radial_step_px));
  stretch.clear();
  for (int j = std::max(0, floor - gap - reach); j <= floor - gap; ++j)
    if (!std::isnan(profile[static_cast<std::size_t>(j)]))
      stretch.push_back(profile[static_cast<std::size_t>(j)]);
  return stretch.size() * 2 > static_cast<std::size_t>(reach) ? Quantile(stretch, 0.5) : std::nan("");
}

// The rim's radius on a profile combined over the channels (each relative to its own level), or
// NaN where no ring is seen: the deepest point of the search window must lie below the head's
// level by min_contrast of it; the edge is where the profile, coming out from the head, falls
// edge_level_fraction of the way down to that floor.
double EdgeOnProfile(std::span<const double> profile, int search_from, const RayWindow& window,
                     const RimOptions& options, std::vector<double>& stretch) {
  int floor = -1;
  for (int j = search_from; j < window.samples; ++j)
    if (!std::isnan(profile[static_cast<std::size_t>(j)]) &&
        (floor < 0 || profile[static_cast<std::size_t>(j)] < profile[static_cast<std::size_t>(floor)]))
      floor = j;
  if (floor < 0) return std::nan("");
  const double low = profile[static_cast<std::size_t>(floor)];
  const double inside = InsideLevel(profile, floor, options, stretch);
  if (!(inside - low >= options.min_contrast * inside) || !(inside > 0.0)) return std::nan("");
  const double level = low + options.edge_level_fraction * (inside - low);
  const int gap = static_cast<int>(std::lround(options.level_gap_px / options.radial_step_px));
  const int reach = static_cast<int>(std::lround(options.level_reach_px / options.radial_step_px));
  for (int j = floor; j > floor - gap - reach && j > 0; --j) {
    const double outer = profile[static_cast<std::size_t>(j)],
                 inner = profile[static_cast<std::size_t>(j - 1)];
    if (std::isnan(outer) || std::isnan(inner)) return std::nan("");
    if (inner >= level && outer < level) {
      const double t = (inner - level) / (inner - outer);
      return window.first_radius_px + (j - 1 + t) * options.radial_step_px;
    }
  }
  return std::nan("");
}

struct CircleFit {
  bool ok = false;
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double radius_px = 0.0;
  double rms_px = 0.0;
  int inliers = 0;
  int sectors = 0;
  Eigen::Matrix2d centre_covariance_px2 = Eigen::Matrix2d::Zero();
};

// Geometric circle fit (Gauss-Newton on |x - c| - r) with Tukey weights, from `centre`, `radius`.
CircleFit FitRimCircle(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d centre, double radius,
                       int passes) {
  CircleFit fit;
  if (points.size() < 6) return fit;
  std::vector<double> weight(points.size(), 1.0);
  for (int pass = 0; pass < passes; ++pass) {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Eigen::Vector2d d = points[k] - centre;
      const double distance = d.norm();
      if (!(distance > 0.0) || weight[k] <= 0.0) continue;
      const Eigen::Vector3d jacobian(-d.x() / distance, -d.y() / distance, -1.0);
      normal += weight[k] * jacobian * jacobian.transpose();
      gradient += weight[k] * jacobian * (distance - radius);
    }
    Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
    if (!lu.isInvertible()) return fit;
    const Eigen::Vector3d delta = -lu.solve(gradient);
    centre += delta.head<2>();
    radius += delta(2);
    // Tukey's biweight at 4.685 robust sigmas (MAD), the sigma no less than 0.2 px (the edges'
    // own noise: a perfect ring must not reject its good edges).
    std::vector<double> residual(points.size());
    for (std::size_t k = 0; k < points.size(); ++k)
      residual[k] = std::abs((points[k] - centre).norm() - radius);
    const double sigma = std::max(0.2, 1.4826 * Quantile(residual, 0.5));
    for (std::size_t k = 0; k < points.size(); ++k) {
      const double u = residual[k] / (4.685 * sigma);
      weight[k] = u < 1.0 ? (1.0 - u * u) * (1.0 - u * u) : 0.0;
    }
  }
  double weighted_squares = 0.0, weights = 0.0;
  std::vector<bool> sector_held(kSpreadSectors, false);
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (weight[k] <= 0.0) continue;
    const Eigen::Vector2d d = points[k] - centre;
    const double distance = d.norm();
    weighted_squares += weight[k] * (distance - radius) * (distance - radius);
    weights += weight[k];
    ++fit.inliers;
    const int sector = static_cast<int>((std::atan2(d.y(), d.x()) + std::numbers::pi) /
                                        (2.0 * std::numbers::pi) * kSpreadSectors);
    sector_held[static_cast<std::size_t>(std::clamp(sector, 0, kSpreadSectors - 1))] = true;
  }
  if (fit.inliers < 6 || !(weights > 3.0)) return fit;
  const std::optional<Eigen::Matrix2d> covariance = CircleCentreCovariance(points, weight, centre, radius);
  if (!covariance) return fit;  // undetermined: the crossings' circle stays
  fit.centre_covariance_px2 = *covariance;
  fit.ok = true;
  fit.centre = centre;
  fit.radius_px = radius;
  fit.rms_px = std::sqrt(weighted_squares / weights);
  fit.sectors = static_cast<int>(std::count(sector_held.begin(), sector_held.end(), true));
  return fit;
}

}  // namespace

std::string RimOptions::Check() const {
  // FuseHeadCircle refits after dropping inner sectors only while 8 are left.
  if (crossing_sectors < 8 || crossing_sectors > 360) return "crossing sectors must be within [8, 360]";
  if (rays < 12 || rays > 3600) return "rim rays must be within [12, 3600]";
  if (!(arc_sample_spacing_px >= 0.5 && arc_sample_spacing_px <= arc_half_length_px))
    return "rim arc sample spacing must be within [0.5 px, the arc's half length]";
  if (!(arc_half_length_px >= 1.0 && arc_half_length_px <= 100.0))
    return "rim arc half length must be within [1, 100] px";
  if (!(arc_percentile > 0.5 && arc_percentile < 1.0)) return "rim arc percentile must be within (0.5, 1)";
  if (!(radial_step_px >= 0.1 && radial_step_px <= 2.0)) return "rim radial step must be within [0.1, 2] px";
  if (!(search_half_width_steps > 0.0 && search_half_width_steps <= 3.0))
    return "rim search half width must be within (0, 3] lattice steps";
  if (!(level_reach_px >= 2.0 * radial_step_px)) return "rim level reach must be at least two radial steps";
  if (!(level_gap_px >= 0.0)) return "rim level gap must be >= 0 px";
  if (!(min_contrast > 0.0 && min_contrast < 1.0)) return "rim minimum contrast must be within (0, 1)";
  if (!(edge_level_fraction > 0.0 && edge_level_fraction < 1.0))
    return "rim edge level fraction must be within (0, 1)";
  if (!(min_ray_fraction > 0.0 && min_ray_fraction <= 1.0))
    return "rim minimum ray fraction must be within (0, 1]";
  if (min_sectors < 1 || min_sectors > kSpreadSectors) return "rim minimum sectors must be within [1, 12]";
  if (!(max_rms_px > 0.0)) return "rim maximum RMS must be > 0 px";
  if (!(max_centre_move_steps > 0.0)) return "rim maximum centre move must be > 0 lattice steps";
  if (fit_passes < 1) return "rim fit passes must be at least 1";
  if (resample_rounds < 0 || resample_rounds > 5) return "rim resample rounds must be within [0, 5]";
  if (!(refine_half_width_px >= 1.0)) return "rim refine half width must be >= 1 px";
  return {};
}

std::vector<RimEdge> FindRimEdges(const std::vector<RimChannel>& channels, double centre_u_px,
                                  double centre_v_px, double radius_px, double half_width_px,
                                  const RimOptions& options) {
  RayWindow window;
  window.centre_u_px = centre_u_px;
  window.centre_v_px = centre_v_px;
  window.first_radius_px =
      std::max(1.0, radius_px - half_width_px - options.level_gap_px - options.level_reach_px);
  window.samples =
      static_cast<int>((radius_px + half_width_px - window.first_radius_px) / options.radial_step_px) + 1;
  const int search_from = std::max(
      0, static_cast<int>((radius_px - half_width_px - window.first_radius_px) / options.radial_step_px));
  // Every ray's profile per channel, then each channel's level on the head: a high quantile
  // of the rays' inside levels (a hidden or shadowed part of the head is dark in its rays).
  // Flat buffers: ray k's directions from k * arc_count, channel c's profile of ray k from
  // (c * rays + k) * samples.
  const auto rays = static_cast<std::size_t>(options.rays),
             samples = static_cast<std::size_t>(window.samples);
  const auto arc_count = static_cast<std::size_t>(ArcSampleCount(options));
  std::vector<Eigen::Vector2d> directions(rays * arc_count);
  for (std::size_t k = 0; k < rays; ++k)
    ArcDirections(2.0 * std::numbers::pi * static_cast<int>(k) / options.rays, radius_px, options,
                  std::span(directions).subspan(k * arc_count, arc_count));
  const auto profile_of = [&](std::vector<double>& all, std::size_t c, std::size_t k) {
    return std::span(all).subspan((c * rays + k) * samples, samples);
  };
  std::vector<double> profiles(channels.size() * rays * samples);
  std::vector<double> levels(channels.size(), std::nan(""));
  std::vector<double> arc(arc_count), inside, stretch;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    inside.clear();
    for (std::size_t k = 0; k < rays; ++k) {
      const std::span<double> profile = profile_of(profiles, c, k);
      ArcProfile(channels[c], window, std::span(directions).subspan(k * arc_count, arc_count), options, arc,
                 profile);
      const double level = InsideLevel(profile, search_from, options, stretch);
      if (!std::isnan(level)) inside.push_back(level);
    }
    levels[c] = Quantile(inside, 0.75);
  }
  std::vector<RimEdge> edges;
  std::vector<double> combined(samples);
  for (std::size_t k = 0; k < rays; ++k) {
    for (std::size_t j = 0; j < samples; ++j) {
      double value = std::nan("");
      for (std::size_t c = 0; c < channels.size(); ++c) {
        const double v = profile_of(profiles, c, k)[j] / levels[c];
        if (levels[c] > 0.0 && !std::isnan(v)) value = std::isnan(value) ? v : std::max(value, v);
      }
      combined[j] = value;
    }
    const double radius = EdgeOnProfile(combined, search_from, window, options, stretch);
    if (!std::isnan(radius))
      edges.push_back({2.0 * std::numbers::pi * static_cast<int>(k) / options.rays, radius});
  }
  return edges;
}

void RefineHeadCircleFromRim(const std::vector<RimChannel>& channels, double step_px,
                             const RimOptions& options, HeadCircle& head) {
  if (!options.enabled || !head.found || channels.empty() || !(step_px > 0.0)) return;
  const Eigen::Vector2d start(head.centre_u_px, head.centre_v_px);
  Eigen::Vector2d centre = start;
  double radius = head.radius_px;
  CircleFit fit;
  for (int round = 0; round <= options.resample_rounds; ++round) {
    const std::vector<RimEdge> edges = FindRimEdges(
        channels, centre.x(), centre.y(), radius,
        round == 0 ? options.search_half_width_steps * step_px : options.refine_half_width_px, options);
    std::vector<Eigen::Vector2d> points;
    for (const RimEdge& e : edges)
      points.push_back(centre + e.radius_px * Eigen::Vector2d(std::cos(e.angle_rad), std::sin(e.angle_rad)));
    fit = FitRimCircle(points, centre, radius, options.fit_passes);
    if (!fit.ok || (fit.centre - start).norm() > options.max_centre_move_steps * step_px ||
        std::abs(fit.radius_px - head.radius_px) > options.search_half_width_steps * step_px)
      return;
    centre = fit.centre;
    radius = fit.radius_px;
  }
  if (fit.inliers < options.min_ray_fraction * options.rays || fit.sectors < options.min_sectors ||
      fit.rms_px > options.max_rms_px)
    return;
  head.centre_u_px = fit.centre.x();
  head.centre_v_px = fit.centre.y();
  head.radius_px = fit.radius_px;
  head.centre_covariance_px2 = fit.centre_covariance_px2;
  head.from_rim = true;
  head.rim_edge_count = fit.inliers;
}

}  // namespace rivet::core
