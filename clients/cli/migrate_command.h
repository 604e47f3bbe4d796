#pragma once
// rivetctl migrate: copy a station's SQLite history into the central PostgreSQL database
// (storage/postgres/postgres_migration.h), then print, per table, the station's rows, the central rows of
// the station's keys, the rows this run copied and whether the two checksums agree.
//   rivetctl migrate --from var/rivet.db --to postgresql://USER@/DATABASE?host=DIR
// Idempotent: run it again (say, once more after stopping the station's rivetd) and it copies
// only what is new. Works on the databases directly, not through a rivetd. Exit 0 when every
// table is verified, 1 when one differs, 2 for bad flags, 3 when a database cannot be reached,
// 4 when the two histories conflict (a request id or an activation order; the message says which).
#include <CLI/CLI.hpp>

namespace rivet::client {

void AddMigrateCommand(CLI::App& app, int& exit_code);

}  // namespace rivet::client
