// The interim check: its rule on constructed results, and end to end on the simulator's step
// artefact measured by the core with a good and with a biased calibration.
#include "core/verify/device_check.h"

#include <gtest/gtest.h>

#include "core/pipeline.h"
#include "core/sim/artefact.h"
#include "core/sim/renderer.h"
#include "core/util/error.h"
#include "tests/sim_support.h"
#include "tests/test_util.h"

namespace rivet::core {
namespace {

MeasurementResult Plateau(double height_um) {
  MeasurementResult result;
  result.head_found = true;
  result.grids = GridUse::kBoth;
  result.statistics.mean_height_um = height_um;
  result.statistics.rivet_point_count = 300;
  result.statistics.skin_point_count = 2000;
  return result;
}

DeviceCheckOptions Options() {
  DeviceCheckOptions options;
  options.certified_height_um = 100.0;
  options.certified_uncertainty_um = 0.5;
  options.mpe_um = 5.0;
  return options;
}

TEST(DeviceCheck, BiasRepeatabilityAndTheIso14253Rule) {
  const DeviceCheckResult check =
      EvaluateDeviceCheck({Plateau(101.0), Plateau(103.0), Plateau(102.0)}, Options());
  EXPECT_TRUE(check.passed) << check.reason;
  EXPECT_EQ(check.frame_count, 3);
  EXPECT_DOUBLE_EQ(check.measured_height_um, 102.0);
  EXPECT_DOUBLE_EQ(check.bias_um, 2.0);
  EXPECT_DOUBLE_EQ(check.repeatability_um, 1.0);
  EXPECT_DOUBLE_EQ(check.max_abs_error_um, 3.0);

  // 4.5 um is the MPE less U: at it the head passes, beyond it not, whichever the sign.
  EXPECT_TRUE(EvaluateDeviceCheck({Plateau(104.5)}, Options()).passed);
  const DeviceCheckResult over = EvaluateDeviceCheck({Plateau(95.4)}, Options());
  EXPECT_FALSE(over.passed);
  EXPECT_NE(over.reason.find("exceeds the MPE"), std::string::npos) << over.reason;
  EXPECT_NEAR(over.bias_um, -4.6, 1e-9);
  EXPECT_DOUBLE_EQ(over.repeatability_um, 0.0);
  // One bad frame fails the check although the mean is within: each indication is judged.
  EXPECT_FALSE(EvaluateDeviceCheck({Plateau(96.0), Plateau(104.0), Plateau(105.0)}, Options()).passed);
}

TEST(DeviceCheck, RepeatabilityBoundAndUnmeasuredFrames) {
  DeviceCheckOptions options = Options();
  options.max_repeatability_um = 1.0;
  const DeviceCheckResult spread = EvaluateDeviceCheck({Plateau(98.0), Plateau(102.0)}, options);
  EXPECT_FALSE(spread.passed);
  EXPECT_NE(spread.reason.find("repeatability"), std::string::npos) << spread.reason;

  MeasurementResult missed = Plateau(100.0);
  missed.head_found = false;
  MeasurementResult one_grid = Plateau(100.0);
  one_grid.grids = GridUse::kRedOnly;
  MeasurementResult sparse = Plateau(100.0);
  sparse.statistics.rivet_point_count = 3;
  for (const MeasurementResult& bad : {missed, one_grid, sparse}) {
    const DeviceCheckResult check = EvaluateDeviceCheck({Plateau(100.0), bad}, Options());
    EXPECT_FALSE(check.passed);
    EXPECT_EQ(check.reason.rfind("frame 2: ", 0), 0u) << check.reason;
  }
}

TEST(DeviceCheck, RefusesBadOptionsAndNoFrames) {
  EXPECT_THROW(EvaluateDeviceCheck({}, Options()), InvalidInputError);
  DeviceCheckOptions options = Options();
  options.certified_uncertainty_um = 5.0;  // U = MPE: nothing could ever be shown to conform
  EXPECT_FALSE(options.Check().empty());
  EXPECT_THROW(EvaluateDeviceCheck({Plateau(100.0)}, options), InvalidInputError);
  options = Options();
  options.mpe_um = 0.0;
  EXPECT_FALSE(options.Check().empty());
}

// The artefact rendered as the camera sees it and measured by the core: the quantity is the
// step height (plateau relative to the flat), so a good calibration passes and one whose pixel
// pitch is 5 % off (every height scales with it) fails with the bias named.
TEST(DeviceCheck, SimulatedStepArtefactEndToEnd) {
  const sim::StepArtefact artefact;
  ASSERT_EQ(artefact.Check(), "");
  const Calibration good = testing::CalibrateSimulatedDevice({});
  std::vector<MeasurementResult> frames;
  for (const auto& [u_mm, v_mm, seed] : {std::tuple{0.0, 0.0, 1}, std::tuple{0.7, -0.4, 2}}) {
    const sim::Scene scene = sim::StepArtefactScene(artefact, u_mm, v_mm, seed);
    frames.push_back(Measure(DecodeFrame(EncodePng(sim::Render(scene).colour)), good, {}));
  }
  DeviceCheckOptions options = Options();
  options.certified_height_um = artefact.certified_height_um;
  options.certified_uncertainty_um = artefact.certified_uncertainty_um;
  const DeviceCheckResult check = EvaluateDeviceCheck(frames, options);
  EXPECT_TRUE(check.passed) << check.reason;
  EXPECT_LT(std::abs(check.bias_um), 2.0) << check.reason;
  EXPECT_LT(check.repeatability_um, 2.0);

  Calibration biased = good;
  biased.pixel_pitch_um.value *= 1.05;
  const sim::Scene scene = sim::StepArtefactScene(artefact);
  const MeasurementResult skewed = Measure(DecodeFrame(EncodePng(sim::Render(scene).colour)), biased, {});
  const DeviceCheckResult failed = EvaluateDeviceCheck({skewed}, options);
  EXPECT_FALSE(failed.passed);
  EXPECT_GT(failed.bias_um, 4.5) << failed.reason;
  EXPECT_NE(failed.reason.find("exceeds the MPE"), std::string::npos) << failed.reason;
}

}  // namespace
}  // namespace rivet::core
