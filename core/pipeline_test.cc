// The measurement pipeline on simulated frames, against the simulator's truth.
#include "core/pipeline.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/calibration/calibrate.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "core/util/error.h"
#include "tests/sim_support.h"
#include "tests/test_util.h"

#include <random>

namespace rivet::core {
namespace {

const Calibration& SimulatedCalibration() {
  static const Calibration calibration = rivet::testing::CalibrateSimulatedDevice({});
  return calibration;
}

ColourFrame Frame(const sim::Scene& scene) { return DecodeFrame(EncodePng(sim::Render(scene).colour)); }

TEST(Pipeline, DefaultMethodMeasuresHeadsAndDecides) {
  struct Case {
    const char* preset;
    Verdict verdict;
  };
  // Within, beyond, across the red wrap, beyond the blue wrap, and on a fuselage.
  for (const Case& c : {Case{"nominal", Verdict::kPass}, Case{"proud_150", Verdict::kFail},
                        Case{"sunk_300", Verdict::kFail}, Case{"fuselage", Verdict::kPass}}) {
    const sim::Scene scene = sim::PresetScene(c.preset);
    const sim::RivetTruth truth = sim::ComputeRivetTruth(scene);
    const MeasurementResult result = Measure(Frame(scene), SimulatedCalibration(), {});
    EXPECT_EQ(result.verdict, c.verdict) << c.preset << ": " << result.reason;
    EXPECT_NEAR(result.statistics.mean_height_um, truth.mean_height_um, 1.5) << c.preset;
    EXPECT_NEAR(result.red.statistics.mean_height_um, result.blue.statistics.mean_height_um, 2.0) << c.preset;
    EXPECT_GT(result.statistics.rivet_point_count, 300) << c.preset;
    EXPECT_GT(result.statistics.skin_point_count, 1500) << c.preset;
    EXPECT_NEAR(result.head_diameter_px, truth.head_diameter_px, 0.05 * truth.head_diameter_px) << c.preset;
    EXPECT_NEAR(result.head_centre_u_px, truth.head_centre_u_px, 10.0) << c.preset;
    EXPECT_LT(result.mean_uncertainty_um, 1.0) << c.preset;
    // Points: on the rivet they carry the head's height, on the skin about zero.
    int rivet = 0, skin_near_zero = 0, skin = 0;
    for (const MeasuredPoint& point : result.points) {
      if (point.on_rivet && !point.rejected) {
        ++rivet;
        EXPECT_NEAR(point.height_um, truth.mean_height_um, 25.0) << c.preset;
      } else if (!point.on_rivet) {
        ++skin;
        skin_near_zero += std::abs(point.height_um) < 5.0 ? 1 : 0;
      }
    }
    EXPECT_EQ(rivet, result.statistics.rivet_point_count);
    EXPECT_GT(skin_near_zero, 0.98 * skin) << c.preset;
  }
}

TEST(Pipeline, PaperMethodWrapsBeyondRedsRangeWhereTheDefaultDoesNot) {
  const sim::Scene scene = sim::PresetScene("red_wrap");  // 140 um: beyond red's 133.9
  const ColourFrame frame = Frame(scene);
  MeasureOptions paper;
  paper.method = Method::kPaper;
  const MeasurementResult by_paper = Measure(frame, SimulatedCalibration(), paper);
  const MeasurementResult by_default = Measure(frame, SimulatedCalibration(), {});
  EXPECT_NEAR(by_default.statistics.mean_height_um, 140.0, 1.5);
  EXPECT_NEAR(by_paper.red.statistics.mean_height_um, 140.0 - 267.8, 3.0);  // read on the next node
}

// A property over a height sweep across both grids' ambiguities, on a randomly placed, tilted
// head on tilted skin: the mean is right within 1.5 um and the verdict follows the truth.
TEST(Pipeline, HeightSweepOnRandomScenesKeepsMeanAndVerdict) {
  std::mt19937_64 rng = rivet::testing::MakeRng(4);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (double height = -300.0; height <= 300.0; height += 75.0) {
    sim::Scene scene = sim::PresetScene("flush");
    scene.seed = rng();
    scene.rivet.height_um = height;
    scene.rivet.tilt_deg = 0.5 + 0.4 * unit(rng);
    scene.rivet.tilt_azimuth_deg = 180.0 * unit(rng);
    scene.rivet.centre_u_mm = 1.0 * unit(rng);
    scene.rivet.centre_v_mm = 0.8 * unit(rng);
    scene.skin.tilt_deg = 1.5 + 1.0 * unit(rng);
    scene.skin.tilt_azimuth_deg = 180.0 * unit(rng);
    scene.skin.standoff_um = 500.0 * unit(rng);
    const sim::RivetTruth truth = sim::ComputeRivetTruth(scene);
    // The product's rule, ISO 14253-1. A verdict is judged on the verified points, whose
    // outermost lies up to a lattice step inside the rim, so near the tolerance a tilted head's
    // true rim maximum can exceed the largest measured point by a micrometre or two: there the
    // answer must be INCONCLUSIVE, never the wrong PASS or FAIL. (The simple rule cannot be
    // right there, and a draw of random scenes lands there now and then.)
    const MeasurementResult result = Measure(Frame(scene), SimulatedCalibration(), {});
    EXPECT_NEAR(result.statistics.mean_height_um, truth.mean_height_um, 1.5) << "height " << height;
    if (result.verdict == Verdict::kInconclusive) {
      EXPECT_LT(std::abs(truth.max_abs_height_um - result.tolerance_um), 2.0 * result.max_uncertainty_um)
          << "height " << height << ": " << result.reason << "; true max " << truth.max_abs_height_um;
    } else {
      EXPECT_EQ(VerdictName(result.verdict), truth.expected_verdict)
          << "height " << height << ": " << result.reason;
    }
  }
}

TEST(Pipeline, TooLittleEvidenceIsInconclusiveAndBadInputIsRefused) {
  const Calibration& calibration = SimulatedCalibration();
  const ColourFrame lens_cap = DecodeFrame(EncodePng(cv::Mat(1500, 2048, CV_8UC3, cv::Scalar(3, 3, 3))));
  const MeasurementResult dark = Measure(lens_cap, calibration, {});
  EXPECT_EQ(dark.verdict, Verdict::kInconclusive);
  EXPECT_NE(dark.reason.find("no grid in the red channel"), std::string::npos) << dark.reason;

  const ColourFrame saturated =
      DecodeFrame(EncodePng(cv::Mat(1500, 2048, CV_8UC3, cv::Scalar(255, 255, 255))));
  const MeasurementResult blinded = Measure(saturated, calibration, {});
  EXPECT_EQ(blinded.verdict, Verdict::kInconclusive) << blinded.reason;

  const MeasurementResult no_rivet = Measure(Frame(sim::PresetScene("flat_plate")), calibration, {});
  EXPECT_EQ(no_rivet.verdict, Verdict::kInconclusive);
  EXPECT_NE(no_rivet.reason.find("no rivet head"), std::string::npos) << no_rivet.reason;

  MeasureOptions bad;
  bad.tolerance_um = -5.0;
  EXPECT_THROW(Measure(lens_cap, calibration, bad), InvalidInputError);
  const ColourFrame small = DecodeFrame(EncodePng(cv::Mat(96, 128, CV_8UC3, cv::Scalar(3, 3, 3))), {128, 96});
  EXPECT_THROW(Measure(small, calibration, {}), InvalidInputError);
  EXPECT_THROW(ParseMethod("magic"), InvalidInputError);
  EXPECT_EQ(ParseDecisionRule("simple"), DecisionRule::kSimple);
}

}  // namespace
}  // namespace rivet::core
