// What is particular to the PostgreSQL backend (the shared behaviour is repository_test.cc's,
// run against both): its migrations beside SQLite's, the URI rules, the statement layer, and a
// lost connection answered as a busy database, the pool then opening a new one.
#include "storage/postgres/postgres.h"

#include <gtest/gtest.h>

#include "storage/postgres/postgres_schema.h"
#include "storage/sqlite/schema.h"
#include "storage/testing/test_databases.h"
#include "storage/testing/test_records.h"

namespace rivet::storage {
namespace {

using testing::Backend;
using testing::kTestActor;
using testing::MakeCalibration;

TEST(PostgresSchema, EachSqliteMigrationHasItsCounterpart) {
  const std::span<const Migration> sqlite = RivetMigrations();
  const std::span<const Migration> postgres = PostgresMigrations();
  ASSERT_EQ(postgres.size(), sqlite.size()) << "a SQLite migration has no PostgreSQL counterpart yet "
                                               "(storage/postgres/postgres_schema.cc)";
  for (std::size_t i = 0; i < sqlite.size(); ++i) {
    EXPECT_EQ(postgres[i].version, sqlite[i].version);
    EXPECT_STREQ(postgres[i].description, sqlite[i].description);
  }
}

TEST(PostgresUri, PathsStaySqliteAndPasswordsAreNotShown) {
  EXPECT_TRUE(IsPostgresUri("postgresql://rivet@/rivet?host=/run/pg"));
  EXPECT_TRUE(IsPostgresUri("postgres://db.plant.example/rivet"));
  EXPECT_FALSE(IsPostgresUri("var/rivet.db"));
  EXPECT_FALSE(IsPostgresUri("/data/postgresql/rivet.db"));
  EXPECT_EQ(RedactedPostgresUri("postgresql://rivet:s3cret@db:5432/rivet"),
            "postgresql://rivet:***@db:5432/rivet");
  EXPECT_EQ(RedactedPostgresUri("postgresql://rivet@/rivet?host=/run/pg"),
            "postgresql://rivet@/rivet?host=/run/pg");
  EXPECT_EQ(RedactedPostgresUri("postgresql:///rivet?user=r&password=s3cret&host=/run/pg"),
            "postgresql:///rivet?user=r&password=***&host=/run/pg");
  EXPECT_EQ(RedactedPostgresUri("var/rivet.db"), "var/rivet.db");
}

class PostgresTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string skip;
    db_ = testing::MakeTestDatabase(Backend::kPostgres, skip);
    if (!db_) GTEST_SKIP() << skip;
  }
  std::unique_ptr<testing::TestDatabase> db_;
};

TEST_F(PostgresTest, SqliteNumberedParametersAreRenumberedDensely) {
  PgConnection connection(db_->location());
  // ?11 and ?2 only, as a filter shape with the page size would use them.
  PgStatement statement(connection, "SELECT ?11::bigint + 1, ?2::text, ?11::bigint");
  statement.Bind(5, std::int64_t{99});  // not in the SQL: ignored, as SQLite ignores it
  statement.Bind(11, std::int64_t{41});
  statement.Bind(2, std::string_view("two"));
  ASSERT_TRUE(statement.Step());
  EXPECT_EQ(statement.ColumnInt64(0), 42);
  EXPECT_EQ(statement.ColumnText(1), "two");
  EXPECT_EQ(statement.ColumnInt64(2), 41);
  EXPECT_FALSE(statement.Step());
  // A double goes as its shortest exact decimal and comes back bit for bit.
  PgStatement exact(connection, "SELECT ?1::double precision");
  exact.Bind(1, 0.1 + 0.2);
  ASSERT_TRUE(exact.Step());
  EXPECT_EQ(exact.ColumnDouble(0), 0.1 + 0.2);
}

TEST_F(PostgresTest, MigratingTwiceChangesNothingAndANewerDatabaseIsRefused) {
  PgConnection connection(db_->location());
  const int newest = PostgresMigrations().back().version;
  EXPECT_EQ(MigratePostgres(connection), newest);
  EXPECT_EQ(MigratePostgres(connection), newest);
  EXPECT_EQ(db_->Count("schema_migrations"), newest);
  connection.Execute("INSERT INTO schema_migrations VALUES (" + std::to_string(newest + 1) +
                     ", 'future', 0)");
  EXPECT_THROW(MigratePostgres(connection), PgError);
  const auto repository_error = [&] {
    try {
      db_->Open();
    } catch (const std::exception& error) {
      return std::string(error.what());
    }
    return std::string("opened");
  }();
  EXPECT_NE(repository_error.find("newer rivetd"), std::string::npos) << repository_error;
}

TEST_F(PostgresTest, ALostConnectionIsBusyAndThePoolReconnects) {
  RepositoryOptions options;
  options.max_connections = 1;
  const auto repository = db_->Open(options);
  repository->AddCalibration(MakeCalibration("RH-0001"), true, kTestActor);
  // The server ends the pool's one connection (as a restart or a failover would).
  db_->Execute(
      "SELECT pg_terminate_backend(pid) FROM pg_stat_activity"
      " WHERE datname = current_database() AND pid <> pg_backend_pid()");
  EXPECT_THROW(repository->ListCalibrations("RH-0001"), BusyError);
  ASSERT_EQ(repository->ListCalibrations("RH-0001").size(), 1u);  // a new connection
  EXPECT_EQ(repository->HealthProblem(), "");
}

TEST(PostgresRepository, AnUnreachableServerIsBusy) {
  const std::string uri = "postgresql://nobody@/rivet?host=/nonexistent-rivet-socket-dir";
  EXPECT_THROW(OpenRepository(uri), BusyError);
}

}  // namespace
}  // namespace rivet::storage
