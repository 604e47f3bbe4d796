#include "core/sim/renderer.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/sim/brushing.h"
#include "core/sim/surface.h"
#include "core/util/angles.h"
#include "core/util/error.h"

namespace rivet::sim {
namespace {

constexpr int kRawMax = 4095;

// One projector's geometry, precomputed from its truth.
struct Projector {
  double e1[3], e2[3];  // DEVICE.md section 2
  double d[3];          // unit vector towards the projector
  double cos_beta, sin_beta;
  double a_centre, b_centre;  // (a, b) of the frame centre at z = 0
  double offset_a, offset_b;
  double period, half_width, half_extent, half_count;
  int count;
  double cos_theta, tan_theta, cot_theta;
  double az_x, az_y;  // azimuth direction in the image plane
  double power;

  Projector(const ProjectorTruth& truth, double centre_x, double centre_y) {
    const double theta = core::RadiansFromDegrees(truth.theta_deg),
                 phi = core::RadiansFromDegrees(truth.phi_deg);
    const double beta = core::RadiansFromDegrees(truth.beta_deg);
    e1[0] = std::cos(theta) * std::cos(phi);
    e1[1] = std::cos(theta) * std::sin(phi);
    e1[2] = -std::sin(theta);
    e2[0] = -std::sin(phi);
    e2[1] = std::cos(phi);
    e2[2] = 0.0;
    d[0] = std::sin(theta) * std::cos(phi);
    d[1] = std::sin(theta) * std::sin(phi);
    d[2] = std::cos(theta);
    cos_beta = std::cos(beta);
    sin_beta = std::sin(beta);
    a_centre = centre_x * e1[0] + centre_y * e1[1];
    b_centre = centre_x * e2[0] + centre_y * e2[1];
    offset_a = truth.offset_a_um;
    offset_b = truth.offset_b_um;
    period = truth.period_um;
    half_width = 0.5 * truth.line_width_um;
    count = truth.line_count;
    half_count = 0.5 * (truth.line_count - 1);
    half_extent = half_count * period + half_width;
    cos_theta = std::cos(theta);
    tan_theta = std::tan(theta);
    cot_theta = 1.0 / tan_theta;
    az_x = std::cos(phi);
    az_y = std::sin(phi);
    power = truth.power;
  }

  // Fraction of [t - w/2, t + w/2] inside [-half, half].
  static double BoxCoverage(double t, double footprint, double half) {
    const double lo = std::max(t - 0.5 * footprint, -half), hi = std::min(t + 0.5 * footprint, half);
    return std::clamp((hi - lo) / footprint, 0.0, 1.0);
  }

  double LineCoverage(double coordinate, double footprint) const {
    const double index = std::clamp(std::floor(coordinate / period + half_count + 0.5), 0.0, count - 1.0);
    return BoxCoverage(coordinate - (index - half_count) * period, footprint, half_width);
  }

  // Irradiance of the grid (0..1) on a surface point with local slope, over a square footprint.
  double Pattern(double x, double y, const SurfacePoint& point, double footprint) const {
    const double a = x * e1[0] + y * e1[1] + point.z_um * e1[2] - a_centre;
    const double b = x * e2[0] + y * e2[1] - b_centre;
    const double ar = cos_beta * a + sin_beta * b - offset_a;
    const double br = -sin_beta * a + cos_beta * b - offset_b;
    // Footprint in reticle coordinates: the box with the variance of the projected square.
    const double da_dx = e1[0] + e1[2] * point.dz_dx, da_dy = e1[1] + e1[2] * point.dz_dy;
    const double db_dx = e2[0], db_dy = e2[1];
    const double dar_dx = cos_beta * da_dx + sin_beta * db_dx, dar_dy = cos_beta * da_dy + sin_beta * db_dy;
    const double dbr_dx = -sin_beta * da_dx + cos_beta * db_dx, dbr_dy = -sin_beta * da_dy + cos_beta * db_dy;
    const double fa = footprint * std::sqrt(dar_dx * dar_dx + dar_dy * dar_dy);
    const double fb = footprint * std::sqrt(dbr_dx * dbr_dx + dbr_dy * dbr_dy);
    const double family_a = LineCoverage(ar, fa) * BoxCoverage(br, fb, half_extent);
    const double family_b = LineCoverage(br, fb) * BoxCoverage(ar, fa, half_extent);
    return family_a + family_b - family_a * family_b;
  }

