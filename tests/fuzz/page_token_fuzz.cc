// libFuzzer target: ListMeasurements' page token, DecodePageToken (storage/rows/page_token.h), which
// any client sends. Contract: refused with std::invalid_argument, or decoded to a key that
// encodes back to the very token (the encoding is one-to-one).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "storage/rows/page_token.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string token(reinterpret_cast<const char*>(data), size);
  rivet::storage::PageKey key;
  try {
    key = rivet::storage::DecodePageToken(token);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  if (rivet::storage::EncodePageToken(key) != token) std::abort();
  return 0;
}
