#include "core/calibration/calibrate.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "core/calibration/calibration.h"
#include "core/calibration/lens_estimate.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "core/util/error.h"
#include "core/util/sha256.h"

namespace rivet::core {
namespace {

std::string ErrorOf(const std::function<void()>& call) {
  try {
    call();
  } catch (const InvalidInputError& error) {
    return error.what();
  }
  return "no error";
}

// The pillars of `scene` whose shadow lies inside a projector's grid and the frame by more than
// `margin_um` (the simulator's truth); a negative margin selects those cut by the edge.
std::set<PillarIndex> PillarsInside(const sim::Scene& scene, bool red, double margin_um) {
  std::set<PillarIndex> inside;
  for (const sim::PillarVisibility& v : sim::TruePillarVisibility(scene, red))
    if (std::min(v.grid_margin_um, v.frame_margin_um) > margin_um) inside.insert({v.row, v.col});
  return inside;
}

std::set<PillarIndex> PillarsOnEdge(const sim::Scene& scene, bool red, double within_um) {
  std::set<PillarIndex> edge;
  for (const sim::PillarVisibility& v : sim::TruePillarVisibility(scene, red))
    if (std::abs(v.grid_margin_um) < within_um) edge.insert({v.row, v.col});
  return edge;
}

// One simulated calibration set (a tilted reticle, off-nominal angles), rendered once.
class CalibrationTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    spec_ = new sim::CalibrationSetSpec();
    spec_->device.red.theta_deg = 44.3;
    spec_->device.red.phi_deg = 1.5;
    spec_->device.red.beta_deg = 2.0;
    spec_->device.blue.theta_deg = 45.8;
    spec_->device.blue.phi_deg = 178.2;
    spec_->device.blue.beta_deg = -3.0;
    pillars_ = new std::vector<std::uint8_t>(EncodePng(sim::Render(sim::PillarScene(*spec_)).colour));
    flat_ = new std::vector<std::uint8_t>(EncodePng(sim::Render(sim::FlatScene(*spec_)).colour));
  }
  static void TearDownTestSuite() {
    delete spec_;
    delete pillars_;
    delete flat_;
  }
  static sim::CalibrationSetSpec* spec_;
  static std::vector<std::uint8_t>* pillars_;
  static std::vector<std::uint8_t>* flat_;
};

sim::CalibrationSetSpec* CalibrationTest::spec_ = nullptr;
std::vector<std::uint8_t>* CalibrationTest::pillars_ = nullptr;
std::vector<std::uint8_t>* CalibrationTest::flat_ = nullptr;

TEST_F(CalibrationTest, RecoversTheDeviceTruth) {
  const Calibration c = Calibrate(*pillars_, *flat_, TargetSpec{}, {});
  const sim::DeviceTruth& truth = spec_->device;
  // Test tolerances sit above the acceptance limits of the evaluation (docs/calibration.md),
  // which eval_calibration checks over eight devices.
  EXPECT_NEAR(c.red.theta_deg.value, truth.red.theta_deg, 0.05);
  EXPECT_NEAR(c.red.phi_deg.value, truth.red.phi_deg, 0.05);
  EXPECT_NEAR(c.red.beta_deg.value, truth.red.beta_deg, 0.03);
  EXPECT_NEAR(c.blue.theta_deg.value, truth.blue.theta_deg, 0.05);
  EXPECT_NEAR(c.blue.phi_deg.value, truth.blue.phi_deg, 0.05);
  EXPECT_NEAR(c.blue.beta_deg.value, truth.blue.beta_deg, 0.03);
  EXPECT_NEAR(c.pixel_pitch_um.value, truth.pixel_pitch_um, 0.002 * truth.pixel_pitch_um);
  // Projected line spacing and widths against the reticle x magnification of DEVICE.md.
  EXPECT_NEAR(c.red.period_um.value, 189.39, 0.5);
  EXPECT_NEAR(c.blue.period_um.value, 378.79, 1.0);
  EXPECT_NEAR(c.red.line_width_a_um.value, 94.7, 6.0);
  EXPECT_NEAR(c.blue.line_width_b_um.value, 94.7, 6.0);
  EXPECT_GT(c.red.cross_pattern.ones(), 20);
  EXPECT_GT(c.red.threshold, 0.05);
  // Crosstalk of DEVICE.md section 6 (simulated 0.04 / 0.02 for red, 0.03 / 0.06 for blue).
  EXPECT_NEAR(c.blue_led_rgb[0].value, truth.blue_led_rgb[0], 0.01);
  EXPECT_NEAR(c.blue_led_rgb[1].value, truth.blue_led_rgb[1], 0.01);
  EXPECT_NEAR(c.red_led_rgb[2].value, truth.red_led_rgb[2], 0.01);
  EXPECT_EQ(c.pillars_sha256, Sha256Hex(*pillars_));
  EXPECT_EQ(c.flat_sha256, Sha256Hex(*flat_));
  EXPECT_GE(c.red.shadows_found + c.blue.shadows_found, 24);
  // Near the frame centre the red grid misses the outer columns: each channel uses only
  // pillars whose shadows lie wholly inside its grid, and enough for the stated uncertainty.
  const sim::Scene scene = sim::PillarScene(*spec_);
  for (const auto& [used, red] :
       {std::pair{&c.red.pillars_used, true}, std::pair{&c.blue.pillars_used, false}}) {
    const std::set<PillarIndex> inside = PillarsInside(scene, red, 0.0);
    EXPECT_GE(used->size(), 4u);
    for (const PillarIndex& pillar : *used)
      EXPECT_TRUE(inside.contains(pillar)) << pillar.row << ", " << pillar.col;
  }
  EXPECT_LE(c.pixel_pitch_um.uncertainty / c.pixel_pitch_um.value, 0.00025);
}

