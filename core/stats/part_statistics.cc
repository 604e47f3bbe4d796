#include "core/stats/part_statistics.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

namespace rivet::core {

bool HasHeight(const MeasurementSummary& m) {
  return !(m.verdict == core::Verdict::kInconclusive && m.rivet_point_count == 0);
}

bool IsLater(const MeasurementSummary& a, const MeasurementSummary& b) {
  return std::tie(a.created_at_us, a.result_id) > std::tie(b.created_at_us, b.result_id);
}

namespace {

void Count(VerdictCounts& counts, core::Verdict verdict) {
  switch (verdict) {
    case core::Verdict::kPass: ++counts.pass; break;
    case core::Verdict::kFail: ++counts.fail; break;
    case core::Verdict::kInconclusive: ++counts.inconclusive; break;
  }
}

// Type 7 of Hyndman & Fan on sorted values: h = (n - 1) p, interpolated between the order
// statistics either side of h.
double Percentile(const std::vector<double>& sorted, double p) {
  const double h = static_cast<double>(sorted.size() - 1) * p;
  const auto low = static_cast<std::size_t>(std::floor(h));
  const std::size_t high = std::min(low + 1, sorted.size() - 1);
  return sorted[low] + (h - static_cast<double>(low)) * (sorted[high] - sorted[low]);
}

HeightSummary Summarise(std::vector<double> heights) {
  HeightSummary summary;
  summary.count = static_cast<int>(heights.size());
  if (heights.empty()) return summary;
  std::sort(heights.begin(), heights.end());
  const double n = static_cast<double>(heights.size());
  double sum = 0.0;
  for (const double h : heights) sum += h;
  summary.mean_um = sum / n;
  if (heights.size() >= 2) {
    double squares = 0.0;  // about the mean, not sum x^2 - n m^2: no cancellation
    for (const double h : heights) squares += (h - summary.mean_um) * (h - summary.mean_um);
    summary.stddev_um = std::sqrt(squares / (n - 1.0));
  }
  summary.min_um = heights.front();
  summary.max_um = heights.back();
  summary.p05_um = Percentile(heights, 0.05);
  summary.p50_um = Percentile(heights, 0.50);
  summary.p95_um = Percentile(heights, 0.95);
  return summary;
}

// Bins of equal width over [-1.5 T, +1.5 T]; each bin holds [lower edge, upper edge) but the
// last, which also holds +1.5 T (as NumPy's histogram).
Histogram MakeHistogram(const std::vector<double>& heights, double tolerance_um, int bins) {
  Histogram histogram;
  if (!(tolerance_um > 0.0)) return histogram;  // no band, nothing to bin against
  const double low = -1.5 * tolerance_um;
  const double width = 3.0 * tolerance_um / bins;
  for (int i = 0; i <= bins; ++i) histogram.edges_um.push_back(i == bins ? -low : low + i * width);
  histogram.counts.assign(static_cast<std::size_t>(bins), 0);
  for (const double h : heights) {
    if (h < low) {
      ++histogram.underflow;
    } else if (h > -low) {
      ++histogram.overflow;
    } else {
      // The division picks the bin; the edges, which are what the caller sees, settle rounding.
      auto bin = std::clamp(static_cast<int>(std::floor((h - low) / width)), 0, bins - 1);
      while (bin > 0 && h < histogram.edges_um[static_cast<std::size_t>(bin)]) --bin;
      while (bin < bins - 1 && h >= histogram.edges_um[static_cast<std::size_t>(bin) + 1]) ++bin;
      ++histogram.counts[static_cast<std::size_t>(bin)];
    }
  }
  return histogram;
}

// Measurement counts and mean heights grouped by `key`, ordered by `order`.
template <typename Order>
std::vector<Breakdown> BreakDown(const std::vector<MeasurementSummary>& measurements,
                                 std::string (*key)(const MeasurementSummary&), Order order) {
  struct Group {
    const MeasurementSummary* first;
    VerdictCounts counts;
    std::vector<double> heights;
    int degraded = 0;
  };
  std::map<std::string, Group> groups;
  for (const MeasurementSummary& m : measurements) {
    Group& group = groups.try_emplace(key(m), Group{&m, {}, {}, 0}).first->second;
    Count(group.counts, m.verdict);
    if (core::IsDegraded(m.grids)) ++group.degraded;
    if (HasHeight(m)) group.heights.push_back(m.mean_height_um);
  }
  std::vector<std::pair<const Group*, Breakdown>> rows;
  rows.reserve(groups.size());
  for (auto& [name, group] : groups) {
    rows.push_back({&group, Breakdown{name, group.counts, Summarise(group.heights), group.degraded, {}}});
  }
  std::sort(rows.begin(), rows.end(),
            [&](const auto& a, const auto& b) { return order(*a.first->first, *b.first->first); });
  std::vector<Breakdown> breakdowns;
  breakdowns.reserve(rows.size());
  for (auto& row : rows) breakdowns.push_back(std::move(row.second));
  return breakdowns;
}

SpecificationLimits Band(double tolerance_um) { return {-tolerance_um, tolerance_um}; }

// Mean heights of the measurements with one, oldest first: the production order.
std::vector<double> HeightsInOrder(std::vector<const MeasurementSummary*> measurements) {
  std::stable_sort(measurements.begin(), measurements.end(),
                   [](const MeasurementSummary* a, const MeasurementSummary* b) { return IsLater(*b, *a); });
  std::vector<double> heights;
  for (const MeasurementSummary* m : measurements) {
    if (HasHeight(*m)) heights.push_back(m->mean_height_um);
  }
  return heights;
}

// The part: each aircraft's current rivets a subgroup, aircraft in the order their first rivet
// was measured.
Capability PartCapability(const std::vector<MeasurementSummary>& rivets, double tolerance_um,
                          const CapabilityOptions& options) {
  std::map<std::string, std::vector<const MeasurementSummary*>> by_serial;
  for (const MeasurementSummary& m : rivets) by_serial[m.aircraft_serial].push_back(&m);
  std::vector<std::pair<const MeasurementSummary*, std::vector<double>>> subgroups;  // (first, heights)
  for (auto& [serial, members] : by_serial) {
    const auto first = std::min_element(members.begin(), members.end(),
                                        [](const auto* a, const auto* b) { return IsLater(*b, *a); });
    subgroups.push_back({*first, HeightsInOrder(members)});
  }
  std::stable_sort(subgroups.begin(), subgroups.end(),
                   [](const auto& a, const auto& b) { return IsLater(*b.first, *a.first); });
  std::vector<std::vector<double>> heights;
  for (auto& subgroup : subgroups) heights.push_back(std::move(subgroup.second));
  return AnalyseCapabilityInSubgroups(heights, Band(tolerance_um), options);
}

// Each rivet id on two or more aircraft: its current result per aircraft, in order.
std::vector<PositionCapability> PositionCapabilities(const std::vector<MeasurementSummary>& rivets,
                                                     double tolerance_um, const CapabilityOptions& options) {
  std::map<std::string, std::vector<const MeasurementSummary*>> by_rivet;
  for (const MeasurementSummary& m : rivets) by_rivet[m.rivet_id].push_back(&m);
  std::vector<PositionCapability> positions;
  for (const auto& [rivet_id, members] : by_rivet) {
    if (members.size() < 2) continue;
    positions.push_back({rivet_id, AnalyseCapability(HeightsInOrder(members), Band(tolerance_um), options)});
  }
  return positions;
}

void AddDeviceCapabilities(std::vector<Breakdown>& devices,
                           const std::vector<MeasurementSummary>& measurements, double tolerance_um,
                           const CapabilityOptions& options) {
  for (Breakdown& device : devices) {
    std::vector<const MeasurementSummary*> members;
    for (const MeasurementSummary& m : measurements) {
      if (m.device_id == device.key) members.push_back(&m);
    }
    device.capability = AnalyseCapability(HeightsInOrder(members), Band(tolerance_um), options);
  }
}

std::string CalibrationKey(const MeasurementSummary& m) {
  return m.device_id + " v" + std::to_string(m.calibration_version);
}
std::string DeviceKey(const MeasurementSummary& m) { return m.device_id; }

}  // namespace

std::string PartStatisticsOptions::Check() const {
  if (!std::isfinite(tolerance_um)) return "tolerance_um must be finite";
  if (histogram_bins < 1 || histogram_bins > kMaxHistogramBins) {
    return "histogram_bins " + std::to_string(histogram_bins) + " must be within 1.." +
           std::to_string(kMaxHistogramBins);
  }
  if (worst_count < 0 || worst_count > kMaxWorstCount) {
    return "worst_count " + std::to_string(worst_count) + " must be within 0.." +
           std::to_string(kMaxWorstCount);
  }
  return capability.Check();
}

PartStatistics ComputePartStatistics(const std::string& part_number,
                                     const std::vector<MeasurementSummary>& measurements,
                                     const PartStatisticsOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw std::invalid_argument("part statistics options: " + problem);
  }
  PartStatistics stats;
  stats.part_number = part_number;

