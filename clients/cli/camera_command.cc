#include "clients/cli/camera_command.h"

#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "api/conversion.h"
#include "clients/cli/exit_codes.h"
#include "clients/cli/server_commands.h"
#include "clients/cli/table.h"
#include "core/image/frame.h"
#include "core/image/pixels.h"

namespace rivet::client {
namespace {

namespace v1 = rivet::v1;

// GetCamera, or the exit code of its failure.
std::optional<v1::CameraInfo> GetCamera(const ClientOptions& connection, int& exit_code) {
  RivetClient client(connection);
  v1::CameraInfo info;
  const grpc::Status status = client.measurements().GetCamera(client.NewContext().get(), {}, &info);
  if (!status.ok()) {
    exit_code = ReportStatus(status, "camera");
    return std::nullopt;
  }
  exit_code = kExitOk;
  return info;
}

void PrintRows(const std::vector<std::pair<std::string, std::string>>& rows) {
  Table table({"field", "value"});
  for (const auto& [field, value] : rows) table.Add({field, value});
  std::printf("%s", table.Text().c_str());
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.6g", value);
  return text;
}

void PrintInfo(const v1::CameraInfo& info) {
  std::vector<std::pair<std::string, std::string>> rows = {{"kind", info.kind()}, {"source", info.source()}};
  if (info.has_genicam()) {
    const v1::GenicamCameraInfo& g = info.genicam();
    std::string formats;
    for (const std::string& format : g.pixel_formats()) formats += (formats.empty() ? "" : " ") + format;
    rows.insert(rows.end(), {{"vendor", g.vendor()},
                             {"model", g.model()},
                             {"serial", g.serial()},
                             {"device_version", g.device_version()},
                             {"protocol", g.protocol()},
                             {"address", g.address()},
                             {"sensor_px", std::to_string(g.sensor_width_px()) + " x " +
                                               std::to_string(g.sensor_height_px())},
                             {"pixel_formats", formats}});
  }
  PrintRows(rows);
}

void PrintSettings(const v1::CameraInfo& info) {
  if (!info.has_genicam()) {
    PrintRows({{"kind", info.kind()}, {"source", info.source()}});
    return;
  }
  const v1::GenicamCameraInfo& g = info.genicam();
  PrintRows({{"pixel_format", g.pixel_format()},
             {"frame_px", std::to_string(g.width_px()) + " x " + std::to_string(g.height_px())},
             {"exposure_us", Number(g.exposure_us())},
             {g.gain_feature() == "Gain" ? "gain_db" : "gain_raw", Number(g.gain())},
             {"trigger_mode", g.trigger_mode()},
             {"trigger_source", g.trigger_source()},
             {"packet_size_bytes", std::to_string(g.packet_size_bytes())},
             {"payload_bytes", std::to_string(g.payload_bytes())}});
}

}  // namespace

void AddCameraCommand(CLI::App& app, const ClientOptions& connection, int& exit_code) {
  CLI::App* camera = app.add_subcommand("camera", "the server's camera: info, settings, grab a frame");
  camera->require_subcommand(1);

  camera->add_subcommand("info", "what the camera is")->callback([&connection, &exit_code] {
    if (auto info = GetCamera(connection, exit_code)) PrintInfo(*info);
  });
  auto json = std::make_shared<bool>(false);
  CLI::App* settings = camera->add_subcommand("settings", "the camera's current settings, read from it");
  settings->add_flag("--json", *json, "print rivet.v1.CameraInfo as JSON");
  settings->callback([&connection, &exit_code, json] {
    if (auto info = GetCamera(connection, exit_code)) {
      if (*json) {
        std::printf("%s\n", api::ToJson(*info, true).c_str());
      } else {
        PrintSettings(*info);
      }
    }
  });

  struct GrabFlags {
    std::string output;
    std::string scene;
  };
  auto flags = std::make_shared<GrabFlags>();
  CLI::App* grab = camera->add_subcommand("grab", "one frame, neither measured nor stored, saved as PNG");
  grab->add_option("-o,--output", flags->output, "the PNG file to write")->required();
  grab->add_option("--scene", flags->scene, "simulated camera: a preset name or scene JSON");
  grab->callback([flags, &connection, &exit_code] {
    RivetClient client(connection);
    v1::GrabFrameRequest request;
    request.set_simulated_scene(flags->scene);
    v1::GrabFrameResponse response;
    const grpc::Status status =
        client.measurements().GrabFrame(client.NewContext().get(), request, &response);
    if (!status.ok()) {
      exit_code = ReportStatus(status, "camera grab");
      return;
    }
    const core::PixelView pixels = api::FromProto(response.raw_frame());
    const std::vector<std::uint8_t> png = core::EncodePng(core::PixelsToImage(pixels));
    std::ofstream out(flags->output, std::ios::binary);
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    if (!out) throw std::invalid_argument("cannot write " + flags->output);
    std::printf("%s %d x %d -> %s", core::PixelFormatName(pixels.format), pixels.width_px, pixels.height_px,
                flags->output.c_str());
    if (response.has_acquisition()) {
      const v1::Acquisition& a = response.acquisition();
      std::printf(" (camera %s %s serial %s, frame %llu, exposure %s us)", a.camera_vendor().c_str(),
                  a.camera_model().c_str(), a.camera_serial().c_str(),
                  static_cast<unsigned long long>(a.frame_id()), Number(a.exposure_us()).c_str());
    }
    std::printf("\n");
    exit_code = kExitOk;
  });
}

}  // namespace rivet::client
