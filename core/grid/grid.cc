#include "core/grid/grid.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "core/util/angles.h"
#include "core/util/circle_fit.h"
#include "core/util/error.h"
#include "core/util/robust_fit.h"

namespace rivet::core {
namespace {

// Uniform-grid acceleration structure over the crossings (the paper's), cell = one lattice step:
// the cells of the crossings' bounding box in one array, each cell's crossings contiguous and in
// their order (a stable counting sort), so a query reads nine short runs of coordinates. A hash
// map of per-cell vectors cost a lookup and a scattered Crossing per candidate: a third of the
// links' time. The answer is the same: the same cells in the same order, the same candidates in
// each, the same distances.
class SpatialIndex {
 public:
  SpatialIndex(const std::vector<Crossing>& crossings, double cell) : cell_(cell) {
    const int n = static_cast<int>(crossings.size());
    if (n == 0) return;
    std::vector<std::pair<long, long>> keys;
    keys.reserve(static_cast<std::size_t>(n));
    for (const Crossing& c : crossings) keys.push_back(CellOf(c.u_px, c.v_px));
    long min_cu = keys[0].first, max_cu = keys[0].first, min_cv = keys[0].second, max_cv = keys[0].second;
    for (const auto& [cu, cv] : keys) {
      min_cu = std::min(min_cu, cu);
      max_cu = std::max(max_cu, cu);
      min_cv = std::min(min_cv, cv);
      max_cv = std::max(max_cv, cv);
    }
    min_cu_ = min_cu;
    min_cv_ = min_cv;
    cols_ = max_cu - min_cu + 1;
    rows_ = max_cv - min_cv + 1;
    start_.assign(static_cast<std::size_t>(cols_ * rows_ + 1), 0);
    for (const auto& key : keys) ++start_[CellIndex(key.first, key.second) + 1];
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    std::vector<int> next(start_.begin(), start_.end() - 1);
    entries_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const Crossing& c = crossings[static_cast<std::size_t>(i)];
      const auto& key = keys[static_cast<std::size_t>(i)];
      entries_[static_cast<std::size_t>(next[CellIndex(key.first, key.second)]++)] = {c.u_px, c.v_px, i};
    }
  }
  // Nearest crossing to (u, v) within `radius`, or -1.
  int Nearest(double u, double v, double radius) const {
    int best = -1;
    double best_d2 = radius * radius;
    if (entries_.empty()) return best;
    const auto [cu, cv] = CellOf(u, v);
    for (long du = -1; du <= 1; ++du) {
      for (long dv = -1; dv <= 1; ++dv) {
        const long column = cu + du - min_cu_, row = cv + dv - min_cv_;
        if (column < 0 || column >= cols_ || row < 0 || row >= rows_) continue;
        const std::size_t cell = CellIndex(cu + du, cv + dv);
        for (int e = start_[cell]; e < start_[cell + 1]; ++e) {
          const Entry& entry = entries_[static_cast<std::size_t>(e)];
          const double d2 = (entry.u_px - u) * (entry.u_px - u) + (entry.v_px - v) * (entry.v_px - v);
          if (d2 < best_d2) {
            best_d2 = d2;
            best = entry.index;
          }
        }
      }
    }
    return best;
  }