  // Each rivet's current status: its latest measurement.
  std::map<std::pair<std::string, std::string>, const MeasurementSummary*> latest;
  const MeasurementSummary* newest = nullptr;
  for (const MeasurementSummary& m : measurements) {
    Count(stats.all, m.verdict);
    if (core::IsDegraded(m.grids)) ++stats.degraded_measurements;
    const MeasurementSummary*& current = latest[{m.aircraft_serial, m.rivet_id}];
    if (current == nullptr || IsLater(m, *current)) current = &m;
    if (newest == nullptr || IsLater(m, *newest)) newest = &m;
  }
  stats.tolerance_um = options.tolerance_um > 0.0 ? options.tolerance_um
                       : newest != nullptr        ? newest->tolerance_um
                                                  : 0.0;

  std::vector<double> heights;
  double points = 0.0, out_of_tolerance_points = 0.0;
  for (const auto& [rivet, m] : latest) {  // the map orders rivets by serial, then rivet id
    stats.rivets.push_back(*m);
    Count(stats.current, m->verdict);
    if (core::IsDegraded(m->grids)) ++stats.degraded_rivets;
    if (HasHeight(*m)) heights.push_back(m->mean_height_um);
    points += m->rivet_point_count;
    out_of_tolerance_points += m->out_of_tolerance_pct / 100.0 * m->rivet_point_count;
  }
  stats.rivets_measured = static_cast<int>(stats.rivets.size());
  stats.out_of_tolerance_points_pct = points > 0.0 ? 100.0 * out_of_tolerance_points / points : 0.0;

