#pragma once
// Renders one acquisition of the measuring head (DEVICE.md sections 1, 2, 6) for a Scene.
//
// Physics, per raw photosite of the 2W x 2H RGGB sensor (pitch p / 2 on the object):
//   1. the surface point under the photosite centre (orthographic, bi-telecentric camera);
//   2. for each projector, the reticle point lighting it, (a, b) = (X.e1, X.e2) rotated by
//      beta; the irradiance of the finite grid of bright lines there, integrated analytically
//      over the photosite footprint along each line family (an exact box filter of a locally
//      linear mapping), and n.d shading; photosites within a photosite of a height
//      discontinuity are further supersampled 4 x 4, so crossings keep sub-pixel truth;
//   3. cast shadows along each projector direction, decided exactly for a piecewise-smooth
//      height field whose smooth slopes are below cot(theta): only the far side of each
//      discontinuity on the ray towards the projector can cast;
//   4. reflectance: paint (even) or raw aluminium (log-normal speckle, brushed streaks and
//      glints, independent per projector because glints are specular), a dark countersink
//      ring, a rough impact mark;
//   5. the optics and sensor: Gaussian blur, the camera's RGB response to each LED
//      (crosstalk), ambient light, sensor dust, shot and read noise, 12-bit quantisation;
//   6. the colour frame by 2 x 2 binning (R, mean of the two G, B), at 8 or 16 bits.
// Deterministic for a given scene (its seed drives every random draw).
#include <opencv2/core.hpp>

#include "core/sim/scene.h"

namespace rivet::sim {

struct RenderOptions {
  bool keep_raw = false;       // also return the raw Bayer frame
  int edge_supersampling = 4;  // n x n samples on photosites at height discontinuities
  std::string Check() const;
};

struct RenderedFrame {
  cv::Mat colour;  // H x W, BGR (OpenCV order), CV_8UC3 or CV_16UC3 per sensor.colour_bits
  cv::Mat raw;     // 2H x 2W, CV_16UC1, 12-bit counts (0..4095); empty unless keep_raw
  // Per-projector irradiance before the sensor (for tests): red and blue, raw resolution,
  // not blurred; empty unless keep_raw.
  cv::Mat1f irradiance_red, irradiance_blue;
};

// Throws core::InvalidInputError when the scene or options do not Check().
RenderedFrame Render(const Scene& scene, const RenderOptions& options = {});

}  // namespace rivet::sim
