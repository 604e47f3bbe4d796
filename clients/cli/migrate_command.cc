#include "clients/cli/migrate_command.h"

#include <cstdio>
#include <memory>
#include <string>

#include "clients/cli/exit_codes.h"
#include "clients/cli/table.h"
#include "storage/errors.h"
#include "storage/postgres/postgres_migration.h"
#include "storage/repository.h"

namespace rivet::client {
namespace {

struct MigrateFlags {
  std::string from;
  std::string to;
};

int RunMigrate(const MigrateFlags& flags) {
  const std::string central = storage::RedactedPostgresUri(flags.to);
  std::fprintf(stderr, "migrating %s into %s\n", flags.from.c_str(), central.c_str());
  storage::MigrationReport report;
  try {
    report = storage::MigrateSqliteToPostgres(
        flags.from, flags.to, [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); });
  } catch (const storage::BusyError& error) {
    std::fprintf(stderr, "rivetctl migrate: %s\n", error.what());
    return kExitUnavailable;
  } catch (const storage::ConflictError& error) {
    std::fprintf(stderr, "rivetctl migrate: %s\n", error.what());
    return kExitServerError;
  }
  Table table({"table", "station_rows", "central_rows", "copied", "checksum", "verified"});
  for (const storage::TableTally& tally : report.tables) {
    table.Add({tally.table, std::to_string(tally.station_rows), std::to_string(tally.central_rows),
               std::to_string(tally.copied), tally.station_sha256.substr(0, 16),
               tally.Matches() ? "yes" : "NO (central " + tally.central_sha256.substr(0, 16) + ")"});
  }
  std::fputs(table.Text().c_str(), stdout);
  if (!report.Verified()) {
    std::fprintf(stderr,
                 "rivetctl migrate: the central database differs from the station's in the tables marked NO "
                 "(rows stored centrally under the same keys are never overwritten)\n");
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

void AddMigrateCommand(CLI::App& app, int& exit_code) {
  auto flags = std::make_shared<MigrateFlags>();
  CLI::App* command = app.add_subcommand(
      "migrate",
      "copy a station's SQLite history into a PostgreSQL database, idempotent and verified per table");
  command->add_option("--from", flags->from, "the station's SQLite database, e.g. var/rivet.db")->required();
  command->add_option("--to", flags->to, "the central database: postgresql://USER@/DATABASE?host=DIR")
      ->required();
  command->callback([flags, &exit_code] { exit_code = RunMigrate(*flags); });
}

}  // namespace rivet::client
