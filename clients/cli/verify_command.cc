#include "clients/cli/verify_command.h"

#include <google/protobuf/util/time_util.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "clients/cli/exit_codes.h"
#include "clients/cli/server_commands.h"
#include "core/image/frame.h"
#include "core/sim/artefact.h"
#include "core/sim/renderer.h"

namespace rivet::client {
namespace {

namespace v1 = rivet::v1;
using google::protobuf::util::TimeUtil;

// Placements of the simulated artefact, as an operator puts it down again for each frame: the
// plateau within 1 mm of the frame centre (the core's head finder accepts 1.5 mm).
constexpr double kPlacementsMm[][2] = {{0.0, 0.0}, {0.6, -0.4}, {-0.5, 0.3}, {0.3, 0.7}, {-0.7, -0.6}};

}  // namespace

std::string DeviceCheckText(const v1::DeviceCheck& c) {
  char line[768];
  std::snprintf(
      line, sizeof(line),
      "device %s check %lld %s: measured %.2f um on artefact %s (certified %.2f +- %.2f um), bias %+.2f "
      "um, repeatability %.2f um over %d frame(s), largest error %.2f um, MPE %.2f um, calibration v%d, "
      "by %s at %s - %s",
      c.device_id().c_str(), static_cast<long long>(c.check_id()), c.passed() ? "PASSED" : "FAILED",
      c.measured_height_um(), c.artefact_id().c_str(), c.certified_height_um(), c.certified_uncertainty_um(),
      c.bias_um(), c.repeatability_um(), c.frame_count(), c.max_abs_error_um(), c.mpe_um(),
      c.calibration_version(), c.checked_by().c_str(), TimeUtil::ToString(c.checked_at()).c_str(),
      c.reason().c_str());
  return line;
}

std::string DeviceCheckStatusText(const v1::DeviceCheckStatus& s) {
  std::string text = "device " + s.device_id() + ": ";
  if (!s.checks_required()) return text + "no interim checks set up (not gated)";
  text += s.verified() ? "VERIFIED" : "NOT VERIFIED";
  if (s.has_settings()) {
    char line[256];
    std::snprintf(line, sizeof(line), "; every %lld s, MPE %.2f um, artefact %s (%.2f +- %.2f um)",
                  static_cast<long long>(s.settings().interval_s()), s.settings().mpe_um(),
                  s.settings().artefact_id().c_str(), s.settings().certified_height_um(),
                  s.settings().certified_uncertainty_um());
    text += line;
  }
  if (s.has_due_at()) text += "; due " + TimeUtil::ToString(s.due_at());
  if (s.has_latest_check()) text += "\nlast: " + DeviceCheckText(s.latest_check());
  if (!s.verified()) text += "\nwhy: " + s.problem();
  return text;
}

namespace {

struct VerifyFlags {
  std::string device;
  std::vector<std::string> frames;
  bool simulated = false;
  int frame_count = 3;
  std::uint64_t seed = 1;
  bool json = false;
};

// The artefact's frames into `request`: rendered (--simulated) or read from the files given.
void AddArtefactFrames(const VerifyFlags& flags, v1::VerifyDeviceRequest& request) {
  if (flags.simulated) {
    const sim::StepArtefact artefact;
    for (int i = 0; i < flags.frame_count; ++i) {
      const sim::Scene scene =
          sim::StepArtefactScene(artefact, kPlacementsMm[i][0], kPlacementsMm[i][1], flags.seed + i);
      const std::vector<std::uint8_t> png = core::EncodePng(sim::Render(scene).colour);
      request.add_images(png.data(), png.size());
    }
    return;
  }
  for (const std::string& path : flags.frames) {
    const std::vector<std::uint8_t> png = core::ReadFileBytes(path);
    request.add_images(png.data(), png.size());
  }
}

// rivetctl verify: measure the artefact, store and print the check.
void AddVerify(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto flags = std::make_shared<VerifyFlags>();
  CLI::App* verify = app.add_subcommand(
      "verify", "interim check of a head: measure its reference artefact, store and print the check");
  verify->add_option("--device", flags->device, "measuring head serial")->required();
  verify->add_option("frames", flags->frames, "PNG frames of the artefact (1 to 10)");
  verify->add_flag("--simulated", flags->simulated,
                   "render the simulator's step artefact (core/sim/artefact.h) instead of reading frames");
  verify->add_option("--frames", flags->frame_count, "with --simulated: frames to render (1 to 5)")
      ->check(CLI::Range(1, 5))
      ->capture_default_str();
  verify->add_option("--seed", flags->seed, "with --simulated: noise seed of the first frame")
      ->capture_default_str();
  verify->callback([flags, &connection, &exit_code] {
    if (flags->simulated == !flags->frames.empty()) {
      std::fprintf(stderr,
                   "rivetctl verify: give the artefact's frames or --simulated, not both or neither\n");
      exit_code = kExitBadInput;
      return;
    }
    v1::VerifyDeviceRequest request;
    request.set_device_id(flags->device);
    request.set_simulated(flags->simulated);
    try {
      AddArtefactFrames(*flags, request);
    } catch (const std::exception& error) {
      std::fprintf(stderr, "rivetctl verify: %s\n", error.what());
      exit_code = kExitBadInput;
      return;
    }
    RivetClient client(connection);
    v1::DeviceCheck check;
    const grpc::Status status =
        client.device_checks().VerifyDevice(client.NewContext().get(), request, &check);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "verify");
      return;
    }
    std::printf("%s\n", DeviceCheckText(check).c_str());
    exit_code = check.passed() ? kExitOk : kExitFailed;
  });
}

