// Load on a real rivetd: the built binary on a loopback port with a fresh SQLite file, called
// by 1, 2 and 4 concurrent clients (or as many as --clients says, 16 for the overload run),
// each with its own channel, sending Measure requests with simulated frames (decoded, measured
// and stored by the server, as on the line). Per phase: requests admitted (answered OK) and
// refused (by status code; a refused client waits 50 ms before its next request), rivets/s,
// the admitted requests' latency percentiles, the server's peak resident memory in that
// phase (VmHWM, reset at the phase's start), and the CPU time the servers spent per admitted
// rivet and this process (the clients) per request sent: the clients share the machine's
// cores with the server, so the service's own cost is the first figure.
//
// --bomb-clients 1,4 adds phases where that many clients send, for the same time, a 0.75 MB
// PNG whose header declares 16000 x 16000 RGB pixels (768 MB decoded) for the calibrated
// device: what the server answers, how fast, and how much memory it takes to say so.
//
// With 1 client and more in the same run (e.g. --clients 1,16), it ends with the overload summary
// of issue 23: the most clients' admitted p99 against the one-client p99 (goal: at most 2x),
// their refusals by code and how fast a refusal came (p50, p99), and the peak RSS.
// --hostile adds, to every phase of more than one client, the other cases of issue 23 at once:
// a reader holding its 4 export streams with points (the most one caller may) unread for the
// whole phase, and a 5th refused; a client sending, without pause, Measure requests whose
// identifiers carry one character of each refused class (an ASCII control, NEL, U+2028,
// U+2029, U+202E, U+200B); a client opening connection after connection that sends an HTTP/1
// request instead of HTTP/2's preface (the plaintext port's handshake flood); and the clients'
// part numbers forged ("P-LOAD-16 verdict=FAIL device=RH-FORGED"). The summary then says what
// the hostile clients got, by code, and how fast.
// --frames rgb8 sends each frame as decoded pixels (MeasureRequest.raw_frame, RGB8, as a
// camera delivers them: no PNG encoding by the client, no decoding by the server) instead of
// the PNG (--frames png, the default), for the throughput of issue 26 without the decode.
// --rivetd-args "ARGS" passes space-separated arguments to every rivetd (e.g.
// "--max-wait-service-times 0" for admission without its wait target, as before issue 23).
//
// --database DB serves DB (a SQLite file's path or a postgresql:// URI, e.g. a fresh database on
// the server tests/postgres/test_server.sh starts) instead of a fresh SQLite file; --servers N
// starts N rivetd on it (stations on one machine, each on its own loopback port), the clients
// spread over them in turn; the peak RSS is then the largest of the N.
//
//   build/release/bench/load_bench [--seconds 10] [--clients 1,2,4] [--bomb-clients 1,4]
//                                  [--database DB] [--servers 1] [--rivetd-args "ARGS"] [--hostile]
//                                  [--frames png|rgb8]
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "clients/cli/client.h"
#include "tests/integration/server_process.h"
#include "tests/service_support.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;
using Clock = std::chrono::steady_clock;
constexpr const char* kDevice = "RH-LOAD";
// How long a refused client waits before its next request: a client that retried at once
// would measure its own loop, not the server.
constexpr auto kRefusedPause = std::chrono::milliseconds(50);

// What the hostile clients of --hostile got in a phase.
struct HostileResult {
  bool ran = false;
  int streams_held = 0;      // unread exports open for the whole phase
  std::string fifth_stream;  // the code of the stream past the caller's bound
  std::vector<double> identifier_ms;
  std::map<std::string, int> identifier_by_code;
  int connections = 0, connections_closed = 0;
};

struct PhaseResult {
  int clients = 0;
  int sent = 0;
  double seconds = 0.0;
  std::vector<double> admitted_ms;  // latencies of the requests answered OK
  std::vector<double> refused_ms;
  std::map<std::string, int> refused_by_code;
  double peak_rss_mib = 0.0;
  double rivetd_cpu_s = 0.0;     // all servers' CPU time over the phase, user + system
  double client_cpu_s = 0.0;     // this process's (the clients', gRPC's and the requests' copies)
  bool peak_since_phase = true;  // false: the kernel refused the reset, the peak is since start
  HostileResult hostile;
};

std::string CodeCounts(const std::map<std::string, int>& counts) {
  std::string text;
  for (const auto& [code, count] : counts) {
    if (!text.empty()) text.append(", ");
    text.append(code).append(" ").append(std::to_string(count));
  }
  return text.empty() ? "-" : text;
}

