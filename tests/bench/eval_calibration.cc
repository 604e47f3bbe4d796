// Calibration accuracy over simulated device truths (issue: phi, theta <= 0.1 deg, beta <= 0.05 deg,
// p <= 0.05 %, lattice periods <= 0.02 px), all nuisances on. Two parts:
//   1. devices: one table row per value and device: truth, estimate, error, limit, and a summary;
//   2. placement sweep: for three devices (the nominal one and two with beta of both signs, phi
//      off nominal, theta 44 to 46 deg), the pillar target hand-placed at the 8 corners of the
//      envelope (offset +-1 mm on both axes, rotation +-5 deg) and at N deterministic
//      pseudo-random placements inside it; per device the success rate and the worst errors.
// Exits 1 when any limit is exceeded or any calibration fails.
//   build/release/bench/eval_calibration [--devices N] [--first K] [--placements N] [--verbose]
//                                        [--device NAME] [--placement K] [--markdown]
// --devices 0 skips part 1, --placements -1 skips part 2; --verbose prints every placement;
// --device NAME sweeps that device only (nominal, tilted-a, tilted-b, second, second-target,
// second-lens),
// --placement K the K-th placement only (0 to 7 the corners, then the drawn ones).
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

struct Row {
  std::string device, value;
  double truth, estimate, limit;
  bool relative;
};

rivet::sim::CalibrationSetSpec DeviceTruth(int index) {
  // Spread over the ranges of the acceptance: theta 43..47, phi +-3 deg of 0 / 180, beta +-5.
  static const double kTheta[8][2] = {{45.0, 45.0}, {43.0, 47.0}, {47.0, 43.0}, {44.2, 45.6},
                                      {46.3, 44.1}, {43.6, 43.5}, {46.9, 46.8}, {45.4, 44.6}};
  static const double kPhi[8][2] = {{0.0, 180.0},  {2.5, 178.0}, {-3.0, 182.5}, {1.2, 180.9},
                                    {-1.8, 177.2}, {2.9, 182.9}, {-2.4, 179.1}, {0.6, 178.6}};
  static const double kBeta[8][2] = {{0.0, 0.0},   {4.0, -3.5}, {-5.0, 2.0},  {1.5, 5.0},
                                     {-2.5, -4.5}, {3.3, 0.8},  {-0.7, -1.9}, {5.0, -5.0}};
  static const double kPitch[8] = {9.857, 9.80, 9.91, 9.857, 9.83, 9.88, 9.857, 9.79};
  rivet::sim::CalibrationSetSpec spec;
  const int k = index % 8;
  spec.name = "device-" + std::to_string(index);
  spec.seed = 1000 + static_cast<std::uint64_t>(index);
  spec.device.device_id = spec.name;
  spec.device.pixel_pitch_um = kPitch[k];
  spec.device.red.theta_deg = kTheta[k][0];
  spec.device.blue.theta_deg = kTheta[k][1];
  spec.device.red.phi_deg = kPhi[k][0];
  spec.device.blue.phi_deg = kPhi[k][1];
  spec.device.red.beta_deg = kBeta[k][0];
  spec.device.blue.beta_deg = kBeta[k][1];
  spec.device.red.offset_a_um = 13.0 * k;
  spec.device.blue.offset_b_um = -21.0 * k;
  // Every nuisance: a paint / raw boundary, glitter, brushing, dust, blur, noise, crosstalk.
  spec.appearance.boundary = true;
  spec.appearance.boundary_angle_deg = 60.0 + 10.0 * k;
  spec.appearance.boundary_offset_mm = -3.0 + 0.7 * k;
  spec.appearance.dust_count = 12;
  spec.sensor.blur_sigma_px = 0.6 + 0.05 * k;
  spec.target.offset_u_um = 150.0 - 40.0 * k;
  spec.target.offset_v_um = -90.0 + 25.0 * k;
  spec.target.rotation_deg = 0.8 - 0.3 * k;
  return spec;
}

// Truth of the crossing lattice: K = (p / s) R(beta) diag(cos theta, 1) R(phi)^T, L = K^-1.
void TrueLattice(const rivet::sim::ProjectorTruth& projector, double pitch_um, double& period_a,
                 double& period_b) {
  const double t = projector.theta_deg * kDegToRad, f = projector.phi_deg * kDegToRad,
               b = projector.beta_deg * kDegToRad;
  Eigen::Matrix2d rotation_beta, rotation_phi_t;
  rotation_beta << std::cos(b), std::sin(b), -std::sin(b), std::cos(b);
  rotation_phi_t << std::cos(f), std::sin(f), -std::sin(f), std::cos(f);
  const Eigen::Matrix2d k = (pitch_um / projector.period_um) * rotation_beta *
                            Eigen::Vector2d(std::cos(t), 1.0).asDiagonal() * rotation_phi_t;
  const Eigen::Matrix2d lattice = k.inverse();
  period_a = lattice.col(0).norm();
  period_b = lattice.col(1).norm();
}

