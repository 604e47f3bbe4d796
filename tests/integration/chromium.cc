#include "tests/integration/chromium.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace rivet::testing {
namespace {

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Reads the child's stdout until it exits or `deadline` passes; then kills its process group
// (renderer and helper processes included) so that nothing outlives the test.
BrowserRun Collect(pid_t pid, int stdout_fd, std::chrono::steady_clock::time_point deadline) {
  BrowserRun run;
  std::array<char, 65536> buffer{};
  bool open = true;
  int status = 0;
  bool exited = false;
  while (!exited) {
    if (std::chrono::steady_clock::now() > deadline) {
      run.timed_out = true;
      ::kill(-pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      break;
    }
    if (open) {
      pollfd poll_fd{stdout_fd, POLLIN, 0};
      if (::poll(&poll_fd, 1, 100) > 0) {
        const ssize_t count = ::read(stdout_fd, buffer.data(), buffer.size());
        if (count > 0) {
          run.stdout_text.append(buffer.data(), static_cast<std::size_t>(count));
        } else {
          open = false;  // EOF: every writer closed; wait for the exit below
        }
      }
    } else {
      ::usleep(20000);
    }
    exited = ::waitpid(pid, &status, WNOHANG) == pid;
  }
  // What the browser wrote just before exiting; a helper still holding the pipe is not waited for.
  ::fcntl(stdout_fd, F_SETFL, O_NONBLOCK);
  for (ssize_t count = 0; open && (count = ::read(stdout_fd, buffer.data(), buffer.size())) > 0;) {
    run.stdout_text.append(buffer.data(), static_cast<std::size_t>(count));
  }
  ::kill(-pid, SIGKILL);
  if (!run.timed_out) run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return run;
}

}  // namespace

std::filesystem::path FindChromium() {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path != nullptr ? path : "");
  for (std::string dir; std::getline(dirs, dir, ':');) {
    std::filesystem::path candidate = std::filesystem::path(dir) / "chromium";
    if (!dir.empty() && ::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return {};
}

HeadlessChromium::HeadlessChromium(std::filesystem::path binary) : binary_(std::move(binary)) {}

BrowserRun HeadlessChromium::DumpDom(const std::filesystem::path& page, std::chrono::seconds limit) {
  return Run({"--dump-dom"}, page, limit);
}

BrowserRun HeadlessChromium::Screenshot(const std::filesystem::path& page, const std::filesystem::path& png,
                                        int width_px, int height_px, std::chrono::seconds limit) {
  return Run(
      {"--screenshot=" + png.string(),
       "--window-size=" + std::to_string(width_px) + "," + std::to_string(height_px), "--hide-scrollbars"},
      page, limit);
}

BrowserRun HeadlessChromium::Run(std::vector<std::string> extra_args, const std::filesystem::path& page,
                                 std::chrono::seconds limit) {
  // A profile per run: a second Chromium on a locked profile would hand its work to the first.
  const std::filesystem::path profile = home_.path() / ("profile-" + std::to_string(++runs_));
  const std::filesystem::path log = home_.path() / ("chromium-" + std::to_string(runs_) + ".log");
  std::vector<std::string> args = {binary_.string(),
                                   "--headless=new",
                                   "--no-sandbox",
                                   "--disable-gpu",
                                   "--disable-dev-shm-usage",
                                   "--no-first-run",
                                   "--user-data-dir=" + profile.string()};
  args.insert(args.end(), extra_args.begin(), extra_args.end());
  args.push_back("file://" + std::filesystem::absolute(page).string());

  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) throw std::runtime_error("pipe() failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork() failed");
  if (pid == 0) {
    ::setpgid(0, 0);
    ::setenv("HOME", home_.path().c_str(), 1);
    ::dup2(pipe_fds[1], STDOUT_FILENO);
    const int log_fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(log_fd, STDERR_FILENO);
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    std::vector<char*> argv;
    argv.reserve(args.size() + 1);
    for (std::string& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::setpgid(pid, pid);  // also from here, so that the group exists before any kill
  ::close(pipe_fds[1]);
  BrowserRun run = Collect(pid, pipe_fds[0], std::chrono::steady_clock::now() + limit);
  ::close(pipe_fds[0]);
  run.log = ReadFile(log);
  return run;
}

}  // namespace rivet::testing
