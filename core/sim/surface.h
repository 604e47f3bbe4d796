#pragma once
// The height field of a scene, evaluated at object points (x, y) in micrometres: the skin
// (plane or cylinder), the planar rivet head with its dome and impact mark, the countersink
// ring, or the pillars of a calibration target. It is both what the renderer lights and the
// ground truth the measurement is judged against.
//
// The rivet head is a plane (plus dome) laid tangent to the skin at the head centre and offset
// by height_um; on a curved skin its height relative to the skin therefore grows towards the
// rim, exactly as a planar head on a fuselage does.
#include <cstdint>
#include <vector>

#include "core/sim/scene.h"

namespace rivet::sim {

// Smooth value noise in [-1, 1] precomputed on a lattice of `cell_um` over a rectangle, for
// textures evaluated at every photosite (far cheaper than hashing four corners each time).
class NoiseTexture {
 public:
  NoiseTexture() = default;
  NoiseTexture(double width_um, double height_um, double cell_um, std::uint64_t seed, std::uint64_t salt);
  double operator()(double x_um, double y_um) const;

 private:
  std::vector<float> values_;
  int cols_ = 0, rows_ = 0;
  double inv_cell_ = 1.0;
};

enum class Region : std::uint8_t { kSkin = 0, kRing = 1, kHead = 2, kPillar = 3 };

struct SurfacePoint {
  double z_um = 0.0;           // absolute height towards the camera
  double height_rel_um = 0.0;  // relative to the skin surface continued under features
  double dz_dx = 0.0;          // local slope of the smooth part (no roughness)
  double dz_dy = 0.0;
  Region region = Region::kSkin;
};

class SurfaceModel {
 public:
  explicit SurfaceModel(const Scene& scene);

  SurfacePoint At(double x_um, double y_um) const;
  double Z(double x_um, double y_um) const { return At(x_um, y_um).z_um; }
  double SkinZ(double x_um, double y_um) const;

  // Highest relative height of anything that can cast a shadow (>= 0).
  double caster_top_um() const { return caster_top_um_; }
  // Largest skin slope anywhere in the frame (for shadow search bounds).
  double max_skin_slope() const { return max_skin_slope_; }
  // True when the segment from (x, y) of `length_um` along unit (dx, dy) comes within reach of
  // a shadow caster (head and ring, or a pillar).
  bool MayBeShadowed(double x_um, double y_um, double dx, double dy, double length_um) const;
  // True within `margin_um` of a height discontinuity (head rim, ring edge, pillar edge).
  bool NearEdge(double x_um, double y_um, double margin_um) const;
  // The lens's radial distortion (DeviceTruth::distortion_corner_pct) between object and image
  // positions, both in object micrometres from the frame's origin: where an object point is
  // seen, and (by fixed-point iteration) which object point a sensor position sees.
  void ImageOfObject(double& x_um, double& y_um) const;
  void ObjectOfImage(double& x_um, double& y_um) const;

  // Head geometry in object micrometres (valid when the scene has a rivet).
  bool has_head() const { return has_head_; }
  double head_x_um() const { return head_x_; }
  double head_y_um() const { return head_y_; }
  double head_radius_um() const { return head_radius_; }
  double ring_outer_radius_um() const { return ring_outer_; }
  // Pillar centres in object micrometres (calibration target), row-major.
  const std::vector<std::pair<double, double>>& pillar_centres_um() const { return pillar_centres_; }
  double pillar_radius_um() const { return pillar_radius_; }
  // Index into pillar_centres_um() of the pillar nearest (x, y); -1 without pillars.
  int NearestPillar(double x_um, double y_um) const;

 private:
  double Roughness(double x_um, double y_um) const;
  // Object point in pillar-lattice units: (col, row) of the nearest pillar is the rounding.
  void TargetCoordinates(double x_um, double y_um, double& tu, double& tv) const;
  // Offset (target axes, um) from the nearest pillar of the lattice; false off the lattice.
  bool PillarOffset(double x_um, double y_um, double& du_um, double& dv_um) const;
  NoiseTexture rough_coarse_, rough_fine_;
  void SkinAt(double x_um, double y_um, double& z, double& dzdx, double& dzdy) const;

  Scene scene_;
  double centre_x_ = 0.0, centre_y_ = 0.0;  // frame centre
  double distortion_per_um2_ = 0.0;         // k of r_image = r_object (1 + k r_object^2 + k2 r_object^4)
  double distortion_k2_per_um4_ = 0.0;
  double axis_x_ = 0.0, axis_y_ = 0.0;  // the lens's axis (the frame centre unless offset)
  double DistortionScale(double dx, double dy) const;
  double skin_slope_x_ = 0.0, skin_slope_y_ = 0.0;
  double axis_cos_ = 1.0, axis_sin_ = 0.0;
  bool cylinder_ = false;
  double radius_um_ = 0.0;
  // head
  bool has_head_ = false;
  double head_x_ = 0.0, head_y_ = 0.0, head_radius_ = 0.0, ring_outer_ = 0.0;
  double head_z0_ = 0.0, head_gx_ = 0.0, head_gy_ = 0.0;  // head plane: z0 + gx dx + gy dy
  double dome_um_ = 0.0;
  double mark_radius_ = 0.0, roughness_um_ = 0.0;
  // pillars
  std::vector<std::pair<double, double>> pillar_centres_;
  double pillar_radius_ = 0.0, pillar_height_ = 0.0;
  double target_cos_ = 1.0, target_sin_ = 0.0, target_x_ = 0.0, target_y_ = 0.0;
  double caster_top_um_ = 0.0;
  double max_skin_slope_ = 0.0;
};

// Deterministic hashing for procedural textures: a value in [0, 1) for integer coordinates.
double HashUnit(std::int64_t i, std::int64_t j, std::uint64_t seed, std::uint64_t salt);
// Smooth value noise in [-1, 1] with unit cell size.
double ValueNoise2(double x, double y, std::uint64_t seed, std::uint64_t salt);
double ValueNoise1(double x, std::uint64_t seed, std::uint64_t salt);

}  // namespace rivet::sim