// The devices of the placement sweep: the nominal one, two with beta of both signs, phi off
// nominal and theta between 44 and 46 deg, different per projector, and a head like the second
// one of issue 22's independent renderings (beta 2 and -3 deg, p 9.863 um), alone and with a
// target whose pillars are off the lattice by 1.5 um RMS.
std::vector<rivet::sim::CalibrationSetSpec> SweepDevices() {
  std::vector<rivet::sim::CalibrationSetSpec> devices(6);
  devices[0].name = "nominal";
  devices[0].device = rivet::sim::DeviceTruth{};
  const auto set_angles = [](rivet::sim::ProjectorTruth& projector, double theta, double phi, double beta) {
    projector.theta_deg = theta;
    projector.phi_deg = phi;
    projector.beta_deg = beta;
  };
  devices[1].name = "tilted-a";
  set_angles(devices[1].device.red, 44.2, 1.0, 1.5);
  set_angles(devices[1].device.blue, 45.8, 181.5, -1.0);
  devices[2].name = "tilted-b";
  devices[2].device.pixel_pitch_um = 9.83;
  set_angles(devices[2].device.red, 45.6, -1.2, -2.0);
  set_angles(devices[2].device.blue, 44.4, 178.8, 1.2);
  devices[3].name = "second";
  devices[3].device.pixel_pitch_um = 9.863;
  set_angles(devices[3].device.red, 44.2, 1.5, 2.0);
  set_angles(devices[3].device.blue, 45.9, 178.7, -3.0);
  // The second head again, with a real target: a machined target's pillars lie off the lattice
  // by a micrometre or two. The calibration reads the nominal lattice of the spec, so these
  // errors, common to both channels, are what its stated u(p) must also cover.
  devices[4] = devices[3];
  devices[4].name = "second-target";
  devices[4].target.position_error_um = 1.5;
  // The second head with a lens of 0.1 % radial distortion at the corner that is not the core's
  // model: its axis 72 px off the frame centre and a fifth-order term of 0.03 % (issue 22).
  devices[5] = devices[3];
  devices[5].name = "second-lens";
  devices[5].device.distortion_corner_pct = 0.1;
  devices[5].device.distortion_centre_u_px = 60.0;
  devices[5].device.distortion_centre_v_px = -40.0;
  devices[5].device.distortion_k2_corner_pct = 0.03;
  for (std::size_t k = 0; k < devices.size(); ++k) {
    rivet::sim::CalibrationSetSpec& spec = devices[k];
    spec.device.device_id = spec.name;
    spec.seed = 2000 + k;
    // Nuisances of a real acquisition: a paint / raw boundary, dust, blur, noise, crosstalk.
    spec.appearance.boundary = true;
    spec.appearance.boundary_angle_deg = 70.0 + 25.0 * static_cast<double>(k);
    spec.appearance.boundary_offset_mm = -2.0 + 1.5 * static_cast<double>(k);
    spec.appearance.dust_count = 12;
    spec.sensor.blur_sigma_px = 0.7 + 0.1 * static_cast<double>(k);
  }
  return devices;
}

struct Placement {
  double offset_u_um, offset_v_um, rotation_deg;
};

// The 8 corners of the envelope, then `random` placements drawn uniformly inside it.
std::vector<Placement> SweepPlacements(int random) {
  constexpr double kOffsetUm = 1000.0, kRotationDeg = 5.0;
  std::vector<Placement> placements;
  for (const double u : {-kOffsetUm, kOffsetUm})
    for (const double v : {-kOffsetUm, kOffsetUm})
      for (const double r : {-kRotationDeg, kRotationDeg}) placements.push_back({u, v, r});
  std::mt19937_64 rng(20261216);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int k = 0; k < random; ++k) {
    const double u = kOffsetUm * unit(rng), v = kOffsetUm * unit(rng), r = kRotationDeg * unit(rng);
    placements.push_back({u, v, r});
  }
  return placements;
}