TEST_F(CalibrationTest, RecordRoundTripsThroughJsonAndIsReadStrictly) {
  const Calibration c = Calibrate(*pillars_, *flat_, TargetSpec{}, {});
  const nlohmann::json json = CalibrationToJson(c);
  EXPECT_EQ(CalibrationToJson(CalibrationFromJson(json)), json);
  nlohmann::json missing = json;
  missing["red"].erase("thetaDeg");
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(missing); }).find("calibration.red.thetaDeg"),
            std::string::npos);
  nlohmann::json future = json;
  future["schemaVersion"] = 99;
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(future); }).find("schemaVersion 99 is not supported"),
            std::string::npos);
  nlohmann::json extra = json;
  extra["blue"]["thetaDegrees"] = 1;
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(extra); }).find("unknown key 'thetaDegrees'"),
            std::string::npos);
  // The frame size it names bounds every frame decoded with it: the frame format's own limits.
  nlohmann::json huge = json;
  huge["widthPx"] = 60000;
  const std::string huge_error = ErrorOf([&] { CalibrationFromJson(huge); });
  EXPECT_NE(
      huge_error.find("calibration widthPx x heightPx (60000 x 1500): frame format: colour frame must be "
                      "at most 8192 x 8192 px"),
      std::string::npos)
      << huge_error;
  // Version 3 carries the lens's distortion, strictly; version 2 names the pillars used.
  ASSERT_EQ(json["schemaVersion"], 3);
  nlohmann::json no_lens = json;
  no_lens.erase("lens");
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(no_lens); }).find("calibration.lens.kPerPx2.value is missing"),
            std::string::npos);
  nlohmann::json wild_lens = json;
  wild_lens["lens"]["kPerPx2"]["value"] = 1e-6;
  EXPECT_NE(
      ErrorOf([&] { CalibrationFromJson(wild_lens); }).find("calibration.lens.kPerPx2.value must be finite"),
      std::string::npos);
  // A version 2 record (before the lens) is read as distortion-free, and written back as it was.
  nlohmann::json v2 = json;
  v2["schemaVersion"] = 2;
  v2.erase("lens");
  const Calibration read_v2 = CalibrationFromJson(v2);
  EXPECT_TRUE(read_v2.lens.identity());
  EXPECT_EQ(read_v2.lens.centre_u_px, 0.5 * c.width_px);
  EXPECT_EQ(CalibrationToJson(read_v2), v2);
  EXPECT_EQ(json["red"]["pillarsUsed"].size(), c.red.pillars_used.size());
  nlohmann::json unnamed = json;
  unnamed["blue"].erase("pillarsUsed");
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(unnamed); }).find("calibration.blue.pillarsUsed is missing"),
            std::string::npos);
  nlohmann::json beyond = json;
  beyond["red"]["pillarsUsed"].push_back({4, 0});
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(beyond); })
                .find("calibration.red.pillarsUsed[" + std::to_string(c.red.pillars_used.size()) +
                      "] is outside the target's 4 rows x 6 cols"),
            std::string::npos);
  nlohmann::json twice = json;
  twice["red"]["pillarsUsed"].push_back(twice["red"]["pillarsUsed"][0]);
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(twice); }).find("names a pillar twice"), std::string::npos);
  // A version 1 record (before pillarsUsed) is still read, and written back as it was.
  nlohmann::json old = v2;
  old["schemaVersion"] = 1;
  old["red"].erase("pillarsUsed");
  old["blue"].erase("pillarsUsed");
  const Calibration read_old = CalibrationFromJson(old);
  EXPECT_EQ(read_old.schema_version, 1);
  EXPECT_TRUE(read_old.red.pillars_used.empty());
  EXPECT_EQ(CalibrationToJson(read_old), old);
  nlohmann::json old_with_new_key = old;
  old_with_new_key["red"]["pillarsUsed"] = nlohmann::json::array();
  EXPECT_NE(ErrorOf([&] { CalibrationFromJson(old_with_new_key); }).find("unknown key 'pillarsUsed'"),
            std::string::npos);
}

