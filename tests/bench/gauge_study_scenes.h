#pragma once
// The scenes of eval_gauge_study (its type 2 study): the rivets, their placements under each head
// and the seeds, in one place, so that eval_outliers renders exactly the study's frames.
#include <cstdint>
#include <random>
#include <vector>

#include "core/sim/scene.h"

namespace rivet::testing {

inline constexpr double kStudyToleranceUm = 100.0;
inline constexpr std::uint64_t kStudyFirstSeed = 20261217;  // the first job's seed is one more

// The rivets of the study: heights across the production range, each its own small tilt and dome.
inline std::vector<sim::RivetHead> StudyRivets(int count) {
  const std::vector<double> heights_um = {-55, -38, -20, -8, 0, 12, 25, 41, 58, 76};
  std::vector<sim::RivetHead> rivets;
  for (int i = 0; i < count; ++i) {
    sim::RivetHead rivet;
    rivet.height_um = heights_um[static_cast<std::size_t>(i) % heights_um.size()] + 3.0 * (i / 10);
    rivet.tilt_deg = 0.1 * (i % 4);
    rivet.tilt_azimuth_deg = 37.0 * i;
    rivet.dome_um = 2.0 * (i % 3);
    rivets.push_back(rivet);
  }
  return rivets;
}

// One placement of a rivet under a head: where it lies, how the skin sits, the noise.
inline sim::Scene StudyPlacement(const sim::DeviceTruth& device, const sim::RivetHead& rivet,
                                 std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  sim::Scene scene;
  scene.seed = seed;
  scene.device = device;
  scene.rivet = rivet;
  scene.rivet.centre_u_mm = 0.4 * unit(rng);
  scene.rivet.centre_v_mm = 0.4 * unit(rng);
  scene.skin.standoff_um = 80.0 * unit(rng);
  scene.skin.tilt_deg = 0.25 * (1.0 + unit(rng));
  scene.skin.tilt_azimuth_deg = 180.0 * unit(rng);
  scene.tolerance_um = kStudyToleranceUm;
  return scene;
}

}  // namespace rivet::testing
