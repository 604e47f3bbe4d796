#include "core/grid/grid.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "core/util/error.h"

namespace rivet::core {
namespace {

constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Uniform-grid acceleration structure over the crossings (the paper's), cell = one lattice step.
class SpatialIndex {
 public:
  SpatialIndex(const std::vector<Crossing>& crossings, double cell) : crossings_(crossings), cell_(cell) {
    for (int i = 0; i < static_cast<int>(crossings.size()); ++i)
      cells_[Key(crossings[i].u_px, crossings[i].v_px)].push_back(i);
  }
  // Nearest crossing to (u, v) within `radius`, or -1.
  int Nearest(double u, double v, double radius) const {
    int best = -1;
    double best_d2 = radius * radius;
    const long cu = static_cast<long>(std::floor(u / cell_)), cv = static_cast<long>(std::floor(v / cell_));
    for (long du = -1; du <= 1; ++du) {
      for (long dv = -1; dv <= 1; ++dv) {
        const auto it = cells_.find(Pack(cu + du, cv + dv));
        if (it == cells_.end()) continue;
        for (const int i : it->second) {
          const double d2 = (crossings_[i].u_px - u) * (crossings_[i].u_px - u) +
                            (crossings_[i].v_px - v) * (crossings_[i].v_px - v);
          if (d2 < best_d2) {
            best_d2 = d2;
            best = i;
          }
        }
      }
    }
    return best;
  }

 private:
  static long long Pack(long a, long b) { return (static_cast<long long>(a) << 32) ^ (b & 0xffffffffLL); }
  long long Key(double u, double v) const {
    return Pack(static_cast<long>(std::floor(u / cell_)), static_cast<long>(std::floor(v / cell_)));
  }
  const std::vector<Crossing>& crossings_;
  double cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

// The paper's rule: the straight path between two crossings is bright (above the threshold) on
// at least 90 % of its Bresenham pixels. Read from the channel itself: a thresholded copy of the
// whole frame would cost more than all the paths together.
bool PathIsBright(const cv::Mat1f& channel, float threshold, const Eigen::Vector2d& a,
                  const Eigen::Vector2d& b, double max_dark) {
  const cv::Point pa(static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y())));
  const cv::Point pb(static_cast<int>(std::floor(b.x())), static_cast<int>(std::floor(b.y())));
  cv::LineIterator it(channel, pa, pb, 8);
  int dark = 0;
  for (int k = 0; k < it.count; ++k, ++it) dark += *reinterpret_cast<const float*>(*it) > threshold ? 0 : 1;
  return it.count > 0 && dark <= max_dark * it.count;
}

int Find(std::vector<int>& parent, int i) {
  while (parent[static_cast<std::size_t>(i)] != i) {
    parent[static_cast<std::size_t>(i)] =
        parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(i)])];
    i = parent[static_cast<std::size_t>(i)];
  }
  return i;
}

// Algebraic (Kasa) circle fit.
bool FitCircle(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d& centre, double& radius) {
  if (points.size() < 3) return false;
  Eigen::MatrixXd design(points.size(), 3);
  Eigen::VectorXd rhs(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    design.row(static_cast<long>(k)) << 2.0 * points[k].x(), 2.0 * points[k].y(), 1.0;
    rhs(static_cast<long>(k)) = points[k].squaredNorm();
  }
  const Eigen::Vector3d solution = design.colPivHouseholderQr().solve(rhs);
  centre = solution.head<2>();
  const double r2 = solution(2) + centre.squaredNorm();
  if (!(r2 > 0.0)) return false;
  radius = std::sqrt(r2);
  return true;
}

}  // namespace

