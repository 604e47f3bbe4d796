// rivetd: the rivet-inspection measurement service. Configuration from flags or RIVETD_*
// environment variables (rivetd --help); stops cleanly on SIGINT or SIGTERM; re-reads its
// --policy file on SIGHUP.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <exception>
#include <thread>

#include "core/util/memory_policy.h"
#include "server/config.h"
#include "server/logging.h"
#include "server/server.h"
#include "server/version.h"

namespace {

// rivetd itself; main adds the last guard.
int Run(int argc, char** argv) {
  rivet::core::KeepFreedMemoryForReuse();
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

  // Block the signals in every thread (gRPC's included); one thread waits for them.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  try {
    rivet::server::RivetServer server(config);
    spdlog::info("rivetd started version={}", rivet::server::kSoftwareVersion);
    std::thread stopper([&server, signals] {
      int signal = 0;
      while (sigwait(&signals, &signal) == 0 && signal == SIGHUP) server.ReloadPolicy();
      spdlog::info("stopping signal={}", signal);
      server.Shutdown();
    });
    server.Wait();
    stopper.join();
    rivet::server::FlushGrpcLogSummaries();  // the counts of gRPC lines left out, not yet written
    spdlog::info("rivetd stopped");
  } catch (const std::exception& error) {
    spdlog::error("rivetd cannot start: {}", error.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (...) {  // what Run does not map: the options' set-up (CLI11's construction errors)
    std::fprintf(stderr, "rivetd: internal error while setting up\n");
    return 1;
  }
}
