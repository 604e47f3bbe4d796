#include "core/pipeline.h"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>

#include <opencv2/imgproc.hpp>

#include "core/crossings/crossings.h"
#include "core/grid/grid.h"
#include "core/grid/skin_reference.h"
#include "core/util/error.h"
#include "core/util/robust_fit.h"

namespace rivet::core {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point since) {
  return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

struct ProjectorWork {
  const ProjectorCalibration* calibration = nullptr;
  int index = 0;  // 0 red, 1 blue
  ProjectorGrid grid;
  SkinReference reference;
  bool linked = false;  // crossings found and linked
  bool usable = false;  // and a skin reference fitted
  std::string problem;
  double um_per_px = 0.0;         // height of one pixel of displacement: p / tan(theta)
  std::vector<double> height_um;  // per grid point (rivet: chosen; skin: residual)
};

// Least-squares plane h = a + b (u - u0) + c (v - v0) through (u, v, h).
struct Plane {
  double a = 0.0, b = 0.0, c = 0.0, u0 = 0.0, v0 = 0.0, sigma = 0.0;
  bool ok = false;
  double At(double u, double v) const { return a + b * (u - u0) + c * (v - v0); }
};

Plane FitPlane(const std::vector<Eigen::Vector3d>& points, bool robust) {
  Plane plane;
  if (points.size() < 3) return plane;
  for (const auto& p : points) {
    plane.u0 += p.x() / points.size();
    plane.v0 += p.y() / points.size();
  }
  const long n = static_cast<long>(points.size());
  Eigen::MatrixXd design(n, 3);
  Eigen::VectorXd observed(n);
  for (long k = 0; k < n; ++k) {
    design.row(k) << 1.0, points[k].x() - plane.u0, points[k].y() - plane.v0;
    observed(k) = points[k].z();
  }
  const RobustFit fit = FitTukey(design, observed, robust ? 6 : 1, 1e-3);
  const Eigen::VectorXd& solution = fit.solution;
  plane.sigma = fit.sigma;
  plane.a = solution(0);
  plane.b = solution(1);
  plane.c = solution(2);
  plane.ok = true;
  return plane;
}

void DetectAndLink(const cv::Mat1f& channel, const ProjectorCalibration& calibration,
                   const MeasureOptions& options, int width, int height, ProjectorWork& work,
                   StageTimes& times) {
  work.calibration = &calibration;
  auto start = Clock::now();
  std::vector<Crossing> crossings =
      options.method == Method::kDefault
          ? RefineCrossings(channel, calibration, DetectCrossingSeeds(channel, calibration))
          : DetectCrossingsPaper(channel, calibration);
  times.crossings_ms += Ms(start);
  if (crossings.size() < 50) {
    work.problem = "no grid in the " + calibration.name + " channel (" + std::to_string(crossings.size()) +
                   " crossings)";
    return;
  }
  start = Clock::now();
  GridOptions grid_options;
  // The paper takes the nearest node along phi: its barycentres (~0.5 px) cannot use beta's
  // across-azimuth test, which the refined crossings (~0.02 px) can.
  if (options.method == Method::kPaper) grid_options.across_tolerance_px = 1.5;
  work.grid = BuildGrid(channel, calibration, crossings, width, height, grid_options);
  work.linked = true;
  times.grid_ms += Ms(start);
}

void FitReference(const MeasureOptions& options, ProjectorWork& work, StageTimes& times) {
  if (!work.linked) return;
  const auto start = Clock::now();
  std::string why;
  const int order = options.method == Method::kDefault ? 2 : 1;
  if (!FitSkinReference(work.grid, order, options.min_skin_points, work.reference, why)) {
    work.problem = work.calibration->name + ": " + why;
  } else {
    work.usable = true;
  }
  times.grid_ms += Ms(start);
}

// Heights of every grid point: skin points their residual, rivet points the candidate chosen
// by `choose(point, heights)`.
template <typename Choose>
void AssignHeights(ProjectorWork& work, double pixel_pitch_um, Choose choose) {
  const double theta = work.calibration->theta_deg.value * kDegToRad;
  work.um_per_px = pixel_pitch_um / std::tan(theta);
  work.height_um.assign(work.grid.points.size(), 0.0);
  for (std::size_t i = 0; i < work.grid.points.size(); ++i) {
    const GridPoint& p = work.grid.points[i];
    const double reference = work.reference.At(p.crossing.u_px, p.crossing.v_px);
    if (p.cls == PointClass::kSkin) {
      work.height_um[i] = (p.displacement_px - reference) * work.um_per_px;
    } else if (p.cls == PointClass::kRivet && !p.candidates_px.empty()) {
      std::vector<double> heights;
      for (const double s : p.candidates_px) heights.push_back((s - reference) * work.um_per_px);
      work.height_um[i] = choose(p, heights);
    }
  }
}

double NearestTo(const std::vector<double>& heights, double target) {
  return *std::min_element(heights.begin(), heights.end(), [target](double a, double b) {
    return std::abs(a - target) < std::abs(b - target);
  });
}

// Area mean over the head disc of a robust quadratic fitted to the head points: shadows and
// rejected points leave holes, which a plain mean of the points would feel on a tilted head.
// The mean of a quadratic over a disc of radius R about (u0, v0) is its value there plus
// (a_uu + a_vv) R^2 / 4.
bool DiscMean(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector2d& centre, double radius_px,
              double& mean_um, double* sigma_um = nullptr) {
  if (points.size() < 12) return false;
  const long n = static_cast<long>(points.size());
  Eigen::MatrixXd design(n, 6);
  Eigen::VectorXd observed(n);
  for (long k = 0; k < n; ++k) {
    const double x = (points[k].x() - centre.x()) / radius_px, y = (points[k].y() - centre.y()) / radius_px;
    design.row(k) << 1.0, x, y, x * x, x * y, y * y;
    observed(k) = points[k].z();
  }
  const RobustFit fit = FitTukey(design, observed, 6, 1e-3);
  const Eigen::VectorXd& solution = fit.solution;
  if (sigma_um != nullptr) *sigma_um = fit.sigma;
  mean_um = solution(0) + 0.25 * (solution(3) + solution(5));  // in units of R: R^2 = 1
  return true;
}

HeadStatistics Statistics(const std::vector<Eigen::Vector3d>& rivet, int skin_count, double tolerance_um,
                          double pixel_pitch_um) {
  HeadStatistics s;
  s.rivet_point_count = static_cast<int>(rivet.size());
  s.skin_point_count = skin_count;
  if (rivet.empty()) return s;
  int beyond = 0;
  for (const Eigen::Vector3d& p : rivet) {
    s.mean_height_um += p.z() / rivet.size();
    s.max_abs_height_um = std::max(s.max_abs_height_um, std::abs(p.z()));
    beyond += std::abs(p.z()) > tolerance_um ? 1 : 0;
  }
  s.out_of_tolerance_pct = 100.0 * beyond / rivet.size();
  const Plane plane = FitPlane(rivet, false);
  if (plane.ok) {
    const double slope = std::hypot(plane.b, plane.c) / pixel_pitch_um;  // um per um
    s.head_tilt_deg = std::atan(slope) / kDegToRad;
    s.head_tilt_direction_deg = std::atan2(plane.c, plane.b) / kDegToRad;
  }
  return s;
}

// Darkness (1 - mean / lit level) of a lit map over a band of the head's cast shadow: for a
// proud head outside the rim on the side away from the projector, for a sunk head inside the
// rim on the projector's side (DEVICE.md section 3). Bands of depth [from, to] px from the rim.
// The lit map is the channel's maximum across the lines that run along the azimuth, bright
// wherever light falls whatever the grid's phase (as for the calibration's pillar shadows).
double BandDarkness(const cv::Mat1f& channel, const HeadCircle& head, const Eigen::Vector2d& azimuth,
                    bool proud, double from_px, double to_px, double lit_level) {
  const Eigen::Vector2d centre(head.centre_u_px, head.centre_v_px);
  const Eigen::Vector2d across(-azimuth.y(), azimuth.x());
  double sum = 0.0;
  int n = 0;
  for (double t = from_px; t <= to_px; t += 1.0) {
    for (double w = -0.35 * head.radius_px; w <= 0.35 * head.radius_px; w += 1.0) {
      // Along the rim: points at depth t from the circle, on the chosen side.
      const double r = proud ? head.radius_px + t : head.radius_px - t;
      const double along = std::sqrt(std::max(0.0, r * r - w * w));
      const Eigen::Vector2d x = centre + (proud ? -along : along) * azimuth + w * across;
      const int u = static_cast<int>(std::floor(x.x())), v = static_cast<int>(std::floor(x.y()));
      if (u < 0 || v < 0 || u >= channel.cols || v >= channel.rows) continue;
      sum += channel(v, u);
      ++n;
    }
  }
  return n > 0 ? 1.0 - sum / n / lit_level : 0.0;
}

}  // namespace