// The lens of the simulated device is distortion-free: the estimate says so within its
// uncertainty, and the shift it would cause at the corner is far below a pixel's hundredth.
TEST_F(CalibrationTest, FindsNoDistortionInADistortionFreeLens) {
  const Calibration c = Calibrate(*pillars_, *flat_, TargetSpec{}, {});
  const double corner_px = std::hypot(0.5 * c.width_px, 0.5 * c.height_px);
  EXPECT_GT(c.lens.flat_crossings, 1000);
  EXPECT_GT(c.lens.k_uncertainty_per_px2, 0.0);
  EXPECT_LT(std::abs(c.lens.k_per_px2), 3.0 * c.lens.k_uncertainty_per_px2 + 1e-15);
  EXPECT_LT(std::abs(c.lens.RadialFraction(corner_px)) * corner_px, 0.01);
  EXPECT_LT(c.lens.residual_across_px, 0.05);
}

// Issue 22: a lens of 0.1 % radial distortion at the corner (pincushion) and one of -0.05 %
// (barrel): the flat frame gives it, and the pixel pitch and angles are those of the ideal image.
TEST(LensCalibration, EstimatesTheLensDistortionFromTheFlatFrame) {
  for (const double corner_pct : {0.1, -0.05}) {
    sim::CalibrationSetSpec spec;
    spec.device.distortion_corner_pct = corner_pct;
    const std::vector<std::uint8_t> pillars = EncodePng(sim::Render(sim::PillarScene(spec)).colour);
    const std::vector<std::uint8_t> flat = EncodePng(sim::Render(sim::FlatScene(spec)).colour);
    const Calibration c = Calibrate(pillars, flat, TargetSpec{}, {});
    const double corner_px = std::hypot(0.5 * c.width_px, 0.5 * c.height_px);
    const double corner_fraction = c.lens.RadialFraction(corner_px);
    // Within 0.003 % of the corner's radius (0.04 px at the corner), and within 3 u.
    EXPECT_NEAR(100.0 * corner_fraction, corner_pct, 0.003) << corner_pct;
    EXPECT_LT(std::abs(corner_fraction - 0.01 * corner_pct),
              3.0 * c.lens.k_uncertainty_per_px2 * corner_px * corner_px)
        << corner_pct;
    EXPECT_NEAR(c.pixel_pitch_um.value, spec.device.pixel_pitch_um, 0.0002 * spec.device.pixel_pitch_um)
        << corner_pct;
    EXPECT_NEAR(c.red.theta_deg.value, spec.device.red.theta_deg, 0.01) << corner_pct;
    EXPECT_NEAR(c.blue.theta_deg.value, spec.device.blue.theta_deg, 0.01) << corner_pct;
    // The lens maps its own estimate back: an ideal point seen and undistorted again.
    const Eigen::Vector2d ideal(100.0, 1400.0);
    EXPECT_LT((c.lens.Ideal(c.lens.Sensor(ideal)) - ideal).norm(), 1e-6);
  }
}

