#include "clients/cli/measure_command.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "api/conversion.h"
#include "clients/cli/context_flags.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/progress.h"
#include "clients/cli/server_commands.h"
#include "core/calibration/calibration.h"
#include "core/image/frame.h"
#include "core/overlay/overlay.h"
#include "core/pipeline.h"
#include "core/util/error.h"

namespace rivet::client {
namespace {

struct MeasureFlags {
  std::string calibration;
  std::string method = "default";
  double tolerance_um = 100.0;
  std::string decision_rule = "iso14253";
  std::string overlay;
  bool json = false;
  std::vector<std::string> images;
  std::string image;  // offline: the one image
  ContextFlags context;
  bool tolerance_given = false, method_given = false, rule_given = false;
};

void WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  if (!out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())) || !out.flush()) {
    throw core::InvalidInputError("cannot write '" + path + "'");
  }
}

// Server mode: each file is sent to rivetd, measured there and stored with the context.
void RunMeasureOnServer(MeasureFlags& flags, const ClientOptions& connection, int& exit_code) {
  if (flags.images.size() > 1 && !flags.overlay.empty()) {
    throw core::InvalidInputError("--overlay takes one image; measure the files one by one");
  }
  if (flags.tolerance_given) flags.context.tolerance_um = flags.tolerance_um;
  if (flags.method_given) flags.context.method = flags.method;
  if (flags.rule_given) flags.context.decision_rule = flags.decision_rule;
  RivetClient client(connection);
  ProgressBar progress("measure", static_cast<int>(flags.images.size()),
                       !flags.json && flags.images.size() > 1);
  exit_code = kExitOk;
  for (const std::string& image : flags.images) {
    rivet::v1::MeasureRequest request;
    // One request id per file of a batch, so each file is its own idempotent job.
    *request.mutable_context() = flags.context.Context(
        flags.images.size() > 1 ? "/" + std::filesystem::path(image).filename().string() : "");
    *request.mutable_options() = flags.context.Options();
    request.mutable_options()->set_return_overlay(!flags.overlay.empty());
    const std::vector<std::uint8_t> bytes = core::ReadFileBytes(image);
    request.set_image(bytes.data(), bytes.size());
    rivet::v1::MeasureResponse response;
    const grpc::Status status = client.measurements().Measure(client.NewContext().get(), request, &response);
    progress.Step();
    if (!status.ok()) {
      exit_code = ReportStatus(status, ("measure " + image).c_str());
      return;
    }
    if (!flags.overlay.empty() && !response.overlay_png().empty())
      WriteFile(flags.overlay, response.overlay_png());
    progress.Print(flags.json ? api::ToJson(response, false)
                              : image + ": " + RecordLine(response.record(), response.replayed()));
  }
}

