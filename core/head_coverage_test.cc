// The head's figures do not depend on where its points fall (issue 22): rivets on skins tilted
// 2.5 and 3 deg, with heads tilted 1 deg against the skin, measured whole and with half the
// head hidden at four orientations (tests/bench/coverage_frames.h; eval_coverage runs every
// rivet and sector of that file). Every point that remains is the same point, so the mean may
// move only within the uncertainty the cut frame states, and must stay within it of the truth.
#include <gtest/gtest.h>

#include <cmath>
#include <future>
#include <vector>

#include "core/image/frame.h"
#include "core/pipeline.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "tests/bench/coverage_frames.h"
#include "tests/sim_support.h"

namespace rivet::core {
namespace {

TEST(HeadCoverage, HidingHalfTheHeadMovesTheMeanByLessThanItsStatedUncertainty) {
  std::future<Calibration> calibration =
      std::async(std::launch::async, [] { return rivet::testing::CalibrateSimulatedDevice({}); });
  const std::vector<sim::Scene> all = rivet::testing::CoverageScenes();
  // Skin 3 deg with a flat head, skin 2.5 deg with a head tilted 1 deg, skin 3 deg with a head
  // tilted 1 deg along the skin's own tilt.
  const std::vector<sim::Scene> scenes = {all[1], all[3], all[5]};
  std::vector<std::future<ColourFrame>> frames;
  for (const sim::Scene& scene : scenes)
    frames.push_back(std::async(std::launch::async,
                                [&scene] { return DecodeFrame(EncodePng(sim::Render(scene).colour)); }));
  const Calibration device = calibration.get();
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    const ColourFrame whole = frames[s].get();
    const sim::RivetTruth truth = sim::ComputeRivetTruth(scenes[s]);
    const MeasurementResult reference = Measure(whole, device, MeasureOptions{});
    ASSERT_STREQ(VerdictName(reference.verdict), "PASS") << scenes[s].name << ": " << reference.reason;
    EXPECT_NEAR(reference.statistics.mean_height_um, truth.mean_height_um, reference.mean_uncertainty_um)
        << scenes[s].name;
    EXPECT_GT(reference.head_coverage, 0.9) << scenes[s].name;
    const double hide_radius_px =
        (0.5 * scenes[s].rivet.diameter_mm * 1000.0 + scenes[s].rivet.ring_width_um) /
        scenes[s].device.pixel_pitch_um;
    for (const double start_deg : {45.0, 135.0, 225.0, 315.0}) {
      ColourFrame cut = whole;
      cut.red = whole.red.clone();
      cut.green = whole.green.clone();
      cut.blue = whole.blue.clone();
      rivet::testing::HideHeadSector(cut, truth.head_centre_u_px, truth.head_centre_v_px, hide_radius_px,
                                     rivet::testing::HeadCut{start_deg, 180.0});
      const MeasurementResult result = Measure(cut, device, MeasureOptions{});
      const std::string what = scenes[s].name + ", half hidden from " + std::to_string(start_deg) + " deg";
      ASSERT_STREQ(VerdictName(result.verdict), "PASS") << what << ": " << result.reason;
      EXPECT_LT(result.head_coverage, 0.7) << what;
      EXPECT_GT(result.mean_uncertainty_um, reference.mean_uncertainty_um)
          << what << ": less coverage, larger U";
      EXPECT_NEAR(result.statistics.mean_height_um, reference.statistics.mean_height_um,
                  result.mean_uncertainty_um)
          << what;
      EXPECT_NEAR(result.statistics.mean_height_um, truth.mean_height_um, result.mean_uncertainty_um) << what;
    }
  }
}

}  // namespace
}  // namespace rivet::core
