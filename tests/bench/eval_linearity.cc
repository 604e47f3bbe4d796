// The linearity and bias study (AIAG MSA 4th ed., ch. III B; core/stats/linearity.h) of the
// simulated measuring head on reference rivets of five certified heights, -150 to +150 um, each
// measured 12 times through the measurement core, re-positioned every time as in
// eval_gauge_study (the rivet anywhere within +-0.4 mm of the frame centre, the skin +-80 um off
// the stand-off and tilted up to 0.5 deg, a new noise draw). The references are flat, untilted
// heads, so the certified value is the head height the simulator renders.
//
// Why an evaluation program and not `rivetctl study --linearity`: a linearity study needs each
// reading's certified reference height, and stored results carry no reference value today (a
// type 1 study passes its one reference in the request); a quality engineer's production route
// needs that field in MeasurementContext and the storage schema first. Until then this program is
// how the head's linearity is established, on the simulator's references, from the same core
// function a stored-results route would call.
//
// Usage: eval_linearity [--trials N] [--threads N]     (60 frames by default, ~1 s a frame a core)
#include <atomic>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/image/frame.h"
#include "core/pipeline.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "core/stats/linearity.h"
#include "tests/bench/gauge_study_scenes.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;  // NOLINT(google-build-using-namespace): a program, not a header

constexpr double kReferencesUm[] = {-150.0, -75.0, 0.0, 75.0, 150.0};
constexpr std::uint64_t kFirstSeed = 20261224;
// %linearity and %bias against the tolerance band's width (AIAG allows the tolerance in place of
// the process variation): +-100 um, as eval_gauge_study's parts.
constexpr double kProcessVariationUm = 2.0 * testing::kStudyToleranceUm;

struct Options {
  int trials = 12, threads = 2;
};

Options Parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--trials")
      options.trials = std::stoi(argv[i + 1]);
    else if (flag == "--threads")
      options.threads = std::stoi(argv[i + 1]);
    else
      throw std::invalid_argument("unknown flag " + flag);
  }
  return options;
}

std::vector<core::LinearityReading> MeasureAll(const std::vector<sim::Scene>& scenes,
                                               const core::Calibration& calibration, int threads) {
  std::vector<core::LinearityReading> readings(scenes.size());
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < scenes.size(); i = next++) {
        const core::ColourFrame frame = core::DecodeFrame(core::EncodePng(sim::Render(scenes[i]).colour));
        const core::MeasurementResult r = core::Measure(frame, calibration, core::MeasureOptions{});
        // The certified value is the reference's nominal height; the rendered head's true mean
        // differs from it by the placement's discretisation (printed, a few nm).
        const double certified_um = scenes[i].rivet.height_um;
        const double truth_um = sim::ComputeRivetTruth(scenes[i]).mean_height_um;
        readings[i] = {certified_um, r.statistics.mean_height_um};
        const std::lock_guard lock(print);
        std::printf(
            "  %2zu/%zu reference %+7.1f um (rendered %+8.3f): measured %+8.3f um, bias %+6.3f um %s\n",
            i + 1, scenes.size(), certified_um, truth_um, r.statistics.mean_height_um,
            r.statistics.mean_height_um - certified_um, core::VerdictName(r.verdict));
        std::fflush(stdout);
      }
    });
  }
  for (std::thread& worker : workers) worker.join();
  return readings;
}

void Report(const core::LinearityStudyResult& r) {
  std::printf("\nbias per reference (process variation %.0f um, the tolerance width)\n", kProcessVariationUm);
  std::printf("  reference_um  n  mean_bias_um  sd_um    t       p      %%bias\n");
  for (const core::ReferenceBias& b : r.references)
    std::printf("  %+11.3f %3d  %+11.4f  %6.4f %7.3f  %6.4f  %6.4f\n", b.reference, b.count, b.mean_bias,
                b.stddev, b.t, b.p, b.percent_bias.value_or(0.0));
  const auto line = [](const char* name, const core::LinearityCoefficient& c) {
    std::printf("  %-9s %+10.6f  SE %9.6f  t %8.3f  p %6.4f  CI [%+.6f, %+.6f]\n", name, c.value,
                c.standard_error, c.t, c.p, c.lower, c.upper);
  };
  std::printf("\nregression of bias on reference, %d readings (t(0.975; %d) = %.4f)\n", r.readings,
              r.readings - 2, r.t_critical);
  line("slope", r.slope);
  line("intercept", r.intercept);
  std::printf("  s %.4f um  R^2 %.4f  average bias %+.4f um\n", r.residual_sd, r.r_squared, r.mean_bias);
  std::printf("  linearity |slope| PV = %.4f um, %%linearity %.3f %%\n", r.linearity.value_or(0.0),
              r.percent_linearity.value_or(0.0));
  std::printf("  band at %+.0f um [%+.4f, %+.4f], at %+.0f um [%+.4f, %+.4f]: bias = 0 %s the band\n",
              r.references.front().reference, r.band_lower_at_min, r.band_upper_at_min,
              r.references.back().reference, r.band_lower_at_max, r.band_upper_at_max,
              r.bias_zero_within_band ? "within" : "NOT within");
  std::printf("  slope %s, intercept %s: linearity %s (AIAG)\n",
              r.slope_significant ? "significant" : "not significant",
              r.intercept_significant ? "significant" : "not significant",
              r.acceptable ? "ACCEPTABLE" : "NOT ACCEPTABLE");
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = Parse(argc, argv);
  const sim::DeviceTruth head;  // SIM-0001, nominal
  sim::CalibrationSetSpec spec;
  spec.device = head;
  std::printf("calibrating %s from its simulated calibration frames...\n", head.device_id.c_str());
  const core::Calibration calibration = testing::CalibrateSimulatedDevice(spec);
  std::vector<sim::Scene> scenes;
  std::uint64_t seed = kFirstSeed;
  for (const double height_um : kReferencesUm) {
    sim::RivetHead reference;  // flat and untilted: its mean height is its certified height
    reference.height_um = height_um;
    for (int trial = 0; trial < options.trials; ++trial)
      scenes.push_back(testing::StudyPlacement(head, reference, ++seed));
  }
  std::printf("rendering and measuring %zu frames with %d threads...\n", scenes.size(), options.threads);
  core::LinearityStudyOptions study;
  study.process_variation = kProcessVariationUm;
  Report(core::AnalyseLinearityStudy(MeasureAll(scenes, calibration, options.threads), study));
  return 0;
}
