#pragma once
// The simulated measuring head: a scene description and its JSON form.
//
// A Scene says everything the renderer needs to produce one acquisition of DEVICE.md:
//   - the device truth (pixel pitch, frame size, both projectors' angles, grids and optics,
//     the camera's colour response to each LED);
//   - the surface: the skin (plane with tilt and stand-off, or a fuselage cylinder), an
//     optional rivet head (offset, tilt, dome, countersink ring, impact mark) or a pillar
//     calibration target;
//   - appearance (paint / raw aluminium with a boundary, glitter, brushed texture, dust) and the
//     sensor (blur, shot and read noise, bit depth, exposure).
// Every field has the DEVICE.md default; JSON documents name only what differs. Unknown JSON
// keys are refused, so a misspelt field cannot silently fall back to its default. The format is
// documented field by field in docs/scene-format.md.
//
// Frames, as DEVICE.md section 2: x = u p, y = v p in micrometres on the object, z towards the
// camera. Positions of the rivet and target are given relative to the frame centre.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace rivet::sim {

struct ProjectorTruth {
  double theta_deg = 45.0;  // zenith angle of the beam
  double phi_deg = 0.0;     // azimuth, in the image plane from +u towards +v
  double beta_deg = 0.0;    // rotation of the reticle inside the projector
  // Line spacing and width on the plane perpendicular to the beam (reticle x magnification).
  double period_um = 189.39;
  double line_width_um = 94.70;
  int line_count = 53;  // lines per family
  // Position of the reticle centre in the projector plane, relative to the ray through the
  // frame centre at z = 0 (a along e1, b along e2 of DEVICE.md section 2).
  double offset_a_um = 0.0;
  double offset_b_um = 0.0;
  // Irradiance of the bright lines relative to a nominal LED.
  double power = 1.0;
  std::string Check(const std::string& name) const;
};

struct DeviceTruth {
  std::string device_id = "SIM-0001";
  double pixel_pitch_um = 9.857;  // colour pixel, object side
  int width_px = 2048;            // colour frame; the raw Bayer frame is twice each
  int height_px = 1500;
  ProjectorTruth red;
  ProjectorTruth blue;
  // Camera response (R, G, B channel) to each LED: the crosstalk of DEVICE.md section 6.
  double red_led_rgb[3] = {1.0, 0.04, 0.02};
  double blue_led_rgb[3] = {0.03, 0.06, 1.0};
  // Radial lens distortion about the frame centre: the image of an object point at the frame's
  // corner lies this percentage of its radius further out (+, pincushion) or in (-, barrel),
  // r_image = r_object (1 + k r_object^2). Bi-telecentric lenses: 0.02-0.1 % (issue 22).
  double distortion_corner_pct = 0.0;
  // What a real lens adds to that model (the core's model has neither): its axis off the frame
  // centre by this many colour pixels, and a fifth-order term, r_image = r_object (1 + k r^2 +
  // k2 r^4), given as its share at the corner in per cent.
  double distortion_centre_u_px = 0.0;
  double distortion_centre_v_px = 0.0;
  double distortion_k2_corner_pct = 0.0;
  DeviceTruth();
  std::string Check() const;
};

struct SkinSurface {
  enum class Shape { kPlane, kCylinder };
  Shape shape = Shape::kPlane;
  double standoff_um = 0.0;            // skin height z at the frame centre (depth of field +-1 mm)
  double tilt_deg = 0.0;               // plane tilt against the device
  double tilt_azimuth_deg = 0.0;       // direction of steepest ascent, from +u towards +v
  double cylinder_radius_mm = 1000.0;  // fuselage radius (convex towards the camera)
  double cylinder_axis_deg = 0.0;      // cylinder axis direction in the image plane
};

struct RivetHead {
  bool present = true;
  double centre_u_mm = 0.0;  // head centre relative to the frame centre, along +u
  double centre_v_mm = 0.0;  // and along +v
  double diameter_mm = 6.0;
  double height_um = 0.0;  // head height at its centre, relative to the skin surface
  double tilt_deg = 0.0;   // head plane tilt relative to the skin
  double tilt_azimuth_deg = 0.0;
  double dome_um = 0.0;                  // extra height at the centre, zero at the rim (paraboloid)
  double ring_width_um = 100.0;          // dark countersink gap around the head
  double ring_depth_um = 40.0;           // depth of that gap below the skin
  double impact_mark_diameter_mm = 1.5;  // rough impact mark at the head centre; 0 = none
  double impact_roughness_um = 1.0;      // RMS height roughness of the mark
};

