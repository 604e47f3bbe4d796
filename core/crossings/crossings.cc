#include "core/crossings/crossings.h"

#include <Eigen/Dense>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <tuple>

#include "core/crossings/line_geometry.h"
#include "core/util/angles.h"
#include "core/util/error.h"
#include "core/util/select.h"

#if defined(__SSE__)
#include <xmmintrin.h>
#endif

// The refinement's profile loops are compiled twice on x86-64, for AVX2 and for the baseline, and
// the loader picks one for the machine: 8 floats a step where the CPU has it, same results.
#if defined(__x86_64__) && defined(__GNUC__)
#define RIVET_AVX2_CLONE __attribute__((target_clones("avx2", "default")))
#else
#define RIVET_AVX2_CLONE
#endif
// The refinement's stages, inlined into each clone of LineCentre so that they too are compiled
// for the CPU's vector width (a call from the AVX2 clone otherwise runs the baseline code).
#if defined(__GNUC__)
#define RIVET_INLINE_INTO_CLONES [[gnu::always_inline]] inline
#else
#define RIVET_INLINE_INTO_CLONES inline
#endif

namespace rivet::core {
namespace {

// floor() for the pixel indices of the refinement: one rounding instruction where the CPU has
// it (the AVX2 clone: SSE4.1's roundsd), GCC's inline sequence otherwise.
RIVET_INLINE_INTO_CLONES int FloorInt(double x) { return static_cast<int>(std::floor(x)); }

// One arm sample's profile, in index coordinates of the profile axis p and the cross axis q
// (pixel j's centre at j + 0.5): sample i lies at (p0 + fp + i, q0 + i * slope).
struct ArmSample {
  int p0 = 0;
  float fp = 0.0f;
  double q0 = 0.0;
  int first_row = 0, last_row = 0;  // the cross-axis rows of its first and last samples (floors)
};

// A run of one arm sample's profile: its samples [from, to) lie between the same two rows of the
// cross axis, `row` pointing at the arm's first pixel (p0) in the first of them.
struct ProfileRun {
  const float* row = nullptr;
  float fp = 0.0f;
  float fq_first = 0.0f;
  int from = 0, to = 0;
};

// Scratch space of the refinement, sized once per call and reused for every profile.
struct ProfileBuffers {
  std::vector<ArmSample> arms;
  std::vector<ProfileRun> runs;  // every arm sample's, in the arms' order
  std::vector<float> patch;      // transposed pixels, for a line whose profile runs down the columns
  std::vector<float> sum;        // the profile summed over the arm samples
  std::vector<float> sorted;     // a copy for its low percentile
};

// The runs of samples between the same two rows of the cross axis, arm sample by arm sample
// (one run unless a profile crosses a row boundary), into `runs`. Pixel (p, q) is at
// pixels[(q - q_origin) * q_stride + (p - p_origin)].
RIVET_INLINE_INTO_CLONES void CollectRuns(const std::vector<ArmSample>& arms, const float* pixels,
                                          std::ptrdiff_t q_stride, int p_origin, int q_origin, double slope,
                                          int count, std::vector<ProfileRun>& runs) {
  runs.clear();
  const double per_row = slope != 0.0 ? 1.0 / slope : 0.0;
  for (const ArmSample& arm : arms) {
    const float* first = pixels + (arm.p0 - p_origin);
    if (arm.first_row == arm.last_row) {  // nearly every arm: the profile stays between two rows
      runs.push_back({first + (arm.first_row - q_origin) * q_stride, arm.fp,
                      static_cast<float>(arm.q0 - arm.first_row), 0, count});
      continue;
    }
    for (int from = 0; from < count;) {
      const int row = FloorInt(arm.q0 + from * slope);
      int to = count;
      if (arm.last_row != row) {
        if (slope > 0.0) to = FloorInt((row + 1 - arm.q0) * per_row) + 1;
        if (slope < 0.0) to = FloorInt((row - arm.q0) * per_row) + 1;
        to = std::clamp(to, from + 1, count);
      }
      runs.push_back(
          {first + (row - q_origin) * q_stride, arm.fp, static_cast<float>(arm.q0 - row), from, to});
      from = to;
    }
  }
}

// Eight profile samples, as one vector: GCC's vector extension, which the AVX2 clone keeps in
// one register and the baseline in two.
using ProfileLanes = float __attribute__((vector_size(8 * sizeof(float))));
using LaneIndices = int __attribute__((vector_size(8 * sizeof(int))));
constexpr int kProfileLanes = 8;

// The mean over the arm samples of their profiles, sample i bilinear between a run's two rows
// (the fraction along the row is the same for every sample, the one across grows by `slope` a
// sample), into sum[0, count). Eight samples at a time, summed over every run in a register
// and stored once: each sample gets the same operations in the same order as one at a time
// (each arm's term added in the arms' order), so the same floats. A run covering only some of a
// block's samples adds zero to the others.
RIVET_INLINE_INTO_CLONES void MeanProfile(const std::vector<ProfileRun>& runs, std::ptrdiff_t row_stride,
                                          float slope, int count, float to_mean, float* sum) {
  const ProfileLanes lane_offsets = {0, 1, 2, 3, 4, 5, 6, 7};
  const LaneIndices lane_indices = {0, 1, 2, 3, 4, 5, 6, 7};
  for (int start = 0; start < count; start += kProfileLanes) {
    // The last block ends at the profile's end, its first samples done twice (the same values):
    // no read beyond the profile. A profile shorter than a block reads beyond it (the caller
    // copies it into a padded patch).
    const int block = count >= kProfileLanes ? std::min(start, count - kProfileLanes) : 0;
    const ProfileLanes index = lane_offsets + static_cast<float>(block);  // small integers: exact
    const LaneIndices index_int = lane_indices + block;
    ProfileLanes total = {};
    for (const ProfileRun& run : runs) {
      if (run.to <= block || run.from >= block + kProfileLanes) continue;
      const float* row = run.row + block;
      const float* next = row + row_stride;
      ProfileLanes r0, r1, n0, n1;  // unaligned loads (no function returns a vector: its ABI differs)
      std::memcpy(&r0, row, sizeof r0);
      std::memcpy(&r1, row + 1, sizeof r1);
      std::memcpy(&n0, next, sizeof n0);
      std::memcpy(&n1, next + 1, sizeof n1);
      const ProfileLanes h0 = r0 + run.fp * (r1 - r0);
      const ProfileLanes h1 = n0 + run.fp * (n1 - n0);
      const ProfileLanes fq = run.fq_first + index * slope;
      const ProfileLanes value = h0 + fq * (h1 - h0);
      if (run.from <= block && run.to >= block + kProfileLanes) {
        total += value;
      } else {
        total += (index_int >= run.from && index_int < run.to) ? value : ProfileLanes{};
      }
    }
    total *= to_mean;
    std::memcpy(sum + block, &total,
                sizeof(float) * static_cast<std::size_t>(std::min(kProfileLanes, count - block)));
  }
}

// Copies rows [v_from, v_to] x columns [u_from, u_to] of `image`: row v to
// out[(v - v_from) * out_stride], from column u_from on.
RIVET_INLINE_INTO_CLONES void CopyInto(const cv::Mat1f& image, int v_from, int v_to, int u_from, int u_to,
                                       float* out, std::ptrdiff_t out_stride) {
  for (int v = v_from; v <= v_to; ++v)
    std::memcpy(out + (v - v_from) * out_stride, image.ptr<float>(v) + u_from,
                sizeof(float) * static_cast<std::size_t>(u_to - u_from + 1));
}

// Copies rows [v_from, v_to] x columns [u_from, u_to] of `image` transposed: column u to
// out[(u - u_from) * out_stride], from row v_from on. In 4 x 4 blocks where SSE is there: one
// float a store otherwise, which was a fifth of a transposed profile's time.
RIVET_INLINE_INTO_CLONES void TransposeInto(const cv::Mat1f& image, int v_from, int v_to, int u_from,
                                            int u_to, float* out, std::ptrdiff_t out_stride) {
  int v = v_from;
#if defined(__SSE__)
  for (; v + 3 <= v_to; v += 4) {
    const float* r0 = image.ptr<float>(v);
    const float* r1 = image.ptr<float>(v + 1);
    const float* r2 = image.ptr<float>(v + 2);
    const float* r3 = image.ptr<float>(v + 3);
    int u = u_from;
    for (; u + 3 <= u_to; u += 4) {
      __m128 a = _mm_loadu_ps(r0 + u), b = _mm_loadu_ps(r1 + u), c = _mm_loadu_ps(r2 + u),
             d = _mm_loadu_ps(r3 + u);
      _MM_TRANSPOSE4_PS(a, b, c, d);
      float* o = out + (u - u_from) * out_stride + (v - v_from);
      _mm_storeu_ps(o, a);
      _mm_storeu_ps(o + out_stride, b);
      _mm_storeu_ps(o + 2 * out_stride, c);
      _mm_storeu_ps(o + 3 * out_stride, d);
    }
    for (; u <= u_to; ++u) {
      float* o = out + (u - u_from) * out_stride + (v - v_from);
      o[0] = r0[u];
      o[1] = r1[u];
      o[2] = r2[u];
      o[3] = r3[u];
    }
  }
#endif
  for (; v <= v_to; ++v) {
    const float* row = image.ptr<float>(v);
    for (int u = u_from; u <= u_to; ++u) out[(u - u_from) * out_stride + (v - v_from)] = row[u];
  }
}

// The midpoint (profile index) of the line's two edges around `centre_index`. Bare metal
// multiplies the pattern by its albedo: a streak inside a line weights one side of the
// centroid, but leaves the edges where they are, and each edge's own top level cancels the
// albedo there. False when an edge is not found where the line's width puts it. `half_width`
// is in profile samples; the options' distances are taken as samples too (a sample is
// about 1 / cos of the line's tilt from the image axis: 1.004 px at 5 deg).
RIVET_INLINE_INTO_CLONES bool EdgeMidpoint(const std::vector<float>& sum, double centre_index,
                                           double half_width, const RefineOptions& options, double low,
                                           double& midpoint) {
  const int count = static_cast<int>(sum.size());
  double edge[2] = {0.0, 0.0};
  for (const int side : {0, 1}) {
    const double s = side == 0 ? -1.0 : 1.0;
    const double expected = centre_index + s * half_width;
    // The top next to this edge: the mean over [top_from, top_to] inside it.
    const double a = expected - s * options.edge_top_to_px, b = expected - s * options.edge_top_from_px;
    const int top_first = std::max(0, static_cast<int>(std::ceil(std::min(a, b))));
    const int top_last = std::min(count - 1, static_cast<int>(std::floor(std::max(a, b))));
    if (top_last < top_first) return false;
    double top = 0.0;
    for (int i = top_first; i <= top_last; ++i) top += sum[static_cast<std::size_t>(i)];
    top /= (top_last - top_first + 1);
    if (top <= low) return false;
    const double threshold = low + options.edge_level_fraction * (top - low);
    // Walk outward from the top's outer end to the first sample below the threshold.
    int j = side == 0 ? top_first : top_last;
    const int step = side == 0 ? -1 : 1;
    if (sum[static_cast<std::size_t>(j)] < threshold) return false;
    while (j + step >= 0 && j + step < count && sum[static_cast<std::size_t>(j + step)] >= threshold)
      j += step;
    if (j + step < 0 || j + step >= count) return false;
    const double inside = sum[static_cast<std::size_t>(j)], outside = sum[static_cast<std::size_t>(j + step)];
    edge[side] = j + step * (inside - threshold) / (inside - outside);
    if (std::abs(edge[side] - expected) > options.max_edge_move_px) return false;
  }
  midpoint = 0.5 * (edge[0] + edge[1]);
  return true;
}

// The box of pixels the arm samples' profiles read: along the profile axis p, and along the
// cross axis q per side (the crossing's centre between the arms is not needed).
struct ArmBox {
  int p_low = 0, p_high = -1;
  int q_low[2] = {0, 0}, q_high[2] = {-1, -1};
};

// The arm samples of a line through `centre` along `along`, |t| in [arm_from, arm_to] on both
// sides, each a profile of 2 `samples` + 1 steps from p (axis `p_axis`) with `slope` q per step;
// into `arms`, and the box they read.
RIVET_INLINE_INTO_CLONES ArmBox CollectArms(const Eigen::Vector2d& centre, const Eigen::Vector2d& along,
                                            int p_axis, int samples, double slope, double arm_from,
                                            double arm_to, int p_size, int q_size,
                                            std::vector<ArmSample>& arms) {
  const int q_axis = 1 - p_axis;
  const int count = 2 * samples + 1;
  arms.clear();
  ArmBox box;
  box.p_low = p_size;
  box.q_low[0] = box.q_low[1] = q_size;
  for (double t = arm_from; t <= arm_to; t += 1.0) {
    for (const int side : {0, 1}) {
      const double signed_t = side == 0 ? -t : t;
      const double p_first = centre[p_axis] + signed_t * along[p_axis] - 0.5 - samples;
      const double q_first = centre[q_axis] + signed_t * along[q_axis] - 0.5 - samples * slope;
      const int p0 = FloorInt(p_first);
      const ArmSample arm{p0, static_cast<float>(p_first - p0), q_first, FloorInt(q_first),
                          FloorInt(q_first + (count - 1) * slope)};
      box.p_low = std::min(box.p_low, arm.p0);
      box.p_high = std::max(box.p_high, arm.p0 + count);
      box.q_low[side] = std::min(box.q_low[side], std::min(arm.first_row, arm.last_row));
      box.q_high[side] = std::max(box.q_high[side], std::max(arm.first_row, arm.last_row) + 1);
      arms.push_back(arm);
    }
  }
  return box;
}

// The line's centre, as a profile index, in the averaged profile `sum` (2 `samples` + 1 long): the
// centroid above its low level (the tenth percentile, NthValue with `sorted` its scratch), then with
// RefineOptions::line_centre kEdges the midpoint of its edges around it (EdgeMidpoint,
// `half_width` in samples). Also the profile's low level and top. False when neither is found.
RIVET_INLINE_INTO_CLONES bool ProfileCentre(const std::vector<float>& sum, int samples, double half_width,
                                            const RefineOptions& options, std::vector<float>& sorted,
                                            double& centre_index, double& low, double& high) {
  const int count = 2 * samples + 1;
  low = NthValue<float>(sum, static_cast<std::size_t>(count / 10), sorted);
  high = *std::max_element(sum.begin(), sum.end());
  double weight = 0.0, moment = 0.0;
  for (int i = 0; i < count; ++i) {
    const double w = std::max(0.0, static_cast<double>(sum[static_cast<std::size_t>(i)]) - low);
    weight += w;
    moment += w * (i - samples);
  }
  if (weight <= 0.0) return false;
  centre_index = samples + moment / weight;
  return options.line_centre != LineCentreEstimator::kEdges ||
         EdgeMidpoint(sum, centre_index, half_width, options, low, centre_index);
}

// Centre of the line of normal `normal` through `centre`, from its profile averaged along the
// arms (|t| in [arm_from, arm_to] along the line): the centroid of the profile above its low
// level, then with RefineOptions::line_centre kEdges the midpoint of the line's edges around it
// (EdgeMidpoint, `line_half_width` the calibrated width / 2).
// Returns the offset along the normal and the profile's contrast; false when the profile leaves
// the image or an edge is not where the line's width puts it.
//
// Each arm sample's profile runs parallel to the other family's lines (direction `other`), one
// pixel per step along the image axis p closer to the normal (u for a nearly vertical line, v
// for a horizontal one). Every sample of a profile then has the same fraction along p; and the
// other line's blurred edge, which the arms start just beyond, adds the same light to the whole
// profile rather than a ramp across it that would pull the centroid (a profile along the normal
// is off the other family by the lattice's shear, over a degree for beta = 2 deg). A step is
// `normal_step` along the normal. For a profile along v the pixels are first copied into a small
// transposed patch, so that the sampling always reads along rows.
RIVET_AVX2_CLONE bool LineCentre(const cv::Mat1f& image, const Eigen::Vector2d& centre,
                                 const Eigen::Vector2d& normal, const Eigen::Vector2d& other,
                                 double half_window, double arm_from, double arm_to, double line_half_width,
                                 const RefineOptions& options, ProfileBuffers& buffers, double& offset,
                                 double& contrast, double& level) {
  const Eigen::Vector2d along(-normal.y(), normal.x());
  const bool vertical = std::abs(normal.x()) >= std::abs(normal.y());
  const int p_axis = vertical ? 0 : 1, q_axis = 1 - p_axis;
  const double slope = other[q_axis] / other[p_axis];  // q per step of the profile
  const double normal_step = normal[p_axis] + normal[q_axis] * slope;
  const int p_size = vertical ? image.cols : image.rows, q_size = vertical ? image.rows : image.cols;
  const int samples = static_cast<int>(half_window / std::abs(normal_step));
  const int count = 2 * samples + 1;

  std::vector<ArmSample>& arms = buffers.arms;
  const ArmBox box =
      CollectArms(centre, along, p_axis, samples, slope, arm_from, arm_to, p_size, q_size, arms);
  const int p_low = box.p_low, p_high = box.p_high;
  const int(&q_low)[2] = box.q_low;
  const int(&q_high)[2] = box.q_high;
  const int q_min = std::min(q_low[0], q_low[1]), q_max = std::max(q_high[0], q_high[1]);
  if (arms.empty() || p_low < 0 || p_high >= p_size || q_min < 0 || q_max >= q_size) return false;

  // Pixel (p, q) at pixels[(q - q_origin) * q_stride + (p - p_origin)].
  const float* pixels = image.ptr<float>(0);
  std::ptrdiff_t q_stride = static_cast<std::ptrdiff_t>(image.step1());
  int p_origin = 0, q_origin = 0;
  if (!vertical || count < kProfileLanes) {
    const int width = p_high - p_low + 1;
    // Padded by a block: MeanProfile reads that far beyond a profile shorter than one.
    buffers.patch.resize(static_cast<std::size_t>(width) * (q_max - q_min + 1) + kProfileLanes);
    float* patch = buffers.patch.data();
    for (const int side : {0, 1}) {
      float* out = patch + (q_low[side] - q_min) * width;
      if (vertical) {
        CopyInto(image, q_low[side], q_high[side], p_low, p_high, out, width);
      } else {
        TransposeInto(image, p_low, p_high, q_low[side], q_high[side], out, width);
      }
    }
    pixels = patch;
    q_stride = width;
    p_origin = p_low;
    q_origin = q_min;
  }

  CollectRuns(arms, pixels, q_stride, p_origin, q_origin, slope, count, buffers.runs);
  std::vector<float>& sum = buffers.sum;
  sum.resize(static_cast<std::size_t>(count));
  MeanProfile(buffers.runs, q_stride, static_cast<float>(slope), count,
              1.0f / static_cast<float>(arms.size()), sum.data());
  double centre_index = 0.0, low = 0.0, high = 0.0;
  if (!ProfileCentre(sum, samples, line_half_width / std::abs(normal_step), options, buffers.sorted,
                     centre_index, low, high))
    return false;
  offset = (centre_index - samples) * normal_step;
  contrast = high - low;
  level = high;
  return true;
}

// Barycentres of the 8-connected components of a binary image given run by run in raster order
// (row by row, each row's runs of set pixels left to right), for sparse images: union-find over
// provisional labels, a label a run, with the runs of the current and the previous row only.
// Components come out in the raster order of their first pixel. Their sums are of integers,
// exact in doubles, so the barycentres do not depend on how the pixels were grouped.
class RunLabeller {
 public:
  void NextRow() {
    std::swap(previous_, current_);
    current_.clear();
    cursor_ = 0;
  }

