#pragma once
// A checksum of table rows written through the same column lists as the INSERTs
// (storage/rows/measurement_columns.h): RowDigest takes the calls a statement takes when a row is
// bound, so BindMeasurement(digest, record) feeds it exactly the values the measurements row
// holds, in column order, whichever database the record was read from. Used to verify a copy
// from one database to another table by table (storage/postgres/postgres_migration.h).
//
// Each value goes in with its kind and its exact bits (a double as its 64 bits, text and blobs
// length-prefixed), so no two different rows give the same stream; the digest is SHA-256 over
// the stream of every row in the order given.
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rivet::storage {

class RowDigest {
 public:
  // The statement calls a column list makes when binding (the parameter index is not hashed:
  // the values come in column order).
  void Bind(int index, std::int64_t value);
  void Bind(int index, double value);
  void Bind(int index, std::string_view value);
  void BindBlob(int index, std::span<const std::uint8_t> value);
  void BindNull(int index);
  // Ends a row (a row of one table is never the prefix of the next row's stream).
  void EndRow();

  std::int64_t rows() const { return rows_; }
  // SHA-256 hex of every row so far.
  std::string Hex() const;

  // A digest is written, never read: the column lists name these for their reading half, which
  // is never called on a digest (std::logic_error if it were).
  std::int64_t ColumnInt64(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  std::vector<std::uint8_t> ColumnBlob(int column) const;
  bool ColumnIsNull(int column) const;

 private:
  void Append(char kind, std::string_view bytes);

  std::string stream_;
  std::int64_t rows_ = 0;
};

}  // namespace rivet::storage
