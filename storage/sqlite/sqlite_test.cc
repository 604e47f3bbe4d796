#include "storage/sqlite/sqlite.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>

#include "storage/sqlite/schema.h"
#include "tests/test_util.h"

namespace rivet::storage {
namespace {

TEST(Connection, OpensRealFileInWalModeWithForeignKeys) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "a.db").string());
  Statement journal(connection.handle(), "PRAGMA journal_mode");
  ASSERT_TRUE(journal.Step());
  EXPECT_EQ(journal.ColumnText(0), "wal");
  Statement foreign_keys(connection.handle(), "PRAGMA foreign_keys");
  ASSERT_TRUE(foreign_keys.Step());
  EXPECT_EQ(foreign_keys.ColumnInt64(0), 1);
  Statement synchronous(connection.handle(), "PRAGMA synchronous");
  ASSERT_TRUE(synchronous.Step());
  EXPECT_EQ(synchronous.ColumnInt64(0), 1);  // NORMAL
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "a.db"));
}

TEST(Connection, ErrorsNameTheStatementAndLocation) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "a.db").string());
  try {
    Statement bad(connection.handle(), "SELEKT 1");
    FAIL() << "a syntax error was prepared";
  } catch (const SqliteError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("syntax error"), std::string::npos) << message;
    EXPECT_NE(message.find("sqlite.cc"), std::string::npos) << message;
  }
}

TEST(Statement, ResetGuardAllowsReuse) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "a.db").string());
  connection.Execute("CREATE TABLE t (x INTEGER)");
  Statement insert(connection.handle(), "INSERT INTO t (x) VALUES (?1)");
  for (std::int64_t i = 0; i < 5; ++i) {
    const StatementReset reset(insert);
    insert.Bind(1, i);
    EXPECT_FALSE(insert.Step());
  }
  Statement sum(connection.handle(), "SELECT SUM(x), COUNT(*) FROM t");
  ASSERT_TRUE(sum.Step());
  EXPECT_EQ(sum.ColumnInt64(0), 10);
  EXPECT_EQ(sum.ColumnInt64(1), 5);
}

TEST(Statement, EmptyBlobIsStoredAsEmptyNotNull) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "a.db").string());
  connection.Execute("CREATE TABLE t (b BLOB NOT NULL) STRICT");
  Statement insert(connection.handle(), "INSERT INTO t (b) VALUES (?1)");
  insert.BindBlob(1, std::span<const std::uint8_t>());
  insert.Step();
  Statement read(connection.handle(), "SELECT length(b), b IS NULL FROM t");
  ASSERT_TRUE(read.Step());
  EXPECT_EQ(read.ColumnInt64(0), 0);
  EXPECT_EQ(read.ColumnInt64(1), 0);
}

TEST(Transaction, RollsBackWithoutCommit) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "a.db").string());
  connection.Execute("CREATE TABLE t (x INTEGER)");
  {
    Transaction transaction(connection);
    connection.Execute("INSERT INTO t VALUES (1)");
  }
  Statement count(connection.handle(), "SELECT COUNT(*) FROM t");
  ASSERT_TRUE(count.Step());
  EXPECT_EQ(count.ColumnInt64(0), 0);
}

TEST(Migrations, AppliesFromEmptyAndFromOlderVersionOnce) {
  const rivet::testing::TempDir dir;
  const std::string path = (dir.path() / "m.db").string();
  constexpr std::array kSteps = {
      Migration{1, "one", "CREATE TABLE a (x INTEGER)"},
      Migration{2, "two", "CREATE TABLE b (y INTEGER)"},
  };
  {
    Connection connection(path);
    EXPECT_EQ(ApplyMigrations(connection, std::span(kSteps).first(1)), 1);
  }
  Connection connection(path);
  EXPECT_EQ(ApplyMigrations(connection, kSteps), 2);
  EXPECT_EQ(ApplyMigrations(connection, kSteps), 2);  // idempotent
  connection.Execute("INSERT INTO a VALUES (1); INSERT INTO b VALUES (2);");
}

TEST(Migrations, FailedStepLeavesVersionUnchanged) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "m.db").string());
  constexpr std::array kSteps = {
      Migration{1, "one", "CREATE TABLE a (x INTEGER)"},
      Migration{2, "broken", "CREATE TABLE a (x INTEGER)"},  // already exists
  };
  EXPECT_THROW(ApplyMigrations(connection, kSteps), SqliteError);
  EXPECT_EQ(SchemaVersion(connection), 1);
}

TEST(Migrations, RefusesDatabaseNewerThanSoftware) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "m.db").string());
  connection.Execute("PRAGMA user_version=99");
  EXPECT_THROW(OpenAndMigrate(connection), SqliteError);
}

TEST(Schema, RivetMigrationsApply) {
  const rivet::testing::TempDir dir;
  Connection connection((dir.path() / "rivet.db").string());
  EXPECT_EQ(OpenAndMigrate(connection), RivetMigrations().back().version);
}

}  // namespace
}  // namespace rivet::storage