// The fit alone, on two lattices of known distortion: a plate that is not flat (its bow moves
// crossings along the azimuth only) and crossings far off their node do not change it.
TEST(LensCalibration, FitUsesOnlyTheAcrossComponentsAndIgnoresOutliers) {
  const int width = 2048, height = 1500;
  LensDistortion truth = NoDistortion(width, height);
  const double corner_px2 = 0.25 * (width * width + height * height);
  truth.k_per_px2 = 0.0008 / corner_px2;  // 0.08 % at the corner
  std::vector<IndexedCrossings> grids(2);
  const Eigen::Vector2d steps[2][2] = {{{27.17, 0.9}, {-0.6, 19.21}}, {{-54.3, -1.8}, {1.2, -38.4}}};
  const Eigen::Vector2d azimuth[2] = {{1.0, 0.0}, {-1.0, 0.0}};
  std::uint64_t state = 12345;
  const auto noise = [&state] {  // uniform in [-0.5, 0.5) px, then scaled
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) / 9007199254740992.0 - 0.5;
  };
  for (int g = 0; g < 2; ++g) {
    grids[static_cast<std::size_t>(g)].across = Eigen::Vector2d(-azimuth[g].y(), azimuth[g].x());
    for (int i = -40; i <= 40; ++i) {
      for (int j = -40; j <= 40; ++j) {
        Eigen::Vector2d ideal = Eigen::Vector2d(1000.0, 760.0) + i * steps[g][0] + j * steps[g][1];
        if (ideal.x() < 40 || ideal.y() < 40 || ideal.x() > width - 40 || ideal.y() > height - 40) continue;
        // A plate bowed by 3 um at its centre, read as a shift along the azimuth (0.3 px).
        const double r2 = (ideal - Eigen::Vector2d(1024.0, 750.0)).squaredNorm() / corner_px2;
        ideal += 0.3 * (1.0 - r2) * azimuth[g];
        Eigen::Vector2d seen = truth.Sensor(ideal) + 0.03 * Eigen::Vector2d(noise(), noise());
        if ((i * 7 + j * 3) % 53 == 0) seen += Eigen::Vector2d(0.0, 2.5);  // a mislocated crossing
        grids[static_cast<std::size_t>(g)].sensor_px.push_back(seen);
        grids[static_cast<std::size_t>(g)].index.emplace_back(i, j);
      }
    }
  }
  const LensDistortion fitted = FitLensDistortion(grids, width, height, LensOptions{});
  EXPECT_NEAR(fitted.k_per_px2 * corner_px2, 0.0008, 0.00002);
  EXPECT_LT(std::abs(fitted.k_per_px2 - truth.k_per_px2), 4.0 * fitted.k_uncertainty_per_px2);
  EXPECT_LT(fitted.residual_across_px, 0.03);
  // Too few crossings, and a distortion no telecentric lens has, are refused with the reason.
  std::vector<IndexedCrossings> few = grids;
  few[0].sensor_px.resize(50);
  few[0].index.resize(50);
  few[1].sensor_px.resize(50);
  few[1].index.resize(50);
  EXPECT_NE(ErrorOf([&] { FitLensDistortion(few, width, height, LensOptions{}); })
                .find("too few crossings on the flat frame to estimate the lens's distortion (100 indexed, "
                      "need 200)"),
            std::string::npos);
  LensOptions strict;
  strict.max_corner_fraction = 0.0005;
  EXPECT_NE(ErrorOf([&] {
              FitLensDistortion(grids, width, height, strict);
            }).find("% at the frame's corner, more than the 0.05 % a bi-telecentric lens has"),
            std::string::npos);
}

TEST_F(CalibrationTest, BadFramesAreRefusedWithWhichAndWhy) {
  const std::vector<std::uint8_t> small = EncodePng(cv::Mat(100, 100, CV_8UC3, cv::Scalar(9, 9, 9)));
  EXPECT_NE(ErrorOf([&] {
              Calibrate(*pillars_, small, TargetSpec{}, {});
            }).find("flat frame: frame's PNG header declares 100 x 100 px"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { Calibrate(small, *flat_, TargetSpec{}, {}); }).find("pillar frame"),
            std::string::npos);
  const std::vector<std::uint8_t> lens_cap = EncodePng(cv::Mat(1500, 2048, CV_8UC3, cv::Scalar(2, 2, 2)));
  EXPECT_NE(ErrorOf([&] {
              Calibrate(*pillars_, lens_cap, TargetSpec{}, {});
            }).find("no grid in the blue channel of the flat frame"),
            std::string::npos);
  // A flat frame where the pillar frame should be: no shadows.
  EXPECT_NE(ErrorOf([&] { Calibrate(*flat_, *flat_, TargetSpec{}, {}); }).find("pillars not found"),
            std::string::npos);
  // A spec with one row more than the target: its centre would be half a pitch off the frame's,
  // where no placement tells the rows apart.
  TargetSpec bigger;
  bigger.rows = 5;
  const std::string placement = ErrorOf([&] { Calibrate(*pillars_, *flat_, bigger, {}); });
  EXPECT_NE(placement.find("pillar target placement: the target's centre is found at"), std::string::npos)
      << placement;
  EXPECT_NE(placement.find("rows and cols"), std::string::npos) << placement;
  // A spec with two rows fewer: the frame shows pillars beyond it.
  TargetSpec smaller;
  smaller.rows = 2;
  EXPECT_NE(
      ErrorOf([&] { Calibrate(*pillars_, *flat_, smaller, {}); }).find("outside the target spec's 2 rows"),
      std::string::npos);
}

