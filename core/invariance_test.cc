// Invariance of the measurement to what changes between a head's calibration and a measurement
// in a factory (issue 10): where the projected pattern lies (the reticle drifts with temperature
// or a knock, across or along the azimuth) and how bright it is (LED ageing, a changed power
// setting). The rivet is the same in every frame, so a measurement that depends only on the
// rivet gives the same mean height from every frame, with both grids.
//
// Expected to FAIL until the core fits the lattice origin per frame and binarises from local
// levels: today a 0.5 px offset across the azimuth or a power of 0.5 loses a grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <future>
#include <string>
#include <thread>
#include <vector>

#include "core/pipeline.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "tests/sim_support.h"

namespace rivet::core {
namespace {

struct Variant {
  std::string name;
  std::function<void(sim::Scene&)> edit;
};

std::vector<Variant> Variants() {
  return {
      {"unchanged", [](sim::Scene&) {}},
      {"red offset_b +5 um (0.5 px across)", [](sim::Scene& s) { s.device.red.offset_b_um = 5.0; }},
      {"red offset_b +47 um (1/4 period)", [](sim::Scene& s) { s.device.red.offset_b_um = 47.0; }},
      {"blue offset_b +140 um", [](sim::Scene& s) { s.device.blue.offset_b_um = 140.0; }},
      {"red offset_a +60 um (along)", [](sim::Scene& s) { s.device.red.offset_a_um = 60.0; }},
      {"power 0.5", [](sim::Scene& s) { s.device.red.power = s.device.blue.power = 0.5; }},
      {"power 1.5", [](sim::Scene& s) { s.device.red.power = s.device.blue.power = 1.5; }},
  };
}

// Renders the frames on every core: rendering dominates this test's run time.
std::vector<ColourFrame> RenderAll(const std::vector<sim::Scene>& scenes) {
  std::vector<ColourFrame> frames(scenes.size());
  std::vector<std::string> errors(scenes.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < scenes.size();) {
      try {
        frames[i] = DecodeFrame(EncodePng(sim::Render(scenes[i]).colour));
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    }
  };
  std::vector<std::thread> workers(std::max(2u, std::thread::hardware_concurrency()));
  for (std::thread& worker : workers) worker = std::thread(work);
  for (std::thread& worker : workers) worker.join();
  for (std::size_t i = 0; i < scenes.size(); ++i) EXPECT_EQ(errors[i], "") << scenes[i].name;
  return frames;
}

// The same tolerances as every other measurement test: 1.5 um against the truth (so that a
// constant answer cannot pass), and 0.3 um between frames of the same rivet, about twice the
// repeatability spread of the default method after re-positioning the head (eval_measurement).
constexpr double kMaxErrorUm = 1.5;
constexpr double kMaxSpreadUm = 0.3;

TEST(Invariance, MeanHeightDoesNotDependOnPatternOffsetOrExposure) {
  std::future<Calibration> calibration =
      std::async(std::launch::async, [] { return rivet::testing::CalibrateSimulatedDevice({}); });
  const std::vector<Variant> variants = Variants();
  std::vector<sim::Scene> scenes;
  for (const Variant& variant : variants) {
    sim::Scene scene = sim::PresetScene("nominal");  // +40 um, seed 1: the same noise draw in every frame
    scene.name = variant.name;
    variant.edit(scene);
    scenes.push_back(scene);
  }
  const std::vector<ColourFrame> frames = RenderAll(scenes);
  const Calibration nominal = calibration.get();
  const double truth_um = sim::ComputeRivetTruth(scenes[0]).mean_height_um;
  double lowest_um = 1e9, highest_um = -1e9;
  std::string means;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const MeasurementResult result = Measure(frames[i], nominal, {});
    const double mean_um = result.statistics.mean_height_um;
    EXPECT_EQ(result.grids, GridUse::kBoth)
        << variants[i].name << ": " << GridUseName(result.grids) << "; " << result.reason;
    EXPECT_NEAR(mean_um, truth_um, kMaxErrorUm) << variants[i].name << ": " << result.reason;
    lowest_um = std::min(lowest_um, mean_um);
    highest_um = std::max(highest_um, mean_um);
    means += "\n  " + variants[i].name + ": " + std::to_string(mean_um) + " um, " +
             std::to_string(result.statistics.rivet_point_count) + " points, " + GridUseName(result.grids);
  }
  EXPECT_LE(highest_um - lowest_um, kMaxSpreadUm) << "mean heights of the same rivet:" << means;
}

}  // namespace
}  // namespace rivet::core
