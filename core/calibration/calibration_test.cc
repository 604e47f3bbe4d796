#include "core/calibration/calibrate.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <nlohmann/json.hpp>

#include "core/calibration/calibration.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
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
  EXPECT_EQ(c.red.shadows_found + c.blue.shadows_found >= 24, true);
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
}

TEST_F(CalibrationTest, BadFramesAreRefusedWithWhichAndWhy) {
  const std::vector<std::uint8_t> small = EncodePng(cv::Mat(100, 100, CV_8UC3, cv::Scalar(9, 9, 9)));
  EXPECT_NE(ErrorOf([&] {
              Calibrate(*pillars_, small, TargetSpec{}, {});
            }).find("flat frame: frame is 100 x 100 px"),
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
  // A spec promising more pillars than the frame shows.
  TargetSpec bigger;
  bigger.rows = 5;
  EXPECT_NE(ErrorOf([&] {
              Calibrate(*pillars_, *flat_, bigger, {});
            }).find("the target spec has 5 x 6 = 30 pillars"),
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