  double Shading(const SurfacePoint& point) const {
    const double nz = 1.0 / std::sqrt(1.0 + point.dz_dx * point.dz_dx + point.dz_dy * point.dz_dy);
    const double cos_incidence = nz * (-point.dz_dx * d[0] - point.dz_dy * d[1] + d[2]);
    return std::max(0.0, cos_incidence) / cos_theta;
  }
};

// Distances along the unit ray (x, y) + r (dx, dy), r > 0, where it crosses a circle.
void CircleCrossings(double x, double y, double dx, double dy, double cx, double cy, double radius,
                     double* out, int& n) {
  const double fx = x - cx, fy = y - cy;
  const double half_b = fx * dx + fy * dy;
  const double c = fx * fx + fy * fy - radius * radius;
  const double disc = half_b * half_b - c;
  if (disc <= 0.0) return;
  const double root = std::sqrt(disc);
  for (const double r : {-half_b - root, -half_b + root}) {
    if (r > 0.0) out[n++] = r;
  }
}

class FrameRenderer {
 public:
  FrameRenderer(const Scene& scene, const RenderOptions& options)
      : scene_(scene),
        options_(options),
        surface_(scene),
        pitch_(scene.device.pixel_pitch_um),
        raw_pitch_(0.5 * scene.device.pixel_pitch_um),
        centre_x_(0.5 * scene.device.width_px * scene.device.pixel_pitch_um),
        centre_y_(0.5 * scene.device.height_px * scene.device.pixel_pitch_um),
        red_(scene.device.red, centre_x_, centre_y_),
        blue_(scene.device.blue, centre_x_, centre_y_) {
    const Appearance& look = scene.appearance;
    boundary_cos_ = std::cos(core::RadiansFromDegrees(look.boundary_angle_deg));
    boundary_sin_ = std::sin(core::RadiansFromDegrees(look.boundary_angle_deg));
    brush_cos_ = std::cos(core::RadiansFromDegrees(look.brushed_angle_deg));
    brush_sin_ = std::sin(core::RadiansFromDegrees(look.brushed_angle_deg));
    const double width = scene.device.width_px * pitch_, height = scene.device.height_px * pitch_;
    paint_texture_ = NoiseTexture(width, height, 50.0, scene.seed, 36);
    mark_texture_ = NoiseTexture(width, height, 30.0, scene.seed, 21);
    if (look.brushed_streak_length_um > 0.0) {
      brush_streaks_ = BrushStreakField(look, 2 * scene.device.height_px, 2 * scene.device.width_px,
                                        raw_pitch_, scene.seed);
    }
  }

  RenderedFrame Render() {
    const int raw_rows = 2 * scene_.device.height_px, raw_cols = 2 * scene_.device.width_px;
    cv::Mat1f red(raw_rows, raw_cols), blue(raw_rows, raw_cols);
    cv::parallel_for_(cv::Range(0, raw_rows), [&](const cv::Range& rows) {
      for (int i = rows.start; i < rows.end; ++i) {
        float* red_row = red.ptr<float>(i);
        float* blue_row = blue.ptr<float>(i);
        for (int j = 0; j < raw_cols; ++j) {
          double l_red = 0.0, l_blue = 0.0;
          Photosite(i, j, l_red, l_blue);
          red_row[j] = static_cast<float>(l_red);
          blue_row[j] = static_cast<float>(l_blue);
        }
      }
    });
    RenderedFrame frame;
    if (options_.keep_raw) {
      frame.irradiance_red = red.clone();
      frame.irradiance_blue = blue.clone();
    }
    const double sigma_raw = 2.0 * scene_.sensor.blur_sigma_px;
    if (sigma_raw > 0.05) {
      cv::GaussianBlur(red, red, cv::Size(0, 0), sigma_raw, sigma_raw, cv::BORDER_REFLECT);
      cv::GaussianBlur(blue, blue, cv::Size(0, 0), sigma_raw, sigma_raw, cv::BORDER_REFLECT);
    }
    cv::Mat raw = Sensor(red, blue);
    frame.colour = Bin(raw);
    if (options_.keep_raw) {
      frame.raw = raw;
    }
    return frame;
  }

