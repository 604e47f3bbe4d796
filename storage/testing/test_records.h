#pragma once
// Records for the storage tests and benchmark: a calibration the strict reader accepts, and
// measurements with every field set to a distinct value, so that a field stored in the wrong
// column or not at all shows up in a round trip.
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "storage/repository.h"

namespace rivet::storage::testing {

core::Calibration MakeCalibration(const std::string& device_id, double pixel_pitch_um = 7.5);

// Who stores and activates the tests' calibrations (Repository::AddCalibration's actor).
inline constexpr const char* kTestActor = "cn:storage-test";

// A deterministic fake frame and its SHA-256; different `frame` numbers give different bytes.
std::vector<std::uint8_t> MakeFrame(int frame, std::size_t size_bytes = 4096);

// A measurement of `frame` by `device_id` at calibration `calibration_version`, every field set
// from `rng` (its acquisition too), with `point_count` points.
MeasurementRecord MakeMeasurement(std::mt19937_64& rng, const std::string& result_id,
                                  const std::string& device_id, int calibration_version, int frame,
                                  int point_count);

}  // namespace rivet::storage::testing
