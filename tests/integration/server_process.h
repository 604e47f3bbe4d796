#pragma once
// The server an integration test talks to: by default the built rivetd binary, started on a
// free loopback port with a temporary database and stopped with SIGTERM at the end; or, when
// RIVET_TEST_ADDRESS is set (the compose `integration` service), an already running server.
// Also the benchmarks' server (load_bench, crash_bench), which may kill and restart it.
#include <string>
#include <vector>

#include "clients/cli/client.h"
#include "tests/test_util.h"

namespace rivet::testing {

class ServerProcess {
 public:
  // `database_path`: the SQLite file to serve; empty: a new one in a temporary folder. Several
  // processes may serve one file (rivetd is stateless). `health_client`: how to reach it while
  // waiting for it to serve (its TLS files, for a TLS server); its address is replaced.
  // `log_path`: a file its stderr (the log) is appended to; empty: the test's stderr. Its log
  // level is warn unless `extra_args` name another --log-level.
  explicit ServerProcess(std::vector<std::string> extra_args = {}, std::string database_path = "",
                         client::ClientOptions health_client = {}, std::string log_path = "");
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  const std::string& address() const { return address_; }
  const std::string& database_path() const { return database_path_; }
  bool external() const { return args_.empty(); }
  // The running process's id; -1 when stopped or external.
  int pid() const { return pid_; }
  // Sends SIGTERM and returns the exit status (-1 for an external server).
  int Stop();
  // A crash: SIGKILL, then reaps the process. Nothing of rivetd's own shutdown runs.
  void Kill();
  // Starts the process again (after Stop or Kill) on the same address and database, and waits
  // until it serves. Throws when it does not within 30 s, or for an external server.
  void Restart();

 private:
  void Start();

  TempDir dir_;
  std::vector<std::string> args_;
  std::string address_;
  std::string database_path_;
  client::ClientOptions health_client_;  // how Start() reaches it while waiting for health
  std::string log_path_;
  int pid_ = -1;
};

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a program with arguments (no shell), capturing its output: stdout and stderr together,
// or stdout alone (stderr discarded) when `with_stderr` is false.
CommandResult RunCommand(const std::vector<std::string>& argv, bool with_stderr = true);

}  // namespace rivet::testing