 private:
  // Each sensor position sees the object point the lens's distortion maps onto it.
  void Photosite(int i, int j, double& l_red, double& l_blue) const {
    double x = (j + 0.5) * raw_pitch_, y = (i + 0.5) * raw_pitch_;
    surface_.ObjectOfImage(x, y);
    if (!surface_.NearEdge(x, y, 0.75 * raw_pitch_)) {
      Sample(x, y, raw_pitch_, i, j, l_red, l_blue);
      return;
    }
    const int n = options_.edge_supersampling;
    const double sub = raw_pitch_ / n;
    for (int sy = 0; sy < n; ++sy) {
      for (int sx = 0; sx < n; ++sx) {
        double r = 0.0, b = 0.0;
        double sample_x = j * raw_pitch_ + (sx + 0.5) * sub, sample_y = i * raw_pitch_ + (sy + 0.5) * sub;
        surface_.ObjectOfImage(sample_x, sample_y);
        Sample(sample_x, sample_y, sub, i, j, r, b);
        l_red += r;
        l_blue += b;
      }
    }
    l_red /= n * n;
    l_blue /= n * n;
  }

  void Sample(double x, double y, double footprint, int i, int j, double& l_red, double& l_blue) const {
    const SurfacePoint point = surface_.At(x, y);
    const double albedo = Albedo(x, y, point.region, i, j);
    const bool raw_finish = FinishAt(x, y, point.region) == Finish::kRaw;
    l_red = Irradiance(red_, x, y, point, footprint) * albedo * Glint(raw_finish, i, j, 1);
    l_blue = Irradiance(blue_, x, y, point, footprint) * albedo * Glint(raw_finish, i, j, 2);
  }

  double Irradiance(const Projector& projector, double x, double y, const SurfacePoint& point,
                    double footprint) const {
    const double lit = LitFraction(projector, x, y, point, footprint);
    if (lit <= 0.0) {
      return 0.0;
    }
    return lit * projector.power * projector.Pattern(x, y, point, footprint) * projector.Shading(point);
  }

  // The lit fraction of a footprint: a shadow's edge crosses photosites anywhere, so where the
  // centre and the four corners disagree the footprint is sampled 4 x 4 (sub-pixel shadow edges,
  // as for the grid lines).
  double LitFraction(const Projector& projector, double x, double y, const SurfacePoint& point,
                     double footprint) const {
    const bool centre = !Shadowed(projector, x, y, point);
    if (!may_be_shadowed_) return centre ? 1.0 : 0.0;
    const double h = 0.5 * footprint;
    bool differs = false;
    for (const auto& [dx, dy] : {std::pair{-h, -h}, std::pair{h, -h}, std::pair{-h, h}, std::pair{h, h}}) {
      if (!Shadowed(projector, x + dx, y + dy, surface_.At(x + dx, y + dy)) != centre) {
        differs = true;
        break;
      }
    }
    if (!differs) return centre ? 1.0 : 0.0;
    constexpr int kSub = 4;
    int lit = 0;
    for (int sy = 0; sy < kSub; ++sy) {
      for (int sx = 0; sx < kSub; ++sx) {
        const double px = x - h + (sx + 0.5) * footprint / kSub, py = y - h + (sy + 0.5) * footprint / kSub;
        lit += Shadowed(projector, px, py, surface_.At(px, py)) ? 0 : 1;
      }
    }
    return lit / static_cast<double>(kSub * kSub);
  }