 private:
  struct Entry {
    double u_px, v_px;
    int index;  // into the crossings
  };
  std::pair<long, long> CellOf(double u, double v) const {
    return {static_cast<long>(std::floor(u / cell_)), static_cast<long>(std::floor(v / cell_))};
  }
  // Row-major in the bounding box; (cu, cv) must be inside it.
  std::size_t CellIndex(long cu, long cv) const {
    return static_cast<std::size_t>((cv - min_cv_) * cols_ + (cu - min_cu_));
  }
  double cell_;
  long min_cu_ = 0, min_cv_ = 0, cols_ = 0, rows_ = 0;
  std::vector<int> start_;  // cell c's entries are [start_[c], start_[c + 1])
  std::vector<Entry> entries_;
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

// The default method's rule: the same count of dark steps, but each step of the path is the mean
// across the line's middle (`half_band_px` each side, along the path's normal), not one pixel.
// On bare metal the light a line returns is modulated by the sheet, not by the pattern: brushing
// streaks a few pixels wide and speckle darken single pixels of a line far below its level
// (contrast 0.35 puts a sixth of them below 0.75 of it), glints brighten others. The mean across
// the line averages the streaks that cross it; the countersink ring, a cast shadow or a line
// moved sideways by a height step darken the whole band.
bool PathBandIsBright(const cv::Mat1f& channel, float threshold, const Eigen::Vector2d& a,
                      const Eigen::Vector2d& b, int half_band_px, double max_dark) {
  const Eigen::Vector2d d = b - a;
  const double length = d.norm();
  if (!(length > 0.0)) return false;
  // The band's samples as whole-pixel offsets from each step's pixel, and the path's box with
  // them checked once: the rule runs on every candidate link of both grids.
  const double nu = -d.y() / length, nv = d.x() / length;
  const int half = half_band_px;
  int offsets[21];
  int reach_u = 0, reach_v = 0;
  const int stride = static_cast<int>(channel.step1());
  for (int m = -half; m <= half; ++m) {
    const int du = static_cast<int>(std::lround(m * nu)), dv = static_cast<int>(std::lround(m * nv));
    offsets[m + half] = dv * stride + du;
    reach_u = std::max(reach_u, std::abs(du));
    reach_v = std::max(reach_v, std::abs(dv));
  }
  const int u_low = static_cast<int>(std::floor(std::min(a.x(), b.x()))) - reach_u,
            u_high = static_cast<int>(std::floor(std::max(a.x(), b.x()))) + reach_u;
  const int v_low = static_cast<int>(std::floor(std::min(a.y(), b.y()))) - reach_v,
            v_high = static_cast<int>(std::floor(std::max(a.y(), b.y()))) + reach_v;
  if (u_low < 0 || v_low < 0 || u_high >= channel.cols || v_high >= channel.rows) return false;
  const int steps = static_cast<int>(std::ceil(std::max(std::abs(d.x()), std::abs(d.y())))) + 1;
  const int allowed = static_cast<int>(max_dark * steps);
  const float sum_threshold = threshold * static_cast<float>(2 * half + 1);
  const float* pixels = channel.ptr<float>(0);
  const double step_u = d.x() / (steps - 1), step_v = d.y() / (steps - 1);
  const auto centre = [&](int k) {
    const int u = static_cast<int>(a.x() + k * step_u), v = static_cast<int>(a.y() + k * step_v);  // >= 0
    return pixels + static_cast<std::ptrdiff_t>(v) * stride + u;
  };
  // Steps in blocks of kLanes, each block's sums side by side: one step's sum is a chain of
  // dependent additions, and the blocks let the processor run several chains at once. Each sum
  // adds its samples in the same order as one at a time, so the counts, and the rule's answer,
  // are the same bits.
  constexpr int kLanes = 4;
  int dark = 0, k = 0;
  for (; k + kLanes <= steps; k += kLanes) {
    std::array<const float*, kLanes> centres;
    std::array<float, kLanes> sums{};
    for (int l = 0; l < kLanes; ++l) centres[static_cast<std::size_t>(l)] = centre(k + l);
    for (int m = 0; m <= 2 * half; ++m) {
      for (int l = 0; l < kLanes; ++l)
        sums[static_cast<std::size_t>(l)] += centres[static_cast<std::size_t>(l)][offsets[m]];
    }
    for (const float sum : sums) dark += sum <= sum_threshold ? 1 : 0;
    if (dark > allowed) return false;
  }
  for (; k < steps; ++k) {
    const float* c = centre(k);
    float sum = 0.0f;
    for (int m = 0; m <= 2 * half; ++m) sum += c[offsets[m]];
    if (sum <= sum_threshold && ++dark > allowed) return false;
  }
  return true;
}

// Breadth first over the links from `seed` among the points `member` accepts, each link one
// step along A or B (the calibrated shape, `to_indices` its inverse): every reached point gets
// the indices of its node relative to the seed's. Returns the reached points, the seed first.
std::vector<int> WalkLinks(const ProjectorGrid& grid, int seed, const Eigen::Matrix2d& to_indices,
                           const std::function<bool(const GridPoint&)>& member,
                           std::vector<Eigen::Vector2i>& indices) {
  indices.assign(grid.points.size(), Eigen::Vector2i::Zero());
  std::vector<bool> visited(grid.points.size(), false);
  std::vector<int> reached;
  std::queue<int> queue;
  visited[static_cast<std::size_t>(seed)] = true;
  queue.push(seed);
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop();
    reached.push_back(i);
    const GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    for (const int j : p.neighbours) {
      const GridPoint& q = grid.points[static_cast<std::size_t>(j)];
      if (visited[static_cast<std::size_t>(j)] || !member(q)) continue;
      const Eigen::Vector2d step =
          to_indices * Eigen::Vector2d(q.crossing.u_px - p.crossing.u_px, q.crossing.v_px - p.crossing.v_px);
      visited[static_cast<std::size_t>(j)] = true;
      indices[static_cast<std::size_t>(j)] =
          indices[static_cast<std::size_t>(i)] +
          Eigen::Vector2i(static_cast<int>(std::lround(step.x())), static_cast<int>(std::lround(step.y())));
      queue.push(j);
    }
  }
  return reached;
}

// The point `member` accepts with at least `min_links` links nearest `target`, or -1.
int NearestWellLinked(const ProjectorGrid& grid, const Eigen::Vector2d& target, std::size_t min_links,
                      const std::function<bool(const GridPoint&)>& member) {
  int seed = -1;
  double seed_distance = 1e18;
  for (int i = 0; i < static_cast<int>(grid.points.size()); ++i) {
    const GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    if (!member(p) || p.neighbours.size() < min_links) continue;
    const double d = (Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px) - target).norm();
    if (d < seed_distance) {
      seed_distance = d;
      seed = i;
    }
  }
  return seed;
}

