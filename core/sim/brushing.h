#pragma once
// Brushed aluminium as a camera sees it: streaks of a few pixels' width running for hundreds of
// pixels (real sheet is brushed over millimetres: 0.5 to 1.4 mm long, tens of um wide).
//
// The field is a sum of many elongated streaks, each a segment along the brushing direction
// with a Gaussian cross-profile of the given full width at half maximum, a flat middle and
// cosine-tapered ends (one width long, so a streak fades rather than stops), a length drawn
// uniformly within +-50 % of the mean and a Gaussian amplitude of random sign. Their centres are
// uniform over the frame (and a streak's length beyond it), as many as make each point lie in
// `brushed_streak_coverage` streaks on average. The sum is then normalised to zero mean and unit
// standard deviation over the frame, so that `brushed_contrast` is the relative standard
// deviation of the albedo it modulates: albedo x (1 + contrast x field).
// Every draw is a hash of the scene's seed with its own salt: the same scene gives the same field
// on any machine and any number of threads.
#include <opencv2/core.hpp>

#include <cstdint>

#include "core/sim/scene.h"

namespace rivet::sim {

// The unit-variance streak field at photosite resolution: `rows` x `cols` samples `pitch_um`
// apart, sample (i, j) at ((j + 0.5) pitch, (i + 0.5) pitch). Needs
// look.brushed_streak_length_um > 0.
cv::Mat1f BrushStreakField(const Appearance& look, int rows, int cols, double pitch_um, std::uint64_t seed);

}  // namespace rivet::sim