  bool Shadowed(const Projector& projector, double x, double y, const SurfacePoint& point) const {
    const double top = surface_.caster_top_um();
    if (top <= 0.0 && point.height_rel_um >= 0.0) {
      may_be_shadowed_ = false;
      return false;
    }
    const double slope = surface_.max_skin_slope();
    const double reach = (std::max(top, 0.0) - std::min(point.height_rel_um, 0.0) + 5.0) *
                         projector.tan_theta / std::max(0.2, 1.0 - slope * projector.tan_theta);
    const double dx = projector.az_x, dy = projector.az_y;
    if (!surface_.MayBeShadowed(x, y, dx, dy, reach)) {
      may_be_shadowed_ = false;
      return false;
    }
    may_be_shadowed_ = true;
    // The ray's clearance f(r) = z(r) - r cot(theta) falls on every smooth piece, so only the
    // start of each piece beyond a discontinuity can rise above the point itself.
    double crossings[8];
    int n = 0;
    if (surface_.has_head()) {
      CircleCrossings(x, y, dx, dy, surface_.head_x_um(), surface_.head_y_um(), surface_.head_radius_um(),
                      crossings, n);
      CircleCrossings(x, y, dx, dy, surface_.head_x_um(), surface_.head_y_um(),
                      surface_.ring_outer_radius_um(), crossings, n);
    }
    if (!surface_.pillar_centres_um().empty()) {
      const auto& centres = surface_.pillar_centres_um();
      // The ray is shorter than the pillar pitch: only the pillars nearest its two ends matter.
      const int first = surface_.NearestPillar(x, y),
                last = surface_.NearestPillar(x + reach * dx, y + reach * dy);
      for (const int index : {first, last}) {
        if (index == last && last == first && n > 0) break;
        const auto& [cx, cy] = centres[static_cast<std::size_t>(index)];
        CircleCrossings(x, y, dx, dy, cx, cy, surface_.pillar_radius_um(), crossings, n);
      }
    }
    constexpr double kStep = 1e-3;  // just past the discontinuity, um
    for (int k = 0; k < n; ++k) {
      const double r = crossings[k] + kStep;
      if (r > reach) continue;
      if (surface_.Z(x + r * dx, y + r * dy) - r * projector.cot_theta > point.z_um + 1e-6) {
        return true;
      }
    }
    return false;
  }

  Finish FinishAt(double x, double y, Region region) const {
    const Appearance& look = scene_.appearance;
    if (region == Region::kHead) return look.head_finish;
    if (!look.boundary) return look.skin_finish;
    const bool far_side =
        (x - centre_x_) * boundary_cos_ + (y - centre_y_) * boundary_sin_ > look.boundary_offset_mm * 1000.0;
    if (!far_side) return look.skin_finish;
    return look.skin_finish == Finish::kPaint ? Finish::kRaw : Finish::kPaint;
  }

  double Albedo(double x, double y, Region region, int i, int j) const {
    const Appearance& look = scene_.appearance;
    if (region == Region::kRing) return look.ring_albedo;
    const Finish finish = FinishAt(x, y, region);
    double albedo = region == Region::kHead    ? look.head_albedo
                    : finish == Finish::kPaint ? look.paint_albedo
                                               : look.raw_albedo;
    if (region == Region::kHead && surface_.has_head()) {
      const double mark_r = 0.5 * scene_.rivet.impact_mark_diameter_mm * 1000.0;
      const double hx = x - surface_.head_x_um(), hy = y - surface_.head_y_um();
      if (hx * hx + hy * hy < mark_r * mark_r) {
        albedo *= 1.0 + 0.25 * mark_texture_(x, y);  // hammered, uneven
      }
    }
    if (finish == Finish::kRaw) {
      // Log-normal speckle per micro-facet (one photosite) and brushing streaks across the frame.
      const double g = (HashUnit(i, j, scene_.seed, 31) + HashUnit(i, j, scene_.seed, 32) +
                        HashUnit(i, j, scene_.seed, 33) + HashUnit(i, j, scene_.seed, 34) - 2.0) *
                       std::sqrt(3.0);
      albedo *= std::exp(look.raw_speckle_sigma * g - 0.5 * look.raw_speckle_sigma * look.raw_speckle_sigma);
      albedo *= 1.0 + look.brushed_contrast * Brushing(x, y, i, j);
    } else {
      albedo *= 1.0 + 0.02 * paint_texture_(x, y);
    }
    return std::max(0.0, albedo);
  }

