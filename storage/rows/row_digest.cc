#include "storage/rows/row_digest.h"

#include <cstring>
#include <stdexcept>

#include "core/util/sha256.h"

namespace rivet::storage {

void RowDigest::Append(char kind, std::string_view bytes) {
  stream_ += kind;
  const std::uint64_t size = bytes.size();
  stream_.append(reinterpret_cast<const char*>(&size), sizeof(size));
  stream_.append(bytes);
}

void RowDigest::Bind(int /*index*/, std::int64_t value) {
  Append('i', std::string_view(reinterpret_cast<const char*>(&value), sizeof(value)));
}

void RowDigest::Bind(int /*index*/, double value) {
  Append('d', std::string_view(reinterpret_cast<const char*>(&value), sizeof(value)));
}

void RowDigest::Bind(int /*index*/, std::string_view value) { Append('t', value); }

void RowDigest::BindBlob(int /*index*/, std::span<const std::uint8_t> value) {
  Append('b', std::string_view(reinterpret_cast<const char*>(value.data()), value.size()));
}

void RowDigest::BindNull(int /*index*/) { Append('n', {}); }

void RowDigest::EndRow() {
  stream_ += '\n';
  ++rows_;
}

std::string RowDigest::Hex() const { return core::Sha256Hex(std::string_view(stream_)); }

namespace {
[[noreturn]] void NotRead() { throw std::logic_error("a RowDigest is written, never read"); }
}  // namespace

std::int64_t RowDigest::ColumnInt64(int /*column*/) const { NotRead(); }
double RowDigest::ColumnDouble(int /*column*/) const { NotRead(); }
std::string RowDigest::ColumnText(int /*column*/) const { NotRead(); }
std::vector<std::uint8_t> RowDigest::ColumnBlob(int /*column*/) const { NotRead(); }
bool RowDigest::ColumnIsNull(int /*column*/) const { NotRead(); }

}  // namespace rivet::storage
