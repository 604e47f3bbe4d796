#include "storage/testing/test_records.h"

#include "core/util/sha256.h"

namespace rivet::storage::testing {
namespace {

core::ProjectorCalibration MakeProjector(const std::string& name, int channel, double theta_deg) {
  core::ProjectorCalibration p;
  p.name = name;
  p.channel = channel;
  p.theta_deg = {theta_deg, 0.02};
  p.phi_deg = {channel == 0 ? 0.0 : 180.0, 0.05};
  p.beta_deg = {0.3, -1.0};
  p.lattice_a_px = {27.17, 0.11};
  p.lattice_b_px = {-0.07, 19.21};
  p.period_a_px = {27.17, 0.004};
  p.period_b_px = {19.21, 0.003};
  p.origin_px = {13.25, 9.125};
  p.period_um = {203.7, 0.1};
  p.line_width_a_um = {41.0, 0.5};
  p.line_width_b_um = {39.5, 0.5};
  p.line_width_a_px = 5.4;
  p.line_width_b_px = 5.2;
  p.threshold = 0.42;
  p.cross_pattern = {1, 1, {"010", "111", "010"}};
  p.shadow_theta_deg = {theta_deg + 0.1, 0.3};
  p.shadow_phi_deg = {p.phi_deg.value - 0.2, 0.4};
  p.shadows_found = 17;
  return p;
}

}  // namespace

core::Calibration MakeCalibration(const std::string& device_id, double pixel_pitch_um) {
  core::Calibration c;
  c.device_id = device_id;
  c.created_at = "2026-12-01T08:30:00Z";
  c.software_version = "rivet 0.9.1";
  c.width_px = 1280;
  c.height_px = 1024;
  c.pixel_pitch_um = {pixel_pitch_um, 0.003};
  c.red = MakeProjector("red", 0, 30.0);
  c.blue = MakeProjector("blue", 2, 45.0);
  c.red_led_rgb = {core::Estimate{1.0, 0.0}, core::Estimate{0.08, 0.01}, core::Estimate{0.02, -1.0}};
  c.blue_led_rgb = {core::Estimate{0.03, 0.01}, core::Estimate{0.12, 0.01}, core::Estimate{1.0, 0.0}};
  c.pillars_sha256 = core::Sha256Hex(std::string_view("pillars of " + device_id));
  c.flat_sha256 = core::Sha256Hex(std::string_view("flat of " + device_id));
  return c;
}

std::vector<std::uint8_t> MakeFrame(int frame, std::size_t size_bytes) {
  std::vector<std::uint8_t> bytes(size_bytes);
  std::mt19937 rng(static_cast<std::uint32_t>(frame) * 7919u + 1u);
  for (std::uint8_t& byte : bytes) byte = static_cast<std::uint8_t>(rng());
  return bytes;
}

namespace {

// A measurement's points, drawn from `rng` after the rest of its record.
std::vector<core::MeasuredPoint> MakePoints(std::mt19937_64& rng, int point_count) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto draw = [&](double low, double high) { return low + (high - low) * unit(rng); };
  std::vector<core::MeasuredPoint> points(static_cast<std::size_t>(point_count));
  for (core::MeasuredPoint& p : points) {
    p.u_px = draw(0.0, 1280.0);
    p.v_px = draw(0.0, 1024.0);
    p.theoretical_u_px = p.u_px + draw(-3.0, 3.0);
    p.theoretical_v_px = p.v_px + draw(-3.0, 3.0);
    p.height_um = draw(-300.0, 300.0);
    p.on_rivet = unit(rng) < 0.4;
    p.out_of_tolerance = unit(rng) < 0.2;
    p.rejected = unit(rng) < 0.05;
    p.projector = unit(rng) < 0.5 ? 0 : 1;
  }
  return points;
}

}  // namespace

MeasurementRecord MakeMeasurement(std::mt19937_64& rng, const std::string& result_id,
                                  const std::string& device_id, int calibration_version, int frame,
                                  int point_count) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto draw = [&](double low, double high) { return low + (high - low) * unit(rng); };
  MeasurementRecord r;
  r.result_id = result_id;
  r.created_at_us = 1'765'000'000'000'000 + static_cast<std::int64_t>(draw(0.0, 1e9));
  r.context = {"A350",
               "MSN-0042",
               "P-7781",
               "R-" + std::to_string(frame % 97),
               device_id,
               "ST-2",
               "op-17",
               "",
               draw(-500.0, 500.0),
               std::nullopt,
               "",
               "",
               std::nullopt};
  r.calibration_version = calibration_version;
  r.software_version = "rivet 0.9.1";
  r.image_sha256 = core::Sha256Hex(MakeFrame(frame));
  r.image_width_px = 1280;
  r.image_height_px = 1024;
  r.simulated = true;
  r.acquisition_ms = draw(1.0, 5.0);
  r.processing_ms = draw(40.0, 80.0);
  core::MeasurementResult& m = r.result;
  m.verdict = core::Verdict::kFail;
  m.reason = "mean height beyond tolerance";
  m.method = core::Method::kPaper;
  m.decision_rule = core::DecisionRule::kSimple;
  m.tolerance_um = 80.0;
  m.statistics = {draw(-100.0, 100.0), draw(0.0, 150.0), draw(0.0, 100.0), 120, 900,
                  draw(0.0, 3.0),      draw(-180, 180)};
  m.mean_uncertainty_um = draw(1.0, 3.0);
  m.max_uncertainty_um = draw(3.0, 6.0);
  m.head_found = true;
  m.head_centre_u_px = draw(500.0, 700.0);
  m.head_centre_v_px = draw(400.0, 600.0);
  m.head_diameter_px = draw(100.0, 200.0);
  m.red = {"red",
           true,
           "",
           {draw(-100, 100), draw(0, 150), draw(0, 100), 60, 450, draw(0, 3), draw(-180, 180)},
           draw(0.5, 2.0)};
  m.blue = {"blue",
            false,
            "too few skin points",
            {draw(-100, 100), draw(0, 150), 0.0, 0, 12, 0.0, 0.0},
            draw(0.5, 2.0)};
  m.grids = core::GridUse::kRedOnly;  // as the core says of red usable, blue not
  m.red.lattice_fitted = true;
  m.red.pattern_offset_across_px = draw(-0.5, 0.5);
  m.red.saturated_crossing_count = 7;
  m.red.mislocated_crossing_count = 2;
  m.blue.pattern_offset_across_px = draw(-0.5, 0.5);
  m.blue.saturated_crossing_count = 3;
  m.blue.mislocated_crossing_count = 1;
  m.red_blue_difference_um = draw(-5.0, 5.0);
  m.head_model = core::HeadModel::kPlaneDome;
  m.head_coverage = draw(0.5, 1.0);
  m.head_circle_from_rim = true;
  m.head_model_max_abs_um = draw(0, 150);
  m.times = {draw(1, 3), draw(10, 30), draw(5, 10), draw(1, 5), draw(20, 50)};
  core::Acquisition& a = r.acquisition.emplace();
  a = {"Aravis",
       "Fake",
       "GV-" + std::to_string(frame),
       "BayerRG12",
       draw(100.0, 20000.0),
       draw(0.0, 10.0),
       "Gain",
       static_cast<std::uint64_t>(draw(1e12, 2e12)),
       r.created_at_us - 40'000,
       static_cast<std::uint64_t>(frame),
       2};
  m.points = MakePoints(rng, point_count);
  return r;
}

}  // namespace rivet::storage::testing