// rivetctl verify-settings: a head's interim-check settings (admin).
void AddVerifySettings(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  struct SettingsFlags {
    std::string device, artefact;
    double interval_h = 0.0, mpe_um = 0.0, certified_um = 0.0, uncertainty_um = -1.0,
           max_repeatability_um = 0.0;
  };
  auto settings = std::make_shared<SettingsFlags>();
  CLI::App* set =
      app.add_subcommand("verify-settings", "set a head's interim checks: interval, MPE, artefact (admin)");
  set->add_option("--device", settings->device, "measuring head serial")->required();
  set->add_option("--interval-h", settings->interval_h, "a check older than this is overdue, hours")
      ->required();
  set->add_option("--mpe-um", settings->mpe_um, "maximum permissible error of one indication, um")
      ->required();
  set->add_option("--artefact", settings->artefact, "the artefact's serial number")->required();
  set->add_option("--certified-um", settings->certified_um, "its certified step height, um")->required();
  set->add_option("--uncertainty-um", settings->uncertainty_um,
                  "its certificate's expanded uncertainty (k = 2), um")
      ->required();
  set->add_option("--max-repeatability-um", settings->max_repeatability_um,
                  "largest standard deviation of one check's frames, um (0: not judged)")
      ->capture_default_str();
  set->callback([settings, &connection, &exit_code] {
    v1::SetDeviceCheckSettingsRequest request;
    v1::DeviceCheckSettings* s = request.mutable_settings();
    s->set_device_id(settings->device);
    s->set_interval_s(std::llround(settings->interval_h * 3600.0));
    s->set_mpe_um(settings->mpe_um);
    s->set_max_repeatability_um(settings->max_repeatability_um);
    s->set_artefact_id(settings->artefact);
    s->set_certified_height_um(settings->certified_um);
    s->set_certified_uncertainty_um(settings->uncertainty_um);
    RivetClient client(connection);
    v1::DeviceCheckSettings stored;
    const grpc::Status status =
        client.device_checks().SetDeviceCheckSettings(client.NewContext().get(), request, &stored);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "verify-settings");
      return;
    }
    std::printf(
        "device %s: interim check every %lld s, MPE %.2f um, artefact %s (%.2f +- %.2f um), set by %s\n",
        stored.device_id().c_str(), static_cast<long long>(stored.interval_s()), stored.mpe_um(),
        stored.artefact_id().c_str(), stored.certified_height_um(), stored.certified_uncertainty_um(),
        stored.set_by().c_str());
    exit_code = kExitOk;
  });
}

// rivetctl verify-status: whether a head may measure.
void AddVerifyStatus(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto status_device = std::make_shared<std::string>();
  CLI::App* show =
      app.add_subcommand("verify-status", "whether a head may measure: its interim-check status");
  show->add_option("--device", *status_device, "measuring head serial")->required();
  show->callback([status_device, &connection, &exit_code] {
    v1::GetDeviceCheckStatusRequest request;
    request.set_device_id(*status_device);
    RivetClient client(connection);
    v1::DeviceCheckStatus response;
    const grpc::Status status =
        client.device_checks().GetDeviceCheckStatus(client.NewContext().get(), request, &response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "verify-status");
      return;
    }
    std::printf("%s\n", DeviceCheckStatusText(response).c_str());
    exit_code = response.verified() ? kExitOk : kExitFailed;
  });
}

}  // namespace

void AddVerifyCommands(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  AddVerify(app, connection, exit_code);
  AddVerifySettings(app, connection, exit_code);
  AddVerifyStatus(app, connection, exit_code);
}

}  // namespace rivet::client
