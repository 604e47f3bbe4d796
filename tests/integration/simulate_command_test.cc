// The built rivetctl's offline simulator: `rivetctl simulate` writes frames that read back in the
// formats DEVICE.md section 6 promises, a truth that matches the scene, and refuses bad input
// with exit code 2. Each render takes a second or two, so every case renders at most once.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tests/integration/server_process.h"

namespace rivet::testing {
namespace {

std::string Rivetctl() { return (BinaryDir() / "rivetctl").string(); }

nlohmann::json ReadJson(const std::filesystem::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << "cannot open " << path;
  return nlohmann::json::parse(in);
}

TEST(SimulateCommand, PresetSceneWritesFramesAndTruth) {
  TempDir dir;
  const std::string colour = (dir.path() / "X.png").string();
  const std::string raw = (dir.path() / "R.png").string();
  const std::string truth = (dir.path() / "T.json").string();
  const std::string mask = (dir.path() / "M.png").string();
  const CommandResult result = RunCommand({Rivetctl(), "simulate", "--scene", "preset:nominal", "-o", colour,
                                           "--truth", truth, "--raw", raw, "--mask", mask});
  ASSERT_EQ(result.exit_code, 0) << result.output;
  // One line per file written.
  for (const std::string& path : {colour, raw, truth, mask}) {
    EXPECT_NE(result.output.find("wrote " + path), std::string::npos) << result.output;
  }

  const cv::Mat colour_image = cv::imread(colour, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(colour_image.cols, 2048);
  EXPECT_EQ(colour_image.rows, 1500);
  EXPECT_EQ(colour_image.type(), CV_8UC3);

  const cv::Mat raw_image = cv::imread(raw, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(raw_image.cols, 4096);
  EXPECT_EQ(raw_image.rows, 3000);
  EXPECT_EQ(raw_image.type(), CV_16UC1);
  double raw_max = 0.0;
  cv::minMaxLoc(raw_image, nullptr, &raw_max);
  EXPECT_LE(raw_max, 4095.0) << "the raw frame holds 12-bit counts";

  const nlohmann::json truth_json = ReadJson(truth);
  EXPECT_TRUE(truth_json.at("hasRivet").get<bool>());
  EXPECT_NEAR(truth_json.at("meanHeightUm").get<double>(), 40.0, 0.5);
  EXPECT_EQ(truth_json.at("expectedVerdict").get<std::string>(), "PASS");
  EXPECT_EQ(truth_json.at("scene").get<std::string>(), "nominal");

  // The mask is Region x 80: the head (2) at the frame centre, skin (0) in the corner.
  const cv::Mat mask_image = cv::imread(mask, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(mask_image.type(), CV_8UC1);
  EXPECT_EQ(mask_image.at<std::uint8_t>(750, 1024), 160);
  EXPECT_EQ(mask_image.at<std::uint8_t>(10, 10), 0);
}

TEST(SimulateCommand, UnknownSceneKeyExitsWithTwoAndNamesIt) {
  TempDir dir;
  const std::filesystem::path scene = dir.path() / "scene.json";
  std::ofstream(scene) << R"({"rivet": {"hieght_um": 5}})";
  const CommandResult result =
      RunCommand({Rivetctl(), "simulate", "--scene", scene.string(), "-o", (dir.path() / "X.png").string()});
  EXPECT_EQ(result.exit_code, 2) << result.output;
  EXPECT_NE(result.output.find("hieght_um"), std::string::npos) << result.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "X.png"));
}

TEST(SimulateCommand, CalibrationSetWritesFourFiles) {
  TempDir dir;
  const std::filesystem::path out = dir.path() / "set";  // created by the command
  const CommandResult result =
      RunCommand({Rivetctl(), "simulate", "--calibration-set", "preset:default", "-o", out.string()});
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* name : {"pillars.png", "flat.png", "target.json", "device_truth.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / name)) << name << "\n" << result.output;
  }
  EXPECT_EQ(ReadJson(out / "target.json").at("pillarPitchUm").get<double>(), 3000.0);
  const nlohmann::json device_truth = ReadJson(out / "device_truth.json");
  EXPECT_EQ(device_truth.at("device").at("width_px").get<int>(), 2048);
  EXPECT_EQ(device_truth.at("target").at("rotation_deg").get<double>(), 0.8);
  const cv::Mat pillars = cv::imread((out / "pillars.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(pillars.cols, 2048);
  EXPECT_EQ(pillars.rows, 1500);
}

// None of these renders: the flags and output folders are checked first.
TEST(SimulateCommand, BadFlagsExitWithTwo) {
  TempDir dir;
  const std::string image = (dir.path() / "X.png").string();
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"simulate"},
           {"simulate", "--scene", "preset:nominal", "--list-presets"},
           {"simulate", "--scene", "preset:nominal", "--calibration-set", "preset:default", "-o", image},
           {"simulate", "--scene", "preset:nominal"},
           {"simulate", "--scene", "preset:no_such_preset", "-o", image},
           {"simulate", "--calibration-set", "preset:default", "-o", image, "--truth", image},
           {"simulate", "--scene", "preset:nominal", "-o", (dir.path() / "missing" / "X.png").string()},
       }) {
    std::vector<std::string> argv = {Rivetctl()};
    argv.insert(argv.end(), args.begin(), args.end());
    const CommandResult result = RunCommand(argv);
    EXPECT_EQ(result.exit_code, 2) << args.size() << " args: " << result.output;
    EXPECT_EQ(std::count(result.output.begin(), result.output.end(), '\n'), 1) << result.output;
  }
}

TEST(SimulateCommand, ListPresets) {
  const CommandResult result = RunCommand({Rivetctl(), "simulate", "--list-presets"});
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_NE(result.output.find("nominal\n"), std::string::npos) << result.output;
  EXPECT_NE(result.output.find("pillar_target\n"), std::string::npos) << result.output;
}

}  // namespace
}  // namespace rivet::testing
