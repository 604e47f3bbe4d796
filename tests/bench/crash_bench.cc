// kill -9 under load: the built rivetd on loopback with a fresh SQLite file, several clients
// sending Measure jobs with simulated frames, each job with its own request id. N times, while
// calls are in flight, rivetd is killed with SIGKILL and started again on the same file and
// port: on odd cycles at a random moment (mostly while frames are being decoded or measured),
// on even cycles the moment a new row shows in the file, i.e. between a transaction's commit
// and its answer reaching the client, the moment that tests idempotency (half the clients ask
// for the overlay, drawn after the commit, which widens that moment to tens of ms). A client whose call
// failed (the kill, the restart) sends the same job again, with the same request id, until it
// is answered; a job whose first answer was lost in the kill comes back as a replay of the
// stored result. Then, with SQLite reading the file:
//   - every acknowledged result is stored exactly once, under its request id, with the result
//     id the client was given (found); none is missing (lost);
//   - no result id was given for two jobs and no row exists that no client was answered for
//     (duplicates);
//   - every stored measurement has its two projector rows and its points (no torn write), and
//     PRAGMA integrity_check says ok.
// Exit status 0 when all of that holds, 1 otherwise: ctest runs it with --cycles 3, the
// benchmark with 20 (docs/service.md quotes it).
//
// --database DB: rivetd serves DB instead of a fresh SQLite file, a SQLite path or a
// postgresql:// URI (a fresh database: the checks count every row in it); on PostgreSQL the
// "new row" is read from the server beside rivetd the same way, and there is no integrity_check
// (the column says "n/a": PostgreSQL's own WAL recovery is what the killed client never touches).
//
//   build/release/bench/crash_bench [--cycles 20] [--clients 4] [--seed 1] [--database DB]
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "rivet/v1/measurement_service.grpc.pb.h"
#include "storage/postgres/postgres.h"
#include "storage/sqlite/sqlite.h"
#include "tests/integration/server_process.h"
#include "tests/service_support.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;
using Clock = std::chrono::steady_clock;
constexpr const char* kDevice = "RH-CRASH";
// The server is killed this long after it served its first answer since the (re)start (on even
// cycles, at the first new row after it): long enough for several jobs at once to be anywhere
// between receiving the frame and answering.
constexpr int kMinUpMs = 100;
constexpr int kMaxUpMs = 1500;

struct Ack {
  std::string request_id;
  std::string result_id;
  bool replayed = false;
  int attempts = 0;
};

struct Load {
  std::atomic<bool> stop{false};
  std::atomic<int> acks_since_start{0};
  std::atomic<int> in_flight{0};
  std::mutex mutex;
  std::vector<Ack> acks;
  std::map<std::string, int> failures_by_code;  // calls that failed and were sent again
  int refused = 0;                              // answers no retry can change: a broken invariant
  int abandoned = 0;                            // jobs never answered
};

// A channel of its own per client that reconnects within 50-250 ms of the restart (gRPC's
// default backoff grows to minutes), and calls that wait for it rather than failing fast.
std::unique_ptr<v1::MeasurementService::Stub> NewStub(const std::string& address) {
  grpc::ChannelArguments arguments;
  arguments.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, 50);
  arguments.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, 50);
  arguments.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, 250);
  arguments.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  arguments.SetMaxSendMessageSize(64 << 20);
  return v1::MeasurementService::NewStub(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), arguments));
}

bool Retryable(grpc::StatusCode code) {
  // What a kill or a restart looks like to a client, and admission control's refusal (sent again
  // after its retry-after-ms); anything else is the server's answer.
  return code == grpc::StatusCode::UNAVAILABLE || code == grpc::StatusCode::UNKNOWN ||
         code == grpc::StatusCode::INTERNAL || code == grpc::StatusCode::CANCELLED ||
         code == grpc::StatusCode::DEADLINE_EXCEEDED || code == grpc::StatusCode::RESOURCE_EXHAUSTED;
}

// The server's retry-after-ms hint of a refusal, at most 5 s; 0 when none was sent.
std::chrono::milliseconds RetryAfter(const grpc::ClientContext& context) {
  const auto& trailers = context.GetServerTrailingMetadata();
  const auto hint = trailers.find("retry-after-ms");
  if (hint == trailers.end()) return std::chrono::milliseconds(0);
  const long ms = std::strtol(std::string(hint->second.data(), hint->second.size()).c_str(), nullptr, 10);
  return std::chrono::milliseconds(std::clamp(ms, 0L, 5000L));
}

