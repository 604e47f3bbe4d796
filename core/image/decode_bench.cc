// PNG intake, side by side in one run (issue 26): the fast reader (DecodeFrame: png_reader.h),
// the same checks through libpng (DecodeFrameWithLibpng, the reference) and OpenCV's decoder
// (cv::imdecode, as a new user would decode: the pixels only, no checks and no float planes), on
// the simulator's nominal frame in each encoding the head delivers: 8- and 16-bit RGB as OpenCV
// writes them, and the raw Bayer frame (12-bit counts in 16-bit samples). One thread.
//
//   build/release/bench/decode_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Compare ratios within one run: machines differ by a factor of several.
#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <vector>

#include "core/image/frame.h"
#include "core/sim/renderer.h"
#include "core/sim/scene.h"

namespace {

using namespace rivet;

enum class Encoding { kRgb8, kRgb16, kBayer };

const std::vector<std::uint8_t>& Frame(Encoding encoding) {
  static const auto frames = [] {
    sim::Scene scene = sim::PresetScene("nominal");
    const sim::RenderedFrame eight = sim::Render(scene, {.keep_raw = true});
    scene.sensor.colour_bits = 16;
    const sim::RenderedFrame sixteen = sim::Render(scene);
    return std::vector<std::vector<std::uint8_t>>{
        core::EncodePng(eight.colour), core::EncodePng(sixteen.colour), core::EncodePng(eight.raw)};
  }();
  return frames[static_cast<int>(encoding)];
}

void SetCounters(benchmark::State& state, Encoding encoding) {
  state.counters["png_MiB"] = static_cast<double>(Frame(encoding).size()) / (1 << 20);
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * Frame(encoding).size()));
}

void BM_DecodeFrame(benchmark::State& state, Encoding encoding) {
  cv::setNumThreads(1);
  const std::vector<std::uint8_t>& png = Frame(encoding);
  for (auto _ : state) benchmark::DoNotOptimize(core::DecodeFrame(png).red.data);
  SetCounters(state, encoding);
}

void BM_DecodeFrameWithLibpng(benchmark::State& state, Encoding encoding) {
  cv::setNumThreads(1);
  const std::vector<std::uint8_t>& png = Frame(encoding);
  for (auto _ : state) benchmark::DoNotOptimize(core::DecodeFrameWithLibpng(png).red.data);
  SetCounters(state, encoding);
}

void BM_OpenCvImdecode(benchmark::State& state, Encoding encoding) {
  cv::setNumThreads(1);
  const std::vector<std::uint8_t>& png = Frame(encoding);
  for (auto _ : state) benchmark::DoNotOptimize(cv::imdecode(png, cv::IMREAD_UNCHANGED).data);
  SetCounters(state, encoding);
}

BENCHMARK_CAPTURE(BM_DecodeFrame, rgb8, Encoding::kRgb8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeFrameWithLibpng, rgb8, Encoding::kRgb8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenCvImdecode, rgb8, Encoding::kRgb8)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeFrame, rgb16, Encoding::kRgb16)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeFrameWithLibpng, rgb16, Encoding::kRgb16)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenCvImdecode, rgb16, Encoding::kRgb16)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeFrame, bayer, Encoding::kBayer)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DecodeFrameWithLibpng, bayer, Encoding::kBayer)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_OpenCvImdecode, bayer, Encoding::kBayer)->Unit(benchmark::kMillisecond);

}  // namespace
