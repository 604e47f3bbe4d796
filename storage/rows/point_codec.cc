#include "storage/rows/point_codec.h"

#include <bit>
#include <stdexcept>
#include <string>

namespace rivet::storage {
namespace {

constexpr std::uint8_t kOnRivet = 1u << 0;
constexpr std::uint8_t kOutOfTolerance = 1u << 1;
constexpr std::uint8_t kRejected = 1u << 2;
constexpr std::uint8_t kBlue = 1u << 3;
constexpr std::uint8_t kKnownFlags = kOnRivet | kOutOfTolerance | kRejected | kBlue;

// Bytes are written one by one, lowest first, so the blob reads the same on any host.
void PutFloat(std::uint8_t* out, double value) {
  const auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(value));
  for (int i = 0; i < 4; ++i) out[i] = static_cast<std::uint8_t>(bits >> (8 * i));
}

double GetFloat(const std::uint8_t* in) {
  std::uint32_t bits = 0;
  for (int i = 0; i < 4; ++i) bits |= static_cast<std::uint32_t>(in[i]) << (8 * i);
  return static_cast<double>(std::bit_cast<float>(bits));
}

}  // namespace

std::vector<std::uint8_t> EncodePoints(const std::vector<core::MeasuredPoint>& points) {
  std::vector<std::uint8_t> blob(points.size() * kPointRecordBytes);
  std::uint8_t* out = blob.data();
  for (const core::MeasuredPoint& point : points) {
    if (point.projector != 0 && point.projector != 1) {
      throw std::invalid_argument("point projector " + std::to_string(point.projector) +
                                  " must be 0 (red) or 1 (blue)");
    }
    PutFloat(out + 0, point.u_px);
    PutFloat(out + 4, point.v_px);
    PutFloat(out + 8, point.theoretical_u_px);
    PutFloat(out + 12, point.theoretical_v_px);
    PutFloat(out + 16, point.height_um);
    out[20] = static_cast<std::uint8_t>(
        (point.on_rivet ? kOnRivet : 0) | (point.out_of_tolerance ? kOutOfTolerance : 0) |
        (point.rejected ? kRejected : 0) | (point.projector == 1 ? kBlue : 0));
    out += kPointRecordBytes;
  }
  return blob;
}

std::vector<core::MeasuredPoint> DecodePoints(int encoding, std::span<const std::uint8_t> blob) {
  if (encoding != kPointEncoding) {
    throw std::runtime_error("points encoding " + std::to_string(encoding) + " is unknown to this software");
  }
  if (blob.size() % kPointRecordBytes != 0) {
    throw std::runtime_error("points blob of " + std::to_string(blob.size()) + " bytes is not whole " +
                             std::to_string(kPointRecordBytes) + "-byte records");
  }
  std::vector<core::MeasuredPoint> points(blob.size() / kPointRecordBytes);
  const std::uint8_t* in = blob.data();
  for (core::MeasuredPoint& point : points) {
    const std::uint8_t flags = in[20];
    if ((flags & ~kKnownFlags) != 0) {
      throw std::runtime_error("points blob has unknown flag bits " + std::to_string(flags));
    }
    point.u_px = GetFloat(in + 0);
    point.v_px = GetFloat(in + 4);
    point.theoretical_u_px = GetFloat(in + 8);
    point.theoretical_v_px = GetFloat(in + 12);
    point.height_um = GetFloat(in + 16);
    point.on_rivet = (flags & kOnRivet) != 0;
    point.out_of_tolerance = (flags & kOutOfTolerance) != 0;
    point.rejected = (flags & kRejected) != 0;
    point.projector = (flags & kBlue) != 0 ? 1 : 0;
    in += kPointRecordBytes;
  }
  return points;
}

}  // namespace rivet::storage