// A hand-placed target: shifted so that its last column is outside the red grid, rotated by the
// 5 deg the operator may leave, with pillars on the grids' edges.
TEST_F(CalibrationTest, UsesThePillarsItCanSeeOfAShiftedRotatedTarget) {
  sim::CalibrationSetSpec shifted = *spec_;
  shifted.target.offset_u_um = 900.0;
  shifted.target.offset_v_um = -400.0;
  shifted.target.rotation_deg = 5.0;
  const sim::Scene scene = sim::PillarScene(shifted);
  // The premises, from the simulator's geometry: column 5 is outside the red grid, some pillar
  // straddles a grid's edge (within 100 um), and the target still shows most of its pillars.
  const std::set<PillarIndex> red_inside = PillarsInside(scene, true, 0.0);
  const std::set<PillarIndex> blue_inside = PillarsInside(scene, false, 0.0);
  for (int row = 0; row < 4; ++row) EXPECT_FALSE(red_inside.contains({row, 5})) << "row " << row;
  const std::set<PillarIndex> red_edge = PillarsOnEdge(scene, true, 100.0);
  const std::set<PillarIndex> blue_edge = PillarsOnEdge(scene, false, 100.0);
  ASSERT_FALSE(red_edge.empty() && blue_edge.empty());

  const std::vector<std::uint8_t> pillars = EncodePng(sim::Render(scene).colour);
  const Calibration c = Calibrate(pillars, *flat_, TargetSpec{}, {});
  const sim::DeviceTruth& truth = shifted.device;
  EXPECT_NEAR(c.red.theta_deg.value, truth.red.theta_deg, 0.05);
  EXPECT_NEAR(c.blue.phi_deg.value, truth.blue.phi_deg, 0.05);
  EXPECT_NEAR(c.pixel_pitch_um.value, truth.pixel_pitch_um, 0.0005 * truth.pixel_pitch_um);
  // Every pillar used is one whose shadow is wholly inside that channel's grid: so the indices
  // are the target's (an index off by a column would name a pillar outside the red grid), and
  // no pillar on an edge was used.
  for (const auto& [used, inside, edge, name] :
       {std::tuple{&c.red.pillars_used, &red_inside, &red_edge, "red"},
        std::tuple{&c.blue.pillars_used, &blue_inside, &blue_edge, "blue"}}) {
    for (const PillarIndex& pillar : *used) {
      EXPECT_TRUE(inside->contains(pillar)) << name << " used (" << pillar.row << ", " << pillar.col << ")";
      EXPECT_FALSE(edge->contains(pillar)) << name << " used (" << pillar.row << ", " << pillar.col << ")";
    }
    EXPECT_TRUE(std::is_sorted(used->begin(), used->end()));
    // The pillars well inside (by a line period) are used, all but a few, in both channels (in
    // blue, before its shadows were measured by their model fit, only half of them).
    const bool red = std::string(name) == "red";
    const std::size_t well_inside = PillarsInside(scene, red, red ? 190.0 : 380.0).size();
    EXPECT_GE(used->size(), well_inside - 2) << name;
  }
  EXPECT_LE(c.pixel_pitch_um.uncertainty / c.pixel_pitch_um.value, 0.00025);
  // The record says which pillars were used, through its JSON.
  EXPECT_EQ(CalibrationFromJson(CalibrationToJson(c)).red.pillars_used, c.red.pillars_used);

  // The same frame against a stricter uncertainty than it can meet: refused, saying why.
  CalibrationOptions strict;
  strict.pillars.max_pitch_height_error_um = 3e-5;  // 1e-5 % at 300 um
  const std::string error = ErrorOf([&] { Calibrate(pillars, *flat_, TargetSpec{}, strict); });
  EXPECT_NE(error.find("too few pillars for the pixel pitch's uncertainty (red: " +
                       std::to_string(c.red.pillars_used.size()) + " usable of "),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("more than the 1e-05 % (3e-05 um of height at 300 um, k = 1) required"),
            std::string::npos)
      << error;
  EXPECT_NE(error.find("would be needed at this scatter"), std::string::npos) << error;
}

