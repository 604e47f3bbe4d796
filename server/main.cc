// rivetd: the rivet-inspection measurement service. Configuration from flags or RIVETD_*
// environment variables (rivetd --help); stops cleanly on SIGINT or SIGTERM.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <malloc.h>

#include <algorithm>
#include <csignal>
#include <exception>
#include <thread>

#include "server/config.h"
#include "server/logging.h"
#include "server/server.h"
#include "server/version.h"

namespace {

// Each measurement allocates and frees some 200 MB of frame-sized buffers. With glibc's
// defaults these come from fresh mmap()s, or from arena memory trimmed back to the kernel,
// and every page of every buffer is faulted in and zeroed again on each request: measured on
// the development machine, that doubled the decode (48 -> 80 ms) and slowed the measurement
// (72 -> 105 ms). Keeping freed memory in the process costs a steady resident set instead
// (load_bench reports it); the arena cap bounds that to a few frames' worth per core.
void KeepFreedMemoryForReuse() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  mallopt(M_TOP_PAD, 64 * 1024 * 1024);
  mallopt(M_ARENA_MAX, 2 * static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
}

}  // namespace

int main(int argc, char** argv) {
  KeepFreedMemoryForReuse();
  rivet::server::ServerConfig config;
  CLI::App app{"rivetd: measures rivet heads from grid-projection frames and stores the results"};
  app.set_version_flag("--version", rivet::server::kSoftwareVersion);
  rivet::server::AddConfigOptions(app, config);
  CLI11_PARSE(app, argc, argv);

  try {
    rivet::server::ConfigureLogging(config.log_level, config.log_format);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "rivetd: %s\n", error.what());
    return 2;
  }
  if (const std::string problem = config.Check(); !problem.empty()) {
    spdlog::error("configuration: {}", problem);
    return 2;
  }

  // Block the stop signals in every thread (gRPC's included); one thread waits for them.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  try {
    rivet::server::RivetServer server(config);
    spdlog::info("rivetd started version={}", rivet::server::kSoftwareVersion);
    std::thread stopper([&server, stop_signals] {
      int signal = 0;
      sigwait(&stop_signals, &signal);
      spdlog::info("stopping signal={}", signal);
      server.Shutdown();
    });
    server.Wait();
    stopper.join();
    spdlog::info("rivetd stopped");
  } catch (const std::exception& error) {
    spdlog::error("rivetd cannot start: {}", error.what());
    return 1;
  }
  return 0;
}
