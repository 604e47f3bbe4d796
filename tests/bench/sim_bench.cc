// Rendering speed of the simulator: one colour frame of a rivet scene and of the pillar target,
// with OpenCV's default thread count (both cores) and with one thread.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"

namespace {

const int kDefaultThreads = cv::getNumThreads();

void BM_RenderColourFrame(benchmark::State& state, const std::string& preset, int threads) {
  cv::setNumThreads(threads > 0 ? threads : kDefaultThreads);
  state.counters["threads"] = cv::getNumThreads();
  const rivet::sim::Scene scene = rivet::sim::PresetScene(preset);
  for (auto _ : state) {
    benchmark::DoNotOptimize(rivet::sim::Render(scene).colour.data);
  }
  cv::setNumThreads(kDefaultThreads);
}

BENCHMARK_CAPTURE(BM_RenderColourFrame, nominal_all_cores, std::string("nominal"), -1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderColourFrame, nominal_one_thread, std::string("nominal"), 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderColourFrame, raw_glitter_all_cores, std::string("raw_glitter"), -1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RenderColourFrame, pillar_target_all_cores, std::string("pillar_target"), -1)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
