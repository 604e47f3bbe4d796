#include "core/sim/surface.h"
#include "core/util/angles.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace rivet::sim {
namespace {

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

double Smooth(double t) { return t * t * (3.0 - 2.0 * t); }

}  // namespace

double HashUnit(std::int64_t i, std::int64_t j, std::uint64_t seed, std::uint64_t salt) {
  const std::uint64_t h =
      SplitMix(SplitMix(SplitMix(static_cast<std::uint64_t>(i) ^ (seed * 0x632BE59BD9B4E019ull)) ^
                        static_cast<std::uint64_t>(j)) ^
               salt);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double ValueNoise2(double x, double y, std::uint64_t seed, std::uint64_t salt) {
  const double fx = std::floor(x), fy = std::floor(y);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = Smooth(x - fx), ty = Smooth(y - fy);
  const double v00 = HashUnit(ix, iy, seed, salt), v10 = HashUnit(ix + 1, iy, seed, salt);
  const double v01 = HashUnit(ix, iy + 1, seed, salt), v11 = HashUnit(ix + 1, iy + 1, seed, salt);
  const double v = (v00 * (1 - tx) + v10 * tx) * (1 - ty) + (v01 * (1 - tx) + v11 * tx) * ty;
  return 2.0 * v - 1.0;
}

double ValueNoise1(double x, std::uint64_t seed, std::uint64_t salt) {
  const double fx = std::floor(x);
  const auto ix = static_cast<std::int64_t>(fx);
  const double t = Smooth(x - fx);
  return 2.0 * (HashUnit(ix, 0, seed, salt) * (1 - t) + HashUnit(ix + 1, 0, seed, salt) * t) - 1.0;
}

NoiseTexture::NoiseTexture(double width_um, double height_um, double cell_um, std::uint64_t seed,
                           std::uint64_t salt)
    : cols_(static_cast<int>(std::ceil(width_um / cell_um)) + 2),
      rows_(static_cast<int>(std::ceil(height_um / cell_um)) + 2),
      inv_cell_(1.0 / cell_um) {
  values_.resize(static_cast<std::size_t>(cols_) * rows_);
  for (int r = 0; r < rows_; ++r) {
    for (int c = 0; c < cols_; ++c) {
      values_[static_cast<std::size_t>(r) * cols_ + c] =
          static_cast<float>(2.0 * HashUnit(c, r, seed, salt) - 1.0);
    }
  }
}

double NoiseTexture::operator()(double x_um, double y_um) const {
  const double gx = std::clamp(x_um * inv_cell_, 0.0, cols_ - 1.001),
               gy = std::clamp(y_um * inv_cell_, 0.0, rows_ - 1.001);
  const int ix = static_cast<int>(gx), iy = static_cast<int>(gy);
  const double tx = Smooth(gx - ix), ty = Smooth(gy - iy);
  const float* top = &values_[static_cast<std::size_t>(iy) * cols_ + ix];
  const float* bottom = top + cols_;
  return (top[0] * (1 - tx) + top[1] * tx) * (1 - ty) + (bottom[0] * (1 - tx) + bottom[1] * tx) * ty;
}

double SurfaceModel::DistortionScale(double dx, double dy) const {
  const double r2 = dx * dx + dy * dy;
  return 1.0 + distortion_per_um2_ * r2 + distortion_k2_per_um4_ * r2 * r2;
}

void SurfaceModel::ImageOfObject(double& x_um, double& y_um) const {
  if (distortion_per_um2_ == 0.0 && distortion_k2_per_um4_ == 0.0) return;
  const double dx = x_um - axis_x_, dy = y_um - axis_y_;
  const double scale = DistortionScale(dx, dy);
  x_um = axis_x_ + dx * scale;
  y_um = axis_y_ + dy * scale;
}

void SurfaceModel::ObjectOfImage(double& x_um, double& y_um) const {
  if (distortion_per_um2_ == 0.0 && distortion_k2_per_um4_ == 0.0) return;
  const double ix = x_um - axis_x_, iy = y_um - axis_y_;
  double dx = ix, dy = iy;
  // r_o = r_i / scale(r_o): four iterations leave an error of order (k r^2)^5 r.
  for (int iteration = 0; iteration < 4; ++iteration) {
    const double scale = DistortionScale(dx, dy);
    dx = ix / scale;
    dy = iy / scale;
  }
  x_um = axis_x_ + dx;
  y_um = axis_y_ + dy;
}

SurfaceModel::SurfaceModel(const Scene& scene) : scene_(scene) {
  const DeviceTruth& device = scene.device;
  const double p = device.pixel_pitch_um;
  centre_x_ = 0.5 * device.width_px * p;
  centre_y_ = 0.5 * device.height_px * p;
  const double corner_um2 = centre_x_ * centre_x_ + centre_y_ * centre_y_;
  distortion_per_um2_ = 0.01 * device.distortion_corner_pct / corner_um2;
  distortion_k2_per_um4_ = 0.01 * device.distortion_k2_corner_pct / (corner_um2 * corner_um2);
  axis_x_ = centre_x_ + device.distortion_centre_u_px * p;
  axis_y_ = centre_y_ + device.distortion_centre_v_px * p;
  const double tilt = std::tan(core::RadiansFromDegrees(scene.skin.tilt_deg));
  skin_slope_x_ = tilt * std::cos(core::RadiansFromDegrees(scene.skin.tilt_azimuth_deg));
  skin_slope_y_ = tilt * std::sin(core::RadiansFromDegrees(scene.skin.tilt_azimuth_deg));
  cylinder_ = scene.skin.shape == SkinSurface::Shape::kCylinder;
  radius_um_ = scene.skin.cylinder_radius_mm * 1000.0;
  axis_cos_ = std::cos(core::RadiansFromDegrees(scene.skin.cylinder_axis_deg));
  axis_sin_ = std::sin(core::RadiansFromDegrees(scene.skin.cylinder_axis_deg));
  const double half_diagonal = 0.5 * std::hypot(device.width_px * p, device.height_px * p);
  max_skin_slope_ =
      tilt +
      (cylinder_ ? half_diagonal / std::sqrt(radius_um_ * radius_um_ - half_diagonal * half_diagonal) : 0.0);

  const RivetHead& rivet = scene.rivet;
  has_head_ = rivet.present;
  if (has_head_) {
    head_x_ = centre_x_ + rivet.centre_u_mm * 1000.0;
    head_y_ = centre_y_ + rivet.centre_v_mm * 1000.0;
    head_radius_ = 0.5 * rivet.diameter_mm * 1000.0;
    ring_outer_ = head_radius_ + rivet.ring_width_um;
    double skin_z = 0, skin_gx = 0, skin_gy = 0;
    SkinAt(head_x_, head_y_, skin_z, skin_gx, skin_gy);
    const double head_tilt = std::tan(core::RadiansFromDegrees(rivet.tilt_deg));
    head_z0_ = skin_z + rivet.height_um;
    head_gx_ = skin_gx + head_tilt * std::cos(core::RadiansFromDegrees(rivet.tilt_azimuth_deg));
    head_gy_ = skin_gy + head_tilt * std::sin(core::RadiansFromDegrees(rivet.tilt_azimuth_deg));
    dome_um_ = rivet.dome_um;
    mark_radius_ = 0.5 * rivet.impact_mark_diameter_mm * 1000.0;
    roughness_um_ = rivet.impact_roughness_um;
    if (roughness_um_ > 0.0 && mark_radius_ > 0.0) {
      const double width = device.width_px * p, height = device.height_px * p;
      rough_coarse_ = NoiseTexture(width, height, 60.0, scene.seed, 11);
      rough_fine_ = NoiseTexture(width, height, 25.0, scene.seed, 12);
    }
    const double rim_rise = head_tilt * head_radius_ + std::max(0.0, dome_um_);
    caster_top_um_ = std::max(0.0, rivet.height_um + rim_rise + 3.0 * roughness_um_ + 20.0);
  }
  const PillarTarget& target = scene.pillars;
  if (target.present) {
    pillar_radius_ = 0.5 * target.diameter_um;
    pillar_height_ = target.height_um;
    target_x_ = centre_x_ + target.offset_u_um;
    target_y_ = centre_y_ + target.offset_v_um;
    target_cos_ = std::cos(core::RadiansFromDegrees(target.rotation_deg));
    target_sin_ = std::sin(core::RadiansFromDegrees(target.rotation_deg));
    std::mt19937_64 target_errors(target.serial);
    std::normal_distribution<double> unit_normal;
    for (int row = 0; row < target.rows; ++row) {
      for (int col = 0; col < target.cols; ++col) {
        double tu = (col - 0.5 * (target.cols - 1)) * target.pitch_um;
        double tv = (row - 0.5 * (target.rows - 1)) * target.pitch_um;
        if (target.position_error_um > 0.0) {
          tu += target.position_error_um * unit_normal(target_errors);
          tv += target.position_error_um * unit_normal(target_errors);
        }
        pillar_centres_.emplace_back(target_x_ + target_cos_ * tu - target_sin_ * tv,
                                     target_y_ + target_sin_ * tu + target_cos_ * tv);
      }
    }
    caster_top_um_ = std::max(caster_top_um_, pillar_height_);
  }
}

void SurfaceModel::SkinAt(double x, double y, double& z, double& dzdx, double& dzdy) const {
  const double dx = x - centre_x_, dy = y - centre_y_;
  z = scene_.skin.standoff_um + skin_slope_x_ * dx + skin_slope_y_ * dy;
  dzdx = skin_slope_x_;
  dzdy = skin_slope_y_;
  if (cylinder_) {
    // Distance across the axis; the surface falls away from the camera as sqrt(R^2 - d^2) - R.
    const double d = -axis_sin_ * dx + axis_cos_ * dy;
    const double root = std::sqrt(radius_um_ * radius_um_ - d * d);
    z += root - radius_um_;
    const double dz_dd = -d / root;
    dzdx += dz_dd * -axis_sin_;
    dzdy += dz_dd * axis_cos_;
  }
}

double SurfaceModel::SkinZ(double x, double y) const {
  double z = 0, gx = 0, gy = 0;
  SkinAt(x, y, z, gx, gy);
  return z;
}

double SurfaceModel::Roughness(double x, double y) const {
  // Two octaves of value noise at 60 and 25 um: a hammered, not a polished, surface.
  return roughness_um_ * (0.8 * rough_coarse_(x, y) + 0.45 * rough_fine_(x, y));
}

SurfacePoint SurfaceModel::At(double x, double y) const {
  SurfacePoint point;
  SkinAt(x, y, point.z_um, point.dz_dx, point.dz_dy);
  if (has_head_) {
    const double dx = x - head_x_, dy = y - head_y_;
    const double rho2 = dx * dx + dy * dy;
    if (rho2 < ring_outer_ * ring_outer_) {
      if (rho2 < head_radius_ * head_radius_) {
        const double skin_z = point.z_um;
        double z = head_z0_ + head_gx_ * dx + head_gy_ * dy +
                   dome_um_ * (1.0 - rho2 / (head_radius_ * head_radius_));
        if (rho2 < mark_radius_ * mark_radius_ && roughness_um_ > 0.0) {
          z += Roughness(x, y);
        }
        const double dome_slope = -2.0 * dome_um_ / (head_radius_ * head_radius_);
        point.z_um = z;
        point.height_rel_um = z - skin_z;
        point.dz_dx = head_gx_ + dome_slope * dx;
        point.dz_dy = head_gy_ + dome_slope * dy;
        point.region = Region::kHead;
      } else {
        point.z_um -= scene_.rivet.ring_depth_um;
        point.height_rel_um = -scene_.rivet.ring_depth_um;
        point.region = Region::kRing;
      }
      return point;
    }
  }
  if (!pillar_centres_.empty()) {
    double du = 0.0, dv = 0.0;
    if (PillarOffset(x, y, du, dv)) {
      if (du * du + dv * dv < pillar_radius_ * pillar_radius_) {
        point.z_um += pillar_height_;
        point.height_rel_um = pillar_height_;
        point.region = Region::kPillar;
      }
    }
  }
  return point;
}

bool SurfaceModel::MayBeShadowed(double x, double y, double dx, double dy, double length) const {
  const auto segment_near = [&](double cx, double cy, double reach) {
    const double t = std::clamp((cx - x) * dx + (cy - y) * dy, 0.0, length);
    const double ex = x + t * dx - cx, ey = y + t * dy - cy;
    return ex * ex + ey * ey <= reach * reach;
  };
  if (has_head_ && segment_near(head_x_, head_y_, ring_outer_ + 1.0)) {
    return true;
  }
  if (!pillar_centres_.empty()) {
    // The ray is shorter than the pillar pitch: only the pillars nearest its two ends matter.
    for (const double along : {0.0, length}) {
      const auto& [cx, cy] =
          pillar_centres_[static_cast<std::size_t>(NearestPillar(x + along * dx, y + along * dy))];
      if (segment_near(cx, cy, pillar_radius_ + 1.0)) {
        return true;
      }
    }
  }
  return false;
}

bool SurfaceModel::PillarOffset(double x, double y, double& du, double& dv) const {
  double tu = 0.0, tv = 0.0;
  TargetCoordinates(x, y, tu, tv);
  const double col = std::floor(tu + 0.5), row = std::floor(tv + 0.5);
  if (col < 0 || col >= scene_.pillars.cols || row < 0 || row >= scene_.pillars.rows) return false;
  // From the pillar's own centre (off the lattice by the target's position errors), in the
  // target's axes.
  const auto [cx, cy] = pillar_centres_[static_cast<std::size_t>(row * scene_.pillars.cols + col)];
  du = target_cos_ * (x - cx) + target_sin_ * (y - cy);
  dv = -target_sin_ * (x - cx) + target_cos_ * (y - cy);
  return true;
}

void SurfaceModel::TargetCoordinates(double x, double y, double& tu, double& tv) const {
  const double pitch = scene_.pillars.pitch_um;
  const double dx = x - target_x_, dy = y - target_y_;
  tu = (target_cos_ * dx + target_sin_ * dy) / pitch + 0.5 * (scene_.pillars.cols - 1);
  tv = (-target_sin_ * dx + target_cos_ * dy) / pitch + 0.5 * (scene_.pillars.rows - 1);
}

int SurfaceModel::NearestPillar(double x, double y) const {
  if (pillar_centres_.empty()) return -1;
  double tu = 0.0, tv = 0.0;
  TargetCoordinates(x, y, tu, tv);
  const int col = std::clamp(static_cast<int>(std::floor(tu + 0.5)), 0, scene_.pillars.cols - 1);
  const int row = std::clamp(static_cast<int>(std::floor(tv + 0.5)), 0, scene_.pillars.rows - 1);
  return row * scene_.pillars.cols + col;
}

bool SurfaceModel::NearEdge(double x, double y, double margin) const {
  if (has_head_) {
    const double rho = std::sqrt((x - head_x_) * (x - head_x_) + (y - head_y_) * (y - head_y_));
    if (std::abs(rho - head_radius_) < margin || std::abs(rho - ring_outer_) < margin) {
      return true;
    }
  }
  double du = 0.0, dv = 0.0;
  if (!pillar_centres_.empty() && PillarOffset(x, y, du, dv)) {
    return std::abs(std::sqrt(du * du + dv * dv) - pillar_radius_) < margin;
  }
  return false;
}

}  // namespace rivet::sim
