#include "server/cameras/camera.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <random>

#include "core/image/frame.h"
#include "core/image/pixels.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"
#include "core/util/error.h"
#include "server/cameras/genicam_camera.h"

namespace rivet::server {
namespace fs = std::filesystem;
namespace {

class NoCamera final : public Camera {
 public:
  CapturedFrame Capture(const std::string& /*simulated_scene*/) override {
    throw CameraUnavailableError(
        "this rivetd has no camera; start it with --camera genicam --camera-id ID, --camera simulated "
        "or --camera directory --spool-dir DIR, or send the frame with Measure");
  }
  CameraDescription Describe() override { return {Kind(), "", std::nullopt}; }
  std::string Kind() const override { return "none"; }
};

// A preset name, or scene JSON (an object's text, or a file holding one).
sim::Scene ResolveScene(const std::string& text) {
  const std::vector<std::string> presets = sim::PresetNames();
  if (std::find(presets.begin(), presets.end(), text) != presets.end()) {
    return sim::PresetScene(text);
  }
  if (!text.empty() && text.front() == '{') {
    const nlohmann::json json = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (json.is_discarded()) {
      throw std::invalid_argument("simulated scene is not valid JSON; see docs/scene-format.md");
    }
    return sim::SceneFromJson(json);
  }
  std::error_code error;
  if (fs::is_regular_file(text, error)) {
    return sim::LoadScene(text);
  }
  throw std::invalid_argument("simulated scene " + core::Quoted(text) +
                              " is neither a preset (rivetctl simulate --list-presets), a scene JSON "
                              "object nor a scene file");
}

class SimulatedCamera final : public Camera {
 public:
  explicit SimulatedCamera(const std::string& scene) : default_scene_(ResolveScene(scene)) {
    std::random_device device;
    next_seed_ = (static_cast<std::uint64_t>(device()) << 32) | device();
  }

  CapturedFrame Capture(const std::string& simulated_scene) override {
    sim::Scene scene = simulated_scene.empty() ? default_scene_ : ResolveScene(simulated_scene);
    // A new noise draw per frame, as a real sensor gives.
    scene.seed = next_seed_.fetch_add(1);
    CapturedFrame frame;
    frame.OwnPixels(core::PixelsFromImage(sim::Render(scene).colour));
    frame.simulated = true;
    frame.source = simulated_scene.empty() ? "configured scene" : "requested scene";
    return frame;
  }

  CameraDescription Describe() override { return {Kind(), default_scene_.name, std::nullopt}; }
  std::string Kind() const override { return "simulated"; }

 private:
  sim::Scene default_scene_;
  std::atomic<std::uint64_t> next_seed_;
};

// Takes the oldest frame file (by name) of a folder. Taking is a rename into taken/, which is
// atomic, so several rivetd processes sharing one spool folder never take the same frame.
class DirectoryCamera final : public Camera {
 public:
  explicit DirectoryCamera(fs::path spool_dir)
      : spool_dir_(std::move(spool_dir)), taken_dir_(spool_dir_ / "taken") {
    fs::create_directories(taken_dir_);
  }

  CapturedFrame Capture(const std::string& simulated_scene) override {
    if (!simulated_scene.empty()) {
      throw std::invalid_argument(
          "simulated_scene is for a simulated camera; this rivetd reads frames from " + spool_dir_.string());
    }
    for (const fs::path& candidate : SortedFrames()) {
      const fs::path taken = taken_dir_ / candidate.filename();
      std::error_code error;
      fs::rename(candidate, taken, error);
      if (error) {
        continue;  // another process took it first
      }
      CapturedFrame frame;
      frame.png = core::ReadFileBytes(taken.string());
      frame.source = taken.string();
      return frame;
    }
    throw CameraUnavailableError("the spool folder " + spool_dir_.string() + " has no frame (*.png) to take");
  }

  CameraDescription Describe() override { return {Kind(), spool_dir_.string(), std::nullopt}; }
  std::string Kind() const override { return "directory"; }

 private:
  std::vector<fs::path> SortedFrames() const {
    std::vector<fs::path> frames;
    std::error_code error;
    for (const fs::directory_entry& entry : fs::directory_iterator(spool_dir_, error)) {
      if (entry.is_regular_file() && entry.path().extension() == ".png") {
        frames.push_back(entry.path());
      }
    }
    if (error) {
      throw CameraUnavailableError("cannot read the spool folder " + spool_dir_.string() + ": " +
                                   error.message());
    }
    std::sort(frames.begin(), frames.end());
    return frames;
  }

  fs::path spool_dir_;
  fs::path taken_dir_;
};

}  // namespace

std::string CameraConfig::Check() const {
  if (kind != "none" && kind != "simulated" && kind != "directory" && kind != "genicam") {
    return "--camera '" + kind + "' must be none, simulated, directory or genicam";
  }
  if (kind == "genicam") {
    return genicam.Check();
  }
  if (kind == "directory" && spool_dir.empty()) {
    return "--camera directory needs --spool-dir DIR";
  }
  if (kind == "simulated" && scene.empty()) {
    return "--camera simulated needs --camera-scene (a preset name or a scene JSON file)";
  }
  return {};
}

void CapturedFrame::OwnPixels(core::PixelFrame frame) {
  auto owned = std::make_shared<const core::PixelFrame>(std::move(frame));
  pixels = owned->view();
  pixel_owner = std::move(owned);
}

std::unique_ptr<Camera> MakeCamera(const CameraConfig& config) {
  if (const std::string problem = config.Check(); !problem.empty()) {
    throw std::invalid_argument(problem);
  }
  if (config.kind == "simulated") {
    return std::make_unique<SimulatedCamera>(config.scene);
  }
  if (config.kind == "directory") {
    return std::make_unique<DirectoryCamera>(config.spool_dir);
  }
  if (config.kind == "genicam") {
    return std::make_unique<GenicamCamera>(config.genicam);
  }
  return std::make_unique<NoCamera>();
}

}  // namespace rivet::server
