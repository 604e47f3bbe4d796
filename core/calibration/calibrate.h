#pragma once
// Device calibration from two frames (DEVICE.md section 4): a pillar-target frame and a plain
// flat-plate frame, both with both projectors on, plus the target's spec.
//
// Which estimator gives which value, and why (each is the most accurate we have here):
//   - each grid's two line families, from the flat frame: FFT peaks refined to a fraction of a
//     bin (core/calibration/lattice.h); hence the lattice vectors, and theta, phi and beta by
//     factoring the frequency matrix; theta from the ratio of the two spacings does not depend
//     on p, so it is far more precise than the shadow length;
//   - the pixel pitch p, from the pillar pitch: the lattice of the pillar centres measured from
//     their shadows (core/calibration/pillars.h), per channel from the pillars whose shadows
//     are complete there (a hand-placed target overhangs the grids), combined over both
//     channels by inverse variance; p then turns the line spacing into the projected period.
//     The calibration fails only when too few pillars remain for p's stated uncertainty
//     (PillarOptions), and says how many each channel had and how many were needed;
//   - theta and phi from the shadows (the paper's method), kept as a cross-check;
//   - line widths and the cross pattern P from the flat frame folded over the lattice; the
//     binarisation threshold by the paper's rule;
//   - the blue LED's crosstalk from the blue grid's fundamental in the R and G channels of the
//     flat frame; the red LED's from the pillar frame's blue shadows, where only red light
//     falls (red's fundamental coincides with blue's second harmonic, so the flat frame
//     cannot separate it). The red channel is corrected for the blue leak before its lattice
//     is estimated, since that leak would otherwise bias it.
//   - the camera lens's radial distortion, first, from the flat frame's crossings across the
//     azimuth (core/calibration/lens_estimate.h); both frames are then resampled as a
//     distortion-free lens would show them, and everything above is estimated on those ideal
//     images, the pixel pitch included (a distortion stretches the pillar lattice by its mean
//     over the lattice, 0.03 % at 0.1 % at the corner).
// The flat plate is assumed perpendicular to the camera axis: a tilt m along the azimuth
// changes the apparent cos(theta) by m sin(theta).
#include <cstdint>
#include <span>
#include <string>

#include "core/calibration/calibration.h"
#include "core/calibration/lens_estimate.h"
#include "core/calibration/pillars.h"
#include "core/image/frame.h"

namespace rivet::core {

struct CalibrationOptions {
  std::string device_id = "RH-0001";
  std::string software_version;
  FrameFormat frame_format;
  // Nominal values of the device configuration: they only resolve ambiguities (which grid
  // family is which, the half-turn of an azimuth) and size search windows.
  double nominal_pixel_pitch_um = 9.857;
  double nominal_red_phi_deg = 0.0;
  double nominal_blue_phi_deg = 180.0;
  double nominal_theta_deg = 45.0;
  // The target's placement envelope and how many pillars the pixel pitch needs.
  PillarOptions pillars;
  // The lens's distortion from the flat frame.
  LensOptions lens;
  // Empty when valid.
  std::string Check() const;
};

// Throws InvalidInputError with a message naming the frame and what is wrong.
Calibration Calibrate(std::span<const std::uint8_t> pillars_png, std::span<const std::uint8_t> flat_png,
                      const TargetSpec& target, const CalibrationOptions& options);

}  // namespace rivet::core
