#include "clients/cli/measure_command.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <memory>

#include "clients/cli/exit_codes.h"
#include "core/calibration/calibration.h"
#include "core/image/frame.h"
#include "core/overlay/overlay.h"
#include "core/pipeline.h"
#include "core/util/error.h"
#include "server/conversion.h"

namespace rivet::client {
namespace {

struct MeasureFlags {
  std::string calibration;
  std::string method = "default";
  double tolerance_um = 100.0;
  std::string decision_rule = "iso14253";
  std::string overlay;
  bool json = false;
  std::string image;
};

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
  if (flags.json) {
    rivet::v1::MeasurementResult message;
    server::ToProto(result, &message);
    std::printf("%s\n", server::ToJson(message, false).c_str());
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
  }
  exit_code = kExitOk;
}

}  // namespace

void AddMeasureCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<MeasureFlags>();
  CLI::App* command = app.add_subcommand("measure", "measure one frame offline with a calibration file");
  command
      ->add_option("--calibration", flags->calibration, "calibration record (JSON, from rivetctl calibrate)")
      ->required();
  command->add_option("--method", flags->method, "paper or default")->capture_default_str();
  command->add_option("--tolerance-um", flags->tolerance_um, "tolerance on |height| in um")
      ->capture_default_str();
  command->add_option("--decision-rule", flags->decision_rule, "iso14253 or simple")->capture_default_str();
  command->add_option("--overlay", flags->overlay, "write the Figure-10 picture to this PNG");
  command->add_flag("--json", flags->json,
                    "print the result as one JSON object (rivet.v1.MeasurementResult)");
  command->add_option("image", flags->image, "colour PNG (8/16-bit RGB) or raw Bayer PNG")->required();
  command->callback([flags, &exit_code] { RunMeasure(*flags, exit_code); });
}

}  // namespace rivet::client
