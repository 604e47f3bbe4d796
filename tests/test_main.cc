// The main of every test binary: fixes the random seeds, so that a test that draws random
// numbers draws the same ones on every run (change them with --gtest_random_seed=N).
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cstdlib>

#include "tests/test_util.h"

namespace {

class FixedSeeds : public ::testing::EmptyTestEventListener {
  void OnTestStart(const ::testing::TestInfo& /*test*/) override {
    const std::uint32_t seed = rivet::testing::TestSeed();
    std::srand(seed);
    cv::theRNG().state = seed;
    cv::setNumThreads(1);  // tests are run two at a time on a 2-core machine
  }
};

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new FixedSeeds);
  return RUN_ALL_TESTS();
}