struct SweepSummary {
  std::string device;
  int placements = 0, calibrated = 0;
  double phi = 0.0, theta = 0.0, beta = 0.0, pitch_pct = 0.0;  // worst absolute errors
  int fewest_red = 1 << 30, fewest_blue = 1 << 30;             // pillars used
  double worst_u_pct = 0.0;                                    // largest stated uncertainty of p
  int within_2u = 0;  // placements whose p error is within twice its stated uncertainty
  // The lens's estimated shift at the corner (% of its radius): its range over the placements.
  double lens_min_pct = 1e9, lens_max_pct = -1e9;
  std::vector<std::string> failures;
};

SweepSummary SweepDevice(const rivet::sim::CalibrationSetSpec& base, const std::vector<Placement>& placements,
                         bool verbose) {
  SweepSummary summary;
  summary.device = base.name;
  // The flat frame does not depend on the target: one per device.
  const auto flat = rivet::core::EncodePng(rivet::sim::Render(rivet::sim::FlatScene(base)).colour);
  const rivet::core::TargetSpec target =
      rivet::core::TargetSpecFromJson(rivet::sim::TargetSpecJson(base.target));
  for (const Placement& placement : placements) {
    rivet::sim::CalibrationSetSpec spec = base;
    spec.target.offset_u_um = placement.offset_u_um;
    spec.target.offset_v_um = placement.offset_v_um;
    spec.target.rotation_deg = placement.rotation_deg;
    const auto pillars = rivet::core::EncodePng(rivet::sim::Render(rivet::sim::PillarScene(spec)).colour);
    ++summary.placements;
    char where[96];
    std::snprintf(where, sizeof(where), "offset (%+6.0f, %+6.0f) um, rotation %+5.2f deg",
                  placement.offset_u_um, placement.offset_v_um, placement.rotation_deg);
    rivet::core::Calibration c;
    try {
      c = rivet::core::Calibrate(pillars, flat, target, {});
    } catch (const std::exception& error) {
      summary.failures.push_back(base.name + ", " + where + ": " + error.what());
      if (verbose) std::printf("%-9s %s: FAILED %s\n", base.name.c_str(), where, error.what());
      continue;
    }
    ++summary.calibrated;
    const rivet::sim::DeviceTruth& truth = spec.device;
    const double pitch_pct = 100.0 * (c.pixel_pitch_um.value - truth.pixel_pitch_um) / truth.pixel_pitch_um;
    summary.pitch_pct = std::max(summary.pitch_pct, std::abs(pitch_pct));
    summary.worst_u_pct =
        std::max(summary.worst_u_pct, 100.0 * c.pixel_pitch_um.uncertainty / c.pixel_pitch_um.value);
    summary.within_2u +=
        std::abs(c.pixel_pitch_um.value - truth.pixel_pitch_um) <= 2.0 * c.pixel_pitch_um.uncertainty ? 1 : 0;
    double phi = 0.0, theta = 0.0, beta = 0.0;
    for (const auto& [t, e] : {std::pair{&truth.red, &c.red}, std::pair{&truth.blue, &c.blue}}) {
      phi = std::max(phi, std::abs(e->phi_deg.value - t->phi_deg));
      theta = std::max(theta, std::abs(e->theta_deg.value - t->theta_deg));
      beta = std::max(beta, std::abs(e->beta_deg.value - t->beta_deg));
    }
    const double lens_pct = rivet::core::LensCornerDistortionPct(c).value;
    summary.lens_min_pct = std::min(summary.lens_min_pct, lens_pct);
    summary.lens_max_pct = std::max(summary.lens_max_pct, lens_pct);
    summary.phi = std::max(summary.phi, phi);
    summary.theta = std::max(summary.theta, theta);
    summary.beta = std::max(summary.beta, beta);
    const int red = static_cast<int>(c.red.pillars_used.size()),
              blue = static_cast<int>(c.blue.pillars_used.size());
    summary.fewest_red = std::min(summary.fewest_red, red);
    summary.fewest_blue = std::min(summary.fewest_blue, blue);
    if (verbose) {
      std::printf(
          "%-9s %s: pillars used red %2d of %2d blue %2d of %2d; p %+.4f %% (u %.4f %%), worst phi %.4f "
          "theta %.4f beta %.4f deg; lens %+.4f %% at the corner (truth %+.4f %% + %+.4f %% fifth order)\n",
          base.name.c_str(), where, red, c.red.shadows_found, blue, c.blue.shadows_found, pitch_pct,
          100.0 * c.pixel_pitch_um.uncertainty / c.pixel_pitch_um.value, phi, theta, beta, lens_pct,
          truth.distortion_corner_pct, truth.distortion_k2_corner_pct);
    }
    std::fflush(stdout);
  }
  return summary;
}

