#include "core/crossings/crossings.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "core/util/error.h"

namespace rivet::core {
namespace {

// The channel's crossing geometry from the calibrated flat-plate lattice.
struct LineGeometry {
  Eigen::Vector2d normal_a, normal_b;     // unit normals of the two line families
  double period_a = 0.0, period_b = 0.0;  // line spacing along each normal, px
  double width_a = 0.0, width_b = 0.0;    // line widths across the lines, px

  explicit LineGeometry(const ProjectorCalibration& projector) {
    Eigen::Matrix2d lattice;
    lattice << projector.lattice_a_px[0], projector.lattice_b_px[0], projector.lattice_a_px[1],
        projector.lattice_b_px[1];
    const Eigen::Matrix2d k = lattice.inverse();  // rows: k_a, k_b
    normal_a = k.row(0).transpose().normalized();
    normal_b = k.row(1).transpose().normalized();
    period_a = 1.0 / k.row(0).norm();
    period_b = 1.0 / k.row(1).norm();
    width_a = projector.line_width_a_px;
    width_b = projector.line_width_b_px;
  }
};

float Bilinear(const cv::Mat1f& image, double x, double y) {
  // Continuous coordinates: pixel (u, v) has its centre at (u + 0.5, v + 0.5).
  const double fx = x - 0.5, fy = y - 0.5;
  const int u = static_cast<int>(std::floor(fx)), v = static_cast<int>(std::floor(fy));
  if (u < 0 || v < 0 || u + 1 >= image.cols || v + 1 >= image.rows) return std::nanf("");
  const float tx = static_cast<float>(fx - u), ty = static_cast<float>(fy - v);
  const float* r0 = image.ptr<float>(v);
  const float* r1 = image.ptr<float>(v + 1);
  return (1 - ty) * ((1 - tx) * r0[u] + tx * r0[u + 1]) + ty * ((1 - tx) * r1[u] + tx * r1[u + 1]);
}

// Centre of the line of normal `normal` through `centre`, from its profile averaged along the
// arms (|t| in [arm_from, arm_to] along the line). Returns the offset along the normal and the
// profile's contrast; NaN when the profile leaves the image.
bool LineCentre(const cv::Mat1f& image, const Eigen::Vector2d& centre, const Eigen::Vector2d& normal,
                double half_window, double arm_from, double arm_to, double& offset, double& contrast) {
  const Eigen::Vector2d along(-normal.y(), normal.x());
  constexpr double kStep = 1.0;
  const int samples = static_cast<int>(half_window / kStep);
  std::vector<double> profile(static_cast<std::size_t>(2 * samples + 1), 0.0);
  for (int i = -samples; i <= samples; ++i) {
    double sum = 0.0;
    int n = 0;
    for (double t = arm_from; t <= arm_to; t += 1.0) {
      for (const double side : {-1.0, 1.0}) {
        const Eigen::Vector2d x = centre + i * kStep * normal + side * t * along;
        const float value = Bilinear(image, x.x(), x.y());
        if (std::isnan(value)) return false;
        sum += value;
        ++n;
      }
    }
    profile[static_cast<std::size_t>(i + samples)] = sum / n;
  }
  std::vector<double> sorted = profile;
  std::sort(sorted.begin(), sorted.end());
  const double low = sorted[sorted.size() / 10], high = sorted.back();
  double weight = 0.0, moment = 0.0;
  for (int i = -samples; i <= samples; ++i) {
    const double w = std::max(0.0, profile[static_cast<std::size_t>(i + samples)] - low);
    weight += w;
    moment += w * i * kStep;
  }
  if (weight <= 0.0) return false;
  offset = moment / weight;
  contrast = high - low;
  return true;
}

}  // namespace

std::string PaperDetectorOptions::Check() const {
  if (!(match_fraction > 0.0 && match_fraction <= 1.0)) return "match fraction must be within (0, 1]";
  if (min_component_px < 1) return "minimum component size must be >= 1 px";
  return {};
}

std::string RefineOptions::Check() const {
  if (!(min_line_contrast >= 0.0 && min_line_contrast < 1.0))
    return "minimum line contrast must be within [0, 1)";
  if (!(max_shift_px > 0.0)) return "maximum refinement shift must be > 0";
  return {};
}

double BayerPhasePx(int channel) {
  // R at the top-left photosite of the 2 x 2 block (centre 0.25 px before the colour pixel's
  // centre... so features appear 0.25 px later), B at the bottom-right, G averaged.
  return channel == 0 ? 0.25 : channel == 2 ? -0.25 : 0.0;
}

ProjectorChannels SeparateProjectors(const ColourFrame& frame, const Calibration& calibration) {
  ProjectorChannels channels;
  const double red_from_blue = calibration.blue_led_rgb[0].value;
  const double blue_from_red = calibration.red_led_rgb[2].value;
  // Inverse of [[1, c_rb], [c_br, 1]]: exact unmixing of the two LEDs in R and B.
  const double determinant = 1.0 - red_from_blue * blue_from_red;
  channels.red = (frame.red - red_from_blue * frame.blue) / determinant;
  channels.blue = (frame.blue - blue_from_red * frame.red) / determinant;
  return channels;
}

std::vector<Crossing> DetectCrossingsPaper(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                           const PaperDetectorOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("paper detector: " + problem);
  const CrossPattern& pattern = projector.cross_pattern;
  const int ones = pattern.ones();
  if (ones == 0) throw InvalidInputError("calibration's cross pattern of " + projector.name + " is empty");
  const int hw = pattern.half_width_px, hh = pattern.half_height_px;
  // P as runs of set pixels per row: the binary correlation is then a sum of row-prefix
  // differences, exact and independent of P's shape.
  struct Run {
    int dv, from, to;  // du in [from, to]
  };
  std::vector<Run> runs;
  for (int dv = -hh; dv <= hh; ++dv) {
    for (int du = -hw; du <= hw; ++du) {
      if (!pattern.at(du, dv)) continue;
      int end = du;
      while (end + 1 <= hw && pattern.at(end + 1, dv)) ++end;
      runs.push_back({dv, du, end});
      du = end;
    }
  }
  const int rows = channel.rows, cols = channel.cols;
  // Row prefix sums of the binary image (the paper's I_b), and column prefix sums.
  cv::Mat1i row_sum(rows, cols + 1, 0), col_sum(rows + 1, cols, 0);
  const float threshold = static_cast<float>(projector.threshold);
  for (int v = 0; v < rows; ++v) {
    const float* in = channel.ptr<float>(v);
    int* rs = row_sum.ptr<int>(v);
    const int* above = col_sum.ptr<int>(v);
    int* cs = col_sum.ptr<int>(v + 1);
    for (int u = 0; u < cols; ++u) {
      const int bright = in[u] > threshold ? 1 : 0;
      rs[u + 1] = rs[u] + bright;
      cs[u] = above[u] + bright;
    }
  }
  // A necessary condition first, on P's centre row and centre column alone (Q within P): a
  // pixel matching >= f of P misses at most (1 - f) |P| pixels, so at most that many of Q.
  std::vector<Run> centre_row;
  for (const Run& run : runs)
    if (run.dv == 0) centre_row.push_back(run);
  std::vector<std::pair<int, int>> centre_col;  // dv ranges at du = 0
  for (int dv = -hh; dv <= hh; ++dv) {
    if (!pattern.at(0, dv)) continue;
    int end = dv;
    while (end + 1 <= hh && pattern.at(0, end + 1)) ++end;
    centre_col.emplace_back(dv, end);
    dv = end;
  }
  int q_size = 0;
  for (const Run& run : centre_row) q_size += run.to - run.from + 1;
  for (const auto& [from, to] : centre_col) q_size += to - from + 1;
  const double allowed_misses = (1.0 - options.match_fraction) * ones + 1e-9;
  const int needed = static_cast<int>(std::ceil(options.match_fraction * ones - 1e-9));
  cv::Mat1f match(rows, cols, 0.0f);
  cv::Mat1b matched(rows, cols, static_cast<std::uint8_t>(0));
  for (int v = hh; v < rows - hh; ++v) {
    const int* rs = row_sum.ptr<int>(v);
    for (int u = hw; u < cols - hw; ++u) {
      int q = 0;
      for (const Run& run : centre_row) q += rs[u + run.to + 1] - rs[u + run.from];
      for (const auto& [from, to] : centre_col) q += col_sum(v + to + 1, u) - col_sum(v + from, u);
      if (q_size - q > allowed_misses) continue;
      int count = 0;
      for (const Run& run : runs) {
        const int* r = row_sum.ptr<int>(v + run.dv);
        count += r[u + run.to + 1] - r[u + run.from];
      }
      if (count >= needed) {
        match(v, u) = static_cast<float>(count) / ones;
        matched(v, u) = 255;
      }
    }
  }
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(matched, labels, stats, centroids, 8, CV_32S);
  const double phase = BayerPhasePx(projector.channel);
  std::vector<Crossing> crossings;
  crossings.reserve(static_cast<std::size_t>(count));
  for (int label = 1; label < count; ++label) {
    if (stats.at<int>(label, cv::CC_STAT_AREA) < options.min_component_px) continue;
    Crossing crossing;
    crossing.u_px = centroids.at<double>(label, 0) + 0.5 - phase;
    crossing.v_px = centroids.at<double>(label, 1) + 0.5 - phase;
    double best = 0.0;
    const cv::Rect box(stats.at<int>(label, cv::CC_STAT_LEFT), stats.at<int>(label, cv::CC_STAT_TOP),
                       stats.at<int>(label, cv::CC_STAT_WIDTH), stats.at<int>(label, cv::CC_STAT_HEIGHT));
    cv::minMaxLoc(match(box), nullptr, &best);
    crossing.strength = best;
    crossings.push_back(crossing);
  }
  return crossings;
}

std::vector<Crossing> DetectCrossingSeeds(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                          const PaperDetectorOptions& options) {
  const LineGeometry geometry(projector);
  // Family a must run (nearly) vertically, family b horizontally.
  const double cos15 = std::cos(15.0 * 3.14159265358979323846 / 180.0);
  if (std::abs(geometry.normal_a.x()) < cos15 || std::abs(geometry.normal_b.y()) < cos15) {
    return DetectCrossingsPaper(channel, projector, options);
  }
  // At half resolution (each pixel the mean of 2 x 2): seeds only need to be within a pixel or
  // two, and a quarter of the pixels cost a quarter of the time.
  constexpr int kScale = 2;
  cv::Mat1f half;
  cv::resize(channel, half, cv::Size(channel.cols / kScale, channel.rows / kScale), 0, 0, cv::INTER_AREA);
  // The cross: a vertical bar inside line a, a horizontal bar inside line b, each reaching 0.4
  // of the other family's period; bar half-widths a third of the line widths (safe for the
  // tilt of a few degrees over the bar's length).
  const int half_a =
      std::max(1, static_cast<int>(geometry.width_a / kScale / 6.0 + 0.5));  // across line a (u)
  const int half_b =
      std::max(1, static_cast<int>(geometry.width_b / kScale / 6.0 + 0.5));             // across line b (v)
  const int reach_v = std::max(2, static_cast<int>(0.4 * geometry.period_b / kScale));  // along line a
  const int reach_u = std::max(2, static_cast<int>(0.4 * geometry.period_a / kScale));  // along line b
  cv::Mat1b binary;
  cv::threshold(half, half, projector.threshold, 1.0, cv::THRESH_BINARY);
  half.convertTo(binary, CV_8U);
  cv::Mat1i integral;
  cv::integral(binary, integral, CV_32S);
  const auto box = [&](int u0, int v0, int u1, int v1) {  // inclusive pixel bounds
    return integral(v1 + 1, u1 + 1) - integral(v0, u1 + 1) - integral(v1 + 1, u0) + integral(v0, u0);
  };
  const int area_vertical = (2 * half_a + 1) * (2 * reach_v + 1);
  const int area_horizontal = (2 * reach_u + 1) * (2 * half_b + 1);
  const int area_both = (2 * half_a + 1) * (2 * half_b + 1);
  const int total = area_vertical + area_horizontal - area_both;
  const int needed = static_cast<int>(std::ceil(options.match_fraction * total - 1e-9));
  const int margin_u = std::max(half_a, reach_u), margin_v = std::max(half_b, reach_v);
  cv::Mat1b matched = cv::Mat1b::zeros(binary.size());
  for (int v = margin_v; v < binary.rows - margin_v; ++v) {
    const std::uint8_t* b = binary.ptr<std::uint8_t>(v);
    std::uint8_t* out = matched.ptr<std::uint8_t>(v);
    for (int u = margin_u; u < binary.cols - margin_u; ++u) {
      if (!b[u]) continue;  // the cross's centre is bright
      const int count = box(u - half_a, v - reach_v, u + half_a, v + reach_v) +
                        box(u - reach_u, v - half_b, u + reach_u, v + half_b) -
                        box(u - half_a, v - half_b, u + half_a, v + half_b);
      if (count >= needed) out[u] = 255;
    }
  }
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(matched, labels, stats, centroids, 8, CV_32S);
  const double phase = BayerPhasePx(projector.channel);
  std::vector<Crossing> seeds;
  seeds.reserve(static_cast<std::size_t>(count));
  for (int label = 1; label < count; ++label) {
    // Half-resolution pixel i spans full-resolution [2i, 2i + 2).
    seeds.push_back({kScale * (centroids.at<double>(label, 0) + 0.5) - phase,
                     kScale * (centroids.at<double>(label, 1) + 0.5) - phase, 1.0});
  }
  return seeds;
}

std::vector<Crossing> RefineCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                      const std::vector<Crossing>& seeds, const RefineOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("refinement: " + problem);
  const LineGeometry geometry(projector);
  const double lit_level = projector.threshold / 0.75;
  const double phase = BayerPhasePx(projector.channel);
  // Along line a, its arms run from just beyond line b's half width to before the next line b.
  const double sine =
      std::abs(geometry.normal_a.x() * geometry.normal_b.y() - geometry.normal_a.y() * geometry.normal_b.x());
  const double arm_a_from = (0.5 * geometry.width_b + 1.5) / sine;
  double arm_a_to = (geometry.period_b - 0.5 * geometry.width_b - 1.5) / sine;
  const double arm_b_from = (0.5 * geometry.width_a + 1.5) / sine;
  double arm_b_to = (geometry.period_a - 0.5 * geometry.width_a - 1.5) / sine;
  // Arms of at most 10 px: longer ones (the blue grid's) add time, not precision.
  arm_a_to = std::min(arm_a_to, arm_a_from + 10.0);
  arm_b_to = std::min(arm_b_to, arm_b_from + 10.0);
  const double window_a = 0.45 * geometry.period_a, window_b = 0.45 * geometry.period_b;
  Eigen::Matrix2d normals;
  normals.row(0) = geometry.normal_a.transpose();
  normals.row(1) = geometry.normal_b.transpose();
  const Eigen::Matrix2d inverse = normals.inverse();
  std::vector<Crossing> refined;
  refined.reserve(seeds.size());
  for (const Crossing& seed : seeds) {
    const Eigen::Vector2d start(seed.u_px + phase, seed.v_px + phase);
    Eigen::Vector2d x = start;
    bool ok = true;
    double contrast_a = 0.0, contrast_b = 0.0;
    for (int iteration = 0; iteration < 2 && ok; ++iteration) {
      double offset_a = 0.0, offset_b = 0.0;
      ok = LineCentre(channel, x, geometry.normal_a, window_a, arm_a_from, arm_a_to, offset_a, contrast_a) &&
           LineCentre(channel, x, geometry.normal_b, window_b, arm_b_from, arm_b_to, offset_b, contrast_b);
      if (ok) x += inverse * Eigen::Vector2d(offset_a, offset_b);
    }
    if (!ok || (x - start).norm() > options.max_shift_px) continue;
    const double contrast = std::min(contrast_a, contrast_b) / lit_level;
    if (contrast < options.min_line_contrast) continue;
    refined.push_back({x.x() - phase, x.y() - phase, contrast});
  }
  return refined;
}

}  // namespace rivet::core
