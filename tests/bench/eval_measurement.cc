// Accuracy of the measurement over a simulated evaluation set, both methods side by side.
//   build/release/bench/eval_measurement [--markdown] [--quick]
// Per scene: error of the mean height, per-point height error (RMS and max, against the truth
// at each reported point), rivet / skin classification precision and recall, verdict against
// the expected one, points per grid. Then the repeatability study (the same rivet after five
// random re-positionings of the head, for three rivets) and the summary against the goals.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/pipeline.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/surface.h"
#include "core/sim/truth.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;

struct EvalScene {
  sim::Scene scene;
  bool raw_input = false;   // measure the raw Bayer frame instead of the colour frame
  bool own_device = false;  // calibrate this scene's device separately (e.g. crosstalk)
};

sim::Scene Base(const std::string& name, double height_um, std::uint64_t seed) {
  sim::Scene scene = sim::PresetScene("flush");
  scene.name = name;
  scene.seed = seed;
  scene.rivet.height_um = height_um;
  return scene;
}

std::vector<EvalScene> EvaluationSet(bool quick) {
  std::vector<EvalScene> set;
  // The 20 rivets of the paper's Table 1 (first row of each cell): mean height, and the maximum
  // absolute height reached at the rim by a tilt of the planar head.
  struct TableRivet {
    const char* label;
    double mean_um, max_um;
  };
  const TableRivet table[] = {
      {"D5", 23.5, 56.8},   {"D4", 41.6, 67.9},  {"D3", -15.2, 71.6},  {"D2", 26.4, 49.4},
      {"D1", 64.1, 76.4},   {"C5", 51.6, 67.9},  {"C4", 35.1, 76.8},   {"C3", 71.6, 159.4},
      {"C2", 37.4, 64.8},   {"C1", 49.3, 68.4},  {"B5", -94.7, 169.4}, {"B4", 45.6, 79.8},
      {"B3", 69.1, 76.4},   {"B2", -24.6, 81.6}, {"B1", -67.3, 89.6},  {"A5", -52.6, 94.8},
      {"A4", -69.4, 126.6}, {"A3", 74.6, 142.7}, {"A2", 41.9, 69.5},   {"A1", 88.6, 152.3}};
  std::uint64_t seed = 100;
  for (const TableRivet& t : table) {
    sim::Scene s = Base(std::string("table1-") + t.label, t.mean_um, ++seed);
    s.rivet.impact_roughness_um = 0.5;
    const double radius_um = 0.5 * s.rivet.diameter_mm * 1000.0;
    s.rivet.tilt_deg = std::atan(std::max(0.0, t.max_um - std::abs(t.mean_um)) / radius_um) * 180.0 / M_PI;
    s.rivet.tilt_azimuth_deg = static_cast<double>(seed % 12) * 30.0;
    set.push_back({s});
  }
  // Heights from -300 to +300 um, across red's (133.9) and blue's (267.8) ambiguities.
  for (const double h : {-300.0, -268.0, -200.0, -140.0, -100.0, 0.0, 100.0, 140.0, 200.0, 268.0, 300.0}) {
    set.push_back({Base("height" + std::to_string(static_cast<int>(h)), h, ++seed)});
  }
  // DEVICE.md section 6: skin, placement, appearance and sensor.
  for (const char* preset :
       {"tilted_skin", "fuselage", "off_centre", "paint_boundary", "raw_glitter", "dusty", "sixteen_bit",
        "blurred_noisy", "domed", "small_head", "large_head", "flush"}) {
    sim::Scene s = sim::PresetScene(preset);
    s.seed = ++seed;
    set.push_back({s});
  }
  sim::Scene raw = sim::PresetScene("nominal");
  raw.name = "raw_bayer";
  raw.seed = ++seed;
  set.push_back({raw, true});
  sim::Scene raw_sunk = Base("raw_bayer_sunk", -80.0, ++seed);
  set.push_back({raw_sunk, true});
  sim::Scene crosstalk = sim::PresetScene("strong_crosstalk");
  crosstalk.seed = ++seed;
  set.push_back({crosstalk, false, true});
  sim::Scene flush_raw = Base("flush_raw_skin", 0.0, ++seed);
  flush_raw.appearance.skin_finish = sim::Finish::kRaw;
  set.push_back({flush_raw});
  if (quick) set.resize(8);
  return set;
}

