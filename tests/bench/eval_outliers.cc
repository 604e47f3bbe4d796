// The frames of eval_gauge_study's type 2 study measured by the core directly (no server): every
// result, and every verified head point whose height is off the simulation's truth at that point
// by more than --threshold-um, with its grid, position, the true region there and whether it
// decided an out-of-tolerance verdict. Built to find the false FAILs of that study quickly
// (docs/quality.md, "Figures"): rendering a frame takes about a second, so one head's 30 frames
// take well under a minute instead of the study's 12 minutes.
//
// Usage: eval_outliers [--heads 0,1,2] [--rivets N] [--trials N] [--threshold-um T] [--only K]
//   --heads: which of SIM-0001 (0), SIM-0002 (1), SIM-0003 (2); --only K: the study's job K alone
//   (1-based, as eval_gauge_study prints it).
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "core/image/frame.h"
#include "core/pipeline.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/surface.h"
#include "core/sim/truth.h"
#include "tests/bench/gauge_study_scenes.h"
#include "tests/sim_devices.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;  // NOLINT(google-build-using-namespace): a program, not a header

struct Options {
  std::vector<int> heads = {0, 1, 2};
  int rivets = 10, trials = 3, only = 0;
  double threshold_um = 30.0;
};

Options Parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--heads") {
      options.heads.clear();
      std::stringstream list(value);
      for (std::string item; std::getline(list, item, ',');) options.heads.push_back(std::stoi(item));
    } else if (flag == "--rivets") {
      options.rivets = std::stoi(value);
    } else if (flag == "--trials") {
      options.trials = std::stoi(value);
    } else if (flag == "--threshold-um") {
      options.threshold_um = std::stod(value);
    } else if (flag == "--only") {
      options.only = std::stoi(value);
    } else {
      throw std::invalid_argument("unknown flag " + flag);
    }
  }
  return options;
}

const char* RegionName(sim::Region region) {
  switch (region) {
    case sim::Region::kSkin: return "skin";
    case sim::Region::kRing: return "ring";
    case sim::Region::kHead: return "head";
    case sim::Region::kPillar: return "pillar";
  }
  return "?";
}

// Prints one frame's result and its points that are off the truth.
bool Report(std::size_t job, const sim::Scene& scene, const core::MeasurementResult& r, double threshold_um) {
  const sim::RivetTruth truth = sim::ComputeRivetTruth(scene);
  const std::string verdict = core::VerdictName(r.verdict);
  const bool wrong = verdict != truth.expected_verdict;
  std::printf(
      "%3zu %s seed %llu centre (%+.3f, %+.3f) mm standoff %+6.1f um tilt %.3f deg @ %+6.1f: mean %8.3f "
      "(true %8.3f) max|h| %7.2f (true %7.2f) U %.2f %s%s%s\n",
      job, scene.device.device_id.c_str(), static_cast<unsigned long long>(scene.seed),
      scene.rivet.centre_u_mm, scene.rivet.centre_v_mm, scene.skin.standoff_um, scene.skin.tilt_deg,
      scene.skin.tilt_azimuth_deg, r.statistics.mean_height_um, truth.mean_height_um,
      r.statistics.max_abs_height_um, truth.max_abs_height_um, r.max_uncertainty_um, verdict.c_str(),
      wrong ? " WRONG, truth " : "", wrong ? (truth.expected_verdict + ": " + r.reason).c_str() : "");
  const sim::SurfaceModel surface(scene);
  const double p = scene.device.pixel_pitch_um;
  for (const core::MeasuredPoint& point : r.points) {
    if (!point.on_rivet || point.rejected) continue;
    const double true_um = sim::TrueHeightUm(surface, p, point.u_px, point.v_px);
    if (std::abs(point.height_um - true_um) <= threshold_um) continue;
    std::printf("    %s point (%7.2f, %7.2f) px h %8.2f um, true %7.2f um (%s), node (%7.2f, %7.2f)%s\n",
                point.projector == 0 ? "red " : "blue", point.u_px, point.v_px, point.height_um, true_um,
                RegionName(sim::TrueRegion(surface, p, point.u_px, point.v_px)), point.theoretical_u_px,
                point.theoretical_v_px, point.out_of_tolerance ? " out of tolerance, verified" : "");
  }
  std::fflush(stdout);
  return wrong;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = Parse(argc, argv);
  const std::vector<sim::DeviceTruth> heads = {sim::DeviceTruth{}, testing::SecondDevice(),
                                               testing::ThirdDevice()};
  std::vector<core::Calibration> calibrations;
  for (const sim::DeviceTruth& head : heads) {
    sim::CalibrationSetSpec spec;
    spec.device = head;
    calibrations.push_back(testing::CalibrateSimulatedDevice(spec));
  }
  core::MeasureOptions measure;
  measure.tolerance_um = testing::kStudyToleranceUm;
  const std::vector<sim::RivetHead> rivets = testing::StudyRivets(options.rivets);
  std::uint64_t seed = testing::kStudyFirstSeed;
  std::size_t job = 0;
  int frames = 0, wrong = 0;
  for (const sim::RivetHead& rivet : rivets) {
    for (std::size_t h = 0; h < heads.size(); ++h) {
      for (int trial = 0; trial < options.trials; ++trial) {
        const sim::Scene scene = testing::StudyPlacement(heads[h], rivet, ++seed);
        ++job;
        bool wanted = false;
        for (const int k : options.heads) wanted = wanted || k == static_cast<int>(h);
        if (!wanted || (options.only > 0 && options.only != static_cast<int>(job))) continue;
        const core::ColourFrame frame = core::DecodeFrame(core::EncodePng(sim::Render(scene).colour));
        const core::MeasurementResult result = core::Measure(frame, calibrations[h], measure);
        ++frames;
        wrong += Report(job, scene, result, options.threshold_um) ? 1 : 0;
      }
    }
  }
  std::printf("%d frames, %d verdicts other than the truth's\n", frames, wrong);
  return 0;
}