void RunClient(int client, const std::string& address, const std::string& run,
               const std::vector<std::uint8_t>& frame, Load& load) {
  auto stub = NewStub(address);
  for (int k = 0; !load.stop; ++k) {
    const std::string job_name = std::to_string(client) + "-" + std::to_string(k);
    const testing::Job job{kDevice, "MSN-CRASH", "P-CRASH", "R" + job_name, "crash/" + run + "/" + job_name};
    v1::MeasureRequest request = testing::MeasureRequestFor(job, frame);
    // Odd clients ask for the overlay, which the server draws after the commit: their answers
    // leave tens of ms after the row is stored, a window a kill can fall into.
    request.mutable_options()->set_return_overlay(client % 2 == 1);
    for (int attempt = 1;; ++attempt) {
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
      context.set_wait_for_ready(true);
      v1::MeasureResponse response;
      ++load.in_flight;
      const grpc::Status status = stub->Measure(&context, request, &response);
      --load.in_flight;
      if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED)
        std::this_thread::sleep_for(RetryAfter(context));
      std::lock_guard lock(load.mutex);
      if (status.ok()) {
        load.acks.push_back({job.request_id, response.record().result_id(), response.replayed(), attempt});
        ++load.acks_since_start;
        break;
      }
      ++load.failures_by_code[testing::StatusCodeName(status.error_code())];
      if (!Retryable(status.error_code())) {
        std::fprintf(stderr, "job %s refused: %s %s\n", job.request_id.c_str(),
                     testing::StatusCodeName(status.error_code()).c_str(), status.error_message().c_str());
        ++load.refused;
        break;
      }
      if (attempt == 100) {
        ++load.abandoned;
        break;
      }
    }
  }
}

// The database rivetd serves, read beside it: the SQLite file (read-only) or the PostgreSQL
// database, on a connection of its own.
class Reader {
 public:
  explicit Reader(const std::string& database) {
    if (storage::IsPostgresUri(database)) {
      postgres_ = std::make_unique<storage::PgConnection>(database);
    } else {
      storage::ConnectionOptions options;
      options.read_only = true;
      sqlite_ = std::make_unique<storage::Connection>(database, options);
    }
  }
  // Every row of `sql`, each column as text (NULL as "").
  std::vector<std::vector<std::string>> Rows(const std::string& sql) {
    std::vector<std::vector<std::string>> rows;
    if (postgres_) {
      storage::PgStatement statement(*postgres_, sql);
      while (statement.Step()) {
        auto& row = rows.emplace_back();
        for (int i = 0; i < statement.ColumnCount(); ++i) row.push_back(statement.ColumnText(i));
      }
    } else {
      storage::Statement statement(sqlite_->handle(), sql);
      while (statement.Step()) {
        auto& row = rows.emplace_back();
        for (int i = 0; i < sqlite3_column_count(statement.handle()); ++i)
          row.push_back(statement.ColumnText(i));
      }
    }
    return rows;
  }
  bool postgres() const { return postgres_ != nullptr; }

 private:
  std::unique_ptr<storage::Connection> sqlite_;
  std::unique_ptr<storage::PgConnection> postgres_;
};

struct Stored {
  std::multimap<std::string, std::string> result_by_request;  // request id -> result id
  std::int64_t torn = 0;  // measurements without their two projector rows or their points
  std::string integrity;  // SQLite's integrity_check; "n/a" on PostgreSQL
};

Stored ReadStored(const std::string& database) {
  Reader reader(database);
  Stored stored;
  for (const auto& row : reader.Rows("SELECT request_id, result_id FROM measurements"))
    stored.result_by_request.emplace(row.at(0), row.at(1));
  stored.torn = std::stoll(
      reader
          .Rows(
              "SELECT COUNT(*) FROM measurements m WHERE "
              "(SELECT COUNT(*) FROM projector_results p WHERE p.measurement_id = m.measurement_id) <> 2 "
              "OR NOT EXISTS (SELECT 1 FROM measurement_points q WHERE q.measurement_id = m.measurement_id)")
          .at(0)
          .at(0));
  stored.integrity = reader.postgres() ? "n/a" : testing::ReadDatabaseState(database).integrity;
  return stored;
}

// The newest measurement's row id in the database (0 when none), as a reader beside the server sees it.
class RowWatcher {
 public:
  explicit RowWatcher(const std::string& database) : reader_(database) {}
  std::int64_t Newest() {
    return std::stoll(reader_.Rows("SELECT COALESCE(MAX(measurement_id), 0) FROM measurements").at(0).at(0));
  }

 private:
  Reader reader_;
};

