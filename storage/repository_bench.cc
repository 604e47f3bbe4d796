// Speed of the storage path alone: AddMeasurement with 300 points (the goal: above 2,000
// results/s), a ListMeasurements page and PartMeasurements over 10,000 stored results, on a real
// SQLite file in a temporary folder, or with --backend=postgresql on a fresh database of the
// PostgreSQL server that RIVET_TEST_POSTGRES_URI names (storage/testing/test_databases.h; e.g. one that
// tests/postgres/test_server.sh started, with RIVET_PG_DURABLE=1 for fsync on every commit).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstring>
#include <random>

#include "core/stats/part_statistics.h"
#include "storage/repository.h"
#include "storage/testing/test_databases.h"
#include "storage/testing/test_records.h"

namespace {

using namespace rivet;
using storage::testing::kTestActor;
using storage::testing::MakeCalibration;
using storage::testing::MakeMeasurement;

constexpr int kPointsPerResult = 300;
constexpr int kStoredResults = 10'000;
constexpr int kParts = 10;  // 1,000 results a part

storage::testing::Backend backend = storage::testing::Backend::kSqlite;  // --backend

// A fresh database of the chosen backend, removed when the benchmark ends.
std::unique_ptr<storage::testing::TestDatabase> BenchDatabase() {
  std::string skip;
  auto database = storage::testing::MakeTestDatabase(backend, skip);
  if (!database) throw std::runtime_error(skip);
  return database;
}

// Distinct records made before timing, so the loop measures storage and not their making.
std::vector<storage::MeasurementRecord> MakeRecords(int count, int parts) {
  std::mt19937_64 rng(20261212);
  std::vector<storage::MeasurementRecord> records;
  for (int i = 0; i < count; ++i) {
    records.push_back(MakeMeasurement(rng, "res-" + std::to_string(i), "RH-0001", 1, i, kPointsPerResult));
    records.back().context.part_number = "P-" + std::to_string(i % parts);
    records.back().context.rivet_id = "R-" + std::to_string(i / parts % 300);
    records.back().context.request_id = "req-" + std::to_string(i);
    records.back().created_at_us = 1'765'000'000'000'000 + std::int64_t{i} * 1000;
  }
  return records;
}

void BM_AddMeasurement(benchmark::State& state) {
  const auto database = BenchDatabase();
  const auto repository = database->Open();
  repository->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
  const std::vector<storage::MeasurementRecord> records = MakeRecords(256, kParts);
  std::int64_t stored = 0;
  for (auto _ : state) {
    storage::MeasurementRecord record = records[static_cast<std::size_t>(stored % 256)];
    record.result_id = "res-" + std::to_string(stored);
    record.context.request_id = "req-" + std::to_string(stored);
    benchmark::DoNotOptimize(repository->AddMeasurement(record, nullptr));
    ++stored;
  }
  state.SetItemsProcessed(stored);
  state.counters["results_per_s"] =
      benchmark::Counter(static_cast<double>(stored), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AddMeasurement)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The same from several threads on one repository: SQLite serialises the writes, so this shows
// what its lock costs rather than a speed-up; PostgreSQL runs them side by side (and commits
// several at once with one WAL flush).
void BM_AddMeasurementThreads(benchmark::State& state) {
  static std::unique_ptr<storage::testing::TestDatabase> database;
  static std::unique_ptr<storage::Repository> repository;
  static std::vector<storage::MeasurementRecord> records;
  static std::atomic<std::int64_t> next{0};
  if (state.thread_index() == 0) {
    database = BenchDatabase();
    repository = database->Open();
    repository->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
    records = MakeRecords(256, kParts);
  }
  for (auto _ : state) {
    const std::int64_t n = next++;
    storage::MeasurementRecord record = records[static_cast<std::size_t>(n % 256)];
    record.result_id = "res-" + std::to_string(n);
    record.context.request_id = "req-" + std::to_string(n);
    benchmark::DoNotOptimize(repository->AddMeasurement(record, nullptr));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["results_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  if (state.thread_index() == 0) {
    repository.reset();
    database.reset();
  }
}
BENCHMARK(BM_AddMeasurementThreads)->Threads(4)->Threads(8)->Unit(benchmark::kMicrosecond)->UseRealTime();

// One database of 10,000 results with 300 points each, filled once for the read benchmarks.
struct Filled {
  std::unique_ptr<storage::testing::TestDatabase> database = BenchDatabase();
  std::unique_ptr<storage::Repository> repository = database->Open();
  Filled() {
    repository->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
    for (const storage::MeasurementRecord& record : MakeRecords(kStoredResults, kParts)) {
      repository->AddMeasurement(record, nullptr);
    }
    // A PostgreSQL database in service has its planner statistics: autovacuum analyses a table
    // about a minute after a bulk load like this one. Without them the newest-first page of 50
    // was planned as a scan and sort of every row (47 ms instead of 1.4). SQLite is left as
    // rivetd runs it, without ANALYZE.
    if (storage::IsPostgresUri(database->location())) database->Execute("ANALYZE");
  }
};

storage::Repository& FilledRepository() {
  static Filled filled;
  return *filled.repository;
}

void BM_ListMeasurementsPage(benchmark::State& state) {
  storage::Repository& repository = FilledRepository();
  const auto page_size = static_cast<int>(state.range(0));
  const bool with_points = state.range(1) != 0;
  const bool by_part = state.range(2) != 0;
  storage::MeasurementFilter filter;
  if (by_part) filter.part_number = "P-3";
  // A page deep in the listing: keyset pages cost the same wherever they are.
  std::string token;
  for (int i = 0; i < 5; ++i)
    token = repository.ListMeasurements(filter, page_size, token, false).next_page_token;
  for (auto _ : state) {
    benchmark::DoNotOptimize(repository.ListMeasurements(filter, page_size, token, with_points));
  }
  state.SetItemsProcessed(state.iterations() * page_size);
}
BENCHMARK(BM_ListMeasurementsPage)
    ->ArgNames({"page", "points", "by_part"})
    ->Args({50, 0, 0})
    ->Args({50, 1, 0})
    ->Args({50, 0, 1})
    ->Args({500, 0, 1})
    ->Unit(benchmark::kMicrosecond);

void BM_PartMeasurements(benchmark::State& state) {
  storage::Repository& repository = FilledRepository();
  storage::MeasurementFilter filter;
  filter.part_number = "P-3";
  std::size_t rows = 0;
  for (auto _ : state) {
    const std::vector<storage::MeasurementSummary> summaries = repository.PartMeasurements(filter);
    rows = summaries.size();
    if (state.range(0) != 0) benchmark::DoNotOptimize(core::ComputePartStatistics("P-3", summaries, {}));
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(rows));
}
BENCHMARK(BM_PartMeasurements)->ArgName("with_statistics")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ExportAll(benchmark::State& state) {
  storage::Repository& repository = FilledRepository();
  std::int64_t exported = 0;
  for (auto _ : state) {
    repository.ExportMeasurements({}, false,
                                  [&](const storage::MeasurementRecord&) { return ++exported, true; });
  }
  state.SetItemsProcessed(exported);
}
BENCHMARK(BM_ExportAll)->Unit(benchmark::kMillisecond);

}  // namespace

// --backend=sqlite (the default) or --backend=postgresql; every other flag is Google Benchmark's.
int main(int argc, char** argv) {
  std::vector<char*> arguments;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--backend=postgresql") == 0) {
      backend = storage::testing::Backend::kPostgres;
    } else if (std::strcmp(argv[i], "--backend=sqlite") == 0) {
      backend = storage::testing::Backend::kSqlite;
    } else {
      arguments.push_back(argv[i]);
    }
  }
  int count = static_cast<int>(arguments.size());
  benchmark::Initialize(&count, arguments.data());
  if (benchmark::ReportUnrecognizedArguments(count, arguments.data())) return 1;
  benchmark::AddCustomContext("backend", storage::testing::BackendName(backend));
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