void FuseHeadCircle(const std::vector<ProjectorGrid*>& grids) {
  std::vector<Eigen::Vector2d> head_points;
  double step = 1e9;
  for (const ProjectorGrid* grid : grids) {
    if (grid->head_component < 0) continue;
    for (const GridPoint& p : grid->points)
      if (p.component == grid->head_component) head_points.emplace_back(p.crossing.u_px, p.crossing.v_px);
    step = std::min(step, grid->min_step_px);
  }
  HeadCircle head;
  if (head_points.size() >= 6) {
    Eigen::Vector2d c0 = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& x : head_points) c0 += x / static_cast<double>(head_points.size());
    // The rim: a circle through the outermost head crossing of each of 36 sectors.
    constexpr int kSectors = 36;
    std::vector<Eigen::Vector2d> outermost(kSectors, c0);
    for (const Eigen::Vector2d& x : head_points) {
      const Eigen::Vector2d d = x - c0;
      const int sector =
          static_cast<int>((std::atan2(d.y(), d.x()) + M_PI) / (2 * M_PI) * kSectors) % kSectors;
      if (d.norm() > (outermost[static_cast<std::size_t>(sector)] - c0).norm())
        outermost[static_cast<std::size_t>(sector)] = x;
    }
    std::vector<Eigen::Vector2d> rim_points;
    for (const Eigen::Vector2d& x : outermost)
      if ((x - c0).norm() > 0.0) rim_points.push_back(x);
    Eigen::Vector2d centre = c0;
    double radius = 0.0;
    // A shadow inside the rim (sunk head) or a rejected stretch pulls sectors inwards: drop the
    // sectors well inside the circle and refit.
    bool fitted = FitCircle(rim_points, centre, radius);
    for (int round = 0; fitted && round < 3; ++round) {
      std::vector<Eigen::Vector2d> kept;
      for (const Eigen::Vector2d& x : rim_points)
        if ((x - centre).norm() - radius > -0.5 * step) kept.push_back(x);
      if (kept.size() == rim_points.size() || kept.size() < 8) break;
      rim_points = kept;
      fitted = FitCircle(rim_points, centre, radius);
    }
    if (fitted) {
      head.found = true;
      head.centre_u_px = centre.x();
      head.centre_v_px = centre.y();
      // The outermost detected crossings lie inside the rim by the cross pattern's reach (about
      // 0.4 of a step: its arms must fit on the head) and the gap to the next node.
      head.radius_px = radius + 0.6 * step;
    }
  }
  for (ProjectorGrid* grid : grids) {
    grid->head = head;
    grid->skin_count = 0;
    grid->rivet_count = 0;
    for (GridPoint& p : grid->points) {
      const Eigen::Vector2d x(p.crossing.u_px, p.crossing.v_px);
      const double r = head.found ? (x - Eigen::Vector2d(head.centre_u_px, head.centre_v_px)).norm() : 1e9;
      p.cls = PointClass::kUnknown;
      if (p.component == grid->skin_component && r > head.radius_px) {
        p.cls = PointClass::kSkin;
        ++grid->skin_count;
      } else if (head.found && (p.component == grid->head_component ||
                                (p.component != grid->skin_component && r < head.radius_px))) {
        // The head component is the head's, also where the circle through the outermost
        // sectors passes inside one of its crossings; smaller pieces join it inside the circle.
        p.cls = PointClass::kRivet;
        ++grid->rivet_count;
      }
    }
  }
}

std::string GridOptions::Check() const {
  if (!(link_tolerance_px > 0.0)) return "link tolerance must be > 0 px";
  if (!(max_dark_fraction >= 0.0 && max_dark_fraction < 1.0))
    return "maximum dark fraction must be within [0, 1)";
  if (!(across_tolerance_px > 0.0)) return "across-azimuth tolerance must be > 0 px";
  if (!(max_displacement_px > 0.0)) return "maximum displacement must be > 0 px";
  return {};
}