void RunMeasure(const MeasureFlags& flags, int& exit_code) {
  const core::Calibration calibration = core::LoadCalibration(flags.calibration);
  core::MeasureOptions options;
  options.method = core::ParseMethod(flags.method);
  options.decision_rule = core::ParseDecisionRule(flags.decision_rule);
  options.tolerance_um = flags.tolerance_um;
  if (const std::string problem = options.Check(); !problem.empty()) throw core::InvalidInputError(problem);
  core::FrameFormat format;
  format.colour_width_px = calibration.width_px;
  format.colour_height_px = calibration.height_px;
  const core::ColourFrame frame = [&] {
    try {
      return core::DecodeFrame(core::ReadFileBytes(flags.image), format);
    } catch (const core::InvalidInputError& error) {
      throw core::InvalidInputError("'" + flags.image + "': " + error.what());
    }
  }();
  const core::MeasurementResult result = core::Measure(frame, calibration, options);
  if (!flags.overlay.empty() && !cv::imwrite(flags.overlay, core::DrawOverlay(frame, result))) {
    throw core::InvalidInputError("cannot write overlay '" + flags.overlay + "'");
  }
  // The proto message for both outputs, so that the text shows what the JSON says; offline the
  // calibration is at hand, so the pattern offsets come in um too.
  rivet::v1::MeasurementResult message;
  api::ToProto(result, &message, calibration.pixel_pitch_um.value);
  if (flags.json) {
    std::printf("%s\n", api::ToJson(message, false).c_str());
  } else {
    std::printf("%s: %s (%s)\n", flags.image.c_str(), core::VerdictName(result.verdict),
                result.reason.c_str());
    std::printf("  mean %.2f um (U %.2f), max |h| %.2f um (U %.2f), beyond %.0f um: %.1f %%\n",
                result.statistics.mean_height_um, result.mean_uncertainty_um,
                result.statistics.max_abs_height_um, result.max_uncertainty_um, result.tolerance_um,
                result.statistics.out_of_tolerance_pct);
    std::printf("  rivet points %d, skin points %d, tilt %.2f deg, red %.2f um, blue %.2f um, %.0f ms (%s)\n",
                result.statistics.rivet_point_count, result.statistics.skin_point_count,
                result.statistics.head_tilt_deg, result.red.statistics.mean_height_um,
                result.blue.statistics.mean_height_um, result.times.total_ms,
                core::MethodName(result.method));
    std::printf("  %s\n", GridUseText(message).c_str());
    std::printf(
        "  head model %s over %.0f %% of the head disc, its largest |h| %.2f um; circle %s\n",
        message.head_model().c_str(), 100.0 * message.head_coverage(), message.head_model_max_abs_um(),
        message.head_circle_from_rim() ? "on the rim" : "through the outermost crossings (no rim seen)");
    for (const rivet::v1::ProjectorResult& projector : message.projectors()) {
      std::printf("  %s: %s, pattern offset across %s, saturated crossings %d, mislocated %d%s%s\n",
                  projector.projector() == rivet::v1::RED ? "red" : "blue",
                  projector.usable() ? "usable" : "not usable", PatternOffsetText(projector).c_str(),
                  projector.saturated_crossing_count(), projector.mislocated_crossing_count(),
                  projector.problem().empty() ? "" : " - ", projector.problem().c_str());
    }
  }
  exit_code = kExitOk;
}

}  // namespace

void AddMeasureCommand(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  auto flags = std::make_shared<MeasureFlags>();
  CLI::App* command = app.add_subcommand(
      "measure",
      "measure frames: offline with --calibration FILE (one image, nothing stored), or on the rivetd server "
      "with the context flags (stored with the device's calibration)");
  command->add_option("--calibration", flags->calibration,
                      "offline: calibration record (JSON, from rivetctl calibrate -o)");
  CLI::Option* method =
      command->add_option("--method", flags->method, "paper or default")->capture_default_str();
  CLI::Option* tolerance =
      command->add_option("--tolerance-um", flags->tolerance_um, "tolerance on |height| in um")
          ->capture_default_str();
  CLI::Option* rule = command->add_option("--decision-rule", flags->decision_rule, "iso14253 or simple")
                          ->capture_default_str();
  command->add_option("--overlay", flags->overlay, "write the Figure-10 picture to this PNG");
  command->add_flag("--json", flags->json,
                    "offline: one JSON object (rivet.v1.MeasurementResult); server: one "
                    "rivet.v1.MeasureResponse JSON object per line");
  command
      ->add_option("images", flags->images,
                   "colour PNG (8/16-bit RGB) or raw Bayer PNG; several for the server")
      ->required();
  AddContextFlags(*command, flags->context);
  command->callback([flags, method, tolerance, rule, &connection, &exit_code] {
    if (flags->calibration.empty()) {
      flags->method_given = method->count() > 0;
      flags->tolerance_given = tolerance->count() > 0;
      flags->rule_given = rule->count() > 0;
      RunMeasureOnServer(*flags, connection, exit_code);
      return;
    }
    if (flags->images.size() != 1) {
      throw core::InvalidInputError("offline measure takes exactly one image (got " +
                                    std::to_string(flags->images.size()) + ")");
    }
    flags->image = flags->images.front();
    RunMeasure(*flags, exit_code);
  });
}

}  // namespace rivet::client
