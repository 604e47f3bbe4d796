#include "clients/cli/calibrate_command.h"

#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "api/conversion.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/server_commands.h"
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
  bool activate = false;
};

// Server mode: the frames go to rivetd, which calibrates and stores a new version.
void RunCalibrateOnServer(const CalibrateFlags& flags, const ClientOptions& connection, int& exit_code) {
  const core::TargetSpec target = core::LoadTargetSpec(flags.target);
  const std::vector<std::uint8_t> pillars = core::ReadFileBytes(flags.pillars);
  const std::vector<std::uint8_t> flat = core::ReadFileBytes(flags.flat);
  rivet::v1::CalibrateRequest request;
  request.set_device_id(flags.device_id);
  request.set_pillars_image(pillars.data(), pillars.size());
  request.set_flat_image(flat.data(), flat.size());
  api::ToProto(target, request.mutable_target());
  request.set_activate(flags.activate);
  RivetClient client(connection);
  rivet::v1::CalibrationRecord record;
  // A calibration is seconds of CPU on the server (the lens, two frames' grids, every pillar's
  // model fit), a minute where the server is loaded: the per-call timeout of 30 s would cut it.
  constexpr double kCalibrationTimeoutS = 600.0;
  const grpc::Status status =
      client.calibrations().Calibrate(client.NewContext(kCalibrationTimeoutS).get(), request, &record);
  if (!status.ok()) {
    exit_code = ReportStatus(status, "calibrate");
    return;
  }
  std::printf(
      "stored device %s calibration v%d%s (p %.5f um; red theta %.3f phi %.3f deg; blue theta %.3f phi %.3f "
      "deg; lens %+.4f %% at the corner) by %s\n",
      record.device_id().c_str(), record.version(), record.active() ? ", active" : "",
      record.pixel_pitch_um().value(), record.red().theta_deg().value(), record.red().phi_deg().value(),
      record.blue().theta_deg().value(), record.blue().phi_deg().value(),
      record.lens_distortion_corner_pct().value(), record.created_by().c_str());
  exit_code = kExitOk;
}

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
      "beta %.3f deg; lens %+.4f %% at the corner)\n",
      flags.output.c_str(), calibration.device_id.c_str(), calibration.pixel_pitch_um.value,
      calibration.red.theta_deg.value, calibration.red.phi_deg.value, calibration.red.beta_deg.value,
      calibration.blue.theta_deg.value, calibration.blue.phi_deg.value, calibration.blue.beta_deg.value,
      core::LensCornerDistortionPct(calibration).value);
  exit_code = kExitOk;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto flags = std::make_shared<CalibrateFlags>();
  CLI::App* command = app.add_subcommand(
      "calibrate",
      "calibrate a device from a pillar-target frame and a flat-plate frame: offline into a file with -o, "
      "or on the rivetd server (a new stored version) without -o");
  command->add_option("--pillars", flags->pillars, "pillar-target frame (PNG, both projectors on)")
      ->required();
  command->add_option("--flat", flags->flat, "flat-plate frame (PNG, both projectors on)")->required();
  command
      ->add_option("--target", flags->target,
                   "target spec JSON: pillarPitchUm, pillarHeightUm, pillarDiameterUm, rows, cols")
      ->required();
  command->add_option("--device-id", flags->device_id, "serial of the measuring head")->capture_default_str();
  command->add_option("-o,--output", flags->output, "offline: calibration record to write (JSON)");
  command->add_flag("--activate", flags->activate,
                    "server: make the new version active (a device's first version always is)");
  command->callback([flags, &connection, &exit_code] {
    if (flags->output.empty()) {
      RunCalibrateOnServer(*flags, connection, exit_code);
    } else {
      RunCalibrate(*flags, exit_code);
    }
  });
}

}  // namespace rivet::client
