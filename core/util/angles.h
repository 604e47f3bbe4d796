#pragma once
// Angles: the one conversion from degrees (the unit of every angle in the calibration, the
// options and the scenes) to radians (the unit of <cmath>), on std::numbers::pi rather than
// std::numbers::pi (POSIX, not C++) or local copies of the digits.
#include <numbers>

namespace rivet::core {

constexpr double RadiansFromDegrees(double degrees) { return degrees * std::numbers::pi / 180.0; }
constexpr double DegreesFromRadians(double radians) { return radians * 180.0 / std::numbers::pi; }

}  // namespace rivet::core
