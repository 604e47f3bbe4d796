// A gauge R&R study and a type 1 study of the simulated measuring head, the way a quality
// engineer would run them, through the service: rivetd in process on loopback with a fresh
// SQLite file, the measurements sent with Measure and tagged with a study id, the analysis by
// `rivetctl study` (the built binary), whose output is printed as it is.
//
//   type 2: 10 rivets (head heights -55 .. +76 um, each with its own small tilt and dome)
//           x 3 heads (SIM-0001 nominal, SIM-0002 and SIM-0003 of tests/sim_devices.h, each
//           calibrated from its own simulated calibration frames) x 3 trials. Every trial is a
//           re-positioning: the rivet anywhere within +-0.4 mm of the frame centre, the skin
//           +-80 um off the stand-off and tilted up to 0.5 deg, a new noise draw. Tolerance
//           +-100 um, so the band is 200 um.
//   type 1: one reference rivet of 40.0 um (flat head, no tilt: its true mean height is its
//           height) measured 25 times by SIM-0001, re-positioned each time.
//
// Usage: eval_gauge_study [--rivets N] [--trials N] [--type1 N] [--threads N]
// Rendering takes about a second a frame per core: the default run is 115 frames.
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>
#include <unistd.h>

#include "api/conversion.h"
#include "clients/cli/client.h"
#include "core/image/frame.h"
#include "core/sim/calibration_set.h"
#include "core/sim/renderer.h"
#include "core/sim/truth.h"
#include "server/server.h"
#include "tests/bench/gauge_study_scenes.h"
#include "tests/sim_devices.h"
#include "tests/sim_support.h"

namespace {

using namespace rivet;  // NOLINT(google-build-using-namespace): a program, not a header
namespace v1 = rivet::v1;

constexpr double kToleranceUm = testing::kStudyToleranceUm;
constexpr double kReferenceUm = 40.0;

struct Options {
  int rivets = 10, trials = 3, type1 = 25, threads = 2;
};

Options Parse(int argc, char** argv) {
  Options options;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const int value = std::stoi(argv[i + 1]);
    if (flag == "--rivets")
      options.rivets = value;
    else if (flag == "--trials")
      options.trials = value;
    else if (flag == "--type1")
      options.type1 = value;
    else if (flag == "--threads")
      options.threads = value;
    else
      throw std::invalid_argument("unknown flag " + flag);
  }
  return options;
}

void Calibrate(client::RivetClient& client, const sim::DeviceTruth& device) {
  sim::CalibrationSetSpec spec;
  spec.device = device;
  const testing::CalibrationFrames frames = testing::RenderCalibrationFrames(spec);
  v1::CalibrateRequest request;
  request.set_device_id(device.device_id);
  request.set_pillars_image(std::string(frames.pillars_png.begin(), frames.pillars_png.end()));
  request.set_flat_image(std::string(frames.flat_png.begin(), frames.flat_png.end()));
  api::ToProto(frames.target, request.mutable_target());
  request.set_activate(true);
  v1::CalibrationRecord record;
  const grpc::Status status = client.calibrations().Calibrate(client.NewContext().get(), request, &record);
  if (!status.ok()) throw std::runtime_error("Calibrate " + device.device_id + ": " + status.error_message());
}

struct Job {
  sim::Scene scene;
  std::string study_id, rivet_id;
};

// Renders and measures the jobs in `threads` workers, printing each result against the scene's
// truth; returns each head's errors (measured - true mean height, um).
std::map<std::string, std::vector<double>> Run(const std::vector<Job>& jobs, client::RivetClient& client,
                                               int threads) {
  std::atomic<std::size_t> next{0};
  std::mutex print;
  std::map<std::string, std::vector<double>> errors;
  std::vector<std::thread> workers;
  for (int t = 0; t < threads; ++t) {
    workers.emplace_back([&] {
      for (std::size_t i = next++; i < jobs.size(); i = next++) {
        const Job& job = jobs[i];
        const std::vector<std::uint8_t> png = core::EncodePng(sim::Render(job.scene).colour);
        v1::MeasureRequest request;
        auto& c = *request.mutable_context();
        c.set_aircraft_serial("MSN-STUDY");
        c.set_part_number("P-STUDY");
        c.set_rivet_id(job.rivet_id);
        c.set_device_id(job.scene.device.device_id);
        c.set_study_id(job.study_id);
        request.set_image(std::string(png.begin(), png.end()));
        request.mutable_options()->set_tolerance_um(kToleranceUm);
        request.set_simulated(true);
        v1::MeasureResponse response;
        const grpc::Status status =
            client.measurements().Measure(client.NewContext().get(), request, &response);
        const sim::RivetTruth truth = sim::ComputeRivetTruth(job.scene);
        const std::lock_guard lock(print);
        if (!status.ok()) {
          std::fprintf(stderr, "Measure %s %s: %s\n", job.rivet_id.c_str(),
                       job.scene.device.device_id.c_str(), status.error_message().c_str());
          continue;
        }
        const auto& r = response.record().result();
        errors[job.scene.device.device_id].push_back(r.mean_height_um() - truth.mean_height_um);
        // A verdict other than the truth's is printed with the core's reason.
        const std::string verdict = v1::MeasurementResult::Verdict_Name(r.verdict());
        const std::string mismatch = verdict == truth.expected_verdict
                                         ? ""
                                         : " (truth " + truth.expected_verdict + ": " + r.reason() + ")";
        std::printf(
            "  %3zu/%zu %s %-8s %s mean %8.3f um (true %8.3f, error %+6.3f) max|h| %7.2f um (true %7.2f) "
            "%s%s%s\n",
            i + 1, jobs.size(), job.study_id.c_str(), job.rivet_id.c_str(),
            job.scene.device.device_id.c_str(), r.mean_height_um(), truth.mean_height_um,
            r.mean_height_um() - truth.mean_height_um, r.max_abs_height_um(), truth.max_abs_height_um,
            verdict.c_str(), r.degraded() ? " DEGRADED" : "", mismatch.c_str());
        std::fflush(stdout);
      }
    });
  }
  for (std::thread& worker : workers) worker.join();
  return errors;
}

