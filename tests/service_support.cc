#include "tests/service_support.h"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "api/conversion.h"
#include "clients/cli/client.h"
#include "storage/sqlite/sqlite.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

void AppendBigEndian(std::vector<std::uint8_t>& out, std::uint32_t value) {
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(value >> shift));
}

void AppendChunk(std::vector<std::uint8_t>& png, const char (&type)[5],
                 const std::vector<std::uint8_t>& data) {
  AppendBigEndian(png, static_cast<std::uint32_t>(data.size()));
  const std::size_t type_at = png.size();
  png.insert(png.end(), type, type + 4);
  png.insert(png.end(), data.begin(), data.end());
  // The CRC covers the chunk type and data (PNG specification, section 5.3).
  const uLong crc = crc32(0L, png.data() + type_at, static_cast<uInt>(png.size() - type_at));
  AppendBigEndian(png, static_cast<std::uint32_t>(crc));
}

int PngColourType(int channels) {
  switch (channels) {
    case 1: return 0;  // grey
    case 2: return 4;  // grey + alpha
    case 3: return 2;  // RGB
    case 4: return 6;  // RGBA
    default: throw std::invalid_argument("ZeroPng: channels must be 1 to 4");
  }
}

// Every row: filter type 0 (none) and its zero samples; the whole stream is zeros, which deflate
// packs at its limit of about 1032:1.
// Stops once `limit_bytes` of output are there (a truncated stream needs no more rows).
std::vector<std::uint8_t> DeflateZeroRows(std::uint32_t height_px, std::size_t row_bytes,
                                          std::size_t limit_bytes) {
  z_stream stream{};
  if (deflateInit(&stream, Z_BEST_COMPRESSION) != Z_OK) throw std::runtime_error("deflateInit failed");
  std::vector<std::uint8_t> row(row_bytes, 0), out, buffer(1 << 16);
  const auto drain = [&](int flush) {
    do {
      stream.next_out = buffer.data();
      stream.avail_out = static_cast<uInt>(buffer.size());
      deflate(&stream, flush);
      out.insert(out.end(), buffer.data(), buffer.data() + (buffer.size() - stream.avail_out));
    } while (stream.avail_out == 0);
  };
  for (std::uint32_t y = 0; y < height_px && out.size() < limit_bytes; ++y) {
    stream.next_in = row.data();
    stream.avail_in = static_cast<uInt>(row.size());
    drain(Z_NO_FLUSH);
  }
  if (out.size() < limit_bytes) drain(Z_FINISH);
  deflateEnd(&stream);
  return out;
}

double StatusFieldMib(pid_t pid, const std::string& field) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (status >> key) {
    if (key == field) {
      double kib = 0;
      status >> kib;
      return kib / 1024.0;
    }
    status.ignore(1 << 16, '\n');
  }
  return 0.0;
}

}  // namespace

v1::CalibrateRequest SimulatedCalibrateRequest(const std::string& device_id) {
  const CalibrationFrames frames = RenderCalibrationFrames({});
  v1::CalibrateRequest request;
  request.set_device_id(device_id);
  request.set_pillars_image(frames.pillars_png.data(), frames.pillars_png.size());
  request.set_flat_image(frames.flat_png.data(), frames.flat_png.size());
  api::ToProto(frames.target, request.mutable_target());
  return request;
}

void CalibrateSimulatedDevice(const std::string& address, const std::string& device_id) {
  client::ClientOptions options;
  options.address = address;
  options.timeout_s = 120;
  client::RivetClient client(options);
  v1::CalibrationRecord record;
  const grpc::Status status = client.calibrations().Calibrate(client.NewContext().get(),
                                                              SimulatedCalibrateRequest(device_id), &record);
  if (!status.ok()) throw std::runtime_error("Calibrate " + device_id + ": " + status.error_message());
}

bool ParseBenchmarkFlags(int argc, char** argv, std::map<std::string, std::string>& values) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag.starts_with("--benchmark")) continue;
    const auto known = values.find(flag);
    if (known == values.end() || i + 1 >= argc) return false;
    known->second = argv[++i];
  }
  return true;
}

v1::MeasureRequest MeasureRequestFor(const Job& job, const std::vector<std::uint8_t>& png) {
  v1::MeasureRequest request;
  v1::MeasurementContext* context = request.mutable_context();
  context->set_device_id(job.device_id);
  context->set_aircraft_serial(job.aircraft_serial);
  context->set_part_number(job.part_number);
  context->set_rivet_id(job.rivet_id);
  context->set_request_id(job.request_id);
  request.set_image(png.data(), png.size());
  request.set_simulated(true);
  return request;
}

