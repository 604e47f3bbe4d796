// Load on a real rivetd: the built binary on a loopback port with a fresh SQLite file, called
// by 1, 2 and 4 concurrent clients, each with its own channel, sending Measure requests with
// simulated frames (decoded, measured and stored by the server, as on the line). Prints
// rivets/s, latency percentiles and the server's peak resident memory.
//
//   build/release/bench/load_bench [--seconds 10] [--clients 1,2,4]
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "clients/cli/client.h"
#include "server/conversion.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;
using Clock = std::chrono::steady_clock;

struct Server {
  pid_t pid = -1;
  std::string address;
  std::filesystem::path dir;
  ~Server() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, nullptr, 0);
    }
    std::error_code error;
    std::filesystem::remove_all(dir, error);
  }
};

int FreePort() {
  // Ports from the ephemeral range's top, unlikely in use on a build machine.
  return 40000 + static_cast<int>(::getpid() % 20000);
}

void StartServer(Server& server, const std::filesystem::path& rivetd) {
  char name[64];
  std::snprintf(name, sizeof(name), "rivet-load-%d", static_cast<int>(::getpid()));
  server.dir = std::filesystem::temp_directory_path() / name;
  std::filesystem::create_directories(server.dir);
  char address[64];
  std::snprintf(address, sizeof(address), "127.0.0.1:%d", FreePort());
  server.address = address;
  const std::string database = (server.dir / "rivet.db").string();
  server.pid = ::fork();
  if (server.pid == 0) {
    ::execl(rivetd.c_str(), rivetd.c_str(), "--listen", server.address.c_str(), "--database",
            database.c_str(), "--log-level", "warn", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  client::ClientOptions options;
  options.address = server.address;
  options.timeout_s = 1.0;
  if (!client::WaitUntilServing(options, std::chrono::seconds(30)))
    throw std::runtime_error("rivetd did not start on " + server.address);
}

// VmHWM: the peak resident set of the process so far, in MiB.
double PeakResidentMib(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string key;
  while (status >> key) {
    if (key == "VmHWM:") {
      double kib = 0;
      status >> kib;
      return kib / 1024.0;
    }
    status.ignore(1 << 16, '\n');
  }
  return 0.0;
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const double rank = p / 100.0 * static_cast<double>(values.size() - 1);
  const auto low = static_cast<std::size_t>(rank);
  const std::size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (rank - static_cast<double>(low)) * (values[high] - values[low]);
}

void Calibrate(client::RivetClient& client) {
  const testing::CalibrationFrames frames = testing::RenderCalibrationFrames({});
  v1::CalibrateRequest request;
  request.set_device_id("RH-LOAD");
  request.set_pillars_image(frames.pillars_png.data(), frames.pillars_png.size());
  request.set_flat_image(frames.flat_png.data(), frames.flat_png.size());
  server::ToProto(frames.target, request.mutable_target());
  v1::CalibrationRecord record;
  const grpc::Status status = client.calibrations().Calibrate(client.NewContext().get(), request, &record);
  if (!status.ok()) throw std::runtime_error("Calibrate: " + status.error_message());
}

struct PhaseResult {
  int clients = 0;
  int rivets = 0;
  int errors = 0;
  double seconds = 0.0;
  std::vector<double> latencies_ms;
};

PhaseResult RunPhase(const std::string& address, int clients, double seconds,
                     const std::vector<std::vector<std::uint8_t>>& frames) {
  PhaseResult result;
  result.clients = clients;
  std::vector<std::vector<double>> latencies(static_cast<std::size_t>(clients));
  std::atomic<int> errors{0};
  std::atomic<int> sequence{0};
  const Clock::time_point start = Clock::now();
  const Clock::time_point end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      client::ClientOptions options;
      options.address = address;
      client::RivetClient client(options);
      while (Clock::now() < end) {
        const int n = sequence.fetch_add(1);
        v1::MeasureRequest request;
        v1::MeasurementContext* context = request.mutable_context();
        context->set_aircraft_serial("MSN-LOAD");
        char text[96];
        std::snprintf(text, sizeof(text), "P-LOAD-%d", clients);
        context->set_part_number(text);
        std::snprintf(text, sizeof(text), "R%d", n);
        context->set_rivet_id(text);
        context->set_device_id("RH-LOAD");
        std::snprintf(text, sizeof(text), "load-%d-%d-%d", static_cast<int>(::getpid()), clients, n);
        context->set_request_id(text);
        const auto& png = frames[static_cast<std::size_t>(n) % frames.size()];
        request.set_image(png.data(), png.size());
        request.set_simulated(true);
        v1::MeasureResponse response;
        const Clock::time_point sent = Clock::now();
        const grpc::Status status =
            client.measurements().Measure(client.NewContext().get(), request, &response);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
        if (status.ok()) {
          latencies[static_cast<std::size_t>(c)].push_back(ms);
        } else {
          ++errors;
          std::fprintf(stderr, "Measure: %s\n", status.error_message().c_str());
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  for (const auto& list : latencies)
    result.latencies_ms.insert(result.latencies_ms.end(), list.begin(), list.end());
  result.rivets = static_cast<int>(result.latencies_ms.size());
  result.errors = errors.load();
  return result;
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  std::vector<int> client_counts = {1, 2, 4};
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag.starts_with("--benchmark")) {  // make bench passes Google Benchmark's flags to every program
      --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "usage: load_bench [--seconds S] [--clients 1,2,4]\n");
      return 2;
    }
    if (flag == "--seconds") {
      seconds = std::stod(argv[i + 1]);
    } else if (flag == "--clients") {
      client_counts.clear();
      std::string list = argv[i + 1];
      for (std::size_t pos = 0; pos <= list.size();) {
        const std::size_t comma = std::min(list.find(',', pos), list.size());
        client_counts.push_back(std::stoi(list.substr(pos, comma - pos)));
        pos = comma + 1;
      }
    } else {
      std::fprintf(stderr, "usage: load_bench [--seconds S] [--clients 1,2,4]\n");
      return 2;
    }
  }
  const std::filesystem::path rivetd =
      std::filesystem::canonical("/proc/self/exe").parent_path().parent_path() / "bin" / "rivetd";
  Server server;
  StartServer(server, rivetd);
  client::ClientOptions options;
  options.address = server.address;
  options.timeout_s = 120;
  client::RivetClient setup(options);
  std::printf("rivetd %s, pid %d; calibrating and rendering frames...\n", server.address.c_str(), server.pid);
  Calibrate(setup);
  std::vector<std::vector<std::uint8_t>> frames;
  for (const char* preset : {"nominal", "proud_80", "sunk_60", "flush"})
    frames.push_back(testing::RenderPresetPng(preset));
  std::printf("frames: %zu (8-bit RGB PNG, %.1f MiB each)\n\n", frames.size(),
              static_cast<double>(frames[0].size()) / (1024.0 * 1024.0));
  std::printf(
      "| clients | rivets | errors | seconds | rivets/s | p50 ms | p99 ms | max ms | rivetd peak RSS MiB "
      "|\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  for (int clients : client_counts) {
    const PhaseResult r = RunPhase(server.address, clients, seconds, frames);
    std::printf("| %d | %d | %d | %.1f | %.1f | %.1f | %.1f | %.1f | %.0f |\n", r.clients, r.rivets, r.errors,
                r.seconds, r.rivets / r.seconds, Percentile(r.latencies_ms, 50),
                Percentile(r.latencies_ms, 99), Percentile(r.latencies_ms, 100), PeakResidentMib(server.pid));
    std::fflush(stdout);
  }
  return 0;
}