// Prints the sweep table; returns the number of devices outside a goal or with a failure.
int PrintSweep(const std::vector<SweepSummary>& summaries, bool markdown) {
  constexpr double kAngleLimitDeg = 0.1, kBetaLimitDeg = 0.05, kPitchLimitPct = 0.05;
  constexpr double kMinWithin2u = 0.95;  // a stated u(p) that is honest covers 95 % at k = 2
  if (markdown) {
    std::printf(
        "\n| device | calibrated | worst phi err (deg) | worst theta err (deg) | worst beta err (deg) | "
        "worst p err "
        "(%%) | largest u(p) (%%) | p within 2 u(p) | fewest pillars used red / blue | lens at the corner "
        "(%%) "
        "| ok |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|\n");
  } else {
    std::printf(
        "\nplacement sweep: device, calibrated, worst |error| of phi, theta, beta (deg) and p (%%), largest "
        "stated u(p) (%%), p within 2 u(p), fewest pillars used red / blue, lens at the corner (%%, range), "
        "ok\n");
  }
  int bad = 0;
  for (const SweepSummary& s : summaries) {
    const bool covered = s.within_2u >= kMinWithin2u * s.calibrated;
    const bool ok = s.calibrated == s.placements && s.phi <= kAngleLimitDeg && s.theta <= kAngleLimitDeg &&
                    s.beta <= kBetaLimitDeg && s.pitch_pct <= kPitchLimitPct && covered;
    bad += ok ? 0 : 1;
    const int red = s.calibrated > 0 ? s.fewest_red : 0, blue = s.calibrated > 0 ? s.fewest_blue : 0;
    char lens[64] = "-";
    if (s.calibrated > 0) std::snprintf(lens, sizeof lens, "%+.4f to %+.4f", s.lens_min_pct, s.lens_max_pct);
    std::printf(markdown
                    ? "| %s | %d / %d | %.4f | %.4f | %.4f | %.4f | %.4f | %d / %d | %d / %d | %s | %s |\n"
                    : "%-9s %3d / %-3d %-8.4f %-8.4f %-8.4f %-8.4f %-8.4f %3d / %-3d %2d / %-2d %s %s\n",
                s.device.c_str(), s.calibrated, s.placements, s.phi, s.theta, s.beta, s.pitch_pct,
                s.worst_u_pct, s.within_2u, s.calibrated, red, blue, lens, ok ? "yes" : "NO");
  }
  std::printf(
      "%sgoals: phi and theta within %.2f deg, beta within %.2f deg, p within %.2f %% and within 2 u(p) in "
      "95 %% of placements; every placement calibrated\n",
      markdown ? "\n" : "", kAngleLimitDeg, kBetaLimitDeg, kPitchLimitPct);
  for (const SweepSummary& s : summaries)
    for (const std::string& failure : s.failures)
      std::printf("%sfailed: %s\n", markdown ? "- " : "", failure.c_str());
  return bad;
}

}  // namespace

