#include "clients/cli/calibrate_command.h"

#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "clients/cli/exit_codes.h"
#include "core/calibration/calibrate.h"
#include "core/image/frame.h"
#include "core/util/error.h"
#include "server/version.h"

namespace rivet::client {
namespace {

struct CalibrateFlags {
  std::string pillars;
  std::string flat;
  std::string target;
  std::string device_id = "RH-0001";
  std::string output;
};

void RunCalibrate(const CalibrateFlags& flags, int& exit_code) {
  const core::TargetSpec target = core::LoadTargetSpec(flags.target);
  const std::vector<std::uint8_t> pillars = core::ReadFileBytes(flags.pillars);
  const std::vector<std::uint8_t> flat = core::ReadFileBytes(flags.flat);
  core::CalibrationOptions options;
  options.device_id = flags.device_id;
  options.software_version = server::kSoftwareVersion;
  const core::Calibration calibration = core::Calibrate(pillars, flat, target, options);
  std::ofstream out(flags.output);
  if (!out) {
    throw core::InvalidInputError("cannot write calibration file '" + flags.output + "'");
  }
  out << core::CalibrationToJson(calibration).dump(2) << "\n";
  if (!out.flush()) {
    throw core::InvalidInputError("error while writing calibration file '" + flags.output + "'");
  }
  std::printf(
      "wrote %s (device %s: p %.5f um; red theta %.3f phi %.3f beta %.3f deg; blue theta %.3f phi %.3f "
      "beta %.3f deg)\n",
      flags.output.c_str(), calibration.device_id.c_str(), calibration.pixel_pitch_um.value,
      calibration.red.theta_deg.value, calibration.red.phi_deg.value, calibration.red.beta_deg.value,
      calibration.blue.theta_deg.value, calibration.blue.phi_deg.value, calibration.blue.beta_deg.value);
  exit_code = kExitOk;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* command = app.add_subcommand(
      "calibrate", "calibrate the device offline from a pillar-target frame and a flat-plate frame");
  command->add_option("--pillars", flags->pillars, "pillar-target frame (PNG, both projectors on)")
      ->required();
  command->add_option("--flat", flags->flat, "flat-plate frame (PNG, both projectors on)")->required();
  command
      ->add_option("--target", flags->target,
                   "target spec JSON: pillarPitchUm, pillarHeightUm, pillarDiameterUm, rows, cols")
      ->required();
  command->add_option("--device-id", flags->device_id, "serial of the measuring head")->capture_default_str();
  command->add_option("-o,--output", flags->output, "calibration record to write (JSON)")->required();
  command->callback([flags, &exit_code] { RunCalibrate(*flags, exit_code); });
}

}  // namespace rivet::client