  // The set pixels [from, to) of row v.
  void AddRun(int from, int to, int v) {
    // The previous row's runs that touch this one, diagonals included: those ending at from - 1
    // or later and starting at to or before. Runs ending earlier touch no later run either.
    while (cursor_ < previous_.size() && previous_[cursor_].to < from) ++cursor_;
    int label = 0;
    for (std::size_t k = cursor_; k < previous_.size() && previous_[k].from <= to; ++k) {
      const int root = Find(previous_[k].label);
      if (label == 0) {
        label = root;
      } else if (root != label) {
        // Keep the older (smaller) label as the root: it is the component's first pixel.
        parent_[static_cast<std::size_t>(std::max(root, label))] = std::min(root, label);
        label = std::min(root, label);
      }
    }
    if (label == 0) {
      label = static_cast<int>(parent_.size());
      parent_.push_back(label);
      sums_.push_back({0.0, 0.0, 0.0});
    }
    current_.push_back({from, to, label});
    const double count = to - from;
    Sums& sums = sums_[static_cast<std::size_t>(label)];
    sums.u += 0.5 * (from + to - 1) * count;  // an integer: from + to - 1 and count are not both odd
    sums.v += v * count;
    sums.n += count;
  }

  std::vector<Eigen::Vector2d> Centroids() {
    // Children have larger labels than their roots: fold them in from the end.
    for (std::size_t label = parent_.size(); label-- > 1;) {
      const std::size_t root = static_cast<std::size_t>(Find(static_cast<int>(label)));
      if (root == label) continue;
      sums_[root].u += sums_[label].u;
      sums_[root].v += sums_[label].v;
      sums_[root].n += sums_[label].n;
    }
    std::vector<Eigen::Vector2d> centroids;
    for (std::size_t label = 1; label < parent_.size(); ++label) {
      if (parent_[label] != static_cast<int>(label)) continue;
      centroids.emplace_back(sums_[label].u / sums_[label].n, sums_[label].v / sums_[label].n);
    }
    return centroids;
  }

