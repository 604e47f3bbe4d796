// The built rivetctl's offline chain, as a quality engineer runs it: simulate a calibration set,
// calibrate, simulate rivets, measure them with --json (exactly one rivet.v1.MeasurementResult
// JSON object on stdout) and with an overlay; bad input exits 2 with a one-line message.
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/integration/server_process.h"

namespace rivet::testing {
namespace {

std::string Rivetctl() { return (BinaryDir() / "rivetctl").string(); }

TEST(MeasureCommand, CalibrateThenMeasureGivesTheProtobufJson) {
  TempDir dir;
  const std::string set = (dir.path() / "set").string();
  ASSERT_EQ(RunCommand({Rivetctl(), "simulate", "--calibration-set", "preset:default", "-o", set}).exit_code,
            0);
  const std::string calibration = (dir.path() / "calib.json").string();
  const CommandResult calibrated =
      RunCommand({Rivetctl(), "calibrate", "--pillars", set + "/pillars.png", "--flat", set + "/flat.png",
                  "--target", set + "/target.json", "--device-id", "SIM-7", "-o", calibration});
  ASSERT_EQ(calibrated.exit_code, 0) << calibrated.output;

  struct Case {
    const char* preset;
    const char* verdict;
    double mean_um;
  };
  for (const Case& c : {Case{"proud_150", "FAIL", 150.0}, Case{"flush", "PASS", 0.0}}) {
    const std::string frame = (dir.path() / (std::string(c.preset) + ".png")).string();
    ASSERT_EQ(RunCommand({Rivetctl(), "simulate", "--scene", std::string("preset:") + c.preset, "-o", frame})
                  .exit_code,
              0);
    const std::string overlay = (dir.path() / (std::string(c.preset) + "-overlay.png")).string();
    const CommandResult measured = RunCommand(
        {Rivetctl(), "measure", "--calibration", calibration, "--json", "--overlay", overlay, frame}, false);
    ASSERT_EQ(measured.exit_code, 0) << measured.output;
    // Exactly one JSON object on stdout.
    const nlohmann::json result = nlohmann::json::parse(measured.output);
    ASSERT_TRUE(result.is_object());
    EXPECT_EQ(result["verdict"], c.verdict) << c.preset;
    EXPECT_NEAR(result["meanHeightUm"].get<double>(), c.mean_um, 1.5) << c.preset;
    for (const char* key : {"reason", "maxAbsHeightUm", "outOfTolerancePct", "toleranceUm", "rivetPointCount",
                            "skinPointCount", "headTiltDeg", "projectors", "points"}) {
      EXPECT_TRUE(result.contains(key)) << key;
    }
    EXPECT_EQ(result["toleranceUm"], 100);
    ASSERT_EQ(result["projectors"].size(), 2u);
    EXPECT_EQ(result["projectors"][0]["projector"], "RED");
    EXPECT_EQ(result["grids"], "BOTH_GRIDS") << c.preset;
    EXPECT_EQ(result["degraded"], false) << c.preset;
    for (const char* key :
         {"latticeFitted", "patternOffsetAcrossPx", "patternOffsetAcrossUm", "saturatedCrossingCount"}) {
      EXPECT_TRUE(result["projectors"][1].contains(key)) << key;  // um too: offline has the pixel pitch
    }
    ASSERT_GT(result["points"].size(), 1000u);
    for (const char* key : {"u", "v", "heightUm", "onRivet", "outOfTolerance", "projector"}) {
      EXPECT_TRUE(result["points"][0].contains(key)) << key;
    }
    const CommandResult text =
        RunCommand({Rivetctl(), "measure", "--calibration", calibration, frame}, false);
    ASSERT_EQ(text.exit_code, 0) << text.output;
    EXPECT_NE(text.output.find("  grids both\n"), std::string::npos) << text.output;
    EXPECT_NE(text.output.find("  blue: usable, pattern offset across "), std::string::npos) << text.output;
    const cv::Mat picture = cv::imread(overlay, cv::IMREAD_UNCHANGED);
    EXPECT_EQ(picture.cols, 2048);
    EXPECT_EQ(picture.type(), CV_8UC3);
  }

  // Bad input: a missing file, a non-PNG, a wrong-size frame, an unknown method.
  const std::string text = (dir.path() / "notes.png").string();
  std::ofstream(text) << "not an image";
  const std::string small = (dir.path() / "small.png").string();
  cv::imwrite(small, cv::Mat(100, 100, CV_8UC3, cv::Scalar(1, 2, 3)));
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{Rivetctl(), "measure", "--calibration", calibration,
                                 (dir.path() / "none.png").string()},
        std::vector<std::string>{Rivetctl(), "measure", "--calibration", calibration, text},
        std::vector<std::string>{Rivetctl(), "measure", "--calibration", calibration, small},
        std::vector<std::string>{Rivetctl(), "measure", "--calibration", calibration, "--method", "magic",
                                 small}}) {
    const CommandResult refused = RunCommand(args);
    EXPECT_EQ(refused.exit_code, 2) << refused.output;
    EXPECT_EQ(std::count(refused.output.begin(), refused.output.end(), '\n'), 1) << refused.output;
  }
}

}  // namespace
}  // namespace rivet::testing
