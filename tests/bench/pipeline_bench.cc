// Speed of the full analysis of one frame (nominal rivet), both methods: decode excluded and
// included, single-threaded and with the two grids on two threads, and each stage's share
// (the result's own stage times, as counters).
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "core/calibration/calibrate.h"
#include "core/pipeline.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;

struct Fixture {
  core::Calibration calibration;
  std::vector<std::uint8_t> png;
  core::ColourFrame frame;
  Fixture() {
    calibration = testing::CalibrateSimulatedDevice({});
    png = core::EncodePng(sim::Render(sim::PresetScene("nominal")).colour);
    frame = core::DecodeFrame(png);
  }
};

const Fixture& Data() {
  static const Fixture fixture;
  return fixture;
}

void BM_Measure(benchmark::State& state, core::Method method, bool parallel, bool decode) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  core::MeasureOptions options;
  options.method = method;
  options.parallel_grids = parallel;
  core::StageTimes sum;
  for (auto _ : state) {
    const core::MeasurementResult result =
        decode ? core::Measure(core::DecodeFrame(f.png), f.calibration, options)
               : core::Measure(f.frame, f.calibration, options);
    sum.channels_ms += result.times.channels_ms;
    sum.crossings_ms += result.times.crossings_ms;
    sum.grid_ms += result.times.grid_ms;
    sum.heights_ms += result.times.heights_ms;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["channels_ms"] = sum.channels_ms / n;
  state.counters["crossings_ms"] = sum.crossings_ms / n;
  state.counters["grid_ms"] = sum.grid_ms / n;
  state.counters["heights_ms"] = sum.heights_ms / n;
}

BENCHMARK_CAPTURE(BM_Measure, default_one_thread, core::Method::kDefault, false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, default_two_grid_threads, core::Method::kDefault, true, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, default_with_decode, core::Method::kDefault, true, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, paper_one_thread, core::Method::kPaper, false, false)
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