// The lattice walk of the skin: from its best-linked crossing nearest the head, so every
// reached skin crossing gets the indices of its node. Returns the reached crossings.
std::vector<int> IndexSkin(ProjectorGrid& grid, const Eigen::Matrix2d& to_indices) {
  const Eigen::Vector2d target = grid.head.found
                                     ? Eigen::Vector2d(grid.head.centre_u_px, grid.head.centre_v_px)
                                     : Eigen::Vector2d(0.0, 0.0);
  const auto skin = [](const GridPoint& p) { return p.cls == PointClass::kSkin; };
  const int seed = NearestWellLinked(grid, target, 4, skin);
  if (seed < 0) return {};
  std::vector<Eigen::Vector2i> indices;
  const std::vector<int> reached = WalkLinks(grid, seed, to_indices, skin, indices);
  for (const int i : reached) {
    GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    p.indexed = true;
    p.index_a = indices[static_cast<std::size_t>(i)].x();
    p.index_b = indices[static_cast<std::size_t>(i)].y();
  }
  return reached;
}

// Candidate displacements along the azimuth of every point: nodes O + i A + j B of the frame's
// lattice on the azimuth line through it, within `across_tolerance_px` across.
void ListCandidates(ProjectorGrid& grid, const GridOptions& options) {
  const FrameLattice& l = grid.lattice;
  const Eigen::Vector2d across(-grid.azimuth.y(), grid.azimuth.x());
  Eigen::Matrix2d lattice;
  lattice.col(0) = l.step_a;
  lattice.col(1) = l.step_b;
  const Eigen::Matrix2d k = lattice.inverse();
  const Eigen::Vector2d g = k * grid.azimuth;  // index change per pixel along the azimuth
  for (GridPoint& p : grid.points) {
    p.candidates_px.clear();
    const Eigen::Vector2d x(p.crossing.u_px, p.crossing.v_px);
    const Eigen::Vector2d q = k * (x - l.origin);
    // Along the azimuth index a changes fastest: enumerate its integers in reach.
    const double reach = options.max_displacement_px * std::abs(g.x());
    for (long i = static_cast<long>(std::ceil(q.x() - reach));
         i <= static_cast<long>(std::floor(q.x() + reach)); ++i) {
      const double s = (q.x() - static_cast<double>(i)) / g.x();
      const double j = std::round(q.y() - s * g.y());
      const Eigen::Vector2d node = l.origin + lattice * Eigen::Vector2d(static_cast<double>(i), j);
      const Eigen::Vector2d d = x - node;
      if (std::abs(d.dot(across)) < options.across_tolerance_px)
        p.candidates_px.push_back(d.dot(grid.azimuth));
    }
  }
}

