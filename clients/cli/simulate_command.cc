#include "clients/cli/simulate_command.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "clients/cli/exit_codes.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"
#include "core/sim/truth.h"
#include "core/util/error.h"

namespace rivet::client {
namespace {

namespace fs = std::filesystem;

// `--scene preset:NAME` and `--calibration-set preset:default` name built-in documents, so that
// a frame can be made without writing a JSON file first.
constexpr std::string_view kPresetPrefix = "preset:";
// The region mask holds sim::Region values 0..3, which look black in any viewer; scaled by 80
// they become the grey levels 0, 80, 160, 240, still one value per region.
constexpr int kMaskDisplayScale = 80;

struct SimulateOptions {
  std::string scene;
  std::string calibration_set;
  bool list_presets = false;
  std::string output;
  std::string raw;
  std::string truth;
  std::string mask;
};

bool IsPreset(const std::string& argument) { return argument.starts_with(kPresetPrefix); }

// One line: an OpenCV message may carry a trailing newline, and rivetctl prints one line per error.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text;
}

// Why `path` could not be written, in words the user can act on; `detail` is the library's
// reason when it gave one, `saved_errno` the errno right after the failure.
[[noreturn]] void ThrowCannotWrite(const std::string& path, const std::string& detail, int saved_errno) {
  std::error_code ec;
  const fs::path parent = fs::path(path).parent_path();
  std::string reason;
  if (path.empty()) {
    reason = "the file name is empty";
  } else if (!parent.empty() && !fs::is_directory(parent, ec)) {
    reason = "folder '" + parent.string() + "' does not exist";
  } else if (fs::is_directory(path, ec)) {
    reason = "it is a folder";
  } else if (!detail.empty()) {
    reason = OneLine(detail);
  } else if (saved_errno != 0) {
    reason = std::strerror(saved_errno);
  } else {
    reason = "the write failed";
  }
  throw core::InvalidInputError("cannot write '" + path + "': " + reason);
}

std::string DescribeImage(const cv::Mat& image) {
  return std::to_string(image.cols) + " x " + std::to_string(image.rows) + ", " +
         (image.depth() == CV_8U ? "8" : "16") + "-bit, " + std::to_string(image.channels()) +
         (image.channels() == 1 ? " channel" : " channels");
}

void WriteImage(const std::string& path, const cv::Mat& image, const std::string& what) {
  bool written = false;
  std::string detail;
  errno = 0;
  try {
    written = cv::imwrite(path, image);
  } catch (const cv::Exception& error) {
    // An extension OpenCV has no encoder for, or a depth the format cannot hold.
    detail = error.err;
  }
  const int saved_errno = errno;
  if (!written) ThrowCannotWrite(path, detail, saved_errno);
  std::printf("wrote %s (%s, %s)\n", path.c_str(), what.c_str(), DescribeImage(image).c_str());
}

void WriteJson(const std::string& path, const nlohmann::json& json, const std::string& what) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (out) {
    out << json.dump(2) << '\n';
    out.close();
  }
  // close() flushes, so a full disk shows here rather than being lost.
  if (!out) ThrowCannotWrite(path, "", errno);
  std::printf("wrote %s (%s)\n", path.c_str(), what.c_str());
}

sim::Scene SceneArgument(const std::string& argument) {
  if (IsPreset(argument)) return sim::PresetScene(argument.substr(kPresetPrefix.size()));
  return sim::LoadScene(argument);
}

sim::CalibrationSetSpec CalibrationSetArgument(const std::string& argument) {
  if (IsPreset(argument)) {
    const std::string name = argument.substr(kPresetPrefix.size());
    if (name != "default") {
      throw core::InvalidInputError("unknown calibration-set preset '" + name +
                                    "'; the only one is 'default'");
    }
    return sim::CalibrationSetSpec{};
  }
  try {
    return sim::LoadCalibrationSet(argument);
  } catch (const nlohmann::json::exception& error) {
    // CalibrationSetFromJson indexes "target" before checking that it is an object, so a
    // document like {"target": 5} surfaces as a JSON library error; it is still bad input.
    throw core::InvalidInputError("calibration set file '" + argument + "' cannot be used: " + error.what());
  }
}

// Everything a calibration can be judged against: the device it should find and the target as
// actually placed (its offset and rotation are what the calibration does not know beforehand).
nlohmann::json DeviceTruthDocument(const sim::CalibrationSetSpec& spec) {
  nlohmann::json target = sim::PillarTargetToJson(spec.target);
  target.erase("present");  // a calibration set's target is always there
  return {{"device", sim::DeviceTruthToJson(spec.device)}, {"target", target}, {"seed", spec.seed}};
}

void RunScene(const SimulateOptions& options) {
  const sim::Scene scene = SceneArgument(options.scene);
  sim::RenderOptions render_options;
  // The raw frame and the irradiance planes cost about 100 MB more; keep them only when asked.
  render_options.keep_raw = !options.raw.empty();
  const sim::RenderedFrame frame = sim::Render(scene, render_options);
  // The colour frame is BGR in memory, which is the order cv::imwrite expects.
  WriteImage(options.output, frame.colour, "colour frame");
  if (!options.raw.empty()) {
    WriteImage(options.raw, frame.raw, "raw Bayer RGGB frame, 12-bit counts");
  }
  if (!options.truth.empty()) {
    WriteJson(options.truth, sim::TruthToJson(scene, sim::ComputeRivetTruth(scene)), "ground truth");
  }
  if (!options.mask.empty()) {
    const cv::Mat1b visible = sim::RegionMask(scene) * kMaskDisplayScale;
    WriteImage(options.mask, visible, "region mask, 80 x region");
  }
}