 private:
  struct Run {
    int from, to, label;
  };
  struct Sums {
    double u, v, n;
  };
  int Find(int label) {
    while (parent_[static_cast<std::size_t>(label)] != label) {
      parent_[static_cast<std::size_t>(label)] =
          parent_[static_cast<std::size_t>(parent_[static_cast<std::size_t>(label)])];
      label = parent_[static_cast<std::size_t>(label)];
    }
    return label;
  }
  std::vector<Run> previous_, current_;
  std::size_t cursor_ = 0;      // the first of previous_ that may touch the next run
  std::vector<int> parent_{0};  // label 0: background
  std::vector<Sums> sums_{{0.0, 0.0, 0.0}};
};

// 1 where the 2 x 2 block's sum exceeds four times the local threshold, at half resolution.
RIVET_AVX2_CLONE void HalfResolutionRow(const float* __restrict r0, const float* __restrict r1,
                                        const float* __restrict limit, int cols,
                                        std::uint8_t* __restrict out) {
  for (int u = 0; u < cols; ++u)
    out[u] = (r0[2 * u] + r0[2 * u + 1]) + (r1[2 * u] + r1[2 * u + 1]) > limit[u] ? 1 : 0;
}

// The integral-image rows one half-resolution row's seed test reads (inclusive pixel bounds
// v0..v1 read rows v0 and v1 + 1): the vertical bar's top and bottom, the horizontal band's.
struct SeedRows {
  const int* bar_top;
  const int* bar_bottom;
  const int* band_top;
  const int* band_bottom;
};

// The seed cross's test for pixels u in [from, to) of one half-resolution row: matched[u] is 1
// where the pixel is bright and the cross (the vertical bar of half-width `half_a` and the
// horizontal bar of half-length `reach_u`, their overlap counted once) holds at least `needed`
// bright pixels. No branch per pixel, so the loop vectorises (8 pixels a step with AVX2): a
// test per pixel with a branch on the vertical bar first was as slow, the branch being taken
// for a third of the pixels (those on the vertical lines) in no pattern a predictor follows.
RIVET_AVX2_CLONE void MatchSeedCross(const std::uint8_t* __restrict bright, const SeedRows& rows, int half_a,
                                     int reach_u, int from, int to, int needed,
                                     std::uint8_t* __restrict matched) {
  const int* __restrict bar_top = rows.bar_top;
  const int* __restrict bar_bottom = rows.bar_bottom;
  const int* __restrict band_top = rows.band_top;
  const int* __restrict band_bottom = rows.band_bottom;
  for (int u = from; u < to; ++u) {
    const int left = u - half_a, right = u + half_a + 1;
    const int far_left = u - reach_u, far_right = u + reach_u + 1;
    const int vertical = bar_bottom[right] - bar_top[right] - bar_bottom[left] + bar_top[left];
    const int horizontal =
        band_bottom[far_right] - band_top[far_right] - band_bottom[far_left] + band_top[far_left];
    const int both = band_bottom[right] - band_top[right] - band_bottom[left] + band_top[left];
    matched[u] = static_cast<std::uint8_t>((bright[u] != 0) & (vertical + horizontal - both >= needed));
  }
}

// Calls `add(first, end)` for each run [first, end) of set flags in [from, to), in order. The
// flags are few (a small blob per crossing in a row of a thousand): eight are tested at once.
template <typename AddRun>
void ForEachRun(const std::uint8_t* flags, int from, int to, const AddRun& add_run) {
  int u = from;
  while (u < to) {
    std::uint64_t eight = 0;
    if (u + 8 <= to) std::memcpy(&eight, flags + u, sizeof eight);
    if (u + 8 <= to && eight == 0) {
      u += 8;
      continue;
    }
    if (!flags[u]) {
      ++u;
      continue;
    }
    const int first = u;
    while (u < to && flags[u]) ++u;
    add_run(first, u);
  }
}

// The limits of one block row's half-resolution pixels: 4 x the threshold of the block each lies
// in (column u in block u / `per_block`, the last block taking the rest). Two columns a block,
// the default's (LevelOptions::block_px 4), by a loop the compiler vectorises: a loop per block
// cost a third of the seeds' time, the block row changing every second row.
void BlockRowLimits(const float* thresholds, int block_cols, int per_block, std::vector<float>& limit) {
  const int cols = static_cast<int>(limit.size()), last = block_cols - 1;
  int u = 0;
  if (per_block == 2) {
    for (const int end = std::min(cols / 2, last); u < end; ++u)
      limit[2 * u] = limit[2 * u + 1] = 4.0f * thresholds[u];
    u *= 2;
  } else {
    for (int c = 0; c < last; ++c)
      for (const int end = std::min(cols, u + per_block); u < end; ++u) limit[u] = 4.0f * thresholds[c];
  }
  for (; u < cols; ++u) limit[u] = 4.0f * thresholds[std::min(u / per_block, last)];
}

cv::Mat1b HalfResolutionBinary(const cv::Mat1f& channel, const LocalLevels& levels) {
  cv::Mat1b binary(channel.rows / 2, channel.cols / 2);
  const int cols = binary.cols;
  std::vector<float> limit(static_cast<std::size_t>(cols));
  int limit_row = -1;
  for (int v = 0; v < binary.rows; ++v) {
    // The limits of this row's blocks, expanded to half-resolution columns once per block row.
    const int block_row = levels.uniform() ? 0 : std::min(2 * v / levels.block_px(), levels.block_rows() - 1);
    if (block_row != limit_row) {
      const float* thresholds = levels.ThresholdRow(block_row);
      if (levels.uniform()) {
        std::fill(limit.begin(), limit.end(), 4.0f * thresholds[0]);
      } else {
        BlockRowLimits(thresholds, levels.block_cols(), std::max(1, levels.block_px() / 2), limit);
      }
      limit_row = block_row;
    }
    HalfResolutionRow(channel.ptr<float>(2 * v), channel.ptr<float>(2 * v + 1), limit.data(), cols,
                      binary.ptr<std::uint8_t>(v));
  }
  return binary;
}

// The paper's cross pattern P as runs of set pixels per row: the binary correlation is then a
// sum of row-prefix differences, exact and independent of P's shape.
struct PatternRun {
  int dv, from, to;  // du in [from, to]
};

std::vector<PatternRun> PatternRuns(const CrossPattern& pattern) {
  const int hw = pattern.half_width_px, hh = pattern.half_height_px;
  std::vector<PatternRun> runs;
  for (int dv = -hh; dv <= hh; ++dv) {
    for (int du = -hw; du <= hw; ++du) {
      if (!pattern.at(du, dv)) continue;
      int end = du;
      while (end + 1 <= hw && pattern.at(end + 1, dv)) ++end;
      runs.push_back({dv, du, end});
      du = end;
    }
  }
  return runs;
}

// Row prefix sums of the binary image (the paper's I_b), and column prefix sums.
struct BinaryPrefixSums {
  cv::Mat1i row_sum, col_sum;
};

BinaryPrefixSums BinaryPrefixSumsOf(const cv::Mat1f& channel, float threshold) {
  const int rows = channel.rows, cols = channel.cols;
  BinaryPrefixSums sums{cv::Mat1i(rows, cols + 1, 0), cv::Mat1i(rows + 1, cols, 0)};
  for (int v = 0; v < rows; ++v) {
    const float* in = channel.ptr<float>(v);
    int* rs = sums.row_sum.ptr<int>(v);
    const int* above = sums.col_sum.ptr<int>(v);
    int* cs = sums.col_sum.ptr<int>(v + 1);
    for (int u = 0; u < cols; ++u) {
      const int bright = in[u] > threshold ? 1 : 0;
      rs[u + 1] = rs[u] + bright;
      cs[u] = above[u] + bright;
    }
  }
  return sums;
}

// P's centre row (as runs) and centre column (dv ranges at du = 0), Q within P: a pixel matching
// >= f of P misses at most (1 - f) |P| pixels, so at most that many of Q, a necessary condition
// that is cheap to test first.
struct CentreCross {
  std::vector<PatternRun> row;
  std::vector<std::pair<int, int>> col;
  int size = 0;  // |Q|
};

CentreCross CentreCrossOf(const CrossPattern& pattern, const std::vector<PatternRun>& runs) {
  const int hh = pattern.half_height_px;
  CentreCross q;
  for (const PatternRun& run : runs)
    if (run.dv == 0) q.row.push_back(run);
  for (int dv = -hh; dv <= hh; ++dv) {
    if (!pattern.at(0, dv)) continue;
    int end = dv;
    while (end + 1 <= hh && pattern.at(0, end + 1)) ++end;
    q.col.emplace_back(dv, end);
    dv = end;
  }
  for (const PatternRun& run : q.row) q.size += run.to - run.from + 1;
  for (const auto& [from, to] : q.col) q.size += to - from + 1;
  return q;
}

// The pixels where at least `match_fraction` of P is bright (255), and in `match` the fraction
// matched there.
cv::Mat1b MatchCrossPattern(const BinaryPrefixSums& sums, const CrossPattern& pattern, double match_fraction,
                            cv::Mat1f& match) {
  const std::vector<PatternRun> runs = PatternRuns(pattern);
  const CentreCross centre = CentreCrossOf(pattern, runs);
  const int ones = pattern.ones();
  const int hw = pattern.half_width_px, hh = pattern.half_height_px;
  const int rows = sums.row_sum.rows, cols = sums.col_sum.cols;
  const double allowed_misses = (1.0 - match_fraction) * ones + 1e-9;
  const int needed = static_cast<int>(std::ceil(match_fraction * ones - 1e-9));
  match = cv::Mat1f(rows, cols, 0.0f);
  cv::Mat1b matched(rows, cols, static_cast<std::uint8_t>(0));
  for (int v = hh; v < rows - hh; ++v) {
    const int* rs = sums.row_sum.ptr<int>(v);
    for (int u = hw; u < cols - hw; ++u) {
      int q = 0;
      for (const PatternRun& run : centre.row) q += rs[u + run.to + 1] - rs[u + run.from];
      for (const auto& [from, to] : centre.col) q += sums.col_sum(v + to + 1, u) - sums.col_sum(v + from, u);
      if (centre.size - q > allowed_misses) continue;
      int count = 0;
      for (const PatternRun& run : runs) {
        const int* r = sums.row_sum.ptr<int>(v + run.dv);
        count += r[u + run.to + 1] - r[u + run.from];
      }
      if (count >= needed) {
        match(v, u) = static_cast<float>(count) / ones;
        matched(v, u) = 255;
      }
    }
  }
  return matched;
}

// One crossing per 8-connected component of `matched` of at least `min_component_px`: its
// barycentre (the Bayer phase removed), with the best match fraction inside it as its strength.
std::vector<Crossing> ComponentCrossings(const cv::Mat1b& matched, const cv::Mat1f& match, double phase,
                                         int min_component_px) {
  cv::Mat labels, stats, centroids;
  const int count = cv::connectedComponentsWithStats(matched, labels, stats, centroids, 8, CV_32S);
  std::vector<Crossing> crossings;
  crossings.reserve(static_cast<std::size_t>(count));
  for (int label = 1; label < count; ++label) {
    if (stats.at<int>(label, cv::CC_STAT_AREA) < min_component_px) continue;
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
  if (!(edge_top_from_px >= 0.0 && edge_top_to_px >= edge_top_from_px + 1.0))
    return "an edge's top must span at least 1 px, from >= 0 px inside it";
  if (!(edge_level_fraction > 0.0 && edge_level_fraction < 1.0))
    return "edge level fraction must be within (0, 1)";
  if (!(max_edge_move_px > 0.0)) return "maximum edge move must be > 0";
  return {};
}

double BayerPhasePx(int channel) {
  // R at the top-left photosite of the 2 x 2 block (centre 0.25 px before the colour pixel's
  // centre... so features appear 0.25 px later), B at the bottom-right, G averaged.
  return channel == 0 ? 0.25 : channel == 2 ? -0.25 : 0.0;
}

std::vector<Crossing> DetectCrossingsPaper(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                           const PaperDetectorOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("paper detector: " + problem);
  const CrossPattern& pattern = projector.cross_pattern;
  if (pattern.ones() == 0)
    throw InvalidInputError("calibration's cross pattern of " + projector.name + " is empty");
  const BinaryPrefixSums sums = BinaryPrefixSumsOf(channel, static_cast<float>(projector.threshold));
  cv::Mat1f match;
  const cv::Mat1b matched = MatchCrossPattern(sums, pattern, options.match_fraction, match);
  return ComponentCrossings(matched, match, BayerPhasePx(projector.channel), options.min_component_px);
}

std::vector<Crossing> DetectCrossingSeeds(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                          const PaperDetectorOptions& options) {
  return DetectCrossingSeeds(channel, projector, LocalLevels::Uniform(projector.threshold), options);
}

std::vector<Crossing> DetectCrossingSeeds(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                          const LocalLevels& levels, const PaperDetectorOptions& options) {
  const LineGeometry geometry(projector);
  // Family a must run (nearly) vertically, family b horizontally: the seed cross's bars are
  // axis-aligned and a third of a line wide, so a line tilted further runs out of them along
  // their length. The device's lattices lie within |beta| <= 5 deg of the axes (DEVICE.md: phi
  // near 0 / 180); 15 deg keeps a margin for an assembly off by a few degrees, and a lattice
  // beyond it still gets crossings, from the paper's detector, which takes any orientation.
  constexpr double kMaxSeedLineTiltDeg = 15.0;
  const double min_cos = std::cos(core::RadiansFromDegrees(kMaxSeedLineTiltDeg));
  if (std::abs(geometry.normal_a.x()) < min_cos || std::abs(geometry.normal_b.y()) < min_cos) {
    return DetectCrossingsPaper(channel, projector, options);
  }
  // At half resolution (each pixel the mean of 2 x 2): seeds only need to be within a pixel or
  // two, and a quarter of the pixels cost a quarter of the time.
  constexpr int kScale = 2;
  // The cross: a vertical bar inside line a, a horizontal bar inside line b, each reaching 0.4
  // of the other family's period; bar half-widths a third of the line widths (safe for the
  // tilt of a few degrees over the bar's length).
  const int half_a =
      std::max(1, static_cast<int>(geometry.width_a / kScale / 6.0 + 0.5));  // across line a (u)
  const int half_b =
      std::max(1, static_cast<int>(geometry.width_b / kScale / 6.0 + 0.5));             // across line b (v)
  const int reach_v = std::max(2, static_cast<int>(0.4 * geometry.period_b / kScale));  // along line a
  const int reach_u = std::max(2, static_cast<int>(0.4 * geometry.period_a / kScale));  // along line b
  // Binarised at half resolution in one pass (2 x 2 sum against 4 x the local threshold: the
  // mean's test without a float image in between).
  const cv::Mat1b binary = HalfResolutionBinary(channel, levels);
  cv::Mat1i integral;
  cv::integral(binary, integral, CV_32S);
  const int area_vertical = (2 * half_a + 1) * (2 * reach_v + 1);
  const int area_horizontal = (2 * reach_u + 1) * (2 * half_b + 1);
  const int area_both = (2 * half_a + 1) * (2 * half_b + 1);
  const int total = area_vertical + area_horizontal - area_both;
  const int needed = static_cast<int>(std::ceil(options.match_fraction * total - 1e-9));
  const int margin_u = std::max(half_a, reach_u), margin_v = std::max(half_b, reach_v);
  const int cols = binary.cols, rows = binary.rows;
  // The matched pixels are few (a small blob per crossing): they are labelled as the scan finds
  // them, without a mask image and a full-image component pass.
  RunLabeller labeller;
  std::vector<std::uint8_t> matched(static_cast<std::size_t>(cols), 0);
  for (int v = margin_v; v < rows - margin_v; ++v) {
    const SeedRows seed_rows{integral.ptr<int>(v - reach_v), integral.ptr<int>(v + reach_v + 1),
                             integral.ptr<int>(v - half_b), integral.ptr<int>(v + half_b + 1)};
    labeller.NextRow();
    MatchSeedCross(binary.ptr<std::uint8_t>(v), seed_rows, half_a, reach_u, margin_u, cols - margin_u, needed,
                   matched.data());
    ForEachRun(matched.data(), margin_u, cols - margin_u,
               [&labeller, v](int first, int end) { labeller.AddRun(first, end, v); });
  }
  const double phase = BayerPhasePx(projector.channel);
  std::vector<Crossing> seeds;
  for (const Eigen::Vector2d& centroid : labeller.Centroids()) {
    // Half-resolution pixel i spans full-resolution [2i, 2i + 2).
    seeds.push_back({kScale * (centroid.x() + 0.5) - phase, kScale * (centroid.y() + 0.5) - phase, 1.0});
  }
  return seeds;
}

std::vector<Crossing> RefineCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                      const std::vector<Crossing>& seeds, const RefineOptions& options) {
  return RefineCrossings(channel, projector, seeds, LocalLevels::Uniform(projector.threshold), options);
}

std::vector<Crossing> RefineCrossings(const cv::Mat1f& channel, const ProjectorCalibration& projector,
                                      const std::vector<Crossing>& seeds, const LocalLevels& levels,
                                      const RefineOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("refinement: " + problem);
  const LineGeometry geometry(projector);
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
  // Each family's line direction: the other family's profiles run along it.
  const Eigen::Vector2d along_a(-geometry.normal_a.y(), geometry.normal_a.x());
  const Eigen::Vector2d along_b(-geometry.normal_b.y(), geometry.normal_b.x());
  std::vector<Crossing> refined;
  refined.reserve(seeds.size());
  ProfileBuffers buffers;
  for (const Crossing& seed : seeds) {
    const Eigen::Vector2d start(seed.u_px + phase, seed.v_px + phase);
    Eigen::Vector2d x = start;
    bool ok = true;
    double contrast_a = 0.0, contrast_b = 0.0, level_a = 0.0, level_b = 0.0;
    for (int iteration = 0; iteration < 2 && ok; ++iteration) {
      double offset_a = 0.0, offset_b = 0.0;
      ok = LineCentre(channel, x, geometry.normal_a, along_b, window_a, arm_a_from, arm_a_to,
                      0.5 * geometry.width_a, options, buffers, offset_a, contrast_a, level_a) &&
           LineCentre(channel, x, geometry.normal_b, along_a, window_b, arm_b_from, arm_b_to,
                      0.5 * geometry.width_b, options, buffers, offset_b, contrast_b, level_b);
      if (ok) x += inverse * Eigen::Vector2d(offset_a, offset_b);
    }
    if (!ok || (x - start).norm() > options.max_shift_px) continue;
    // Contrast relative to the lit level where the crossing is, not the calibration flat's.
    const double lit_level = levels.LitAt(static_cast<int>(x.x()), static_cast<int>(x.y()));
    const double contrast = std::min(contrast_a, contrast_b) / lit_level;
    if (contrast < options.min_line_contrast) continue;
    refined.push_back({x.x() - phase, x.y() - phase, contrast, std::min(level_a, level_b)});
  }
  return refined;
}

std::string SaturationOptions::Check() const {
  if (!(clip_margin >= 0.0 && clip_margin < 0.5)) return "clip margin must be within [0, 0.5)";
  if (!(max_clipped_fraction > 0.0 && max_clipped_fraction <= 1.0))
    return "maximum clipped fraction must be within (0, 1]";
  return {};
}

int RemoveSaturatedCrossings(const cv::Mat1f& source, const ProjectorCalibration& projector,
                             const SaturationOptions& options, std::vector<Crossing>& crossings) {
  if (const std::string problem = options.Check(); !problem.empty())
    throw InvalidInputError("saturation: " + problem);
  // Each line's two edges (its half-maximum level, half a width from its centre), sampled on
  // the arms just beyond the other line: 8 points per family.
  const LineGeometry geometry(projector);
  std::vector<Eigen::Vector2d> edges;
  for (const auto& [normal, width, other_width] :
       {std::tuple{geometry.normal_a, geometry.width_a, geometry.width_b},
        std::tuple{geometry.normal_b, geometry.width_b, geometry.width_a}}) {
    const Eigen::Vector2d along(-normal.y(), normal.x());
    for (const double t : {0.5 * other_width + 2.0, 0.5 * other_width + 4.0})
      for (const double side : {-1.0, 1.0})
        for (const double edge : {-0.5 * width, 0.5 * width})
          edges.push_back(side * t * along + edge * normal);
  }
  const float clip = static_cast<float>(1.0 - options.clip_margin);
  const double phase = BayerPhasePx(projector.channel);
  const auto saturated = [&](const Crossing& c) {
    int clipped = 0, total = 0;
    for (const Eigen::Vector2d& offset : edges) {
      const int u = static_cast<int>(std::floor(c.u_px + phase + offset.x()));
      const int v = static_cast<int>(std::floor(c.v_px + phase + offset.y()));
      if (u < 0 || v < 0 || u >= source.cols || v >= source.rows) continue;
      clipped += source(v, u) >= clip ? 1 : 0;
      ++total;
    }
    return total > 0 && clipped > options.max_clipped_fraction * total;
  };
  const auto end = std::remove_if(crossings.begin(), crossings.end(), saturated);
  const int removed = static_cast<int>(crossings.end() - end);
  crossings.erase(end, crossings.end());
  return removed;
}

}  // namespace rivet::core