ProjectorGrid BuildGrid(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                        const std::vector<Crossing>& crossings, int width_px, int height_px,
                        const GridOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("grid options: " + problem);
  ProjectorGrid grid;
  const int n = static_cast<int>(crossings.size());
  grid.points.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    grid.points[static_cast<std::size_t>(i)].crossing = crossings[static_cast<std::size_t>(i)];
  const double phi = projector.phi_deg.value * kDegToRad;
  grid.azimuth = Eigen::Vector2d(std::cos(phi), std::sin(phi));
  const Eigen::Vector2d across(-grid.azimuth.y(), grid.azimuth.x());
  const Eigen::Vector2d step_a(projector.lattice_a_px[0], projector.lattice_a_px[1]);
  const Eigen::Vector2d step_b(projector.lattice_b_px[0], projector.lattice_b_px[1]);
  grid.min_step_px = std::min(step_a.norm(), step_b.norm());
  if (n == 0) return grid;

  // Links.
  const double phase = BayerPhasePx(projector.channel);
  const float threshold = static_cast<float>(projector.threshold);
  const SpatialIndex index(crossings, std::max(step_a.norm(), step_b.norm()));
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d x(crossings[static_cast<std::size_t>(i)].u_px,
                            crossings[static_cast<std::size_t>(i)].v_px);
    for (const Eigen::Vector2d& step : {step_a, step_b}) {  // +a and +b: each pair once
      const Eigen::Vector2d target = x + step;
      const int j = index.Nearest(target.x(), target.y(), options.link_tolerance_px);
      if (j < 0) continue;
      const Eigen::Vector2d y(crossings[static_cast<std::size_t>(j)].u_px,
                              crossings[static_cast<std::size_t>(j)].v_px);
      if (!PathIsBright(channel, threshold, x + Eigen::Vector2d(phase, phase),
                        y + Eigen::Vector2d(phase, phase), options.max_dark_fraction))
        continue;
      grid.points[static_cast<std::size_t>(i)].neighbours.push_back(j);
      grid.points[static_cast<std::size_t>(j)].neighbours.push_back(i);
      parent[static_cast<std::size_t>(Find(parent, i))] = Find(parent, j);
    }
  }
  std::unordered_map<int, int> sizes;
  for (int i = 0; i < n; ++i) {
    grid.points[static_cast<std::size_t>(i)].component = Find(parent, i);
    ++sizes[grid.points[static_cast<std::size_t>(i)].component];
  }
  // Skin: the largest component. Head: the largest other component whose centre is near the
  // frame centre.
  const int skin = std::max_element(sizes.begin(), sizes.end(), [](const auto& a, const auto& b) {
                     return a.second < b.second;
                   })->first;
  std::unordered_map<int, Eigen::Vector2d> centroid;  // sums first
  for (const GridPoint& p : grid.points) {
    const auto [it, inserted] = centroid.try_emplace(p.component, Eigen::Vector2d::Zero());
    it->second += Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px);
  }
  const Eigen::Vector2d frame_centre(0.5 * width_px, 0.5 * height_px);
  int head = -1;
  for (const auto& [component, size] : sizes) {
    if (component == skin || size < 6) continue;
    const Eigen::Vector2d c = centroid[component] / size;
    if ((c - frame_centre).norm() > options.centre_search_px) continue;
    if (head < 0 || size > sizes[head]) head = component;
  }
  grid.skin_component = skin;
  grid.head_component = head;
  FuseHeadCircle({&grid});

  // Candidate displacements along the azimuth: nodes O + i A + j B on the azimuth line.
  Eigen::Matrix2d lattice;
  lattice.col(0) = step_a;
  lattice.col(1) = step_b;
  const Eigen::Matrix2d k = lattice.inverse();
  const Eigen::Vector2d origin(projector.origin_px[0] - phase, projector.origin_px[1] - phase);
  const Eigen::Vector2d g = k * grid.azimuth;  // index change per pixel along the azimuth
  for (GridPoint& p : grid.points) {
    const Eigen::Vector2d x(p.crossing.u_px, p.crossing.v_px);
    const Eigen::Vector2d q = k * (x - origin);
    // Along the azimuth index a changes fastest: enumerate its integers in reach.
    const double reach = options.max_displacement_px * std::abs(g.x());
    for (long i = static_cast<long>(std::ceil(q.x() - reach));
         i <= static_cast<long>(std::floor(q.x() + reach)); ++i) {
      const double s = (q.x() - static_cast<double>(i)) / g.x();
      const double j = std::round(q.y() - s * g.y());
      const Eigen::Vector2d node = origin + lattice * Eigen::Vector2d(static_cast<double>(i), j);
      const Eigen::Vector2d d = x - node;
      if (std::abs(d.dot(across)) < options.across_tolerance_px)
        p.candidates_px.push_back(d.dot(grid.azimuth));
    }
  }
  return grid;
}

}  // namespace rivet::core
