#include "core/util/select.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

namespace rivet::core {
namespace {

// NthValue and KthLargest give nth_element's value for every rank of every list from 1 to 60
// long, with many equal values (few distinct levels) and without, floats and doubles: both
// one-pass paths (ranks within 8 of either end) and the nth_element path for the others.
template <typename T>
void ExpectEveryRankAsNthElement(int levels, std::uint32_t seed) {
  std::mt19937 random(seed);
  std::uniform_int_distribution<int> level(0, levels - 1);
  std::vector<T> scratch;
  for (std::size_t n = 1; n <= 60; ++n) {
    std::vector<T> values(n);
    for (T& v : values) v = static_cast<T>(level(random)) * static_cast<T>(0.37) - static_cast<T>(3);
    const std::vector<T> unchanged = values;
    for (std::size_t k = 0; k < n; ++k) {
      std::vector<T> sorted = values;
      std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(k), sorted.end());
      ASSERT_EQ(NthValue<T>(values, k, scratch), sorted[k]) << "n " << n << ", k " << k;
    }
    if (n >= 3) {
      EXPECT_EQ(KthLargest<3>(std::span<const T>(values)), NthValue<T>(values, n - 3, scratch));
    }
    EXPECT_EQ(values, unchanged);
  }
}

TEST(Select, EveryRankOfEveryShortListIsNthElementsValue) {
  ExpectEveryRankAsNthElement<float>(1000000, 1);
  ExpectEveryRankAsNthElement<float>(4, 2);
  ExpectEveryRankAsNthElement<double>(1000000, 3);
  ExpectEveryRankAsNthElement<double>(3, 4);
}

}  // namespace
}  // namespace rivet::core
