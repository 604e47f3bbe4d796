// Crossing localisation against the simulator's analytic crossings on a flat plate.
#include "core/crossings/crossings.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>

#include "core/calibration/calibrate.h"
#include "core/image/channels.h"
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

// A fine reticle (red period 75 um on the reticle, about 11 px in the image): one family's
// profiles are then 7 samples long, shorter than the refinement's block of eight, the case that
// sums from a padded copy of the pixels (MeanProfile) rather than from the channel. Those
// crossings are located as precisely as the nominal reticle's. The half-resolution seed cross is
// at its limit there (its bars a pixel wide): 8143 of the 17689 true crossings were matched when
// this test was written, so a third is asked, enough to exercise the short profiles thousands of
// times.
TEST(Crossings, AFineReticlesShortProfilesAreRefinedToo) {
  sim::CalibrationSetSpec spec;
  spec.device.red.period_um = 75.0;
  spec.device.red.line_width_um = 37.5;
  spec.device.red.line_count = 133;
  spec.device.red.beta_deg = 1.5;
  const Calibration calibration = rivet::testing::CalibrateSimulatedDevice(spec);
  sim::Scene plate = sim::FlatScene(spec);
  plate.seed = 78;
  const ColourFrame frame = DecodeFrame(EncodePng(sim::Render(plate).colour));
  const ProjectorChannels channels = SeparateProjectors(frame, calibration);
  const std::vector<sim::TrueCrossing> truth = sim::TrueSkinCrossings(plate, true);
  const LocalLevels levels = EstimateLocalLevels(channels.red, calibration.red);
  const Localisation error =
      Compare(RefineCrossings(channels.red, calibration.red,
                              DetectCrossingSeeds(channels.red, calibration.red, levels), levels),
              truth);
  std::printf("fine red reticle: %zu true, %d matched, rms %.4f px\n", truth.size(), error.matched,
              error.rms_px);
  EXPECT_GT(error.matched, truth.size() / 3);
  EXPECT_LT(error.rms_px, 0.05);
}

// The default's crossings from the frame's own levels: a plate lit at 0.4 and 1.6 times the
// calibration flat's power, and one whose right part reflects a third of the rest, are found and
// located as well as the nominal one. A frame clipped far beyond full scale is flagged, not
// measured; an evenly clipped line top is not.
TEST(Crossings, LocalLevelsFindEveryCrossingFromDimToClippedAndFlagSaturation) {
  sim::CalibrationSetSpec spec;
  const Calibration calibration = rivet::testing::CalibrateSimulatedDevice(spec);
  struct Case {
    const char* name;
    double power;
    bool dark_region;
    bool expect_flagged;
  };
  for (const Case& c : {Case{"power 0.4", 0.4, false, false}, Case{"power 1.6", 1.6, false, false},
                        Case{"dark region 0.33", 1.0, true, false}, Case{"power 4", 4.0, false, true}}) {
    sim::Scene plate = sim::FlatScene(spec);
    plate.seed = 91;
    plate.device.red.power = plate.device.blue.power = c.power;
    if (c.dark_region) {
      plate.appearance.boundary = true;
      plate.appearance.boundary_angle_deg = 0.0;
      plate.appearance.boundary_offset_mm = 1.0;
      plate.appearance.skin_finish = sim::Finish::kPaint;
      plate.appearance.raw_albedo = plate.appearance.paint_albedo / 3.0;  // the far side: raw, a third
    }
    const ColourFrame frame = DecodeFrame(EncodePng(sim::Render(plate).colour));
    const ProjectorChannels channels = SeparateProjectors(frame, calibration);
    for (const bool red : {true, false}) {
      const ProjectorCalibration& projector = red ? calibration.red : calibration.blue;
      const cv::Mat1f& channel = red ? channels.red : channels.blue;
      const std::vector<sim::TrueCrossing> truth = sim::TrueSkinCrossings(plate, red);
      const LocalLevels levels = EstimateLocalLevels(channel, projector);
      std::vector<Crossing> found =
          RefineCrossings(channel, projector, DetectCrossingSeeds(channel, projector, levels), levels);
      const int flagged = RemoveSaturatedCrossings(red ? frame.red : frame.blue, projector, {}, found);
      const Localisation error = Compare(found, truth);
      std::printf("%s, %s: %zu true, %d matched, rms %.4f px, %d flagged saturated\n", c.name,
                  projector.name.c_str(), truth.size(), error.matched, error.rms_px, flagged);
      if (c.expect_flagged) {
        EXPECT_GT(flagged, 0.5 * truth.size()) << c.name << ", " << projector.name;
        continue;
      }
      EXPECT_EQ(flagged, 0) << c.name << ", " << projector.name;
      EXPECT_GT(error.matched, 0.85 * truth.size()) << c.name << ", " << projector.name;
      EXPECT_LT(error.rms_px, 0.06) << c.name << ", " << projector.name;
    }
  }
}

// Bare brushed sheet multiplies the pattern by its albedo: streaks a few pixels wide, along or
// across the lines, weight one side of a line's profile. Its centroid moves with them; the
// midpoint of its two edges, each read against the line's top next to it, does not.
TEST(Crossings, EdgeMidpointsLocateLinesOnBrushedSheetWhereCentroidsDoNot) {
  sim::CalibrationSetSpec spec;
  const Calibration calibration = rivet::testing::CalibrateSimulatedDevice(spec);
  for (const double angle_deg : {0.0, 30.0, 90.0}) {
    sim::Scene plate = sim::FlatScene(spec);
    plate.seed = 93;
    plate.appearance.skin_finish = sim::Finish::kRaw;
    plate.appearance.raw_speckle_sigma = 0.25;
    plate.appearance.brushed_contrast = 0.35;
    plate.appearance.brushed_streak_length_um = 1000.0;
    plate.appearance.brushed_angle_deg = angle_deg;
    const ColourFrame frame = DecodeFrame(EncodePng(sim::Render(plate).colour));
    const ProjectorChannels channels = SeparateProjectors(frame, calibration);
    for (const bool red : {true, false}) {
      const ProjectorCalibration& projector = red ? calibration.red : calibration.blue;
      const cv::Mat1f& channel = red ? channels.red : channels.blue;
      const std::vector<sim::TrueCrossing> truth = sim::TrueSkinCrossings(plate, red);
      // The same seeds (the simulator's truth) for both estimators: only the line centre differs.
      std::vector<Crossing> seeds;
      for (const sim::TrueCrossing& t : truth) seeds.push_back({t.u_px, t.v_px, 1.0, 0.0});
      const LocalLevels levels = EstimateLocalLevels(channel, projector);
      RefineOptions centroid, edges;
      centroid.line_centre = LineCentreEstimator::kCentroid;
      edges.line_centre = LineCentreEstimator::kEdges;
      const Localisation by_centroid =
          Compare(RefineCrossings(channel, projector, seeds, levels, centroid), truth);
      const Localisation by_edges = Compare(RefineCrossings(channel, projector, seeds, levels, edges), truth);
      std::printf(
          "brushed at %.0f deg, %s: %zu true; centroid %d matched rms %.4f px; edges %d matched rms %.4f "
          "px\n",
          angle_deg, projector.name.c_str(), truth.size(), by_centroid.matched, by_centroid.rms_px,
          by_edges.matched, by_edges.rms_px);
      EXPECT_GT(by_edges.matched, 0.85 * truth.size()) << angle_deg << " deg, " << projector.name;
      EXPECT_LT(by_edges.rms_px, 0.7 * by_centroid.rms_px) << angle_deg << " deg, " << projector.name;
    }
  }
}

}  // namespace
}  // namespace rivet::core