// `clients` threads send requests made by `request_for(sequence number)` until `seconds` pass.
using Servers = std::vector<std::unique_ptr<testing::ServerProcess>>;

// A connection to `address` that sends an HTTP/1 request where gRPC expects HTTP/2's preface,
// waited for until the server closes it. True when it did.
bool GarbagePreface(const std::string& address) {
  const std::size_t colon = address.rfind(':');
  sockaddr_in server{};
  server.sin_family = AF_INET;
  server.sin_port = htons(static_cast<std::uint16_t>(std::stoi(address.substr(colon + 1))));
  inet_pton(AF_INET, address.substr(0, colon).c_str(), &server.sin_addr);
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  constexpr std::string_view kRequest = "GET / HTTP/1.1\r\nHost: rivetd\r\n\r\n";
  bool closed = false;
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&server), sizeof(server)) == 0 &&
      ::send(fd, kRequest.data(), kRequest.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(kRequest.size())) {
    const timeval wait{10, 0};
    ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &wait, sizeof(wait));
    char ignored[512];
    ssize_t got = 0;
    while ((got = ::recv(fd, ignored, sizeof(ignored), 0)) > 0) {
    }
    closed = got == 0;
  }
  ::close(fd);
  return closed;
}

// The hostile clients of --hostile against `address` until `end`.
void RunHostile(const std::string& address, Clock::time_point end, HostileResult& result) {
  result.ran = true;
  std::mutex mutex;
  std::vector<std::thread> threads;
  // The reader: its 4 streams, opened and never read, and a 5th.
  threads.emplace_back([&] {
    client::ClientOptions options;
    options.address = address;
    client::RivetClient reader(options);
    v1::ExportMeasurementsRequest request;
    request.mutable_filter()->set_part_number("P-LOAD-1");
    request.set_include_points(true);
    std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
    std::vector<std::unique_ptr<grpc::ClientReader<v1::MeasurementRecord>>> streams;
    for (int i = 0; i < 5; ++i) {
      contexts.push_back(reader.NewStreamingContext());
      streams.push_back(reader.measurements().ExportMeasurements(contexts.back().get(), request));
    }
    v1::MeasurementRecord record;
    streams.back()->Read(&record);  // the 5th: refused at once
    const grpc::Status fifth = streams.back()->Finish();
    streams.pop_back();
    contexts.pop_back();
    {
      std::lock_guard lock(mutex);
      result.fifth_stream = testing::StatusCodeName(fifth.error_code());
      result.streams_held = static_cast<int>(streams.size());
    }
    std::this_thread::sleep_until(end);
    for (auto& context : contexts) context->TryCancel();
    for (auto& stream : streams) {
      while (stream->Read(&record)) {
      }
      stream->Finish();
    }
  });
  // Identifiers with a character of each refused class, one request after another.
  threads.emplace_back([&] {
    client::ClientOptions options;
    options.address = address;
    options.timeout_s = 60;
    client::RivetClient client(options);
    const std::vector<std::string> characters = {"\x07",         "\xc2\x85",     "\xe2\x80\xa8",
                                                 "\xe2\x80\xa9", "\xe2\x80\xae", "\xe2\x80\x8b"};
    for (int n = 0; Clock::now() < end; ++n) {
      v1::MeasureRequest request = testing::MeasureRequestFor(
          {kDevice, "MSN-HOSTILE", "P-HOSTILE", "R" + characters[n % characters.size()] + "level=error", ""},
          {});
      v1::MeasureResponse response;
      const Clock::time_point sent = Clock::now();
      const grpc::Status status =
          client.measurements().Measure(client.NewContext().get(), request, &response);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
      std::lock_guard lock(mutex);
      result.identifier_ms.push_back(ms);
      ++result.identifier_by_code[testing::StatusCodeName(status.error_code())];
    }
  });
  // The handshake flood of a plaintext port: connection after connection of HTTP/1.
  threads.emplace_back([&] {
    while (Clock::now() < end) {
      const bool closed = GarbagePreface(address);
      std::lock_guard lock(mutex);
      ++result.connections;
      result.connections_closed += closed ? 1 : 0;
    }
  });
  for (auto& thread : threads) thread.join();
}

