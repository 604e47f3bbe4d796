#include "tests/integration/server_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include "clients/cli/client.h"

namespace rivet::testing {
namespace {

std::vector<char*> ArgvPointers(std::vector<std::string>& args) {
  std::vector<char*> pointers;
  for (std::string& arg : args) {
    pointers.push_back(arg.data());
  }
  pointers.push_back(nullptr);
  return pointers;
}

bool WaitServing(const std::string& address, std::chrono::seconds limit, client::ClientOptions options = {}) {
  options.address = address;
  options.timeout_s = 1.0;
  return client::WaitUntilServing(options, limit);
}

}  // namespace

ServerProcess::ServerProcess(std::vector<std::string> extra_args, std::string database_path,
                             client::ClientOptions health_client, std::string log_path)
    : database_path_(std::move(database_path)),
      health_client_(std::move(health_client)),
      log_path_(std::move(log_path)) {
  if (const char* external = std::getenv("RIVET_TEST_ADDRESS"); external != nullptr && *external != '\0') {
    address_ = external;
    if (!WaitServing(address_, std::chrono::seconds(30), health_client_)) {
      throw std::runtime_error("RIVET_TEST_ADDRESS=" + address_ + " is not serving");
    }
    return;
  }
  address_ = "127.0.0.1:" + std::to_string(FreeLoopbackPort());
  if (database_path_.empty()) database_path_ = (dir_.path() / "rivet.db").string();
  args_ = {(BinaryDir() / "rivetd").string(), "--listen", address_, "--database", database_path_};
  if (std::find(extra_args.begin(), extra_args.end(), "--log-level") == extra_args.end()) {
    args_.insert(args_.end(), {"--log-level", "warn"});
  }
  args_.insert(args_.end(), extra_args.begin(), extra_args.end());
  Start();
}

ServerProcess::~ServerProcess() { Stop(); }

void ServerProcess::Start() {
  pid_ = ::fork();
  if (pid_ == 0) {
    if (!log_path_.empty()) {
      const int log = ::open(log_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (log < 0) std::_Exit(126);
      ::dup2(log, STDERR_FILENO);
    }
    std::vector<char*> argv = ArgvPointers(args_);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  if (pid_ < 0 || !WaitServing(address_, std::chrono::seconds(30), health_client_)) {
    Stop();
    throw std::runtime_error("rivetd at " + args_[0] + " did not start serving on " + address_);
  }
}

void ServerProcess::Restart() {
  if (external()) throw std::logic_error("cannot restart the external server at " + address_);
  Stop();
  Start();
}

int ServerProcess::Stop() {
  if (pid_ <= 0) {
    return -1;
  }
  ::kill(pid_, SIGTERM);
  int status = 0;
  ::waitpid(pid_, &status, 0);
  pid_ = -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

void ServerProcess::Kill() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, nullptr, 0);
  pid_ = -1;
}

CommandResult RunCommand(const std::vector<std::string>& argv_in, bool with_stderr) {
  std::vector<std::string> args = argv_in;
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) {
    throw std::runtime_error("pipe() failed");
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    if (with_stderr) {
      ::dup2(pipe_fds[1], STDERR_FILENO);
    } else {
      const int null = ::open("/dev/null", O_WRONLY);
      ::dup2(null, STDERR_FILENO);
    }
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    std::vector<char*> argv = ArgvPointers(args);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::close(pipe_fds[1]);
  CommandResult result;
  std::array<char, 4096> buffer{};
  ssize_t count = 0;
  while ((count = ::read(pipe_fds[0], buffer.data(), buffer.size())) > 0) {
    result.output.append(buffer.data(), static_cast<std::size_t>(count));
  }
  ::close(pipe_fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

}  // namespace rivet::testing
