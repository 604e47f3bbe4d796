// Crossing localisation against the simulator's analytic crossings on a flat plate.
#include "core/crossings/crossings.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include "core/calibration/calibrate.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "tests/sim_support.h"

namespace rivet::core {
namespace {

struct Localisation {
  int matched = 0;
  double rms_px = 0.0;
  double max_px = 0.0;
  double mean_u = 0.0, mean_v = 0.0;
};

// Each true crossing's nearest detection within 3 px.
Localisation Compare(const std::vector<Crossing>& found, const std::vector<sim::TrueCrossing>& truth) {
  Localisation result;
  double sum_sq = 0.0;
  for (const sim::TrueCrossing& t : truth) {
    double best = 1e9, du = 0, dv = 0;
    for (const Crossing& c : found) {
      const double d = std::hypot(c.u_px - t.u_px, c.v_px - t.v_px);
      if (d < best) {
        best = d;
        du = c.u_px - t.u_px;
        dv = c.v_px - t.v_px;
      }
    }
    if (best > 3.0) continue;
    ++result.matched;
    sum_sq += best * best;
    result.max_px = std::max(result.max_px, best);
    result.mean_u += du;
    result.mean_v += dv;
  }
  if (result.matched > 0) {
    result.rms_px = std::sqrt(sum_sq / result.matched);
    result.mean_u /= result.matched;
    result.mean_v /= result.matched;
  }
  return result;
}

TEST(Crossings, PaperAndRefinedLocalisationOnAFlatPlate) {
  sim::CalibrationSetSpec spec;
  spec.device.red.beta_deg = 1.5;
  spec.device.blue.beta_deg = -2.0;
  const Calibration calibration = rivet::testing::CalibrateSimulatedDevice(spec);
  sim::Scene plate = sim::FlatScene(spec);
  plate.seed = 77;  // another acquisition than the calibration's
  plate.skin.standoff_um = 350.0;
  const ColourFrame frame = DecodeFrame(EncodePng(sim::Render(plate).colour));
  const ProjectorChannels channels = SeparateProjectors(frame, calibration);
  for (const bool red : {true, false}) {
    const ProjectorCalibration& projector = red ? calibration.red : calibration.blue;
    const cv::Mat1f& channel = red ? channels.red : channels.blue;
    const std::vector<sim::TrueCrossing> truth = sim::TrueSkinCrossings(plate, red);
    const std::vector<Crossing> paper = DetectCrossingsPaper(channel, projector);
    const std::vector<Crossing> refined = RefineCrossings(channel, projector, paper);
    const Localisation paper_error = Compare(paper, truth), refined_error = Compare(refined, truth);
    // The default method's own seeds (the fast axis-aligned cross) refine as well.
    const Localisation seeded_error =
        Compare(RefineCrossings(channel, projector, DetectCrossingSeeds(channel, projector)), truth);
    EXPECT_GT(seeded_error.matched, 0.85 * truth.size()) << projector.name;
    EXPECT_LT(seeded_error.rms_px, 0.05) << projector.name;
    std::printf("%s: fast seeds refined: %d matched, rms %.4f px\n", projector.name.c_str(),
                seeded_error.matched, seeded_error.rms_px);
    // Nearly every true crossing is found (those at the grid's end have only one or two arms).
    EXPECT_GT(paper_error.matched, 0.85 * truth.size()) << projector.name;
    EXPECT_GT(refined_error.matched, 0.85 * truth.size()) << projector.name;
    // The paper's barycentres of binary-match plateaus are good to about half a pixel (its
    // ~10 um), the refinement to a few hundredths.
    EXPECT_LT(paper_error.rms_px, 1.0) << projector.name;
    EXPECT_LT(refined_error.rms_px, 0.05) << projector.name;
    EXPECT_LT(std::abs(refined_error.mean_u), 0.02) << projector.name;
    EXPECT_LT(std::abs(refined_error.mean_v), 0.02) << projector.name;
    std::printf(
        "%s: %zu true, paper %d matched rms %.3f max %.3f px; refined %d matched rms %.4f max %.3f px, "
        "bias (%.4f, %.4f)\n",
        projector.name.c_str(), truth.size(), paper_error.matched, paper_error.rms_px, paper_error.max_px,
        refined_error.matched, refined_error.rms_px, refined_error.max_px, refined_error.mean_u,
        refined_error.mean_v);
  }
}

}  // namespace
}  // namespace rivet::core