  stats.mean_height = Summarise(heights);
  const double t = stats.tolerance_um;
  stats.capability = PartCapability(stats.rivets, t, options.capability);
  stats.by_rivet_position = PositionCapabilities(stats.rivets, t, options.capability);
  stats.histogram = MakeHistogram(heights, t, options.histogram_bins);

  // Worst first by |max height|; rivets without a head have no height and are not ranked.
  for (const MeasurementSummary& m : stats.rivets) {
    if (HasHeight(m)) stats.worst.push_back(m);
  }
  std::stable_sort(stats.worst.begin(), stats.worst.end(),
                   [](const auto& a, const auto& b) { return a.max_abs_height_um > b.max_abs_height_um; });
  if (stats.worst.size() > static_cast<std::size_t>(options.worst_count)) {
    stats.worst.resize(static_cast<std::size_t>(options.worst_count));
  }

  stats.by_calibration = BreakDown(measurements, CalibrationKey, [](const auto& a, const auto& b) {
    return std::tie(a.device_id, a.calibration_version) < std::tie(b.device_id, b.calibration_version);
  });
  stats.by_device = BreakDown(measurements, DeviceKey,
                              [](const auto& a, const auto& b) { return a.device_id < b.device_id; });
  AddDeviceCapabilities(stats.by_device, measurements, t, options.capability);
  return stats;
}

}  // namespace rivet::core
