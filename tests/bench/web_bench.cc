// rivetweb's first pages against a large history (issue 27: 100,000 stored results, first page
// in under 1 s): a SQLite database filled through the storage interface (fast; the records are
// storage's test records, 20 points each, spread over parts, aircraft and rivets), served by
// the built rivetd and rivetweb on loopback, then each JSON endpoint a first page needs timed
// over HTTP, and each first page in headless Chromium (TimePages). Not Google Benchmark: it measures
// processes.
//
//   build/release/bench/web_bench [--results 100000] [--parts 10] [--database FILE|URI] [--repeat 5]
//
// With --database, an existing file is served as it is (filled only when missing), so that a
// second run skips the filling; a PostgreSQL URI likewise (filled only when it holds no result;
// `rivetctl migrate` copies a filled file into one faster than filling it).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <utility>

#include <nlohmann/json.hpp>

#include "storage/repository.h"
#include "storage/testing/test_records.h"
#include "tests/integration/chromium.h"
#include "tests/integration/server_process.h"
#include "tests/integration/web_process.h"

namespace {

using namespace rivet;
using Clock = std::chrono::steady_clock;

double Ms(Clock::duration duration) { return std::chrono::duration<double, std::milli>(duration).count(); }

// `results` measurements over `parts` parts; each part's k-th is rivet R-(k % 100) of aircraft
// MSN-(k / 100), at its place on a 10 x 10 grid, most passing.
void Fill(const std::string& path, int results, int parts) {
  const auto repository = storage::OpenRepository(path);
  repository->AddCalibration(storage::testing::MakeCalibration("RH-0001"), true,
                             storage::testing::kTestActor);
  std::mt19937_64 rng(20261224);
  const auto start = Clock::now();
  for (int i = 0; i < results; ++i) {
    storage::MeasurementRecord record =
        storage::testing::MakeMeasurement(rng, "res-" + std::to_string(i), "RH-0001", 1, i, 20);
    const int k = i / parts;
    record.context.part_number = "P-" + std::to_string(i % parts);
    record.context.aircraft_serial = "MSN-" + std::to_string(k / 100);
    record.context.rivet_id = "R-" + std::to_string(k % 100);
    record.context.request_id = "req-" + std::to_string(i);
    record.context.part_x_mm = 50.0 * (k % 10);
    record.context.part_y_mm = 50.0 * (k % 100 / 10);
    record.created_at_us = 1'765'000'000'000'000 + std::int64_t{i} * 1'000'000;
    record.result.verdict = i % 17 == 0 ? core::Verdict::kFail : core::Verdict::kPass;
    repository->AddMeasurement(record, nullptr);
    if ((i + 1) % 10000 == 0) {
      std::printf("  filled %d results (%.0f s)\n", i + 1, Ms(Clock::now() - start) / 1000.0);
      std::fflush(stdout);
    }
  }
}

struct Timing {
  double first_ms = 0.0;
  double best_ms = 1e300;
};

template <typename Step>
Timing Time(int repeat, Step step) {
  Timing timing;
  for (int i = 0; i < repeat; ++i) {
    const auto start = Clock::now();
    step();
    const double ms = Ms(Clock::now() - start);
    if (i == 0) timing.first_ms = ms;
    timing.best_ms = std::min(timing.best_ms, ms);
  }
  return timing;
}

void Report(const char* what, const Timing& timing) {
  std::printf("  %-58s first %7.1f ms  best %7.1f ms\n", what, timing.first_ms, timing.best_ms);
}

void TimeJson(const testing::WebProcess& web, int repeat) {
  const char* paths[] = {"/api/v1/parts", "/api/v1/statistics?part=P-0", "/api/v1/measurements?part=P-0",
                         "/api/v1/measurements?part=P-0&serial=MSN-3&rivet=R-7&points=true"};
  for (const char* path : paths) {
    Report(path, Time(repeat, [&] {
             httplib::Client client(web.host(), web.port());
             client.set_read_timeout(120, 0);
             const httplib::Result result = client.Get(path);
             if (!result || result->status != 200) throw std::runtime_error(std::string(path) + " failed");
           }));
  }
}

// Each page in headless Chromium, as an engineer opens it: the time from the navigation's start
// to the page's data drawn (app.js's performance mark rivetweb-drawn) and, on the parts page, to
// every part's counts filled (rivetweb-filled), read from the page's performance API; and the
// navigation's own responseEnd (the shell) and loadEventEnd. A fresh document each run
// (about:blank between), the same browser (its cache holds the script and style, as a
// colleague's does after the first visit).
void TimePages(const testing::WebProcess& web, int repeat) {
  const std::filesystem::path chromium = testing::FindChromium();
  if (chromium.empty()) {
    std::printf("  pages: chromium is not on PATH (make deps); not timed\n");
    return;
  }
  testing::BrowserSession browser(chromium, 1280, 1000);
  const std::pair<const char*, const char*> pages[] = {
      {"/", "rivetweb-filled"},
      {"/part?part=P-0", "rivetweb-drawn"},
      {"/rivet?part=P-0&serial=MSN-3&rivet=R-7", "rivetweb-drawn"}};
  for (const auto& [path, mark] : pages) {
    const std::string url = web.url() + path;
    Timing drawn, filled, shell;
    for (int i = 0; i < repeat; ++i) {
      browser.Navigate("about:blank");
      browser.WaitFor("location.href === 'about:blank'");
      browser.Navigate(url);
      const std::string condition = "location.href === " + nlohmann::json(url).dump() +
                                    " && performance.getEntriesByName('" + mark + "').length > 0";
      if (!browser.WaitFor(condition, std::chrono::seconds(120)))
        throw std::runtime_error(std::string(path) + ": the page did not draw its data within 120 s");
      const nlohmann::json times = nlohmann::json::parse(browser.Evaluate(
          std::string("({drawn: performance.getEntriesByName('rivetweb-drawn')[0].startTime, ") +
          "filled: performance.getEntriesByName('" + mark +
          "')[0].startTime, "
          "shell: performance.getEntriesByType('navigation')[0].responseEnd})"));
      for (auto& [timing, key] : {std::pair{&drawn, "drawn"}, {&filled, "filled"}, {&shell, "shell"}}) {
        const double ms = times.at(key).get<double>();
        if (i == 0) timing->first_ms = ms;
        timing->best_ms = std::min(timing->best_ms, ms);
      }
    }
    Report((std::string(path) + " (page: shell)").c_str(), shell);
    Report((std::string(path) + " (page: data drawn)").c_str(), drawn);
    if (std::string(mark) == "rivetweb-filled")
      Report((std::string(path) + " (page: every count filled)").c_str(), filled);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // each line as it is measured
  CLI::App app{"web_bench: rivetweb's first pages against a large stored history"};
  int results = 100'000;
  int parts = 10;
  int repeat = 5;
  std::string database;
  app.add_option("--results", results, "stored results")->check(CLI::Range(1, 10'000'000));
  app.add_option("--parts", parts, "parts they are spread over")->check(CLI::Range(1, 1000));
  app.add_option("--repeat", repeat, "timed runs of each step")->check(CLI::Range(1, 100));
  app.add_option("--database", database,
                 "SQLite file or PostgreSQL URI to serve (filled when missing or without results)");
  CLI11_PARSE(app, argc, argv);
  try {
    testing::TempDir dir;
    if (database.empty()) database = (dir.path() / "web-bench.db").string();
    const bool empty = storage::IsPostgresUri(database)
                           ? storage::OpenRepository(database)->ListParts().empty()
                           : !std::filesystem::exists(database);
    if (empty) {
      std::printf("filling %s with %d results over %d parts\n", database.c_str(), results, parts);
      Fill(database, results, parts);
    }
    testing::ServerProcess server({}, database);
    testing::WebProcess web(server.address());
    std::printf("rivetd %s, rivetweb %s; %d runs each\n", server.address().c_str(), web.url().c_str(),
                repeat);
    TimeJson(web, repeat);
    TimePages(web, repeat);
  } catch (const std::exception& error) {
    std::fprintf(stderr, "web_bench: %s\n", error.what());
    return 1;
  }
  return 0;
}
