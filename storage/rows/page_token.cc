#include "storage/rows/page_token.h"

#include <array>
#include <stdexcept>

#include "core/util/error.h"

namespace rivet::storage {
namespace {

constexpr std::uint8_t kTokenFormat = 1;
constexpr std::size_t kTokenBytes = 17;
constexpr char kHexDigits[] = "0123456789abcdef";

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

void PutBigEndian(std::array<std::uint8_t, kTokenBytes>& bytes, std::size_t offset, std::int64_t value) {
  const auto bits = static_cast<std::uint64_t>(value);
  for (std::size_t i = 0; i < 8; ++i) bytes[offset + i] = static_cast<std::uint8_t>(bits >> (56 - 8 * i));
}

std::int64_t GetBigEndian(const std::array<std::uint8_t, kTokenBytes>& bytes, std::size_t offset) {
  std::uint64_t bits = 0;
  for (std::size_t i = 0; i < 8; ++i) bits = (bits << 8) | bytes[offset + i];
  return static_cast<std::int64_t>(bits);
}

}  // namespace

std::string EncodePageToken(const PageKey& key) {
  std::array<std::uint8_t, kTokenBytes> bytes{};
  bytes[0] = kTokenFormat;
  PutBigEndian(bytes, 1, key.created_at_us);
  PutBigEndian(bytes, 9, key.measurement_id);
  std::string token;
  token.reserve(2 * kTokenBytes);
  for (const std::uint8_t byte : bytes) {
    token += kHexDigits[byte >> 4];
    token += kHexDigits[byte & 0x0f];
  }
  return token;
}

PageKey DecodePageToken(const std::string& token) {
  if (token.size() != 2 * kTokenBytes) {
    throw std::invalid_argument("page token " + core::Quoted(token) +
                                " is malformed: pass the next_page_token of the previous page");
  }
  std::array<std::uint8_t, kTokenBytes> bytes{};
  for (std::size_t i = 0; i < kTokenBytes; ++i) {
    const int high = HexValue(token[2 * i]);
    const int low = HexValue(token[2 * i + 1]);
    if (high < 0 || low < 0) {
      throw std::invalid_argument("page token " + core::Quoted(token) + " is malformed: not lowercase hex");
    }
    bytes[i] = static_cast<std::uint8_t>(high << 4 | low);
  }
  if (bytes[0] != kTokenFormat) {
    throw std::invalid_argument("page token " + core::Quoted(token) + " is of an unknown format");
  }
  const PageKey key{GetBigEndian(bytes, 1), GetBigEndian(bytes, 9)};
  if (key.measurement_id <= 0) {
    throw std::invalid_argument("page token " + core::Quoted(token) +
                                " is malformed: no record has that key");
  }
  return key;
}

}  // namespace rivet::storage
