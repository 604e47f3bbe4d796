// Speed of the full analysis of one frame (nominal rivet), in one binary so that every ratio is
// measured in one run on one machine:
//   - the full analysis, both methods: decode excluded and included, one thread and the two
//     grids on two threads, with the result's own stage times as counters;
//   - each stage of the default method alone (channels, local levels, seeds, refinement,
//     saturation check, grid links with the frame's lattice fit, skin reference), per grid, one
//     thread; the head circle's rim refinement on both channels;
//   - the naive baseline of the crossing stage: float cv::matchTemplate of each binarised
//     channel with P, threshold at 90 % of P, connected components, barycentres; both channels.
// cv::setNumThreads(1) everywhere: "one thread" means one core for OpenCV's own loops too.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

#include "core/calibration/calibrate.h"
#include "core/crossings/crossings.h"
#include "core/grid/grid.h"
#include "core/grid/head_rim.h"
#include "core/grid/skin_reference.h"
#include "core/image/channels.h"
#include "core/image/pixels.h"
#include "core/pipeline.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;

struct GridData {
  core::LocalLevels levels;
  std::vector<core::Crossing> seeds, refined;
  core::ProjectorGrid grid;
};

struct Fixture {
  core::Calibration calibration;
  std::vector<std::uint8_t> png;
  core::ColourFrame frame;
  core::ProjectorChannels channels;
  GridData red, blue;
  Fixture() {
    calibration = testing::CalibrateSimulatedDevice({});
    png = core::EncodePng(sim::Render(sim::PresetScene("nominal")).colour);
    frame = core::DecodeFrame(png);
    channels = core::SeparateProjectors(frame, calibration);
    for (const bool is_red : {true, false}) {
      GridData& data = is_red ? red : blue;
      const cv::Mat1f& channel = is_red ? channels.red : channels.blue;
      const core::ProjectorCalibration& projector = is_red ? calibration.red : calibration.blue;
      data.levels = core::EstimateLocalLevels(channel, projector);
      data.seeds = core::DetectCrossingSeeds(channel, projector, data.levels);
      data.refined = core::RefineCrossings(channel, projector, data.seeds, data.levels);
      data.grid = core::BuildGrid(channel, projector, data.refined, frame.width_px(), frame.height_px());
    }
  }
  const cv::Mat1f& Channel(bool is_red) const { return is_red ? channels.red : channels.blue; }
  const core::ProjectorCalibration& Projector(bool is_red) const {
    return is_red ? calibration.red : calibration.blue;
  }
  const GridData& Grid(bool is_red) const { return is_red ? red : blue; }
};

const Fixture& Data() {
  static const Fixture fixture;
  return fixture;
}

// The settings whose cost issue 22 asks about, each optional: `before_issue22` measures with the
// crossings' circle alone (no rim), line centres as centroids and seeds at 0.75, as the default
// was before, so that one run gives the ratio on one machine.
void BM_Measure(benchmark::State& state, core::Method method, bool parallel, bool decode,
                bool before_issue22 = false) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  core::MeasureOptions options;
  if (before_issue22) {
    options.grid.rim.enabled = false;
    options.refinement.line_centre = core::LineCentreEstimator::kCentroid;
    options.levels.seed_fraction = 0.75;
  }
  options.method = method;
  options.parallel_grids = parallel;
  core::StageTimes sum;
  double decode_ms = 0.0;
  for (auto _ : state) {
    core::MeasurementResult result;
    if (decode) {
      const auto start = std::chrono::steady_clock::now();
      const core::ColourFrame frame = core::DecodeFrame(f.png);
      decode_ms +=
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      result = core::Measure(frame, f.calibration, options);
    } else {
      result = core::Measure(f.frame, f.calibration, options);
    }
    sum.channels_ms += result.times.channels_ms;
    sum.crossings_ms += result.times.crossings_ms;
    sum.grid_ms += result.times.grid_ms;
    sum.heights_ms += result.times.heights_ms;
    benchmark::DoNotOptimize(result.statistics.mean_height_um);
  }
  const double n = static_cast<double>(state.iterations());
  if (decode) state.counters["decode_ms"] = decode_ms / n;
  state.counters["channels_ms"] = sum.channels_ms / n;
  state.counters["crossings_ms"] = sum.crossings_ms / n;
  state.counters["grid_ms"] = sum.grid_ms / n;
  state.counters["heights_ms"] = sum.heights_ms / n;
}