core::Calibration CalibrateDevice(const sim::DeviceTruth& device, std::uint64_t seed) {
  sim::CalibrationSetSpec spec;
  spec.device = device;
  spec.seed = seed;
  return testing::CalibrateSimulatedDevice(spec);
}

struct Score {
  double mean_error_um = 0.0;
  double point_rms_um = 0.0, point_max_um = 0.0;
  double precision = 1.0, recall = 1.0;
  std::string verdict, expected;
  int red_points = 0, blue_points = 0;
  bool wrong_pass = false;
  double ms = 0.0;
};

Score Evaluate(const EvalScene& e, const core::ColourFrame& frame, const core::Calibration& calibration,
               core::Method method) {
  core::MeasureOptions options;
  options.method = method;
  const core::MeasurementResult r = core::Measure(frame, calibration, options);
  const sim::RivetTruth truth = sim::ComputeRivetTruth(e.scene);
  const sim::SurfaceModel surface(e.scene);
  const double p = e.scene.device.pixel_pitch_um;
  Score s;
  s.mean_error_um = r.statistics.mean_height_um - truth.mean_height_um;
  s.verdict = core::VerdictName(r.verdict);
  s.expected = truth.expected_verdict;
  s.wrong_pass = r.verdict == core::Verdict::kPass && truth.expected_verdict == "FAIL";
  s.ms = r.times.total_ms;
  double sum_sq = 0.0;
  int n = 0, tp = 0, fp = 0, fn = 0;
  for (const core::MeasuredPoint& point : r.points) {
    if (point.rejected) continue;
    const sim::Region region = sim::TrueRegion(surface, p, point.u_px, point.v_px);
    const bool truly_head = region == sim::Region::kHead;
    if (point.on_rivet && truly_head) ++tp;
    if (point.on_rivet && !truly_head) ++fp;
    if (!point.on_rivet && truly_head) ++fn;
    if (point.on_rivet) {
      (point.projector == 0 ? s.red_points : s.blue_points)++;
      const double error = point.height_um - sim::TrueHeightUm(surface, p, point.u_px, point.v_px);
      sum_sq += error * error;
      s.point_max_um = std::max(s.point_max_um, std::abs(error));
      ++n;
    }
  }
  s.point_rms_um = n > 0 ? std::sqrt(sum_sq / n) : 0.0;
  s.precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 0.0;
  s.recall = tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 0.0;
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  bool markdown = false, quick = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--markdown") == 0) markdown = true;
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
  }
  const sim::DeviceTruth nominal;
  const core::Calibration nominal_calibration = CalibrateDevice(nominal, 1);
  const std::vector<EvalScene> set = EvaluationSet(quick);
  const char* methods[2] = {"paper", "default"};
  std::map<std::string, std::vector<Score>> scores;  // per method
  if (markdown) {
    std::printf(
        "| scene | truth mean | paper: mean err | RMS | max | P / R | verdict | default: mean err | RMS | "
        "max | P / R | verdict | expected | points red / blue |\n");
    std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  } else {
    std::printf("%-18s %8s | %-40s | %-40s | %-8s %s\n", "scene", "truth", "paper: err rms max P R verdict",
                "default: err rms max P R verdict", "expected", "points r/b");
  }
  for (const EvalScene& e : set) {
    const core::Calibration calibration =
        e.own_device ? CalibrateDevice(e.scene.device, e.scene.seed) : nominal_calibration;
    sim::RenderOptions render_options;
    render_options.keep_raw = e.raw_input;
    const sim::RenderedFrame rendered = sim::Render(e.scene, render_options);
    const core::ColourFrame frame =
        core::DecodeFrame(core::EncodePng(e.raw_input ? rendered.raw : rendered.colour));
    const double truth_mean = sim::ComputeRivetTruth(e.scene).mean_height_um;
    Score s[2];
    for (int m = 0; m < 2; ++m) {
      s[m] = Evaluate(e, frame, calibration, m == 0 ? core::Method::kPaper : core::Method::kDefault);
      scores[methods[m]].push_back(s[m]);
    }
    if (markdown) {
      std::printf(
          "| %s | %.1f | %+.2f | %.2f | %.1f | %.3f / %.3f | %s | %+.2f | %.2f | %.1f | %.3f / %.3f | %s | "
          "%s | %d / %d |\n",
          e.scene.name.c_str(), truth_mean, s[0].mean_error_um, s[0].point_rms_um, s[0].point_max_um,
          s[0].precision, s[0].recall, s[0].verdict.c_str(), s[1].mean_error_um, s[1].point_rms_um,
          s[1].point_max_um, s[1].precision, s[1].recall, s[1].verdict.c_str(), s[1].expected.c_str(),
          s[1].red_points, s[1].blue_points);
    } else {
      std::printf(
          "%-18s %8.1f | %+7.2f %6.2f %6.1f %.3f %.3f %-12s | %+7.2f %6.2f %6.1f %.3f %.3f %-12s | %-8s "
          "%d/%d\n",
          e.scene.name.c_str(), truth_mean, s[0].mean_error_um, s[0].point_rms_um, s[0].point_max_um,
          s[0].precision, s[0].recall, s[0].verdict.c_str(), s[1].mean_error_um, s[1].point_rms_um,
          s[1].point_max_um, s[1].precision, s[1].recall, s[1].verdict.c_str(), s[1].expected.c_str(),
          s[1].red_points, s[1].blue_points);
    }
    std::fflush(stdout);
  }

  // Repeatability: three rivets, five random re-positionings each (stand-off, tilt, lateral
  // offset of the head in the frame, a new noise draw).
  std::printf(
      "\nRepeatability (5 re-positionings, spread = sample standard deviation of the mean height):\n");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  double worst_spread[2] = {0.0, 0.0};
  for (const double height : {-45.0, 30.0, 80.0}) {
    std::vector<double> means[2];
    for (int k = 0; k < 5; ++k) {
      sim::Scene s =
          Base("repeat", height,
               500 + static_cast<std::uint64_t>(k) + static_cast<std::uint64_t>(height + 1000) * 10);
      s.skin.standoff_um = 400.0 * unit(rng);
      s.skin.tilt_deg = 1.5 + 1.0 * unit(rng);
      s.skin.tilt_azimuth_deg = 180.0 * unit(rng);
      s.rivet.centre_u_mm = 0.8 * unit(rng);
      s.rivet.centre_v_mm = 0.8 * unit(rng);
      const core::ColourFrame frame = core::DecodeFrame(core::EncodePng(sim::Render(s).colour));
      for (int m = 0; m < 2; ++m) {
        core::MeasureOptions options;
        options.method = m == 0 ? core::Method::kPaper : core::Method::kDefault;
        means[m].push_back(core::Measure(frame, nominal_calibration, options).statistics.mean_height_um);
      }
    }
    for (int m = 0; m < 2; ++m) {
      double mean = 0.0, var = 0.0;
      for (const double x : means[m]) mean += x / 5.0;
      for (const double x : means[m]) var += (x - mean) * (x - mean) / 4.0;
      worst_spread[m] = std::max(worst_spread[m], std::sqrt(var));
      std::printf("  rivet %+6.1f um, %-7s: mean %.2f um, spread %.3f um\n", height, methods[m], mean,
                  std::sqrt(var));
    }
  }

  std::printf(
      "\nSummary over %zu scenes (goals for the default: |mean error| <= 1.5 um on every scene, point RMS <= "
      "4 um, "
      "precision and recall >= 99 %%, no wrong PASS, spread < 0.5 um):\n",
      set.size());
  for (int m = 0; m < 2; ++m) {
    const std::vector<Score>& v = scores[methods[m]];
    double worst_mean = 0.0, worst_rms = 0.0, sum_rms = 0.0, min_p = 1.0, min_r = 1.0, ms = 0.0;
    int wrong_pass = 0, agree = 0, inconclusive = 0;
    for (const Score& s : v) {
      worst_mean = std::max(worst_mean, std::abs(s.mean_error_um));
      worst_rms = std::max(worst_rms, s.point_rms_um);
      sum_rms += s.point_rms_um / v.size();
      min_p = std::min(min_p, s.precision);
      min_r = std::min(min_r, s.recall);
      wrong_pass += s.wrong_pass ? 1 : 0;
      agree += s.verdict == s.expected ? 1 : 0;
      inconclusive += s.verdict == "INCONCLUSIVE" ? 1 : 0;
      ms += s.ms / v.size();
    }
    std::printf(
        "  %-7s worst |mean error| %.2f um, point RMS mean %.2f worst %.2f um, min precision %.4f, min "
        "recall %.4f, "
        "verdicts as expected %d / %zu (%d inconclusive), wrong PASS %d, repeatability spread %.3f um, %.0f "
        "ms per frame\n",
        methods[m], worst_mean, sum_rms, worst_rms, min_p, min_r, agree, v.size(), inconclusive, wrong_pass,
        worst_spread[m], ms);
  }
  return 0;
}
