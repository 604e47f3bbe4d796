// A main for the fuzz targets where libFuzzer is not linked (the release preset, gcc, in
// `make test`): runs LLVMFuzzerTestOneInput on every file of the folders or files named, then
// on `--mutations N` mutants of each (bit flips, interesting bytes, erased, inserted and
// repeated ranges, truncations, splices of two inputs), drawn from a fixed seed so that a
// failure repeats exactly. It is not a fuzzer: nothing is guided by coverage and nothing is
// learnt from run to run. What it gives CI for a few seconds a target is the targets' own
// contracts checked on their seeds and on inputs near them, with the release compiler, and any
// crash file a fuzzing run ever found kept failing until fixed (put it in the folder given).
// The search itself is `make fuzz` (tests/fuzz/run.sh, the fuzz preset).
//
// Usage: TARGET [--mutations N] [--seed S] FILE_OR_FOLDER...
// A contract broken aborts the process (the targets call std::abort, an exception escapes to
// std::terminate): the input is then written to ./replay-crash-<TARGET> and its path printed.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::uint8_t>;

// The input being run, for the signal handler (which may only call async-signal-safe functions).
const Bytes* g_current = nullptr;
char g_crash_path[512] = "replay-crash";

extern "C" void WriteCurrentInput(int signal) {
  if (g_current != nullptr) {
    const int fd = ::open(g_crash_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      const ssize_t written = ::write(fd, g_current->data(), g_current->size());
      (void)written;
      ::close(fd);
    }
    static constexpr char kMessage[] = "replay: a contract broke; the input is in ";
    ssize_t ignored = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
    ignored = ::write(STDERR_FILENO, g_crash_path, std::strlen(g_crash_path));
    ignored = ::write(STDERR_FILENO, "\n", 1);
    (void)ignored;
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

void Run(const Bytes& input) {
  g_current = &input;
  LLVMFuzzerTestOneInput(input.data(), input.size());
  g_current = nullptr;
}

Bytes ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Bytes that parsers treat specially: bounds, signs, JSON's structure, digits.
constexpr std::uint8_t kInteresting[] = {0x00, 0x01, 0x7f, 0x80, 0xff, '"', '\\', '{', '}', '[',
                                         ']',  ',',  ':',  '-',  '.',  'e', '0',  '9', ' ', '\n'};

Bytes Mutate(const Bytes& input, const Bytes& other, std::mt19937_64& rng) {
  Bytes out = input;
  const auto below = [&](std::size_t n) {
    return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
  };
  const int steps = 1 + static_cast<int>(below(4));
  for (int step = 0; step < steps; ++step) {
    switch (below(7)) {
      case 0:  // flip one bit
        if (!out.empty()) out[below(out.size())] ^= static_cast<std::uint8_t>(1u << below(8));
        break;
      case 1:  // an interesting byte
        if (!out.empty()) out[below(out.size())] = kInteresting[below(std::size(kInteresting))];
        break;
      case 2: {  // erase a range
        if (out.empty()) break;
        const std::size_t at = below(out.size());
        const std::size_t n = 1 + below(std::min<std::size_t>(16, out.size() - at));
        out.erase(out.begin() + static_cast<std::ptrdiff_t>(at),
                  out.begin() + static_cast<std::ptrdiff_t>(at + n));
        break;
      }
      case 3: {  // insert random bytes
        const std::size_t at = below(out.size() + 1);
        Bytes inserted(1 + below(8));
        for (std::uint8_t& b : inserted) b = static_cast<std::uint8_t>(below(256));
        out.insert(out.begin() + static_cast<std::ptrdiff_t>(at), inserted.begin(), inserted.end());
        break;
      }
      case 4: {  // repeat a range (lengths and counts grow)
        if (out.empty()) break;
        const std::size_t at = below(out.size());
        const std::size_t n = 1 + below(std::min<std::size_t>(32, out.size() - at));
        const Bytes range(out.begin() + static_cast<std::ptrdiff_t>(at),
                          out.begin() + static_cast<std::ptrdiff_t>(at + n));
        out.insert(out.begin() + static_cast<std::ptrdiff_t>(at), range.begin(), range.end());
        break;
      }
      case 5:  // truncate
        out.resize(below(out.size() + 1));
        break;
      default: {  // splice: this input's head, the other's tail
        const std::size_t head = below(out.size() + 1);
        const std::size_t tail = below(other.size() + 1);
        out.resize(head);
        out.insert(out.end(), other.begin() + static_cast<std::ptrdiff_t>(tail), other.end());
        break;
      }
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  long mutations = 0;
  std::uint64_t seed = 20261217;
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--mutations" || arg == "--seed") && i + 1 < argc) {
      const char* value = argv[++i];
      char* end = nullptr;
      const unsigned long long number = std::strtoull(value, &end, 10);
      if (end == value || *end != '\0') {
        std::fprintf(stderr, "%s: %s wants a number, got '%s'\n", argv[0], arg.c_str(), value);
        return 2;
      }
      if (arg == "--mutations") {
        mutations = static_cast<long>(number);
      } else {
        seed = number;
      }
    } else if (fs::is_directory(arg)) {
      for (const auto& entry : fs::recursive_directory_iterator(arg)) {
        if (entry.is_regular_file()) files.push_back(entry.path());
      }
    } else if (fs::is_regular_file(arg)) {
      files.emplace_back(arg);
    } else {
      std::fprintf(stderr, "%s: no file or folder '%s'\n", argv[0], arg.c_str());
      return 2;
    }
  }
  std::sort(files.begin(), files.end());  // the same order, so the same mutants, on every machine
  if (files.empty()) {
    std::fprintf(stderr, "%s: no inputs (give the seed folder)\n", argv[0]);
    return 2;
  }
  std::snprintf(g_crash_path, sizeof g_crash_path, "replay-crash-%s", fs::path(argv[0]).filename().c_str());
  std::signal(SIGABRT, WriteCurrentInput);
  std::signal(SIGSEGV, WriteCurrentInput);
  std::signal(SIGFPE, WriteCurrentInput);

  std::vector<Bytes> inputs;
  for (const fs::path& file : files) inputs.push_back(ReadFile(file));
  for (const Bytes& input : inputs) Run(input);
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const Bytes& other = inputs[(i + 1) % inputs.size()];
    for (long m = 0; m < mutations; ++m) Run(Mutate(inputs[i], other, rng));
  }
  std::printf("%s: %zu inputs and %ld mutants of each (seed %llu): every contract held\n", argv[0],
              inputs.size(), mutations, static_cast<unsigned long long>(seed));
  return 0;
}
