#include "core/sim/brushing.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/sim/surface.h"
#include "core/util/angles.h"

namespace rivet::sim {
namespace {

// Salts of the streak draws (the other textures use 11 to 44).
constexpr std::uint64_t kSaltCentreX = 51, kSaltCentreY = 52, kSaltLength = 53, kSaltAmplitude1 = 54,
                        kSaltAmplitude2 = 55;
// Full width at half maximum of a Gaussian, in standard deviations.
constexpr double kFwhmSigmas = 2.354820045;
// The cross-profile is drawn out to this many standard deviations (exp(-4.5) = 1 %).
constexpr double kProfileReachSigmas = 3.0;
// Rows of samples drawn per task: the bands are summed independently, each in streak order.
constexpr int kBandRows = 64;

struct Streak {
  double cx, cy;       // centre, um
  double half_length;  // um, the flat middle plus one taper
  double amplitude;
  double u_min, u_max, v_min, v_max;  // bounding box, um
};

// A standard normal draw from two hashed uniforms (Box-Muller).
double Normal(std::int64_t k, std::uint64_t seed) {
  const double u1 = std::max(HashUnit(k, 0, seed, kSaltAmplitude1), 1e-12);
  const double u2 = HashUnit(k, 0, seed, kSaltAmplitude2);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

std::vector<Streak> DrawStreaks(const Appearance& look, double width_um, double height_um, std::uint64_t seed,
                                double dx, double dy, double reach_um) {
  const double length = look.brushed_streak_length_um;
  const double margin = 0.75 * length + look.brushed_streak_width_um;
  const double area = (width_um + 2.0 * margin) * (height_um + 2.0 * margin);
  // Each streak covers about length x FWHM of the plane.
  const auto count = static_cast<std::int64_t>(
      std::ceil(look.brushed_streak_coverage * area / (length * look.brushed_streak_width_um)));
  std::vector<Streak> streaks;
  streaks.reserve(static_cast<std::size_t>(count));
  for (std::int64_t k = 0; k < count; ++k) {
    Streak s;
    s.cx = -margin + HashUnit(k, 0, seed, kSaltCentreX) * (width_um + 2.0 * margin);
    s.cy = -margin + HashUnit(k, 0, seed, kSaltCentreY) * (height_um + 2.0 * margin);
    s.half_length = 0.5 * length * (0.5 + HashUnit(k, 0, seed, kSaltLength));
    s.amplitude = Normal(k, seed);
    const double ex = std::abs(dx) * s.half_length + std::abs(dy) * reach_um;
    const double ey = std::abs(dy) * s.half_length + std::abs(dx) * reach_um;
    s.u_min = s.cx - ex;
    s.u_max = s.cx + ex;
    s.v_min = s.cy - ey;
    s.v_max = s.cy + ey;
    streaks.push_back(s);
  }
  return streaks;
}

// The x interval (um, relative to the streak's centre) where |x a + c| < h, intersected with
// [lo, hi].
void Clip(double a, double c, double h, double& lo, double& hi) {
  if (std::abs(a) < 1e-12) {
    if (std::abs(c) >= h) hi = lo - 1.0;
    return;
  }
  const double x0 = (-h - c) / a, x1 = (h - c) / a;
  lo = std::max(lo, std::min(x0, x1));
  hi = std::min(hi, std::max(x0, x1));
}

// Adds one streak to the rows [row_from, row_to) of `field`: per row only the samples within
// its length and its cross-profile's reach.
void AddStreak(const Streak& s, double dx, double dy, double sigma_um, double taper_um, double reach_um,
               double pitch_um, int row_from, int row_to, cv::Mat1f& field) {
  const int i0 = std::max(row_from, static_cast<int>(std::floor(s.v_min / pitch_um - 0.5)));
  const int i1 = std::min(row_to - 1, static_cast<int>(std::ceil(s.v_max / pitch_um - 0.5)));
  const double inv_two_var = 0.5 / (sigma_um * sigma_um);
  const double flat = s.half_length - taper_um;
  for (int i = i0; i <= i1; ++i) {
    float* row = field.ptr<float>(i);
    const double y = (i + 0.5) * pitch_um - s.cy;
    double lo = s.u_min - s.cx, hi = s.u_max - s.cx;
    Clip(dx, y * dy, s.half_length, lo, hi);  // along = x dx + y dy
    Clip(-dy, y * dx, reach_um, lo, hi);      // across = -x dy + y dx
    if (hi <= lo) continue;
    const int j0 = std::max(0, static_cast<int>(std::floor((s.cx + lo) / pitch_um - 0.5)));
    const int j1 = std::min(field.cols - 1, static_cast<int>(std::ceil((s.cx + hi) / pitch_um - 0.5)));
    for (int j = j0; j <= j1; ++j) {
      const double x = (j + 0.5) * pitch_um - s.cx;
      const double along = std::abs(x * dx + y * dy), across = -x * dy + y * dx;
      if (along >= s.half_length || std::abs(across) >= reach_um) continue;
      const double end =
          along <= flat ? 1.0 : 0.5 + 0.5 * std::cos(std::numbers::pi * (along - flat) / taper_um);
      row[j] += static_cast<float>(s.amplitude * end * std::exp(-across * across * inv_two_var));
    }
  }
}

void Normalise(cv::Mat1f& field) {
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < field.rows; ++i) {
    const float* row = field.ptr<float>(i);
    for (int j = 0; j < field.cols; ++j) {
      sum += row[j];
      sum_sq += static_cast<double>(row[j]) * row[j];
    }
  }
  const double n = static_cast<double>(field.total());
  const double mean = sum / n, sigma = std::sqrt(std::max(sum_sq / n - mean * mean, 1e-30));
  field = (field - mean) / sigma;
}

}  // namespace

cv::Mat1f BrushStreakField(const Appearance& look, int rows, int cols, double pitch_um, std::uint64_t seed) {
  const double angle = core::RadiansFromDegrees(look.brushed_angle_deg);
  const double dx = std::cos(angle), dy = std::sin(angle);
  const double sigma_um = look.brushed_streak_width_um / kFwhmSigmas;
  const double reach_um = kProfileReachSigmas * sigma_um;
  // The tapers are one width long, but at most a quarter of the shortest streak.
  const double taper_um = std::min(look.brushed_streak_width_um, 0.125 * look.brushed_streak_length_um);
  const std::vector<Streak> streaks =
      DrawStreaks(look, cols * pitch_um, rows * pitch_um, seed, dx, dy, reach_um);
  cv::Mat1f field(rows, cols, 0.0f);
  const int bands = (rows + kBandRows - 1) / kBandRows;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    for (int band = range.start; band < range.end; ++band) {
      const int row_from = band * kBandRows, row_to = std::min(rows, row_from + kBandRows);
      const double v_from = row_from * pitch_um - pitch_um, v_to = row_to * pitch_um + pitch_um;
      for (const Streak& s : streaks) {
        if (s.v_max < v_from || s.v_min > v_to) continue;
        AddStreak(s, dx, dy, sigma_um, taper_um, reach_um, pitch_um, row_from, row_to, field);
      }
    }
  });
  Normalise(field);
  return field;
}

}  // namespace rivet::sim