  // The brushing texture at photosite (i, j), centred on 0.
  double Brushing(double x, double y, int i, int j) const {
    if (!brush_streaks_.empty()) return brush_streaks_(i, j);        // unit standard deviation
    const double across = (-brush_sin_ * x + brush_cos_ * y) / 4.0;  // streaks ~4 um apart
    return ValueNoise1(across, scene_.seed, 35);
  }

  double Glint(bool raw_finish, int i, int j, std::uint64_t projector_salt) const {
    if (!raw_finish) return 1.0;
    return HashUnit(i, j, scene_.seed, 40 + projector_salt) < scene_.appearance.glitter_density
               ? scene_.appearance.glitter_gain
               : 1.0;
  }

  // Sensor dust as a transmission map; empty when the scene has no dust.
  cv::Mat1f DustTransmission(int rows, int cols) const {
    if (scene_.appearance.dust_count == 0) return {};
    cv::Mat1f transmission(rows, cols, 1.0f);
    const Appearance& look = scene_.appearance;
    std::mt19937_64 rng(scene_.seed * 7919 + 5);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    for (int k = 0; k < look.dust_count; ++k) {
      const double cx = u01(rng) * cols, cy = u01(rng) * rows;
      const double radius = 2.0 * look.dust_radius_px * (0.5 + u01(rng));  // raw pixels
      const double depth = look.dust_attenuation * (0.6 + 0.4 * u01(rng));
      const double sigma = 0.6 * radius;
      const int x0 = std::max(0, static_cast<int>(cx - 3 * sigma)),
                x1 = std::min(cols, static_cast<int>(cx + 3 * sigma) + 1);
      const int y0 = std::max(0, static_cast<int>(cy - 3 * sigma)),
                y1 = std::min(rows, static_cast<int>(cy + 3 * sigma) + 1);
      for (int y = y0; y < y1; ++y) {
        float* row = transmission.ptr<float>(y);
        for (int x = x0; x < x1; ++x) {
          const double r2 = (x + 0.5 - cx) * (x + 0.5 - cx) + (y + 0.5 - cy) * (y + 0.5 - cy);
          row[x] *= static_cast<float>(1.0 - depth * std::exp(-0.5 * r2 / (sigma * sigma)));
        }
      }
    }
    return transmission;
  }