int main(int argc, char** argv) {
  int devices = 8;
  int random_placements = 16;  // plus the 8 corners of the envelope
  bool markdown = false, verbose = false;
  std::string only_device;  // --device NAME: the sweep of that device only
  int only_placement = -1;  // --placement K: the K-th placement of the sweep only (corners first)
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--devices") == 0 && i + 1 < argc) devices = std::atoi(argv[++i]);
    if (std::strcmp(argv[i], "--placements") == 0 && i + 1 < argc) random_placements = std::atoi(argv[++i]);
    if (std::strcmp(argv[i], "--markdown") == 0) markdown = true;
    if (std::strcmp(argv[i], "--verbose") == 0) verbose = true;
    if (std::strcmp(argv[i], "--device") == 0 && i + 1 < argc) only_device = argv[++i];
    if (std::strcmp(argv[i], "--placement") == 0 && i + 1 < argc) only_placement = std::atoi(argv[++i]);
  }
  std::vector<Row> rows;
  double seconds = 0.0;
  int calibration_failures = 0;
  int first_device = 0;
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--first") == 0 && i + 1 < argc) first_device = std::atoi(argv[++i]);
  for (int index = first_device; index < first_device + devices; ++index) {
    const rivet::sim::CalibrationSetSpec spec = DeviceTruth(index);
    const auto pillars = rivet::core::EncodePng(rivet::sim::Render(rivet::sim::PillarScene(spec)).colour);
    const auto flat = rivet::core::EncodePng(rivet::sim::Render(rivet::sim::FlatScene(spec)).colour);
    rivet::core::TargetSpec target;
    const auto start = std::chrono::steady_clock::now();
    rivet::core::Calibration c;
    try {
      c = rivet::core::Calibrate(pillars, flat, target, {});
    } catch (const std::exception& error) {
      std::printf("%s: calibration failed: %s\n", spec.name.c_str(), error.what());
      ++calibration_failures;
      continue;
    }
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const std::string& name = spec.name;
    rows.push_back({name, "p_um", spec.device.pixel_pitch_um, c.pixel_pitch_um.value, 0.05, true});
    for (const auto& [truth, estimate] :
         {std::pair{&spec.device.red, &c.red}, std::pair{&spec.device.blue, &c.blue}}) {
      const std::string n = estimate->name;
      double period_a = 0.0, period_b = 0.0;
      TrueLattice(*truth, spec.device.pixel_pitch_um, period_a, period_b);
      rows.push_back({name, n + ".theta_deg", truth->theta_deg, estimate->theta_deg.value, 0.1, false});
      rows.push_back({name, n + ".phi_deg", truth->phi_deg, estimate->phi_deg.value, 0.1, false});
      rows.push_back({name, n + ".beta_deg", truth->beta_deg, estimate->beta_deg.value, 0.05, false});
      rows.push_back({name, n + ".period_a_px", period_a, estimate->period_a_px.value, 0.02, false});
      rows.push_back({name, n + ".period_b_px", period_b, estimate->period_b_px.value, 0.02, false});
      rows.push_back({name, n + ".shadow_theta_deg (paper)", truth->theta_deg,
                      estimate->shadow_theta_deg.value, -1, false});
      rows.push_back(
          {name, n + ".shadow_phi_deg (paper)", truth->phi_deg, estimate->shadow_phi_deg.value, -1, false});
    }
    std::fflush(stdout);
  }
  int failures = 0;
  if (devices > 0) {
    const char* header =
        markdown
            ? "| device | value | truth | estimate | error | limit | ok |\n|---|---|---|---|---|---|---|\n"
            : "device     value                          truth        estimate     error        limit    "
              "ok\n";
    std::printf("%s", header);
    for (const Row& row : rows) {
      const double error =
          row.relative ? 100.0 * (row.estimate - row.truth) / row.truth : row.estimate - row.truth;
      const bool ok = row.limit < 0 || std::abs(error) <= row.limit;
      failures += ok ? 0 : 1;
      const std::string limit = row.limit < 0 ? "-"
                                              : (row.relative ? std::to_string(row.limit).substr(0, 4) + "%"
                                                              : std::to_string(row.limit).substr(0, 4));
      const char* verdict = row.limit < 0 ? "(info)" : ok ? "yes" : "NO";
      if (markdown) {
        std::printf("| %s | %s | %.5f | %.5f | %+.5f%s | %s | %s |\n", row.device.c_str(), row.value.c_str(),
                    row.truth, row.estimate, error, row.relative ? " %" : "", limit.c_str(), verdict);
      } else {
        std::printf("%-10s %-30s %-12.5f %-12.5f %+-12.5f %-8s %s\n", row.device.c_str(), row.value.c_str(),
                    row.truth, row.estimate, error, limit.c_str(), verdict);
      }
    }
    int checked = 0;
    for (const Row& row : rows) checked += row.limit < 0 ? 0 : 1;
    std::printf(
        "\n%d devices (%d failed to calibrate), %d values checked against limits, %d outside; "
        "calibration %.2f s per device\n",
        devices, calibration_failures, checked, failures,
        seconds / std::max(1, devices - calibration_failures));
  }
  int sweep_bad = 0;
  if (random_placements >= 0) {
    std::vector<Placement> placements = SweepPlacements(random_placements);
    if (only_placement >= 0 && only_placement < static_cast<int>(placements.size()))
      placements = {placements[static_cast<std::size_t>(only_placement)]};
    std::vector<SweepSummary> summaries;
    for (const rivet::sim::CalibrationSetSpec& device : SweepDevices())
      if (only_device.empty() || device.name == only_device)
        summaries.push_back(SweepDevice(device, placements, verbose));
    sweep_bad = PrintSweep(summaries, markdown);
  }
  return failures == 0 && calibration_failures == 0 && sweep_bad == 0 ? 0 : 1;
}
