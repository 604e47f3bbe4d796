// Head figures against coverage (issue 22): each rivet of tests/bench/coverage_frames.h (skins
// tilted up to 3 deg, heads up to 1 deg against the skin, two with a dome) is measured whole and
// with a sector of its head hidden (90 deg at four orientations, 180 deg at four). Every point
// that remains is the same point; only where the points fall changes. Per cut: the verdict, the
// rivet points per grid, the mean, its error against the truth, its shift from the whole frame's
// mean and the stated expanded uncertainty U (k = 2) of the cut frame's mean.
//
// Goals (printed as GOAL lines): every cut's |shift| <= its U; every |mean error| <= its U and
// <= 1 um; no verdict other than the truth's; no wrong PASS (a hidden sector holding the head's
// high side must not pass it).
//
// Usage: eval_coverage [--markdown] [--quick]   (--quick: the first three rivets)
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "core/image/frame.h"
#include "core/pipeline.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "tests/bench/coverage_frames.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;  // NOLINT(google-build-using-namespace): a program, not a header

struct Rendered {
  core::ColourFrame frame;
  sim::RivetTruth truth;
  double hide_radius_px = 0.0;
};

std::vector<Rendered> RenderAll(const std::vector<sim::Scene>& scenes) {
  std::vector<Rendered> rendered(scenes.size());
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t i; (i = next++) < scenes.size();) {
      rendered[i].frame = core::DecodeFrame(core::EncodePng(sim::Render(scenes[i]).colour));
      rendered[i].truth = sim::ComputeRivetTruth(scenes[i]);
      rendered[i].hide_radius_px =
          (0.5 * scenes[i].rivet.diameter_mm * 1000.0 + scenes[i].rivet.ring_width_um) /
          scenes[i].device.pixel_pitch_um;
    }
  };
  std::vector<std::thread> workers(std::max(2u, std::thread::hardware_concurrency()));
  for (std::thread& worker : workers) worker = std::thread(work);
  for (std::thread& worker : workers) worker.join();
  return rendered;
}

}  // namespace

int main(int argc, char** argv) {
  bool markdown = false, quick = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--markdown") {
      markdown = true;
    } else if (flag == "--quick") {
      quick = true;
    } else if (flag.rfind("--benchmark", 0) == 0) {
      // make bench (tests/bench/run.sh) gives every program Google Benchmark's flags.
    } else {
      std::fprintf(stderr, "usage: eval_coverage [--markdown] [--quick]\n");
      return 2;
    }
  }
  std::vector<sim::Scene> scenes = testing::CoverageScenes();
  if (quick) scenes.resize(3);
  const core::Calibration calibration = testing::CalibrateSimulatedDevice({});
  const std::vector<Rendered> rendered = RenderAll(scenes);
  std::vector<testing::HeadCut> cuts = {testing::HeadCut{}};
  for (const testing::HeadCut& cut : testing::CoverageCuts()) cuts.push_back(cut);

  const char* row = markdown ? "| %s | %s | %s | %d/%d | %s | %+.2f | %+.2f | %.2f | %s | %.1f / %.1f |\n"
                             : "%-58s %-20s %-12s %4d/%-4d %-10s %+7.2f %+7.2f %6.2f %-8s %6.1f / %.1f\n";
  if (markdown) {
    std::printf(
        "| rivet | hidden | verdict | points r/b | model | mean error (um) | shift (um) | U (um) | "
        "within U | max \\|h\\| / truth (um) |\n|---|---|---|---|---|---|---|---|---|---|\n");
  } else {
    std::printf("%-58s %-20s %-12s %9s %-10s %7s %7s %6s %-8s %s\n", "rivet", "hidden", "verdict", "points",
                "model", "error", "shift", "U", "within U", "max |h| / truth");
  }
  int cut_count = 0, shift_within = 0, error_within = 0, error_within_1um = 0, verdicts = 0, measured = 0,
      wrong_pass = 0;
  double worst_shift_ratio = 0.0, worst_error = 0.0;
  for (std::size_t s = 0; s < scenes.size(); ++s) {
    double whole_mean = 0.0;
    for (const testing::HeadCut& cut : cuts) {
      core::ColourFrame frame = rendered[s].frame;
      frame.red = frame.red.clone();
      frame.green = frame.green.clone();
      frame.blue = frame.blue.clone();
      const sim::RivetTruth& truth = rendered[s].truth;
      testing::HideHeadSector(frame, truth.head_centre_u_px, truth.head_centre_v_px,
                              rendered[s].hide_radius_px, cut);
      const core::MeasurementResult result = core::Measure(frame, calibration, core::MeasureOptions{});
      const double mean = result.statistics.mean_height_um, u = result.mean_uncertainty_um;
      const double error = mean - truth.mean_height_um;
      if (cut.extent_deg <= 0.0) whole_mean = mean;
      const double shift = mean - whole_mean;
      const bool has_points = result.statistics.rivet_point_count > 0;
      measured += has_points ? 1 : 0;
      verdicts += truth.expected_verdict == core::VerdictName(result.verdict) ? 1 : 0;
      wrong_pass += result.verdict == core::Verdict::kPass && truth.expected_verdict != "PASS" ? 1 : 0;
      error_within += has_points && std::abs(error) <= u ? 1 : 0;
      error_within_1um += has_points && std::abs(error) <= 1.0 ? 1 : 0;
      worst_error = std::max(worst_error, std::abs(error));
      if (cut.extent_deg > 0.0) {
        ++cut_count;
        shift_within += has_points && std::abs(shift) <= u ? 1 : 0;
        worst_shift_ratio = std::max(worst_shift_ratio, u > 0.0 ? std::abs(shift) / u : 1e9);
      }
      if (std::getenv("EVAL_COVERAGE_CENTRE") != nullptr)
        std::printf("  centre off truth %+.2f %+.2f px, diameter %.1f (truth %.1f)\n",
                    result.head_centre_u_px - truth.head_centre_u_px,
                    result.head_centre_v_px - truth.head_centre_v_px, result.head_diameter_px,
                    truth.head_diameter_px);
      std::printf(row, scenes[s].name.c_str(), cut.Name().c_str(), core::VerdictName(result.verdict),
                  result.red.statistics.rivet_point_count, result.blue.statistics.rivet_point_count,
                  core::HeadModelName(result.head_model), error, shift, u,
                  cut.extent_deg <= 0.0 ? "-" : (std::abs(shift) <= u ? "yes" : "NO"),
                  result.statistics.max_abs_height_um, truth.max_abs_height_um);
    }
  }
  const int frames = static_cast<int>(scenes.size() * cuts.size());
  std::printf(
      "\nGOAL |shift| <= U for every hidden sector          %s (%d / %d cuts; worst |shift| / U %.2f)\n",
      shift_within == cut_count ? "PASS" : "FAIL", shift_within, cut_count, worst_shift_ratio);
  std::printf("GOAL |mean error| <= U                             %s (%d / %d frames)\n",
              error_within == frames ? "PASS" : "FAIL", error_within, frames);
  std::printf("GOAL |mean error| <= 1 um                          %s (%d / %d frames; worst %.2f um)\n",
              error_within_1um == frames ? "PASS" : "FAIL", error_within_1um, frames, worst_error);
  std::printf("GOAL verdict as the truth's                        %s (%d / %d frames; %d with points)\n",
              verdicts == frames ? "PASS" : "FAIL", verdicts, frames, measured);
  std::printf("GOAL no wrong PASS                                  %s (%d wrong PASS)\n",
              wrong_pass == 0 ? "PASS" : "FAIL", wrong_pass);
  return 0;
}
