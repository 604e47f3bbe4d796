#pragma once
// The value of rank k of a short list (what std::nth_element puts at index k), for the stages
// that take a percentile of each of thousands of small profiles: a line's profile in the
// refinement (its tenth percentile, k of 1 to 4 of 17 to 49), a rim arc's 80th percentile (the
// 3rd largest of 13). Keeping the k + 1 smallest (or the n - k largest) in one pass gives the
// same value as nth_element on a copy, at a fraction of its cost for these sizes: equal values
// are interchangeable, and no NaN is passed (the callers leave them out). Each value is passed
// down the kept ones by compare-exchanges (a min and a max each, no branch): an insertion's
// branches, taken in no pattern a predictor follows, cost twice as much (the rim's arcs: 2.25 ->
// 1.19 ms a frame). Other ranks take nth_element on a copy in `scratch`.
#include <algorithm>
#include <array>
#include <cstddef>
#include <functional>
#include <limits>
#include <span>
#include <vector>

namespace rivet::core {

namespace select_detail {

// The kept values' capacity: ranks this close to either end take the one-pass path.
inline constexpr std::size_t kMaxKept = 8;

// The (Keep - 1)-th value in the order `before` (the smallest first for std::less) of `values`
// (at least Keep of them), the Keep first in that order kept in order, in registers.
template <std::size_t Keep, typename T, typename Before>
T KeptRankOf(std::span<const T> values, Before before) {
  // Beyond every value in the order `before`: +inf for std::less, -inf for std::greater.
  const T beyond =
      before(T{0}, T{1}) ? std::numeric_limits<T>::infinity() : -std::numeric_limits<T>::infinity();
  std::array<T, Keep> kept;
  kept.fill(beyond);
  for (T value : values) {
    for (std::size_t j = 0; j < Keep; ++j) {
      // Each a comparison of its own, so that each is one min or max instruction (a shared one
      // made a compare and two blends, half as fast again).
      const T passed = before(kept[j], value) ? value : kept[j];
      kept[j] = before(value, kept[j]) ? value : kept[j];
      value = passed;
    }
  }
  return kept[Keep - 1];
}

template <typename T, typename Before, std::size_t... Keep>
T KeptRank(std::span<const T> values, std::size_t keep, Before before, std::index_sequence<Keep...>) {
  T result{};
  // The one instance for `keep` (1 to kMaxKept) runs.
  (void)((keep == Keep + 1 && ((result = KeptRankOf<Keep + 1>(values, before)), true)) || ...);
  return result;
}

}  // namespace select_detail

// The Keep-th largest of `values` (at least Keep of them): NthValue's value for rank size - Keep,
// for a caller whose rank is fixed, which can then inline it.
template <std::size_t Keep, typename T>
T KthLargest(std::span<const T> values) {
  return select_detail::KeptRankOf<Keep>(values, std::greater<T>());
}

// The value std::nth_element(values, k) would put at index k (0 <= k < values.size()), with
// `values` left as they are.
template <typename T>
T NthValue(std::span<const T> values, std::size_t k, std::vector<T>& scratch) {
  static_assert(std::numeric_limits<T>::has_infinity, "the one-pass ranks start from an infinity");
  constexpr auto kAllKept = std::make_index_sequence<select_detail::kMaxKept>();
  const std::size_t n = values.size();
  if (k < select_detail::kMaxKept) return select_detail::KeptRank(values, k + 1, std::less<T>(), kAllKept);
  if (n - k <= select_detail::kMaxKept)
    return select_detail::KeptRank(values, n - k, std::greater<T>(), kAllKept);
  scratch.assign(values.begin(), values.end());
  std::nth_element(scratch.begin(), scratch.begin() + static_cast<std::ptrdiff_t>(k), scratch.end());
  return scratch[k];
}

}  // namespace rivet::core
