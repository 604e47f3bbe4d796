#pragma once
// Row conversions shared by the PNG reader (core/image/frame.cc, big-endian samples as PNG stores
// them) and the raw-pixel intake (core/image/pixels.cc): one row of interleaved samples into the
// float planes, each sample times `scale` in float (sample x float(1 / full scale)), so that a
// frame gives the same floats whichever way it came. Compiled for AVX2 and for the baseline on
// x86-64, picked at load time.
#include <cstdint>

namespace rivet::core {

// One row of `width` 8-bit RGB pixels into the three planes.
void ConvertRgb8Row(const std::uint8_t* __restrict row, int width, float scale, float* __restrict red,
                    float* __restrict green, float* __restrict blue);

// One row of `width` 16-bit big-endian RGB pixels (PNG's order) into the three planes.
void ConvertRgb16BigEndianRow(const std::uint8_t* __restrict row, int width, float scale,
                              float* __restrict red, float* __restrict green, float* __restrict blue);

// One raw row of `width` big-endian counts in host order; returns its largest count.
std::uint16_t ConvertRawBigEndianRow(const std::uint8_t* __restrict row, int width,
                                     std::uint16_t* __restrict out);

}  // namespace rivet::core