const char* MethodName(Method method) { return method == Method::kPaper ? "paper" : "default"; }
const char* DecisionRuleName(DecisionRule rule) {
  return rule == DecisionRule::kIso14253 ? "iso14253" : "simple";
}
const char* VerdictName(Verdict verdict) {
  return verdict == Verdict::kPass ? "PASS" : verdict == Verdict::kFail ? "FAIL" : "INCONCLUSIVE";
}

const char* GridUseName(GridUse grids) {
  switch (grids) {
    case GridUse::kBoth: return "both";
    case GridUse::kRedOnly: return "red_only";
    case GridUse::kBlueOnly: return "blue_only";
    case GridUse::kNone: break;
  }
  return "none";
}

GridUse ParseGridUse(const std::string& text) {
  for (const GridUse grids : {GridUse::kNone, GridUse::kBoth, GridUse::kRedOnly, GridUse::kBlueOnly})
    if (text == GridUseName(grids)) return grids;
  throw InvalidInputError("grid use '" + text + "' must be none, both, red_only or blue_only");
}

Method ParseMethod(const std::string& text) {
  if (text == "paper") return Method::kPaper;
  if (text == "default") return Method::kDefault;
  throw InvalidInputError("method '" + text + "' must be paper or default");
}

DecisionRule ParseDecisionRule(const std::string& text) {
  if (text == "iso14253") return DecisionRule::kIso14253;
  if (text == "simple") return DecisionRule::kSimple;
  throw InvalidInputError("decision rule '" + text + "' must be iso14253 or simple");
}