// No height moves a crossing across the azimuth, on the head as on the skin. A crossing that the
// countersink ring or a shadow cuts (at the head's rim where the rim runs along the azimuth,
// the line along the rim loses an edge) is displaced across by up to a pixel, while the
// candidate test per point allows `across_tolerance_px`: its own node then falls outside and a
// node a period or two along the azimuth may fall inside, a height off by whole wraps that the
// next such crossing along the rim confirms. The links see it: walked from an inner crossing,
// every crossing of a component off the skin gets its node relative to the walk's start, and
// its position across the azimuth from that node is the component's common one, whatever the
// heights. A crossing farther from the component's median than the across tolerance is not on
// its node: its candidates are removed (it gets no height). Returns how many were removed.
int RemoveMislocatedCandidates(ProjectorGrid& grid, const GridOptions& options) {
  const FrameLattice& l = grid.lattice;
  Eigen::Matrix2d lattice;
  lattice.col(0) = l.step_a;
  lattice.col(1) = l.step_b;
  const Eigen::Matrix2d to_indices = lattice.inverse();
  const Eigen::Vector2d across(-grid.azimuth.y(), grid.azimuth.x());
  std::unordered_map<int, std::vector<int>> components;  // off the skin, by component
  for (int i = 0; i < static_cast<int>(grid.points.size()); ++i)
    if (grid.points[static_cast<std::size_t>(i)].component != grid.skin_component)
      components[grid.points[static_cast<std::size_t>(i)].component].push_back(i);
  int removed = 0;
  for (const auto& [component_id, members] : components) {
    // A copy, not the binding: clang 14 (the fuzz preset) cannot capture a structured binding.
    const int component = component_id;
    if (static_cast<int>(members.size()) < options.min_walk_points) continue;
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (const int i : members) {
      const Crossing& c = grid.points[static_cast<std::size_t>(i)].crossing;
      centroid += Eigen::Vector2d(c.u_px, c.v_px) / static_cast<double>(members.size());
    }
    const auto in_component = [component](const GridPoint& p) { return p.component == component; };
    int seed = NearestWellLinked(grid, centroid, 4, in_component);
    if (seed < 0) seed = NearestWellLinked(grid, centroid, 1, in_component);
    if (seed < 0) continue;
    std::vector<Eigen::Vector2i> indices;
    const std::vector<int> reached = WalkLinks(grid, seed, to_indices, in_component, indices);
    std::vector<double> offset(grid.points.size(), 0.0);
    std::vector<double> sorted;
    for (const int i : reached) {
      const GridPoint& p = grid.points[static_cast<std::size_t>(i)];
      const Eigen::Vector2d relative_node = lattice * indices[static_cast<std::size_t>(i)].cast<double>();
      offset[static_cast<std::size_t>(i)] =
          (Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px) - relative_node).dot(across);
      sorted.push_back(offset[static_cast<std::size_t>(i)]);
    }
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    for (const int i : reached) {
      GridPoint& p = grid.points[static_cast<std::size_t>(i)];
      if (std::abs(offset[static_cast<std::size_t>(i)] - median) <= options.across_tolerance_px) continue;
      removed += p.candidates_px.empty() ? 0 : 1;
      p.candidates_px.clear();
      p.mislocated = true;
    }
  }
  return removed;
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