bool WaitFor(const std::function<bool()>& condition, std::chrono::seconds limit) {
  const Clock::time_point end = Clock::now() + limit;
  while (!condition()) {
    if (Clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::map<std::string, std::string> flags = {
      {"--cycles", "20"}, {"--clients", "4"}, {"--seed", "1"}, {"--database", ""}};
  if (!testing::ParseBenchmarkFlags(argc, argv, flags)) {
    std::fprintf(stderr, "usage: crash_bench [--cycles N] [--clients C] [--seed S] [--database DB]\n");
    return 2;
  }
  const int cycles = std::max(1, std::stoi(flags["--cycles"]));
  const int clients = std::max(1, std::stoi(flags["--clients"]));
  const std::uint64_t seed = std::stoull(flags["--seed"]);
  testing::ServerProcess server({}, flags["--database"]);
  if (server.external()) {
    // 77: skipped, ctest's SKIP_RETURN_CODE of both integration_crash_bench tests, so that the
    // suite run against a server it may not kill (make image-test) skips them as it skips the
    // other tests that need a rivetd of their own.
    std::fprintf(stderr, "crash_bench kills its own rivetd: unset RIVET_TEST_ADDRESS (skipped)\n");
    return 77;
  }
  std::printf("rivetd %s, %d kill -9 cycles, %d clients, seed %llu; calibrating and rendering frames...\n",
              server.address().c_str(), cycles, clients, static_cast<unsigned long long>(seed));
  std::fflush(stdout);
  testing::CalibrateSimulatedDevice(server.address(), kDevice);
  // One frame for every job: the jobs differ by rivet and request id, which is what a replay checks.
  const std::vector<std::uint8_t> frame = testing::RenderPresetPng("nominal");

  Load load;
  const std::string run = std::to_string(seed) + "-" + std::to_string(::getpid());
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] { RunClient(c, server.address(), run, frame, load); });
  }
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> up_ms(kMinUpMs, kMaxUpMs);
  bool load_flowed = true;
  for (int cycle = 1; cycle <= cycles && load_flowed; ++cycle) {
    load_flowed = WaitFor([&] { return load.acks_since_start > 0; }, std::chrono::seconds(60));
    const int delay_ms = up_ms(rng);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const bool on_commit = cycle % 2 == 0;
    if (on_commit) {
      RowWatcher watcher(server.database_path());
      const std::int64_t newest = watcher.Newest();
      load_flowed = WaitFor([&] { return watcher.Newest() > newest; }, std::chrono::seconds(60));
    }
    const int in_flight = load.in_flight;
    server.Kill();
    load.acks_since_start = 0;
    const Clock::time_point killed = Clock::now();
    server.Restart();
    std::printf("cycle %2d: killed %s, %d calls in flight; serving again after %.0f ms\n", cycle,
                on_commit ? "as a new row showed in the database" : "at a random moment", in_flight,
                std::chrono::duration<double, std::milli>(Clock::now() - killed).count());
    std::fflush(stdout);
  }
  // Every client answered at least once by the last process before the load stops.
  load_flowed =
      load_flowed && WaitFor([&] { return load.acks_since_start >= clients; }, std::chrono::seconds(60));
  load.stop = true;
  for (auto& thread : threads) thread.join();
  server.Stop();

  const Stored stored = ReadStored(server.database_path());
  std::set<std::string> acknowledged_requests, result_ids;
  int found = 0, lost = 0, duplicates = 0, replayed = 0;
  for (const Ack& ack : load.acks) {
    acknowledged_requests.insert(ack.request_id);
    if (!result_ids.insert(ack.result_id).second) ++duplicates;  // one result id answered twice
    replayed += ack.replayed;
    const auto [first, last] = stored.result_by_request.equal_range(ack.request_id);
    const auto rows = std::distance(first, last);
    if (rows == 1 && first->second == ack.result_id) {
      ++found;
    } else {
      ++lost;
      std::fprintf(stderr, "request %s answered with result %s: %ld rows in the file\n",
                   ack.request_id.c_str(), ack.result_id.c_str(), static_cast<long>(rows));
    }
    duplicates += rows > 1 ? static_cast<int>(rows - 1) : 0;
  }
  int unanswered_rows = 0;  // stored, yet no client was ever given the result: a duplicate job
  for (const auto& [request_id, result_id] : stored.result_by_request) {
    unanswered_rows += acknowledged_requests.count(request_id) == 0;
  }
  duplicates += unanswered_rows;
  std::string failures;
  int failed_calls = 0;
  for (const auto& [code, count] : load.failures_by_code) {
    if (!failures.empty()) failures.append(", ");
    failures.append(code).append(" ").append(std::to_string(count));
    failed_calls += count;
  }

  std::printf(
      "\n| kill -9 cycles | clients | acknowledged | found | lost | duplicates | replayed after a kill "
      "| failed calls, sent again | torn rows | integrity_check |\n");
  std::printf("|---:|---:|---:|---:|---:|---:|---:|---|---:|---|\n");
  std::printf("| %d | %d | %zu | %d | %d | %d | %d | %d (%s) | %lld | %s |\n", cycles, clients,
              load.acks.size(), found, lost, duplicates, replayed, failed_calls,
              failures.empty() ? "none" : failures.c_str(), static_cast<long long>(stored.torn),
              stored.integrity.c_str());
  const bool sound = load_flowed && lost == 0 && duplicates == 0 && stored.torn == 0 &&
                     (stored.integrity == "ok" || stored.integrity == "n/a") && load.refused == 0 &&
                     load.abandoned == 0 && !load.acks.empty();
  if (!load_flowed) std::printf("FAILED: the load stopped flowing (no answer within 60 s of a restart)\n");
  if (load.refused > 0 || load.abandoned > 0)
    std::printf("FAILED: %d jobs refused, %d never answered\n", load.refused, load.abandoned);
  std::printf("%s\n", sound ? "every acknowledged result stored exactly once" : "FAILED");
  return sound ? 0 : 1;
}