std::string MeasureOptions::Check() const {
  if (!(tolerance_um > 0.0 && tolerance_um <= 1000.0)) return "tolerance must be within (0, 1000] um";
  if (min_skin_points < 10) return "minimum skin points must be at least 10";
  if (min_rivet_points < 3) return "minimum rivet points must be at least 3";
  if (!(max_grid_disagreement_um > 0.0)) return "maximum grid disagreement must be > 0 um";
  return {};
}

MeasurementResult Measure(const ColourFrame& frame, const Calibration& calibration,
                          const MeasureOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("measure options: " + problem);
  if (frame.width_px() != calibration.width_px || frame.height_px() != calibration.height_px) {
    throw InvalidInputError("frame is " + std::to_string(frame.width_px()) + " x " +
                            std::to_string(frame.height_px()) + " px but the calibration is for " +
                            std::to_string(calibration.width_px) + " x " +
                            std::to_string(calibration.height_px));
  }
  const auto start = Clock::now();
  MeasurementResult result;
  result.method = options.method;
  result.decision_rule = options.decision_rule;
  result.tolerance_um = options.tolerance_um;
  result.red.name = "red";
  result.blue.name = "blue";

  auto stage = Clock::now();
  const ProjectorChannels channels = SeparateProjectors(frame, calibration);
  result.times.channels_ms = Ms(stage);
  ProjectorWork red, blue;
  red.index = 0;
  blue.index = 1;
  if (options.parallel_grids) {
    // The two grids are independent until they are fused: one thread each.
    StageTimes red_times, blue_times;
    auto red_done = std::async(std::launch::async, [&] {
      DetectAndLink(channels.red, calibration.red, options, frame.width_px(), frame.height_px(), red,
                    red_times);
    });
    DetectAndLink(channels.blue, calibration.blue, options, frame.width_px(), frame.height_px(), blue,
                  blue_times);
    red_done.get();
    result.times.crossings_ms += std::max(red_times.crossings_ms, blue_times.crossings_ms);
    result.times.grid_ms += std::max(red_times.grid_ms, blue_times.grid_ms);
  } else {
    DetectAndLink(channels.red, calibration.red, options, frame.width_px(), frame.height_px(), red,
                  result.times);
    DetectAndLink(channels.blue, calibration.blue, options, frame.width_px(), frame.height_px(), blue,
                  result.times);
  }
  // Default: one head circle from both grids' crossings (a shadow hides them on opposite sides).
  if (options.method == Method::kDefault) {
    std::vector<ProjectorGrid*> linked;
    for (ProjectorWork* work : {&red, &blue})
      if (work->linked) linked.push_back(&work->grid);
    if (linked.size() > 1) FuseHeadCircle(linked);
  }
  FitReference(options, red, result.times);
  FitReference(options, blue, result.times);

  stage = Clock::now();
  const double p = calibration.pixel_pitch_um.value;
  const auto smallest = [](const GridPoint&, const std::vector<double>& h) { return NearestTo(h, 0.0); };
  if (blue.usable) AssignHeights(blue, p, smallest);
  // Blue's own wrap (|h| near 268 um at beta = 0: h and h -+ 535.7 um both fit) is decided by
  // the cast shadow: a proud head darkens the skin outside its rim away from the projector, a
  // sunk head its own rim on the projector's side (DEVICE.md section 3).
  if (options.method == Method::kDefault && blue.usable && blue.grid.head.found) {
    const double wrap_um = std::abs(blue.grid.azimuth.dot(Eigen::Vector2d(
                               calibration.blue.lattice_a_px[0], calibration.blue.lattice_a_px[1]))) *
                           blue.um_per_px;
    // One head height for all blue points, modulo the wrap: the circular mean of their heights
    // (per point, the smallest |h| flips sign at random near +-wrap / 2); then each point takes
    // its candidate nearest to it.
    double sin_sum = 0.0, cos_sum = 0.0;
    int count = 0;
    for (std::size_t i = 0; i < blue.grid.points.size(); ++i)
      if (blue.grid.points[i].cls == PointClass::kRivet && !blue.grid.points[i].candidates_px.empty()) {
        const double phase = 2.0 * M_PI * blue.height_um[i] / wrap_um;
        sin_sum += std::sin(phase);
        cos_sum += std::cos(phase);
        ++count;
      }
    const double mean = std::atan2(sin_sum, cos_sum) / (2.0 * M_PI) * wrap_um;
    if (count > 0) {
      AssignHeights(blue, p,
                    [&](const GridPoint&, const std::vector<double>& h) { return NearestTo(h, mean); });
    }
    if (count > 0 && std::abs(mean) > 0.35 * wrap_um) {
      const double alternative = mean - std::copysign(wrap_um, mean);
      const double depth_px = std::min(std::abs(mean), std::abs(alternative)) / blue.um_per_px;
      const double across_period =
          std::hypot(calibration.blue.lattice_b_px[0], calibration.blue.lattice_b_px[1]);
      cv::Mat1f lit;
      cv::dilate(
          channels.blue, lit,
          cv::getStructuringElement(cv::MORPH_RECT, cv::Size(1, static_cast<int>(0.8 * across_period) | 1)));
      // The red grid's denser crossings give the better rim.
      const HeadCircle& head = red.usable && red.grid.head.found ? red.grid.head : blue.grid.head;
      std::vector<float> reference;  // lit skin just beyond the shadows' reach, all round
      for (int k = 0; k < 72; ++k) {
        const double angle = k * 5.0 * kDegToRad, r = head.radius_px + depth_px + 30.0;
        const int u = static_cast<int>(head.centre_u_px + r * std::cos(angle)),
                  v = static_cast<int>(head.centre_v_px + r * std::sin(angle));
        if (u >= 0 && v >= 0 && u < lit.cols && v < lit.rows) reference.push_back(lit(v, u));
      }
      std::nth_element(reference.begin(), reference.begin() + static_cast<long>(reference.size() / 2),
                       reference.end());
      const double lit_level =
          reference.empty() ? calibration.blue.threshold / 0.75 : reference[reference.size() / 2];
      const double ring_px = 16.0;  // the countersink ring, at most 150 um, lies just outside the rim
      const double proud = BandDarkness(lit, head, blue.grid.azimuth, true, ring_px,
                                        std::max(ring_px + 2.0, 0.9 * depth_px), lit_level);
      const double sunk =
          BandDarkness(lit, head, blue.grid.azimuth, false, 4.0, std::max(6.0, 0.9 * depth_px), lit_level);
      const bool shadow_says_proud = proud > sunk;
      if (shadow_says_proud != (mean > 0.0)) {
        AssignHeights(blue, p, [&](const GridPoint&, const std::vector<double>& h) {
          return NearestTo(h, alternative);
        });
      }
    }
  }
  // Default: blue resolves red's wrap, red gives the precision (DEVICE.md section 3).
  Plane blue_plane;
  if (options.method == Method::kDefault && blue.usable) {
    std::vector<Eigen::Vector3d> blue_rivet;
    for (std::size_t i = 0; i < blue.grid.points.size(); ++i)
      if (blue.grid.points[i].cls == PointClass::kRivet && !blue.grid.points[i].candidates_px.empty())
        blue_rivet.emplace_back(blue.grid.points[i].crossing.u_px, blue.grid.points[i].crossing.v_px,
                                blue.height_um[i]);
    if (blue_rivet.size() >= 6) blue_plane = FitPlane(blue_rivet, true);
  }
  if (red.usable) {
    if (blue_plane.ok) {
      AssignHeights(red, p, [&](const GridPoint& point, const std::vector<double>& h) {
        return NearestTo(h, blue_plane.At(point.crossing.u_px, point.crossing.v_px));
      });
    } else {
      AssignHeights(red, p, smallest);
    }
  }

  // Points, verification and statistics.
  std::vector<Eigen::Vector3d> accepted;
  std::vector<Eigen::Vector3d> per_projector[2];
  int skin_count = 0;
  for (ProjectorWork* work : {&red, &blue}) {
    if (!work->usable) continue;
    const ProjectorGrid& grid = work->grid;
    for (std::size_t i = 0; i < grid.points.size(); ++i) {
      const GridPoint& g = grid.points[i];
      if (g.cls == PointClass::kUnknown || (g.cls == PointClass::kRivet && g.candidates_px.empty())) continue;
      MeasuredPoint point;
      point.u_px = g.crossing.u_px;
      point.v_px = g.crossing.v_px;
      point.height_um = work->height_um[i];
      point.on_rivet = g.cls == PointClass::kRivet;
      point.projector = work->index;
      const double shift_px = point.height_um / work->um_per_px;
      point.theoretical_u_px = point.u_px - shift_px * grid.azimuth.x();
      point.theoretical_v_px = point.v_px - shift_px * grid.azimuth.y();
      if (point.on_rivet) {
        // Neighbours on the head: an out-of-tolerance point needs one that is out too; the
        // default method also rejects a point far from its neighbours' median.
        std::vector<double> around;
        for (const int j : g.neighbours)
          if (grid.points[static_cast<std::size_t>(j)].cls == PointClass::kRivet)
            around.push_back(work->height_um[static_cast<std::size_t>(j)]);
        const bool beyond = std::abs(point.height_um) > options.tolerance_um;
        if (beyond) {
          const bool confirmed = std::any_of(around.begin(), around.end(), [&](double h) {
            return std::abs(h) > options.tolerance_um && h * point.height_um > 0.0;
          });
          point.rejected = !confirmed;
        }
        if (options.method == Method::kDefault && !around.empty() && !point.rejected) {
          std::vector<double> sorted = around;
          std::sort(sorted.begin(), sorted.end());
          const double median = sorted[sorted.size() / 2];
          point.rejected = std::abs(point.height_um - median) > 20.0;
        }
        point.out_of_tolerance = beyond && !point.rejected;
        if (!point.rejected) {
          accepted.emplace_back(point.u_px, point.v_px, point.height_um);
          per_projector[work->index].emplace_back(point.u_px, point.v_px, point.height_um);
        }
      } else {
        ++skin_count;
      }
      result.points.push_back(point);
    }
  }
  result.times.heights_ms = Ms(stage);

  for (ProjectorWork* work : {&red, &blue}) {
    ProjectorOutcome& outcome = work->index == 0 ? result.red : result.blue;
    outcome.usable = work->usable;
    outcome.problem = work->problem;
    if (!work->usable) continue;
    outcome.statistics =
        Statistics(per_projector[work->index], work->grid.skin_count, options.tolerance_um, p);
    outcome.reference_sigma_um = work->reference.sigma_px * work->um_per_px;
  }
  result.statistics = Statistics(accepted, skin_count, options.tolerance_um, p);
  // (the head's geometry is needed for the default's area mean: it is set just below)
  const ProjectorWork* head_source = red.usable && red.grid.head.found     ? &red
                                     : blue.usable && blue.grid.head.found ? &blue
                                                                           : nullptr;
  if (head_source != nullptr) {
    result.head_found = true;
    result.head_centre_u_px = head_source->grid.head.centre_u_px;
    result.head_centre_v_px = head_source->grid.head.centre_v_px;
    result.head_diameter_px = 2.0 * head_source->grid.head.radius_px;
  }
  double head_sigma_um = -1.0;  // scatter about the head's fitted surface (default method)
  if (options.method == Method::kDefault && result.head_found) {
    // The default reports the area mean over the head (the paper: the mean of its points).
    const Eigen::Vector2d centre(result.head_centre_u_px, result.head_centre_v_px);
    const double radius = 0.5 * result.head_diameter_px;
    double mean = 0.0;
    if (DiscMean(accepted, centre, radius, mean, &head_sigma_um)) result.statistics.mean_height_um = mean;
    for (int k = 0; k < 2; ++k) {
      ProjectorOutcome& outcome = k == 0 ? result.red : result.blue;
      if (outcome.usable && DiscMean(per_projector[k], centre, radius, mean))
        outcome.statistics.mean_height_um = mean;
    }
  }
  result.red_blue_difference_um =
      result.red.statistics.mean_height_um - result.blue.statistics.mean_height_um;

  // Uncertainty: scatter of the head points about their plane and the reference's uncertainty
  // under the head centre (the more precise grid's), combined; expanded with k = 2.
  const Plane head_plane = FitPlane(accepted, true);
  const ProjectorWork* reference_source = red.usable ? &red : blue.usable ? &blue : nullptr;
  double reference_u = 0.0;
  if (reference_source != nullptr && result.head_found) {
    reference_u = reference_source->reference.StdAt(result.head_centre_u_px, result.head_centre_v_px) *
                  reference_source->um_per_px;
  }
  // The default's head surface is a quadratic (domes, fuselage-curved heads), the paper's a plane.
  const double point_sigma = head_sigma_um >= 0.0 ? head_sigma_um : head_plane.ok ? head_plane.sigma : 0.0;
  const double n = std::max<double>(1.0, static_cast<double>(accepted.size()));
  // The calibration's own uncertainty scales heights: h = shift p / tan(theta).
  const ProjectorCalibration& scale_source = calibration.red;
  const double theta = scale_source.theta_deg.value * kDegToRad;
  const double u_theta = std::max(0.0, scale_source.theta_deg.uncertainty) * kDegToRad;
  const double u_pitch = std::max(0.0, calibration.pixel_pitch_um.uncertainty) / p;
  const double scale_u = std::hypot(u_pitch, u_theta / (std::sin(theta) * std::cos(theta)));
  const double mean_scale_u = std::abs(result.statistics.mean_height_um) * scale_u;
  const double max_scale_u = result.statistics.max_abs_height_um * scale_u;
  result.mean_uncertainty_um = 2.0 * std::sqrt(point_sigma * point_sigma / n + reference_u * reference_u +
                                               mean_scale_u * mean_scale_u);
  result.max_uncertainty_um =
      2.0 * std::sqrt(point_sigma * point_sigma + reference_u * reference_u + max_scale_u * max_scale_u);

  // Verdict.
  const auto inconclusive = [&](const std::string& reason) {
    result.verdict = Verdict::kInconclusive;
    result.reason = reason;
  };
  if (!red.usable && !blue.usable) {
    inconclusive(red.problem + "; " + blue.problem);
  } else if (!result.head_found) {
    inconclusive("no rivet head found in the frame");
  } else if (result.statistics.rivet_point_count < options.min_rivet_points) {
    inconclusive("too few rivet points (" + std::to_string(result.statistics.rivet_point_count) + ", need " +
                 std::to_string(options.min_rivet_points) + ")");
  } else if (red.usable && blue.usable && result.red.statistics.rivet_point_count >= 3 &&
             result.blue.statistics.rivet_point_count >= 3 &&
             std::abs(result.red_blue_difference_um) >
                 options.max_grid_disagreement_um + result.mean_uncertainty_um) {
    inconclusive("grids disagree: red head mean " + std::to_string(result.red.statistics.mean_height_um) +
                 " um, blue " + std::to_string(result.blue.statistics.mean_height_um) + " um");
  } else {
    const double worst = result.statistics.max_abs_height_um;
    if (options.decision_rule == DecisionRule::kSimple) {
      result.verdict = worst > options.tolerance_um ? Verdict::kFail : Verdict::kPass;
      result.reason = worst > options.tolerance_um ? "a verified point is out of tolerance"
                                                   : "all points within tolerance";
    } else if (worst > options.tolerance_um + result.max_uncertainty_um) {
      result.verdict = Verdict::kFail;
      result.reason = "a verified point is out of tolerance by more than U";
    } else if (worst < options.tolerance_um - result.max_uncertainty_um) {
      result.verdict = Verdict::kPass;
      result.reason = "all points inside the tolerance by more than U";
    } else {
      inconclusive("not decidable: the worst point is within U of the tolerance (ISO 14253-1)");
    }
  }
  result.grids = red.usable && blue.usable ? GridUse::kBoth
                 : red.usable              ? GridUse::kRedOnly
                 : blue.usable             ? GridUse::kBlueOnly
                                           : GridUse::kNone;
  if (!red.usable && blue.usable && result.verdict != Verdict::kInconclusive)
    result.reason += " (blue grid only: " + red.problem + ")";
  if (!blue.usable && red.usable && result.verdict != Verdict::kInconclusive)
    result.reason += " (red grid only: " + blue.problem + ")";
  result.times.total_ms = Ms(start);
  return result;
}

}  // namespace rivet::core