void FuseHeadCircle(const std::vector<ProjectorGrid*>& grids, const std::vector<RimChannel>& channels,
                    const RimOptions& rim) {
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
    // The rim: a circle through the outermost head crossing of each sector.
    const int sectors = rim.crossing_sectors;
    std::vector<Eigen::Vector2d> outermost(static_cast<std::size_t>(sectors), c0);
    for (const Eigen::Vector2d& x : head_points) {
      const Eigen::Vector2d d = x - c0;
      const int sector =
          static_cast<int>((std::atan2(d.y(), d.x()) + std::numbers::pi) / (2 * std::numbers::pi) * sectors) %
          sectors;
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
      head.centre_covariance_px2 =
          CircleCentreCovariance(rim_points, {}, centre, radius).value_or(Eigen::Matrix2d::Zero());
      RefineHeadCircleFromRim(channels, step, rim, head);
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
  if (!(link_threshold_fraction > 0.0 && link_threshold_fraction < 1.0))
    return "link threshold fraction must be within (0, 1)";
  if (link_band_half_width_px < 0 || link_band_half_width_px > 10)
    return "link band half width must be within [0, 10] px";
  if (!(link_band_threshold_fraction > 0.0 && link_band_threshold_fraction < 1.0))
    return "link band threshold fraction must be within (0, 1)";
  if (!(across_tolerance_px > 0.0)) return "across-azimuth tolerance must be > 0 px";
  if (!(across_tolerance_sigmas >= 0.0 && across_tolerance_sigmas <= 10.0))
    return "across-azimuth tolerance in skin sigmas must be within [0, 10]";
  if (!(max_displacement_px > 0.0)) return "maximum displacement must be > 0 px";
  if (!(max_head_radius_px > 0.0)) return "maximum head radius must be > 0 px";
  if (min_lattice_points < 3) return "minimum lattice points must be at least 3";
  if (!(max_lattice_correction >= 0.0 && max_lattice_correction < 0.2))
    return "maximum lattice correction must be within [0, 0.2)";
  if (lattice_fit_passes < 1) return "lattice fit passes must be at least 1";
  if (min_walk_points < 2) return "minimum walk points must be at least 2";
  return rim.Check();
}

// The calibration flat's lattice, in crossing coordinates (the channel's Bayer phase removed).
static FrameLattice CalibratedLattice(const ProjectorCalibration& projector) {
  FrameLattice lattice;
  lattice.step_a = Eigen::Vector2d(projector.lattice_a_px[0], projector.lattice_a_px[1]);
  lattice.step_b = Eigen::Vector2d(projector.lattice_b_px[0], projector.lattice_b_px[1]);
  lattice.origin = Eigen::Vector2d(projector.origin_px[0], projector.origin_px[1]) -
                   Eigen::Vector2d::Constant(BayerPhasePx(projector.channel));
  return lattice;
}

FrameLattice FitFrameLattice(ProjectorGrid& grid, const ProjectorCalibration& projector,
                             const GridOptions& options) {
  FrameLattice lattice = CalibratedLattice(projector);
  const Eigen::Vector2d calibrated_origin = lattice.origin;
  Eigen::Matrix2d shape;
  shape.col(0) = lattice.step_a;
  shape.col(1) = lattice.step_b;
  const Eigen::Matrix2d to_indices = shape.inverse();
  const std::vector<int> reached = IndexSkin(grid, to_indices);
  if (static_cast<int>(reached.size()) < options.min_lattice_points) {
    lattice.problem = "too few linked skin crossings to fit the frame's lattice (" +
                      std::to_string(reached.size()) + ", need " +
                      std::to_string(options.min_lattice_points) + ")";
    return lattice;
  }
  // Across the azimuth: c . n = O_n + i A_n + j B_n, whatever the heights.
  const Eigen::Vector2d across(-grid.azimuth.y(), grid.azimuth.x());
  const long m = static_cast<long>(reached.size());
  Eigen::MatrixXd design(m, 3);
  Eigen::VectorXd observed(m);
  for (long k = 0; k < m; ++k) {
    const GridPoint& p = grid.points[static_cast<std::size_t>(reached[static_cast<std::size_t>(k)])];
    design.row(k) << 1.0, p.index_a, p.index_b;
    observed(k) = Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px).dot(across);
  }
  const RobustFit fit = FitTukey(design, observed, options.lattice_fit_passes, 1e-3);
  const double correction_a = fit.solution(1) - lattice.step_a.dot(across);
  const double correction_b = fit.solution(2) - lattice.step_b.dot(across);
  const double relative = std::max(std::abs(correction_a) / lattice.step_a.norm(),
                                   std::abs(correction_b) / lattice.step_b.norm());
  if (relative > options.max_lattice_correction) {
    char text[200];
    std::snprintf(text, sizeof(text),
                  "the %s pattern's lattice differs from the calibration's by %.2f %% across the azimuth "
                  "(at most %.2f %%): recalibrate the device",
                  projector.name.c_str(), 100.0 * relative, 100.0 * options.max_lattice_correction);
    lattice.problem = text;
    return lattice;
  }
  lattice.step_a += correction_a * across;
  lattice.step_b += correction_b * across;
  // The origin: the seed's node, across as fitted; along the azimuth (where a drift is the
  // stand-off's) where the calibration's nearest node to the seed lies.
  const GridPoint& seed = grid.points[static_cast<std::size_t>(reached.front())];
  const Eigen::Vector2d seed_x(seed.crossing.u_px, seed.crossing.v_px);
  const Eigen::Vector2d nearest = to_indices * (seed_x - calibrated_origin);
  const Eigen::Vector2d calibrated_node =
      calibrated_origin + shape * Eigen::Vector2d(std::round(nearest.x()), std::round(nearest.y()));
  lattice.origin = calibrated_node.dot(grid.azimuth) * grid.azimuth + fit.solution(0) * across;
  lattice.fitted = true;
  lattice.points = static_cast<int>(reached.size());
  lattice.sigma_across_px = fit.sigma;
  // The drift indicator: the offset to the frame lattice's node nearest the calibrated origin.
  Eigen::Matrix2d frame_shape;
  frame_shape.col(0) = lattice.step_a;
  frame_shape.col(1) = lattice.step_b;
  const Eigen::Vector2d delta = lattice.origin - calibrated_origin;
  const Eigen::Vector2d q = frame_shape.inverse() * delta;
  double best = 1e18;
  for (const double i : {std::floor(q.x()), std::ceil(q.x())}) {
    for (const double j : {std::floor(q.y()), std::ceil(q.y())}) {
      const Eigen::Vector2d r = delta - frame_shape * Eigen::Vector2d(i, j);
      if (r.norm() < best) {
        best = r.norm();
        lattice.offset_across_px = r.dot(across);
      }
    }
  }
  // Each indexed skin crossing's displacement along the azimuth from its node.
  for (const int i : reached) {
    GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    const Eigen::Vector2d node = lattice.origin + frame_shape * Eigen::Vector2d(p.index_a, p.index_b);
    p.displacement_px = (Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px) - node).dot(grid.azimuth);
  }
  return lattice;
}