// `clients` threads, client c on server c mod N, send requests made by `request_for(sequence
// number)` until `seconds` pass; with `hostile`, the hostile clients too (on the first server).
PhaseResult RunPhase(const Servers& servers, int clients, double seconds,
                     const std::function<v1::MeasureRequest(int)>& request_for, bool hostile = false) {
  PhaseResult result;
  result.clients = clients;
  for (const auto& server : servers) {
    result.peak_since_phase = testing::ResetPeakResident(server->pid()) && result.peak_since_phase;
    result.rivetd_cpu_s -= testing::CpuSeconds(server->pid());
  }
  result.client_cpu_s -= testing::CpuSeconds(::getpid());
  std::mutex mutex;
  std::atomic<int> sequence{0};
  const Clock::time_point start = Clock::now();
  const Clock::time_point end =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
  std::vector<std::thread> threads;
  if (hostile) threads.emplace_back([&] { RunHostile(servers.front()->address(), end, result.hostile); });
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      client::ClientOptions options;
      options.address = servers[static_cast<std::size_t>(c) % servers.size()]->address();
      options.timeout_s = 120;
      client::RivetClient client(options);
      while (Clock::now() < end) {
        const v1::MeasureRequest request = request_for(sequence.fetch_add(1));
        v1::MeasureResponse response;
        const Clock::time_point sent = Clock::now();
        const grpc::Status status =
            client.measurements().Measure(client.NewContext().get(), request, &response);
        const double ms = std::chrono::duration<double, std::milli>(Clock::now() - sent).count();
        std::lock_guard lock(mutex);
        ++result.sent;
        if (status.ok()) {
          result.admitted_ms.push_back(ms);
          continue;
        }
        result.refused_ms.push_back(ms);
        const std::string code = testing::StatusCodeName(status.error_code());
        if (result.refused_by_code[code]++ == 0)
          std::fprintf(stderr, "first %s: %.300s\n", code.c_str(), status.error_message().c_str());
        std::this_thread::sleep_for(kRefusedPause);
      }
    });
  }
  for (auto& thread : threads) thread.join();
  result.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  result.client_cpu_s += testing::CpuSeconds(::getpid());
  for (const auto& server : servers) {
    result.peak_rss_mib = std::max(result.peak_rss_mib, testing::PeakResidentMib(server->pid()));
    result.rivetd_cpu_s += testing::CpuSeconds(server->pid());
  }
  return result;
}

std::vector<std::string> SplitWords(const std::string& text) {
  std::vector<std::string> words;
  std::size_t pos = 0;
  while ((pos = text.find_first_not_of(' ', pos)) != std::string::npos) {
    const std::size_t end = std::min(text.find(' ', pos), text.size());
    words.push_back(text.substr(pos, end - pos));
    pos = end;
  }
  return words;
}

// The one-client phase against the phase with the most clients, measured in the same run.
void PrintOverloadSummary(const std::vector<PhaseResult>& phases) {
  const auto alone =
      std::find_if(phases.begin(), phases.end(), [](const PhaseResult& r) { return r.clients == 1; });
  const auto most =
      std::max_element(phases.begin(), phases.end(),
                       [](const PhaseResult& a, const PhaseResult& b) { return a.clients < b.clients; });
  if (alone == phases.end() || most == phases.end() || most->clients == 1 || alone->admitted_ms.empty())
    return;
  const double alone_p99 = testing::Percentile(alone->admitted_ms, 99);
  const double most_p99 = testing::Percentile(most->admitted_ms, 99);
  std::printf(
      "\noverload: %d clients, admitted %zu: p50 %.1f ms, p99 %.1f ms = %.2f x the one-client p99 %.1f ms "
      "(goal <= 2x: %s); refused %zu (%s), answered in p50 %.1f ms / p99 %.1f ms; rivetd peak RSS %.0f MiB\n",
      most->clients, most->admitted_ms.size(), testing::Percentile(most->admitted_ms, 50), most_p99,
      most_p99 / alone_p99, alone_p99, most_p99 <= 2.0 * alone_p99 ? "met" : "NOT met",
      most->refused_ms.size(), CodeCounts(most->refused_by_code).c_str(),
      testing::Percentile(most->refused_ms, 50), testing::Percentile(most->refused_ms, 99),
      most->peak_rss_mib);
  const HostileResult& h = most->hostile;
  if (!h.ran) return;
  std::printf(
      "hostile, beside those %d clients: %d unread export streams held the whole phase, the 5th %s; "
      "%zu Measure with refused identifiers (%s), answered in p50 %.1f ms / p99 %.1f ms; %d HTTP/1 "
      "connections to the gRPC port, %d closed by the server; the clients' part numbers forged\n",
      most->clients, h.streams_held, h.fifth_stream.c_str(), h.identifier_ms.size(),
      CodeCounts(h.identifier_by_code).c_str(), testing::Percentile(h.identifier_ms, 50),
      testing::Percentile(h.identifier_ms, 99), h.connections, h.connections_closed);
}

