#pragma once
// What the integration tests and the benchmarks that drive a real rivetd share: a simulated
// device calibrated over the API, the Measure request of one job, the frames a hostile client
// sends (a PNG whose header declares more pixels than its few hundred KB suggest), the server
// process's memory, and the database file as SQLite itself reads it.
#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <grpcpp/support/status.h>

#include "rivet/v1/calibration.pb.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "rivet/v1/measurement_service.pb.h"

namespace rivet::testing {

// Calibrate request of the default simulated device (tests/sim_support.h), rendered anew each
// call (about 2 s on one core): its pillar and flat frames and its target spec.
v1::CalibrateRequest SimulatedCalibrateRequest(const std::string& device_id);

// Calibrates `device_id` on the server at `address` with SimulatedCalibrateRequest (the first
// version is made active). Throws std::runtime_error with the server's answer when refused.
void CalibrateSimulatedDevice(const std::string& address, const std::string& device_id);

// A benchmark program's `--name value` flags into `values`, which holds every accepted name with
// its default. Google Benchmark's --benchmark... flags, which make bench passes to every program,
// are skipped. False for an unknown name or a missing value.
bool ParseBenchmarkFlags(int argc, char** argv, std::map<std::string, std::string>& values);

// The context of one measurement job; request_id empty: no idempotency key.
struct Job {
  std::string device_id;
  std::string aircraft_serial;
  std::string part_number;
  std::string rivet_id;
  std::string request_id;
};
v1::MeasureRequest MeasureRequestFor(const Job& job, const std::vector<std::uint8_t>& png);

// A PNG of `width_px` x `height_px` zero pixels (colour type: 1 channel grey, 2 grey + alpha,
// 3 RGB, 4 RGBA; 8 or 16 bits per channel) with a valid IHDR, one IDAT and IEND. The pixel rows
// are deflated as they are generated, never held: a 16000 x 16000 RGB frame (768 MB decoded)
// is a 0.75 MB file. `idat_limit_bytes` >= 0 keeps only that many bytes of the compressed data
// (a header that promises a huge frame followed by almost nothing). `stream_rows` > 0 deflates
// that many rows instead of the header's height (more image data than the header declares).
std::vector<std::uint8_t> ZeroPng(std::uint32_t width_px, std::uint32_t height_px, int channels,
                                  int bit_depth, long long idat_limit_bytes = -1,
                                  std::uint32_t stream_rows = 0);

// The peak resident set of a process (VmHWM of /proc/PID/status), MiB; 0 when unreadable.
double PeakResidentMib(pid_t pid);
// Its current resident set (VmRSS), MiB.
double ResidentMib(pid_t pid);
// Resets the peak to the current resident set (writes 5 to /proc/PID/clear_refs), so that the
// next PeakResidentMib is the peak of what follows. False when the kernel refused.
bool ResetPeakResident(pid_t pid);

// The CPU time a process has used so far (user + system, /proc/PID/stat), seconds; NaN when
// unreadable.
double CpuSeconds(pid_t pid);

// How many measurements the server lists (one page of up to 1000): what a failed request must
// leave unchanged. Throws std::runtime_error when ListMeasurements fails.
int StoredCount(v1::MeasurementService::Stub& measurements);

// "INVALID_ARGUMENT", "RESOURCE_EXHAUSTED", ...: the code's name in the gRPC documentation.
std::string StatusCodeName(grpc::StatusCode code);

// Linear interpolation between order statistics (type 7), p in [0, 100]; 0 for no values.
double Percentile(std::vector<double> values, double p);

// The database file as SQLite reads it, opened read-only beside the server that writes it.
struct DatabaseState {
  std::map<std::string, std::int64_t> row_counts;  // every table of the schema -> its rows
  std::string integrity;                           // PRAGMA integrity_check: "ok" when sound
  bool operator==(const DatabaseState&) const = default;
};
DatabaseState ReadDatabaseState(const std::string& database_path);
std::string DescribeDatabaseState(const DatabaseState& state);

}  // namespace rivet::testing