namespace {

// Links every crossing to its +a and +b neighbours where the Bresenham rule finds the path
// between them bright (grid.points' neighbours); returns the union-find parents of the linked
// components. `lattice` is the calibrated one (crossing coordinates).
std::vector<int> LinkCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                               const std::vector<Crossing>& crossings, const FrameLattice& lattice,
                               const GridOptions& options, ProjectorGrid& grid) {
  const int n = static_cast<int>(crossings.size());
  const Eigen::Vector2d step_a = lattice.step_a, step_b = lattice.step_b;
  const double calibrated_lit = projector.threshold / options.link_threshold_fraction;
  const auto LitLevel = [calibrated_lit](const Crossing& c) {
    return c.level > 0.0 ? c.level : calibrated_lit;
  };
  const double phase = BayerPhasePx(projector.channel);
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
      const Crossing &from = crossings[static_cast<std::size_t>(i)],
                     &to = crossings[static_cast<std::size_t>(j)];
      const double level = std::min(LitLevel(from), LitLevel(to));
      const Eigen::Vector2d pa = x + Eigen::Vector2d(phase, phase), pb = y + Eigen::Vector2d(phase, phase);
      // Refined crossings carry their level: the default method's band rule; the paper's, its own.
      const bool bright =
          from.level > 0.0 && to.level > 0.0 && options.link_band_half_width_px > 0
              ? PathBandIsBright(channel, static_cast<float>(options.link_band_threshold_fraction * level),
                                 pa, pb, options.link_band_half_width_px, options.max_dark_fraction)
              : PathIsBright(channel, static_cast<float>(options.link_threshold_fraction * level), pa, pb,
                             options.max_dark_fraction);
      if (!bright) continue;
      grid.points[static_cast<std::size_t>(i)].neighbours.push_back(j);
      grid.points[static_cast<std::size_t>(j)].neighbours.push_back(i);
      parent[static_cast<std::size_t>(Find(parent, i))] = Find(parent, j);
    }
  }
  return parent;
}

// Per component (a component is named by its root, an index into the points): size, centroid,
// and reach (its farthest point from the centroid).
struct Components {
  std::vector<int> sizes;
  std::vector<Eigen::Vector2d> centroid;
  std::vector<double> reach;

