// Writes the fuzz targets' seed corpora, one folder per target under OUTPUT_DIR, from what the
// unit tests use: the simulator's preset scenes, storage's test records (a calibration and
// measurements with every field set), the default target spec, page tokens of real keys, and
// small frames of each accepted encoding. Run at build time by the fuzz preset, so that the
// seeds always follow the current formats and nothing binary is checked in.
//
// Usage: fuzz_seeds OUTPUT_DIR
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/calibration/calibration.h"
#include "core/image/frame.h"
#include "core/sim/calibration_set.h"
#include "core/sim/scene.h"
#include "server/auth/policy_examples.h"
#include "storage/rows/page_token.h"
#include "storage/rows/point_codec.h"
#include "storage/testing/test_records.h"

namespace {

namespace fs = std::filesystem;

void Write(const fs::path& dir, const std::string& name, const std::vector<std::uint8_t>& bytes) {
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void Write(const fs::path& dir, const std::string& name, const std::string& text) {
  Write(dir, name, std::vector<std::uint8_t>(text.begin(), text.end()));
}

// A 64 x 64 frame (the frame target's format) with a grid of bright lines, as the head sees.
cv::Mat GridImage(int type, int side, double full_scale) {
  cv::Mat image(side, side, type, cv::Scalar::all(0.1 * full_scale));
  for (int at = 3; at < side; at += 9) {
    cv::line(image, {at, 0}, {at, side - 1},
             cv::Scalar(0.9 * full_scale, 0.2 * full_scale, 0.6 * full_scale));
    cv::line(image, {0, at}, {side - 1, at},
             cv::Scalar(0.3 * full_scale, 0.2 * full_scale, 0.9 * full_scale));
  }
  return image;
}

void FrameSeeds(const fs::path& dir) {
  Write(dir, "rgb8.png", rivet::core::EncodePng(GridImage(CV_8UC3, 64, 255.0)));
  Write(dir, "rgb16.png", rivet::core::EncodePng(GridImage(CV_16UC3, 64, 65535.0)));
  Write(dir, "raw12.png", rivet::core::EncodePng(GridImage(CV_16UC1, 128, 4095.0)));
  Write(dir, "wrong_size.png", rivet::core::EncodePng(GridImage(CV_8UC3, 48, 255.0)));
}

void JsonSeeds(const fs::path& root) {
  for (const std::string& name : rivet::sim::PresetNames()) {
    Write(root / "scene_json_fuzz", name + ".json",
          rivet::sim::SceneToJson(rivet::sim::PresetScene(name)).dump());
  }
  // Small devices, which the scene target also renders.
  for (const std::string name : {"nominal", "flat_plate", "raw_glitter"}) {
    rivet::sim::Scene scene = rivet::sim::PresetScene(name);
    scene.device.width_px = 96;
    scene.device.height_px = 72;
    scene.rivet.centre_u_mm = scene.rivet.centre_v_mm = 0.0;
    if (!scene.Check().empty()) continue;
    Write(root / "scene_json_fuzz", name + "_96x72.json", rivet::sim::SceneToJson(scene).dump());
  }
  const rivet::sim::CalibrationSetSpec set;
  const nlohmann::json scene = rivet::sim::SceneToJson(rivet::sim::PillarScene(set));
  Write(root / "calibration_set_json_fuzz", "default.json",
        nlohmann::json{{"name", set.name},
                       {"seed", set.seed},
                       {"device", scene["device"]},
                       {"target", scene["pillars"]},
                       {"appearance", scene["appearance"]},
                       {"sensor", scene["sensor"]}}
            .dump());
  Write(root / "calibration_set_json_fuzz", "empty.json", std::string("{}"));
  Write(root / "calibration_json_fuzz", "record.json",
        rivet::core::CalibrationToJson(rivet::storage::testing::MakeCalibration("RH-0001")).dump());
  rivet::core::TargetSpec target;
  Write(root / "target_json_fuzz", "default.json", rivet::core::TargetSpecToJson(target).dump());
  target.rows = 5;
  target.pillar_pitch_um = 2500.0;
  Write(root / "target_json_fuzz", "five_rows.json", rivet::core::TargetSpecToJson(target).dump());
}

void StorageSeeds(const fs::path& root) {
  Write(root / "page_token_fuzz", "first", rivet::storage::EncodePageToken({1700000000000000, 1}));
  Write(root / "page_token_fuzz", "extremes", rivet::storage::EncodePageToken({-1, INT64_MAX}));
  std::mt19937_64 rng(11);
  for (const int count : {0, 1, 12}) {
    // Appended, not "r" + to_string: gcc 12's -Wrestrict misreads the operator+ (a known false
    // positive) and the release preset builds this file with -Werror.
    std::string result_id = "r";
    result_id += std::to_string(count);
    const rivet::storage::MeasurementRecord record =
        rivet::storage::testing::MakeMeasurement(rng, result_id, "RH-0001", 1, count, count);
    std::vector<std::uint8_t> input = {static_cast<std::uint8_t>(rivet::storage::kPointEncoding)};
    const std::vector<std::uint8_t> blob = rivet::storage::EncodePoints(record.result.points);
    input.insert(input.end(), blob.begin(), blob.end());
    Write(root / "point_codec_fuzz", std::to_string(count) + "_points", input);
  }
}

}  // namespace

// Policy files as the policy tests write them: every kind of identity, and the smallest.
void PolicySeeds(const fs::path& dir) {
  Write(dir, "plant.json", std::string(rivet::server::examples::kPlantPolicy));
  Write(dir, "empty.json", std::string(rivet::server::examples::kEmptyPolicy));
}

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_seeds OUTPUT_DIR\n");
    return 2;
  }
  const fs::path root = argv[1];
  FrameSeeds(root / "frame_fuzz");
  JsonSeeds(root);
  StorageSeeds(root);
  PolicySeeds(root / "policy_fuzz");
  return 0;
}
