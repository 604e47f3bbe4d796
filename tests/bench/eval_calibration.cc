// Calibration accuracy over simulated device truths (issue: phi, theta <= 0.1 deg, beta <= 0.05 deg,
// p <= 0.05 %, lattice periods <= 0.02 px), all nuisances on. Prints one table row per value and
// device: truth, estimate, error, limit, and a summary; exits 1 when any limit is exceeded.
//   build/release/bench/eval_calibration [--devices N] [--markdown]
#include <Eigen/Dense>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"

namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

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

}  // namespace

int main(int argc, char** argv) {
  int devices = 8;
  bool markdown = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--devices") == 0 && i + 1 < argc) devices = std::atoi(argv[++i]);
    if (std::strcmp(argv[i], "--markdown") == 0) markdown = true;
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
  const char* header =
      markdown
          ? "| device | value | truth | estimate | error | limit | ok |\n|---|---|---|---|---|---|---|\n"
          : "device     value                          truth        estimate     error        limit    ok\n";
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
  return failures == 0 && calibration_failures == 0 ? 0 : 1;
}