void RunCalibrationSet(const SimulateOptions& options) {
  const sim::CalibrationSetSpec spec = CalibrationSetArgument(options.calibration_set);
  const fs::path dir = options.output;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw core::InvalidInputError("cannot write into '" + dir.string() + "': it exists and is not a folder");
  }
  fs::create_directories(dir, ec);
  if (ec) {
    throw core::InvalidInputError("cannot create folder '" + dir.string() + "': " + ec.message());
  }
  // One frame at a time, so that only one rendering is held in memory.
  WriteImage((dir / "pillars.png").string(), sim::Render(sim::PillarScene(spec)).colour,
             "pillar target frame");
  WriteImage((dir / "flat.png").string(), sim::Render(sim::FlatScene(spec)).colour, "flat plate frame");
  WriteJson((dir / "target.json").string(), sim::TargetSpecJson(spec.target),
            "target spec for the calibration");
  WriteJson((dir / "device_truth.json").string(), DeviceTruthDocument(spec), "device and target truth");
}

void RunListPresets() {
  for (const std::string& name : sim::PresetNames()) std::printf("%s\n", name.c_str());
}

// The flag combinations CLI11 cannot express as one rule, and the output folders, checked before
// any rendering; each refusal is one line saying what to do.
void CheckFlags(const CLI::App& command, const SimulateOptions& options) {
  const bool scene = command.count("--scene") > 0;
  const bool calibration_set = command.count("--calibration-set") > 0;
  const bool list_presets = options.list_presets;
  const bool output = command.count("-o") > 0;
  const bool scene_files = command.count("--raw") + command.count("--truth") + command.count("--mask") > 0;
  if (static_cast<int>(scene) + static_cast<int>(calibration_set) + static_cast<int>(list_presets) != 1) {
    throw std::invalid_argument(
        "simulate: give exactly one of --scene, --calibration-set or --list-presets (see simulate --help)");
  }
  if (list_presets && (output || scene_files)) {
    throw std::invalid_argument("simulate: --list-presets takes no output options");
  }
  if (calibration_set && scene_files) {
    throw std::invalid_argument("simulate: --raw, --truth and --mask go with --scene, not --calibration-set");
  }
  if ((scene || calibration_set) && (!output || options.output.empty())) {
    throw std::invalid_argument(scene ? "simulate --scene needs -o IMAGE.png"
                                      : "simulate --calibration-set needs -o DIR");
  }
  for (const auto& [flag, value] :
       {std::pair{"--scene", &options.scene}, std::pair{"--calibration-set", &options.calibration_set},
        std::pair{"--raw", &options.raw}, std::pair{"--truth", &options.truth},
        std::pair{"--mask", &options.mask}}) {
    if (command.count(flag) > 0 && value->empty()) {
      throw std::invalid_argument(std::string("simulate: ") + flag + " needs a file name");
    }
  }
  // A render takes seconds; a mistyped output folder should not cost them. (The folder of
  // --calibration-set is created, so only the --scene files are checked.)
  if (scene) {
    for (const std::string* path : {&options.output, &options.raw, &options.truth, &options.mask}) {
      const fs::path parent = fs::path(*path).parent_path();
      std::error_code ec;
      if (!path->empty() && !parent.empty() && !fs::is_directory(parent, ec)) {
        throw core::InvalidInputError("cannot write '" + *path + "': folder '" + parent.string() +
                                      "' does not exist");
      }
    }
  }
}

}  // namespace

void AddSimulateCommand(CLI::App& app, int& exit_code) {
  // Shared with the callback, which outlives this function: CLI11 writes the flags into it.
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* simulate = app.add_subcommand(
      "simulate", "render simulated frames of the head with their ground truth (offline, no server)");
  simulate->add_option("--scene", options->scene,
                       "scene JSON (docs/scene-format.md), or preset:NAME for a built-in scene");
  simulate->add_option("--calibration-set", options->calibration_set,
                       "calibration-set JSON (docs/scene-format.md), or preset:default");
  simulate->add_flag("--list-presets", options->list_presets, "print the names of the scene presets");
  simulate->add_option("-o,--output", options->output,
                       "with --scene: the colour frame PNG; with --calibration-set: the output folder, "
                       "which receives pillars.png, flat.png, target.json and device_truth.json");
  simulate->add_option("--raw", options->raw,
                       "also write the raw 4096 x 3000 16-bit Bayer RGGB PNG (12-bit counts)");
  simulate->add_option("--truth", options->truth,
                       "also write the ground truth JSON (mean height, verdict, ...)");
  simulate->add_option("--mask", options->mask,
                       "also write the region mask PNG, 8-bit, scaled by 80 to be visible: "
                       "0 skin, 80 ring, 160 head, 240 pillar");
  simulate->footer(
      "Forms:\n"
      "  rivetctl simulate --scene SCENE.json|preset:NAME -o IMAGE.png [--raw RAW.png] [--truth TRUTH.json] "
      "[--mask MASK.png]\n"
      "  rivetctl simulate --calibration-set DEVICE.json|preset:default -o DIR\n"
      "  rivetctl simulate --list-presets\n"
      "Scene and calibration-set formats: docs/scene-format.md.");
  simulate->callback([simulate, options, &exit_code] {
    CheckFlags(*simulate, *options);
    if (options->list_presets) {
      RunListPresets();
    } else if (!options->scene.empty()) {
      RunScene(*options);
    } else {
      RunCalibrationSet(*options);
    }
    exit_code = kExitOk;
  });
}

}  // namespace rivet::client
