#include "storage/schema.h"

#include <array>

namespace rivet::storage {
namespace {

constexpr std::array kMigrations = {
    Migration{1, "devices: the measuring heads known to this database",
              R"sql(
CREATE TABLE devices (
  device_id     TEXT PRIMARY KEY NOT NULL,   -- serial of the measuring head, e.g. "RH-0001"
  created_at_us INTEGER NOT NULL             -- first seen, microseconds since the Unix epoch, UTC
) STRICT;
)sql"},
};

}  // namespace

std::span<const Migration> RivetMigrations() { return kMigrations; }

int OpenAndMigrate(Connection& connection) { return ApplyMigrations(connection, RivetMigrations()); }

}  // namespace rivet::storage
