#pragma once
// The compact encoding of a measurement's points: one BLOB a measurement instead of a row a
// point, so that storing ~300 points costs one write, not 300.
//
// Encoding 1 (measurement_points.encoding = 1): the points one after the other, 21 bytes each,
// little-endian whatever the host:
//   offset  0  float32  u_px
//   offset  4  float32  v_px
//   offset  8  float32  theoretical_u_px
//   offset 12  float32  theoretical_v_px
//   offset 16  float32  height_um
//   offset 20  uint8    flags: bit 0 on_rivet, bit 1 out_of_tolerance, bit 2 rejected,
//                       bit 3 projector (0 red, 1 blue); bits 4..7 are zero
// float32 keeps pixel coordinates below 4096 px to 0.0005 px and heights below 1000 um to
// 0.0001 um, far finer than the measurement itself. A new layout gets a new encoding number;
// the decoder keeps reading the old ones.
#include <cstdint>
#include <span>
#include <vector>

#include "core/measurement.h"

namespace rivet::storage {

inline constexpr int kPointEncoding = 1;
inline constexpr std::size_t kPointRecordBytes = 21;

// Throws std::invalid_argument for a point whose projector is neither 0 nor 1.
std::vector<std::uint8_t> EncodePoints(const std::vector<core::MeasuredPoint>& points);
// Throws std::runtime_error for an unknown encoding or a blob that is not whole records.
std::vector<core::MeasuredPoint> DecodePoints(int encoding, std::span<const std::uint8_t> blob);

}  // namespace rivet::storage