  // Skin: the largest component.
  int Skin() const { return static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin()); }

  // Head: the largest other component near the frame centre that is no larger than a head; -1
  // where there is none.
  int Head(int skin, int width_px, int height_px, const GridOptions& options) const {
    const int n = static_cast<int>(sizes.size());
    const Eigen::Vector2d frame_centre(0.5 * width_px, 0.5 * height_px);
    int head = -1;
    for (int c = 0; c < n; ++c) {
      const int size = sizes[static_cast<std::size_t>(c)];
      if (c == skin || size < 6) continue;
      if ((centroid[static_cast<std::size_t>(c)] - frame_centre).norm() > options.centre_search_px ||
          reach[static_cast<std::size_t>(c)] > options.max_head_radius_px)
        continue;
      if (head < 0 || size > sizes[static_cast<std::size_t>(head)]) head = c;
    }
    return head;
  }
};

// Sets every point's component (its root in `parent`) and measures the components.
Components ComponentsOf(std::vector<int>& parent, ProjectorGrid& grid) {
  const int n = static_cast<int>(grid.points.size());
  Components components;
  std::vector<int>& sizes = components.sizes;
  std::vector<Eigen::Vector2d>& centroid = components.centroid;
  sizes.assign(static_cast<std::size_t>(n), 0);
  centroid.assign(static_cast<std::size_t>(n), Eigen::Vector2d::Zero());
  for (int i = 0; i < n; ++i) {
    GridPoint& p = grid.points[static_cast<std::size_t>(i)];
    p.component = Find(parent, i);
    ++sizes[static_cast<std::size_t>(p.component)];
    centroid[static_cast<std::size_t>(p.component)] += Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px);
  }
  for (int c = 0; c < n; ++c)
    if (sizes[static_cast<std::size_t>(c)] > 0)
      centroid[static_cast<std::size_t>(c)] /= sizes[static_cast<std::size_t>(c)];
  std::vector<double>& reach = components.reach;
  reach.assign(static_cast<std::size_t>(n), 0.0);
  for (const GridPoint& p : grid.points) {
    const std::size_t c = static_cast<std::size_t>(p.component);
    reach[c] = std::max(reach[c], (Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px) - centroid[c]).norm());
  }
  return components;
}

}  // namespace

ProjectorGrid BuildGrid(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                        const std::vector<Crossing>& crossings, int width_px, int height_px,
                        const GridOptions& options, const LensDistortion& lens) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("grid options: " + problem);
  ProjectorGrid grid;
  const int n = static_cast<int>(crossings.size());
  grid.points.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    grid.points[static_cast<std::size_t>(i)].crossing = crossings[static_cast<std::size_t>(i)];
  const double phi = core::RadiansFromDegrees(projector.phi_deg.value);
  grid.azimuth = Eigen::Vector2d(std::cos(phi), std::sin(phi));
  grid.lattice = CalibratedLattice(projector);  // until the frame's is fitted
  grid.min_step_px = std::min(grid.lattice.step_a.norm(), grid.lattice.step_b.norm());
  if (n == 0) return grid;

  std::vector<int> parent = LinkCrossings(channel, projector, crossings, grid.lattice, options, grid);
  // The links read the image where the lens shows the crossings; from here on, where a
  // distortion-free lens would (the calibration's lattices and pitch are of that image).
  if (!lens.identity()) {
    for (GridPoint& p : grid.points) {
      const Eigen::Vector2d ideal = lens.Ideal(Eigen::Vector2d(p.crossing.u_px, p.crossing.v_px));
      p.crossing.u_px = ideal.x();
      p.crossing.v_px = ideal.y();
    }
  }
  const Components components = ComponentsOf(parent, grid);
  grid.skin_component = components.Skin();
  grid.head_component = components.Head(grid.skin_component, width_px, height_px, options);
  FuseHeadCircle({&grid}, {}, options.rim);  // no channels: the crossings' circle alone

  grid.lattice = FitFrameLattice(grid, projector, options);
  GridOptions candidates = options;
  if (grid.lattice.fitted)
    candidates.across_tolerance_px =
        std::max(options.across_tolerance_px, options.across_tolerance_sigmas * grid.lattice.sigma_across_px);
  ListCandidates(grid, candidates);
  grid.mislocated_count = RemoveMislocatedCandidates(grid, candidates);
  return grid;
}

}  // namespace rivet::core