// A frame as the request carries it: the PNG, or its pixels (RGB8) in raw_frame.
struct Frame {
  std::vector<std::uint8_t> png;
  v1::RawFrame raw;  // pixel_format unset: send the PNG
};

Frame FrameOf(std::vector<std::uint8_t> png, bool raw) {
  Frame frame;
  if (raw) {
    cv::Mat bgr = cv::imdecode(png, cv::IMREAD_COLOR), rgb;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    frame.raw.set_pixel_format(v1::RawFrame::RGB8);
    frame.raw.set_width_px(static_cast<std::uint32_t>(rgb.cols));
    frame.raw.set_height_px(static_cast<std::uint32_t>(rgb.rows));
    frame.raw.set_pixels(rgb.data, rgb.total() * rgb.elemSize());
  } else {
    frame.png = std::move(png);
  }
  return frame;
}

v1::MeasureRequest RequestFor(const testing::Job& job, const Frame& frame) {
  v1::MeasureRequest request = testing::MeasureRequestFor(job, frame.png);
  if (frame.raw.pixel_format() != v1::RawFrame::PIXEL_FORMAT_UNSPECIFIED)
    *request.mutable_raw_frame() = frame.raw;
  return request;
}

std::vector<int> ParseList(const std::string& list) {
  std::vector<int> values;
  for (std::size_t pos = 0; !list.empty() && pos <= list.size();) {
    const std::size_t comma = std::min(list.find(',', pos), list.size());
    values.push_back(std::stoi(list.substr(pos, comma - pos)));
    pos = comma + 1;
  }
  return values;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> flags = {
      {"--seconds", "10"}, {"--clients", "1,2,4"}, {"--bomb-clients", ""}, {"--database", ""},
      {"--servers", "1"},  {"--rivetd-args", ""},  {"--hostile", "no"},    {"--frames", "png"}};
  if (!testing::ParseBenchmarkFlags(argc, argv, flags)) {
    std::fprintf(stderr,
                 "usage: load_bench [--seconds S] [--clients 1,2,4] [--bomb-clients 1,4] [--database DB] "
                 "[--servers N] [--rivetd-args \"ARGS\"] [--hostile yes] [--frames png|rgb8]\n");
    return 2;
  }
  const double seconds = std::stod(flags["--seconds"]);
  const std::vector<int> client_counts = ParseList(flags["--clients"]);
  const std::vector<int> bomb_client_counts = ParseList(flags["--bomb-clients"]);
  const std::vector<std::string> rivetd_args = SplitWords(flags["--rivetd-args"]);
  const bool hostile = flags["--hostile"] == "yes";
  Servers servers;
  servers.push_back(std::make_unique<testing::ServerProcess>(rivetd_args, flags["--database"]));
  const testing::ServerProcess& server = *servers.front();
  if (server.external()) {
    std::fprintf(stderr, "load_bench measures its own rivetd: unset RIVET_TEST_ADDRESS\n");
    return 2;
  }
  for (int i = 1; i < std::max(1, std::stoi(flags["--servers"])); ++i)
    servers.push_back(std::make_unique<testing::ServerProcess>(rivetd_args, server.database_path()));
  for (const auto& s : servers) std::printf("rivetd %s, pid %d\n", s->address().c_str(), s->pid());
  if (!rivetd_args.empty()) std::printf("rivetd arguments: %s\n", flags["--rivetd-args"].c_str());
  std::printf("database %s; calibrating and rendering frames...\n",
              flags["--database"].empty() ? "a fresh SQLite file" : flags["--database"].c_str());
  testing::CalibrateSimulatedDevice(server.address(), kDevice);
  if (flags["--frames"] != "png" && flags["--frames"] != "rgb8") {
    std::fprintf(stderr, "load_bench: --frames must be png or rgb8\n");
    return 2;
  }
  const bool raw = flags["--frames"] == "rgb8";
  std::vector<Frame> frames;
  for (const char* preset : {"nominal", "proud_80", "sunk_60", "flush"})
    frames.push_back(FrameOf(testing::RenderPresetPng(preset), raw));
  const std::size_t frame_bytes = raw ? frames[0].raw.pixels().size() : frames[0].png.size();
  std::printf("frames: %zu (%s, %.1f MiB each); rivetd resident %.0f MiB\n\n", frames.size(),
              raw ? "RGB8 pixels in raw_frame" : "8-bit RGB PNG",
              static_cast<double>(frame_bytes) / (1024.0 * 1024.0), testing::ResidentMib(server.pid()));

  if (!client_counts.empty()) {
    std::printf(
        "| clients | sent | admitted | refused (by code) | rivets/s | p50 ms | p99 ms | max ms "
        "| rivetd peak RSS MiB | rivetd CPU ms / admitted | client CPU ms / sent |\n");
    std::printf("|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|\n");
  }
  std::vector<PhaseResult> phases;
  for (int clients : client_counts) {
    const bool hostile_phase = hostile && clients > 1;
    const std::string part = std::string("P-LOAD-") + std::to_string(clients) +
                             (hostile_phase ? " verdict=FAIL device=RH-FORGED" : "");
    const std::string run = std::to_string(::getpid()) + "-" + std::to_string(clients);
    const PhaseResult r = RunPhase(
        servers, clients, seconds,
        [&](int n) {
          const std::string rivet = std::string("R") + std::to_string(n);
          return RequestFor({kDevice, "MSN-LOAD", part, rivet, "load-" + run + "-" + rivet},
                            frames[static_cast<std::size_t>(n) % frames.size()]);
        },
        hostile_phase);
    std::printf("| %d | %d | %zu | %zu (%s) | %.1f | %.1f | %.1f | %.1f | %.0f%s | %.1f | %.1f |\n",
                r.clients, r.sent, r.admitted_ms.size(), r.refused_ms.size(),
                CodeCounts(r.refused_by_code).c_str(), static_cast<double>(r.admitted_ms.size()) / r.seconds,
                testing::Percentile(r.admitted_ms, 50), testing::Percentile(r.admitted_ms, 99),
                testing::Percentile(r.admitted_ms, 100), r.peak_rss_mib,
                r.peak_since_phase ? "" : " (since start)",
                1000.0 * r.rivetd_cpu_s / std::max<std::size_t>(1, r.admitted_ms.size()),
                1000.0 * r.client_cpu_s / std::max(1, r.sent));
    std::fflush(stdout);
    phases.push_back(r);
  }
  PrintOverloadSummary(phases);

  if (bomb_client_counts.empty()) return 0;
  const std::vector<std::uint8_t> bomb = testing::ZeroPng(16000, 16000, 3, 8);
  std::printf("\nbomb: a %.0f KB PNG declaring 16000 x 16000 8-bit RGB (%.0f MiB decoded)\n\n",
              static_cast<double>(bomb.size()) / 1024.0, 16000.0 * 16000.0 * 3.0 / (1024.0 * 1024.0));
  std::printf(
      "| bomb clients | sent | answers (by code) | p50 ms | max ms | rivetd RSS before MiB "
      "| rivetd peak RSS MiB |\n");
  std::printf("|---:|---:|---|---:|---:|---:|---:|\n");
  for (int clients : bomb_client_counts) {
    const double before_mib = testing::ResidentMib(server.pid());
    const PhaseResult r = RunPhase(servers, clients, seconds, [&](int n) {
      return testing::MeasureRequestFor(
          {kDevice, "MSN-LOAD", "P-BOMB", std::string("R") + std::to_string(n), ""}, bomb);
    });
    std::map<std::string, int> answers = r.refused_by_code;
    if (!r.admitted_ms.empty()) answers["OK"] = static_cast<int>(r.admitted_ms.size());
    std::vector<double> all_ms = r.refused_ms;
    all_ms.insert(all_ms.end(), r.admitted_ms.begin(), r.admitted_ms.end());
    std::printf("| %d | %d | %s | %.0f | %.0f | %.0f | %.0f%s |\n", r.clients, r.sent,
                CodeCounts(answers).c_str(), testing::Percentile(all_ms, 50),
                testing::Percentile(all_ms, 100), before_mib, r.peak_rss_mib,
                r.peak_since_phase ? "" : " (since start)");
    std::fflush(stdout);
  }
  return 0;
}