// A target mostly outside the grids (its centre beyond the frame's corner): too few pillars
// remain. (With 8 pillars inside each grid, as this test had until the shadows were measured by
// their model fit, the pitch now meets its uncertainty: only fewer than 4 per channel refuse.)
TEST_F(CalibrationTest, FailsWhenTooFewPillarsRemainAndSaysHowMany) {
  sim::CalibrationSetSpec outside = *spec_;
  outside.target.offset_u_um = 9500.0;
  outside.target.offset_v_um = 7300.0;
  outside.target.rotation_deg = 1.0;
  const sim::Scene scene = sim::PillarScene(outside);
  // The premise: fewer pillars inside either grid than a channel's lattice fit needs.
  const std::size_t red_inside = PillarsInside(scene, true, 0.0).size();
  const std::size_t blue_inside = PillarsInside(scene, false, 0.0).size();
  ASSERT_LT(red_inside, 4u) << red_inside;
  ASSERT_LT(blue_inside, 4u) << blue_inside;
  ASSERT_GT(red_inside + blue_inside, 0u);
  const std::vector<std::uint8_t> pillars = EncodePng(sim::Render(scene).colour);
  const std::string error = ErrorOf([&] { Calibrate(pillars, *flat_, TargetSpec{}, {}); });
  EXPECT_NE(error.find("too few pillars"), std::string::npos) << error;
  EXPECT_NE(error.find("(red: "), std::string::npos) << error;
  EXPECT_NE(error.find(" usable of "), std::string::npos) << error;
  EXPECT_NE(error.find("; blue: "), std::string::npos) << error;
  EXPECT_NE(error.find("centre the target under the grids"), std::string::npos) << error;
}

TEST(CalibrationOptions, PillarLimitsAreChecked) {
  CalibrationOptions options;
  options.pillars.min_pillars_per_channel = 3;
  EXPECT_NE(options.Check().find("at least 4"), std::string::npos);
  options = {};
  options.pillars.max_target_rotation_deg = 45.0;
  EXPECT_NE(options.Check().find("quarter turn"), std::string::npos);
  options = {};
  options.pillars.max_target_offset_um = 1600.0;  // the default target's half pitch is 1500 um
  EXPECT_NE(ErrorOf([&] {
              Calibrate(std::vector<std::uint8_t>{}, std::vector<std::uint8_t>{}, TargetSpec{}, options);
            }).find("must be below half the target's pillar pitch"),
            std::string::npos);
}

TEST(TargetSpec, ParsesTheDocumentedKeysStrictly) {
  const TargetSpec spec = TargetSpecFromJson({{"pillarPitchUm", 2500},
                                              {"pillarHeightUm", 250},
                                              {"pillarDiameterUm", 350},
                                              {"rows", 3},
                                              {"cols", 5}});
  EXPECT_EQ(spec.pillar_pitch_um, 2500);
  EXPECT_EQ(spec.cols, 5);
  EXPECT_NE(ErrorOf([] {
              TargetSpecFromJson({{"pillarPitchUm", 3000}});
            }).find("target.pillarHeightUm is missing"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              TargetSpecFromJson({{"pillarPitchUm", 3000},
                                  {"pillarHeightUm", 300},
                                  {"pillarDiameterUm", 400},
                                  {"rows", "four"},
                                  {"cols", 6}});
            }).find("target.rows has the wrong type"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              TargetSpecFromJson({{"pillarPitchUm", 3000},
                                  {"pillarHeightUm", -1},
                                  {"pillarDiameterUm", 400},
                                  {"rows", 4},
                                  {"cols", 6}});
            }).find("pillarHeightUm must be > 0"),
            std::string::npos);
}

}  // namespace
}  // namespace rivet::core