struct PillarTarget {
  bool present = false;
  int rows = 4;
  int cols = 6;
  double pitch_um = 3000.0;
  double height_um = 300.0;
  double diameter_um = 400.0;
  double offset_u_um = 0.0;  // target centre relative to the frame centre
  double offset_v_um = 0.0;
  double rotation_deg = 0.0;  // in-plane rotation
  // A machined target's pillars are not exactly on the lattice: each pillar's centre is off by a
  // normal draw of this RMS per axis, the same for every placement of one target (`serial`).
  double position_error_um = 0.0;
  std::uint64_t serial = 1;
};

enum class Finish { kPaint, kRaw };

struct Appearance {
  Finish skin_finish = Finish::kPaint;
  // A straight boundary across the frame beyond which the skin has the other finish:
  // points with (u - uc) cos(a) + (v - vc) sin(a) > offset are on the far side.
  bool boundary = false;
  double boundary_angle_deg = 90.0;
  double boundary_offset_mm = 2.0;
  Finish head_finish = Finish::kRaw;
  double paint_albedo = 0.80;
  double raw_albedo = 0.70;
  double head_albedo = 0.75;
  double ring_albedo = 0.12;
  // Raw aluminium: multiplicative speckle (log-normal sigma), glitter and brushed texture.
  double raw_speckle_sigma = 0.25;
  double glitter_density = 0.004;  // fraction of raw-surface micro-facets that glint
  double glitter_gain = 6.0;       // brightness of a glint relative to a diffuse point
  // Brushing. With brushed_streak_length_um = 0, value noise across the brushing direction with
  // streaks ~4 um apart (below the optics' resolution) and brushed_contrast its amplitude; with
  // a length, the streak model of core/sim/brushing.h (streaks of that mean length and width,
  // brushed_contrast their relative standard deviation).
  double brushed_contrast = 0.2;
  double brushed_angle_deg = 20.0;        // direction the streaks run in, from +u towards +v
  double brushed_streak_length_um = 0.0;  // mean streak length; 0: the value-noise model
  double brushed_streak_width_um = 30.0;  // full width at half maximum of a streak's cross-profile
  double brushed_streak_coverage = 4.0;   // streaks over a point on average
  // Dust on the sensor: small dark blobs fixed in the image.
  int dust_count = 0;
  double dust_radius_px = 6.0;    // mean radius in colour pixels
  double dust_attenuation = 0.5;  // fraction of light a blob removes at its centre
};

struct SensorModel {
  double blur_sigma_px = 0.6;    // optical blur, Gaussian sigma in colour pixels
  double exposure = 0.80;        // bright line on albedo 1 as a fraction of full scale
  double ambient = 0.01;         // stray light, fraction of full scale
  double full_well_e = 10500.0;  // shot noise: electrons at full scale
  double read_noise_dn = 2.0;    // read noise, 12-bit counts
  int colour_bits = 8;           // colour frame output: 8 or 16 bits per channel
};

struct Scene {
  std::string name = "custom";
  std::uint64_t seed = 1;
  DeviceTruth device;
  SkinSurface skin;
  RivetHead rivet;
  PillarTarget pillars;
  Appearance appearance;
  SensorModel sensor;
  double tolerance_um = 100.0;  // for the expected verdict of the truth
  // Empty when usable; otherwise what is wrong, naming the JSON field.
  std::string Check() const;
};

// JSON, with DEVICE.md defaults for missing fields. Throws core::InvalidInputError naming the
// offending field for unknown keys, wrong types or out-of-range values.
Scene SceneFromJson(const nlohmann::json& json);
nlohmann::json SceneToJson(const Scene& scene);
Scene LoadScene(const std::string& path);
DeviceTruth DeviceTruthFromJson(const nlohmann::json& json);
nlohmann::json DeviceTruthToJson(const DeviceTruth& device);
// The scene's "pillars" object (every PillarTarget field, "present" included).
nlohmann::json PillarTargetToJson(const PillarTarget& target);

// Named scenes covering DEVICE.md section 6; PresetScene throws for an unknown name.
std::vector<std::string> PresetNames();
Scene PresetScene(const std::string& name);

}  // namespace rivet::sim