std::vector<std::uint8_t> ZeroPng(std::uint32_t width_px, std::uint32_t height_px, int channels,
                                  int bit_depth, long long idat_limit_bytes, std::uint32_t stream_rows) {
  if (bit_depth != 8 && bit_depth != 16) throw std::invalid_argument("ZeroPng: bit depth must be 8 or 16");
  std::vector<std::uint8_t> png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<std::uint8_t> header;
  AppendBigEndian(header, width_px);
  AppendBigEndian(header, height_px);
  // Bit depth, colour type, compression 0 (deflate), filter method 0, no interlace.
  header.insert(header.end(), {static_cast<std::uint8_t>(bit_depth),
                               static_cast<std::uint8_t>(PngColourType(channels)), 0, 0, 0});
  AppendChunk(png, "IHDR", header);
  const std::size_t row_bytes = 1 + static_cast<std::size_t>(width_px) * channels * (bit_depth / 8);
  const std::size_t limit_bytes = idat_limit_bytes >= 0 ? static_cast<std::size_t>(idat_limit_bytes)
                                                        : std::numeric_limits<std::size_t>::max();
  std::vector<std::uint8_t> data =
      DeflateZeroRows(stream_rows > 0 ? stream_rows : height_px, row_bytes, limit_bytes);
  if (data.size() > limit_bytes) data.resize(limit_bytes);
  AppendChunk(png, "IDAT", data);
  AppendChunk(png, "IEND", {});
  return png;
}

double PeakResidentMib(pid_t pid) { return StatusFieldMib(pid, "VmHWM:"); }

double ResidentMib(pid_t pid) { return StatusFieldMib(pid, "VmRSS:"); }

bool ResetPeakResident(pid_t pid) {
  std::ofstream clear_refs("/proc/" + std::to_string(pid) + "/clear_refs");
  clear_refs << "5";
  clear_refs.flush();
  return static_cast<bool>(clear_refs);
}

double CpuSeconds(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  // Field 2 (the command) is in parentheses and may hold spaces: count from the last ')'.
  const std::size_t close = text.rfind(')');
  if (close == std::string::npos) return std::nan("");
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  long long utime = -1, stime = -1;
  for (int n = 3; n <= 15 && fields >> field; ++n) {
    if (n == 14) utime = std::stoll(field);
    if (n == 15) stime = std::stoll(field);
  }
  if (utime < 0 || stime < 0) return std::nan("");
  return static_cast<double>(utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

int StoredCount(v1::MeasurementService::Stub& measurements) {
  grpc::ClientContext context;
  v1::ListMeasurementsRequest request;
  request.set_page_size(1000);
  v1::ListMeasurementsResponse response;
  const grpc::Status status = measurements.ListMeasurements(&context, request, &response);
  if (!status.ok()) throw std::runtime_error("ListMeasurements failed: " + status.error_message());
  return response.records_size();
}

std::string StatusCodeName(grpc::StatusCode code) {
  static constexpr std::array<const char*, 17> kNames = {
      "OK",        "CANCELLED",      "UNKNOWN",           "INVALID_ARGUMENT",   "DEADLINE_EXCEEDED",
      "NOT_FOUND", "ALREADY_EXISTS", "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "FAILED_PRECONDITION",
      "ABORTED",   "OUT_OF_RANGE",   "UNIMPLEMENTED",     "INTERNAL",           "UNAVAILABLE",
      "DATA_LOSS", "UNAUTHENTICATED"};
  const auto index = static_cast<std::size_t>(code);
  return index < kNames.size() ? kNames[index] : "code " + std::to_string(index);
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = p / 100.0 * static_cast<double>(values.size() - 1);
  const auto low = static_cast<std::size_t>(rank);
  const std::size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (rank - static_cast<double>(low)) * (values[high] - values[low]);
}

DatabaseState ReadDatabaseState(const std::string& database_path) {
  storage::ConnectionOptions options;
  options.read_only = true;
  storage::Connection connection(database_path, options);
  DatabaseState state;
  std::vector<std::string> tables;
  {
    storage::Statement list(
        connection.handle(),
        "SELECT name FROM sqlite_schema WHERE type = 'table' AND name NOT LIKE 'sqlite_%'");
    while (list.Step()) tables.push_back(list.ColumnText(0));
  }
  for (const std::string& table : tables) {
    storage::Statement count(connection.handle(), "SELECT COUNT(*) FROM \"" + table + "\"");
    count.Step();
    state.row_counts[table] = count.ColumnInt64(0);
  }
  storage::Statement check(connection.handle(), "PRAGMA integrity_check");
  while (check.Step()) state.integrity += (state.integrity.empty() ? "" : "; ") + check.ColumnText(0);
  return state;
}

std::string DescribeDatabaseState(const DatabaseState& state) {
  std::string text = "integrity_check " + state.integrity + ";";
  for (const auto& [table, rows] : state.row_counts) text += " " + table + " " + std::to_string(rows);
  return text;
}

}  // namespace rivet::testing