  // Irradiance -> 12-bit raw counts through the colour filter array, crosstalk, dust and noise.
  cv::Mat Sensor(const cv::Mat1f& red, const cv::Mat1f& blue) const {
    const int rows = red.rows, cols = red.cols;
    const SensorModel& sensor = scene_.sensor;
    const cv::Mat1f dust = DustTransmission(rows, cols);
    cv::Mat raw(rows, cols, CV_16UC1);
    const DeviceTruth& device = scene_.device;
    const double gain_e = sensor.full_well_e / kRawMax;  // electrons per count
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
      cv::Mat1f noise(1, cols);
      for (int i = range.start; i < range.end; ++i) {
        // One generator per row: the draws do not depend on how rows are split across threads.
        cv::RNG rng(scene_.seed * 104729 + 17 + static_cast<std::uint64_t>(i) * 7919);
        rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
        const float* r = red.ptr<float>(i);
        const float* b = blue.ptr<float>(i);
        const float* t = dust.empty() ? nullptr : dust.ptr<float>(i);
        const float* z = noise.ptr<float>(0);
        auto* out = raw.ptr<std::uint16_t>(i);
        for (int j = 0; j < cols; ++j) {
          const int channel = (i % 2 == 0) ? (j % 2 == 0 ? 0 : 1) : (j % 2 == 0 ? 1 : 2);  // RGGB
          const double signal =
              (sensor.exposure * (device.red_led_rgb[channel] * r[j] + device.blue_led_rgb[channel] * b[j]) +
               sensor.ambient) *
              (t != nullptr ? t[j] : 1.0f) * kRawMax;
          const double shot_var = sensor.full_well_e > 0.0 ? std::max(signal, 0.0) / gain_e : 0.0;
          const double sigma = std::sqrt(shot_var + sensor.read_noise_dn * sensor.read_noise_dn);
          const double counts = std::round(signal + sigma * z[j]);
          out[j] = static_cast<std::uint16_t>(std::clamp(counts, 0.0, static_cast<double>(kRawMax)));
        }
      }
    });
    return raw;
  }

  cv::Mat Bin(const cv::Mat& raw) const {
    const int rows = raw.rows / 2, cols = raw.cols / 2;
    const bool sixteen = scene_.sensor.colour_bits == 16;
    const double scale = (sixteen ? 65535.0 : 255.0) / kRawMax;
    cv::Mat colour(rows, cols, sixteen ? CV_16UC3 : CV_8UC3);
    cv::parallel_for_(cv::Range(0, rows), [&](const cv::Range& range) {
      for (int v = range.start; v < range.end; ++v) {
        const auto* top = raw.ptr<std::uint16_t>(2 * v);
        const auto* bottom = raw.ptr<std::uint16_t>(2 * v + 1);
        for (int u = 0; u < cols; ++u) {
          const double r = top[2 * u], g = 0.5 * (top[2 * u + 1] + bottom[2 * u]), b = bottom[2 * u + 1];
          const double bgr[3] = {b * scale, g * scale, r * scale};
          for (int c = 0; c < 3; ++c) {
            if (sixteen) {
              colour.ptr<cv::Vec3w>(v)[u][c] = static_cast<std::uint16_t>(std::lround(bgr[c]));
            } else {
              colour.ptr<cv::Vec3b>(v)[u][c] = static_cast<std::uint8_t>(std::lround(bgr[c]));
            }
          }
        }
      }
    });
    return colour;
  }

  const Scene& scene_;
  RenderOptions options_;
  SurfaceModel surface_;
  double pitch_, raw_pitch_, centre_x_, centre_y_;
  Projector red_, blue_;
  NoiseTexture paint_texture_, mark_texture_;
  cv::Mat1f brush_streaks_;  // the streak model's field per photosite; empty: value noise
  // Whether the last Shadowed() call's ray could reach a caster (per thread: set and read in
  // the same LitFraction call).
  static thread_local bool may_be_shadowed_;
  double boundary_cos_ = 1.0, boundary_sin_ = 0.0, brush_cos_ = 1.0, brush_sin_ = 0.0;
};

thread_local bool FrameRenderer::may_be_shadowed_ = false;

}  // namespace

std::string RenderOptions::Check() const {
  if (edge_supersampling < 1 || edge_supersampling > 16) {
    return "edge_supersampling must be between 1 and 16";
  }
  return {};
}

RenderedFrame Render(const Scene& scene, const RenderOptions& options) {
  if (const std::string problem = scene.Check(); !problem.empty()) {
    throw core::InvalidInputError("scene '" + scene.name + "': " + problem);
  }
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw core::InvalidInputError("render options: " + problem);
  }
  return FrameRenderer(scene, options).Render();
}

}  // namespace rivet::sim
