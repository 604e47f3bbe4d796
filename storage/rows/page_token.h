#pragma once
// The opaque page token of ListMeasurements: the key of the last record on the page, so the
// next page starts strictly after it (keyset pagination: no offsets, no duplicates or gaps when
// rows are added meanwhile, the same cost for page 1 and page 1000).
//
// Layout: hex of 17 bytes, a format byte (1), then created_at_us and measurement_id as
// big-endian 64-bit integers. Callers must treat it as opaque.
#include <cstdint>
#include <string>

namespace rivet::storage {

struct PageKey {
  std::int64_t created_at_us = 0;
  std::int64_t measurement_id = 0;
};

std::string EncodePageToken(const PageKey& key);
// Throws std::invalid_argument, saying what is wrong, for a token EncodePageToken did not make.
PageKey DecodePageToken(const std::string& token);

}  // namespace rivet::storage