// The default method's stages one at a time, one thread.
void BM_Decode(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state) benchmark::DoNotOptimize(core::DecodeFrame(f.png).width_px());
}

// A raw RGB8 frame (Capture's and raw_frame's intake) into the float planes, and beside it the
// way it was done before issue 26 (cv::split, then convertTo each plane), for the ratio in one run.
const core::PixelFrame& RawRgb8() {
  static const core::PixelFrame pixels = [] {
    cv::Mat rgb;
    cv::cvtColor(cv::imdecode(Data().png, cv::IMREAD_COLOR), rgb, cv::COLOR_BGR2RGB);
    return core::PixelsFromImage(rgb);
  }();
  return pixels;
}

void BM_RawRgb8Intake(benchmark::State& state) {
  cv::setNumThreads(1);
  const core::PixelFrame& pixels = RawRgb8();
  const core::FrameFormat format{.colour_width_px = pixels.width_px, .colour_height_px = pixels.height_px};
  for (auto _ : state) benchmark::DoNotOptimize(core::FrameFromPixels(pixels.view(), format).red.data);
}

void BM_RawRgb8IntakeSplitConvertTo(benchmark::State& state) {
  cv::setNumThreads(1);
  const core::PixelFrame& pixels = RawRgb8();
  const cv::Mat interleaved(pixels.height_px, pixels.width_px, CV_8UC3,
                            const_cast<std::uint8_t*>(pixels.bytes.data()));
  for (auto _ : state) {
    std::array<cv::Mat, 3> planes;
    cv::split(interleaved, planes.data());
    std::array<cv::Mat1f, 3> floats;
    for (int c = 0; c < 3; ++c)
      planes[static_cast<std::size_t>(c)].convertTo(floats[static_cast<std::size_t>(c)], CV_32F, 1.0 / 255.0);
    benchmark::DoNotOptimize(floats[0].data);
  }
}

void BM_Channels(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state) benchmark::DoNotOptimize(core::SeparateProjectors(f.frame, f.calibration).red.data);
}

void BM_Levels(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        core::EstimateLocalLevels(f.Channel(is_red), f.Projector(is_red)).bright_level());
}

void BM_Seeds(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state)
    benchmark::DoNotOptimize(
        core::DetectCrossingSeeds(f.Channel(is_red), f.Projector(is_red), f.Grid(is_red).levels).size());
  state.counters["seeds"] = static_cast<double>(f.Grid(is_red).seeds.size());
}

void BM_Refine(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state)
    benchmark::DoNotOptimize(core::RefineCrossings(f.Channel(is_red), f.Projector(is_red),
                                                   f.Grid(is_red).seeds, f.Grid(is_red).levels)
                                 .size());
  state.counters["crossings"] = static_cast<double>(f.Grid(is_red).refined.size());
}

void BM_Saturation(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<core::Crossing> crossings = f.Grid(is_red).refined;
    state.ResumeTiming();
    benchmark::DoNotOptimize(core::RemoveSaturatedCrossings(
        is_red ? f.frame.red : f.frame.blue, f.Projector(is_red), core::SaturationOptions{}, crossings));
  }
}

void BM_GridLinks(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state)
    benchmark::DoNotOptimize(core::BuildGrid(f.Channel(is_red), f.Projector(is_red), f.Grid(is_red).refined,
                                             f.frame.width_px(), f.frame.height_px())
                                 .points.size());
}

void BM_SkinReference(benchmark::State& state, bool is_red) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  for (auto _ : state) {
    state.PauseTiming();
    core::ProjectorGrid grid = f.Grid(is_red).grid;  // the fit writes the unwrapped displacements
    state.ResumeTiming();
    core::SkinReference reference;
    std::string why;
    benchmark::DoNotOptimize(core::FitSkinReference(grid, 2, 100, reference, why));
  }
}

// The head's circle from its rim (both rounds, both channels) from the two grids' crossings'
// circle, as FuseHeadCircle refines it.
void BM_RimEdges(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  core::ProjectorGrid red = f.red.grid, blue = f.blue.grid;
  const core::RimOptions rim;
  core::FuseHeadCircle({&red, &blue}, {}, rim);  // no channels: the crossings' circle alone
  const core::HeadCircle start = red.head;
  const double step_px = std::min(red.min_step_px, blue.min_step_px);
  const std::vector<core::RimChannel> channels{
      {&f.channels.red, core::BayerPhasePx(f.calibration.red.channel)},
      {&f.channels.blue, core::BayerPhasePx(f.calibration.blue.channel)}};
  core::HeadCircle head;
  for (auto _ : state) {
    head = start;
    core::RefineHeadCircleFromRim(channels, step_px, rim, head);
    benchmark::DoNotOptimize(head.radius_px);
  }
  state.counters["from_rim"] = head.from_rim ? 1.0 : 0.0;
  state.counters["rim_edges"] = head.rim_edge_count;
}

