#pragma once
// SHA-256 of byte buffers, as lowercase hex: the identity of a frame or a calibration source
// image in records and in the content-addressed image archive. OpenSSL's libcrypto does the work.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace rivet::core {

std::string Sha256Hex(std::span<const std::uint8_t> bytes);
std::string Sha256Hex(std::string_view bytes);

}  // namespace rivet::core
