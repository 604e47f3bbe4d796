#pragma once
// The fixture of the suites that run unchanged against both backends (storage/testing/test_databases.h):
// TEST_P(X, ...) with X derived from BackendTest, instantiated over kBackends with BackendTestName.
#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "storage/testing/test_databases.h"

namespace rivet::storage::testing {

// A fresh, empty database of the parameter's backend (skipped, saying why, where it cannot be had).
class BackendTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    std::string skip;
    db_ = MakeTestDatabase(GetParam(), skip);
    if (!db_) GTEST_SKIP() << skip;
  }

  std::int64_t Count(const std::string& table) { return db_->Count(table); }

  std::unique_ptr<TestDatabase> db_;
};

inline std::string BackendTestName(const ::testing::TestParamInfo<Backend>& info) {
  return BackendName(info.param);
}

inline const auto kBackends = ::testing::Values(Backend::kSqlite, Backend::kPostgres);

}  // namespace rivet::storage::testing