int RunCtl(const std::filesystem::path& rivetctl, const std::string& address, const std::string& arguments) {
  const std::string command = rivetctl.string() + " --address " + address + " --timeout 300 " + arguments;
  std::printf("\n$ rivetctl %s\n", arguments.c_str());
  std::fflush(stdout);
  return std::system(command.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = Parse(argc, argv);
  const std::filesystem::path bin =
      std::filesystem::canonical("/proc/self/exe").parent_path().parent_path() / "bin";
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("eval_gauge_study-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  server::ServerConfig config;
  config.listen_address = "127.0.0.1:0";
  config.database_path = (dir / "rivet.db").string();
  spdlog::set_level(spdlog::level::warn);  // the log of each measurement would drown the results
  server::RivetServer server(config);
  const std::string address = "127.0.0.1:" + std::to_string(server.port());
  client::ClientOptions client_options;
  client_options.address = address;
  client_options.timeout_s = 300.0;
  client::RivetClient client(client_options);

  const auto start = std::chrono::steady_clock::now();
  sim::DeviceTruth nominal;
  const std::vector<sim::DeviceTruth> heads = {nominal, testing::SecondDevice(), testing::ThirdDevice()};
  std::printf("rivetd in process on %s, database %s\ncalibrating %zu heads...\n", address.c_str(),
              config.database_path.c_str(), heads.size());
  for (const sim::DeviceTruth& head : heads) Calibrate(client, head);

  std::vector<Job> jobs;
  const std::vector<sim::RivetHead> rivets = testing::StudyRivets(options.rivets);
  std::uint64_t seed = testing::kStudyFirstSeed;
  for (std::size_t r = 0; r < rivets.size(); ++r) {
    for (const sim::DeviceTruth& head : heads) {
      for (int trial = 0; trial < options.trials; ++trial) {
        char id[32];
        std::snprintf(id, sizeof(id), "R%02zu", r + 1);
        jobs.push_back({testing::StudyPlacement(head, rivets[r], ++seed), "GRR-EVAL", id});
      }
    }
  }
  sim::RivetHead reference;
  reference.height_um = kReferenceUm;
  for (int i = 0; i < options.type1; ++i)
    jobs.push_back({testing::StudyPlacement(nominal, reference, ++seed), "T1-EVAL", "REF"});
  std::printf("rendering and measuring %zu frames with %d threads...\n", jobs.size(), options.threads);
  const std::map<std::string, std::vector<double>> errors = Run(jobs, client, options.threads);
  std::printf("\nerror of the mean height against the simulation's truth, per head (all its frames)\n");
  for (const auto& [head, values] : errors) {
    double sum = 0.0, squares = 0.0;
    for (const double e : values) sum += e;
    const double mean = sum / static_cast<double>(values.size());
    for (const double e : values) squares += (e - mean) * (e - mean);
    std::printf("  %s  n %3zu  mean %+7.3f um  sd %6.3f um\n", head.c_str(), values.size(), mean,
                values.size() > 1 ? std::sqrt(squares / static_cast<double>(values.size() - 1)) : 0.0);
  }

  const std::filesystem::path rivetctl = bin / "rivetctl";
  int code = RunCtl(rivetctl, address, "study GRR-EVAL");
  if (options.type1 > 0) {
    code |= RunCtl(rivetctl, address,
                   "study T1-EVAL --type1 --reference-um " + std::to_string(kReferenceUm) +
                       " --tolerance-width-um " + std::to_string(2 * kToleranceUm));
  }
  std::printf("\n%zu frames in %.0f s\n", jobs.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  server.Shutdown(1000);
  std::filesystem::remove_all(dir);
  return code == 0 ? 0 : 1;
}