// The naive baseline of the crossing stage, both channels: the paper's binary match with P done
// by float cv::matchTemplate (P's count of bright pixels at every position), >= 90 % of P,
// connected components, barycentres: core::DetectCrossingsPaper's rule, without its tricks.
std::vector<core::Crossing> NaiveCrossings(const cv::Mat1f& channel,
                                           const core::ProjectorCalibration& projector) {
  const core::CrossPattern& pattern = projector.cross_pattern;
  cv::Mat1f templ(2 * pattern.half_height_px + 1, 2 * pattern.half_width_px + 1);
  for (int dv = -pattern.half_height_px; dv <= pattern.half_height_px; ++dv)
    for (int du = -pattern.half_width_px; du <= pattern.half_width_px; ++du)
      templ(dv + pattern.half_height_px, du + pattern.half_width_px) = pattern.at(du, dv) ? 1.0f : 0.0f;
  cv::Mat1f binary, score;
  cv::threshold(channel, binary, projector.threshold, 1.0, cv::THRESH_BINARY);
  cv::matchTemplate(binary, templ, score, cv::TM_CCORR);
  // The score is a count of pixels; the DFT behind matchTemplate leaves it off by rounding only.
  const int needed = static_cast<int>(std::ceil(0.9 * pattern.ones() - 1e-9));
  const cv::Mat1b peaks = score > static_cast<float>(needed) - 0.5f;
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(peaks, labels, stats, centroids, 8, CV_32S);
  const double phase = core::BayerPhasePx(projector.channel);
  std::vector<core::Crossing> crossings;
  for (int label = 1; label < count; ++label) {
    // Score pixel (0, 0) is P centred on channel pixel (half_width, half_height).
    crossings.push_back({centroids.at<double>(label, 0) + pattern.half_width_px + 0.5 - phase,
                         centroids.at<double>(label, 1) + pattern.half_height_px + 0.5 - phase, 1.0});
  }
  return crossings;
}

void BM_NaiveMatchTemplateBothChannels(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  std::size_t found = 0;
  for (auto _ : state) {
    found = NaiveCrossings(f.channels.red, f.calibration.red).size() +
            NaiveCrossings(f.channels.blue, f.calibration.blue).size();
    benchmark::DoNotOptimize(found);
  }
  state.counters["crossings"] = static_cast<double>(found);
}

// The default's crossing stage (local levels, seeds, refinement), both grids, one thread: what
// the baseline is compared with.
void BM_DefaultCrossingsBothChannels(benchmark::State& state) {
  cv::setNumThreads(1);
  const Fixture& f = Data();
  std::size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const bool is_red : {true, false}) {
      const core::LocalLevels levels = core::EstimateLocalLevels(f.Channel(is_red), f.Projector(is_red));
      found += core::RefineCrossings(
                   f.Channel(is_red), f.Projector(is_red),
                   core::DetectCrossingSeeds(f.Channel(is_red), f.Projector(is_red), levels), levels)
                   .size();
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["crossings"] = static_cast<double>(found);
}

BENCHMARK_CAPTURE(BM_Measure, default_one_thread, core::Method::kDefault, false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, default_one_thread_as_before_issue22, core::Method::kDefault, false, false,
                  true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, default_two_grid_threads, core::Method::kDefault, true, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Measure, default_one_thread_with_decode, core::Method::kDefault, false, true)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Measure, default_two_grid_threads_with_decode, core::Method::kDefault, true, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Measure, paper_one_thread, core::Method::kPaper, false, false)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Decode)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RawRgb8Intake)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RawRgb8IntakeSplitConvertTo)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Channels)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Levels, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Levels, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Seeds, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Seeds, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Refine, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Refine, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Saturation, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Saturation, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GridLinks, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GridLinks, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SkinReference, red, true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SkinReference, blue, false)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RimEdges)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DefaultCrossingsBothChannels)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NaiveMatchTemplateBothChannels)->Unit(benchmark::kMillisecond);

}  // namespace
