#pragma once
// Interim check of a measuring head (ISO 10360-1 / VDI/VDE 2617 "interim check"; ISO 14253-1
// decision rule): between two calibrations, a reference artefact with a certified value is
// measured and the head is judged fit, or not, to go on measuring.
//
// The artefact (core/sim/artefact.h renders one) is a flat plate with a circular plateau of
// certified step height H +- U (U expanded, k = 2). The core measures it as a rivet: the
// measured value of one frame is its fused head mean height, the plateau relative to the plane
// fitted on the flat. From n >= 1 frames:
//
//   measured = mean of the n frame values; bias = measured - H
//   repeatability = sample standard deviation of the n values (n - 1; 0 for one frame)
//   error of frame i: e_i = h_i - H
//
// The head passes when every frame measured the plateau (head found, points on both surfaces,
// not a degraded single-grid result) and, for every frame, |e_i| + U <= MPE: ISO 14253-1's rule
// for proving conformance, the artefact's own uncertainty taken off the maximum permissible
// error (so an artefact whose U is not well below the MPE cannot pass anything, as it should
// not). The mean's bias passes then too (|bias| <= max |e_i|). Judging each frame and not only
// the mean is ISO 10360's "every indication within the MPE": averaging frames must not hide a
// bad one. When more than one frame is given, the repeatability is also bounded by
// max_repeatability_um when that is set (> 0).
#include <string>
#include <vector>

#include "core/measurement.h"

namespace rivet::core {

struct DeviceCheckOptions {
  double certified_height_um = 100.0;
  double certified_uncertainty_um = 0.5;  // expanded, k = 2
  double mpe_um = 5.0;                    // maximum permissible error of one indication
  double max_repeatability_um = 0.0;      // 0: not judged
  int min_rivet_points = 20;              // fewer plateau points: the frame did not measure it
  int min_skin_points = 100;              // fewer flat points: no reference plane worth the name
  std::string Check() const;
};

struct DeviceCheckFrame {
  bool measured = false;
  std::string problem;  // why not measured
  double height_um = 0.0;
  double error_um = 0.0;  // height - certified
  int rivet_point_count = 0;
  int skin_point_count = 0;
};

struct DeviceCheckResult {
  bool passed = false;
  std::string reason;  // why it failed, or a one-line summary when it passed
  int frame_count = 0;
  double measured_height_um = 0.0;  // mean over the frames
  double bias_um = 0.0;
  double repeatability_um = 0.0;
  double max_abs_error_um = 0.0;
  std::vector<DeviceCheckFrame> frames;
};

// Throws InvalidInputError when `options` fail Check() or `frames` is empty.
DeviceCheckResult EvaluateDeviceCheck(const std::vector<MeasurementResult>& frames,
                                      const DeviceCheckOptions& options);

}  // namespace rivet::core
