// The gauge-study tags on both backends (a real SQLite file, a real PostgreSQL database;
// storage/testing/test_databases.h): stored and read back (NULL when unset, never ''), refused by the
// schema when inconsistent, a study's rows read by its tag in measurement order (through the
// study index: checked on SQLite's plan), and a device's rows across parts.
#include <gtest/gtest.h>

#include "storage/sqlite/sqlite.h"
#include "storage/testing/test_databases.h"
#include "storage/testing/test_records.h"
#include "tests/test_util.h"

namespace rivet::storage {
namespace {

using testing::Backend;
using testing::MakeCalibration;
using testing::MakeMeasurement;

class StudyStoreTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    std::string skip;
    db_ = testing::MakeTestDatabase(GetParam(), skip);
    if (!db_) GTEST_SKIP() << skip;
    repository_ = db_->Open();
    repository_->AddCalibration(MakeCalibration("RH-0001"), true, testing::kTestActor);
    repository_->AddCalibration(MakeCalibration("RH-0002"), true, testing::kTestActor);
  }

  MeasurementRecord Add(const std::string& result_id, const std::string& device, const std::string& part,
                        const std::string& rivet, const std::string& study, const std::string& appraiser = "",
                        std::optional<int> trial = std::nullopt) {
    MeasurementRecord record = MakeMeasurement(rng_, result_id, device, 1, ++frame_, 10);
    record.created_at_us = 1'000'000 + frame_;  // measurement order = insertion order
    record.context.part_number = part;
    record.context.rivet_id = rivet;
    record.context.request_id.clear();
    record.context.study_id = study;
    record.context.appraiser = appraiser;
    record.context.trial = trial;
    return repository_->AddMeasurement(record, nullptr).record;
  }

  std::unique_ptr<testing::TestDatabase> db_;
  std::unique_ptr<Repository> repository_;
  std::mt19937_64 rng_ = rivet::testing::MakeRng();
  int frame_ = 0;
};

TEST_P(StudyStoreTest, TagsRoundTripAndUnsetTagsAreNull) {
  Add("r1", "RH-0001", "P-1", "R1", "GRR-1", "fixture-B", 3);
  Add("r2", "RH-0001", "P-1", "R1", "");
  const MeasurementRecord tagged = repository_->GetMeasurement("r1", false);
  EXPECT_EQ(tagged.context.study_id, "GRR-1");
  EXPECT_EQ(tagged.context.appraiser, "fixture-B");
  EXPECT_EQ(tagged.context.trial, 3);
  const MeasurementRecord untagged = repository_->GetMeasurement("r2", false);
  EXPECT_EQ(untagged.context.study_id, "");
  EXPECT_EQ(untagged.context.appraiser, "");
  EXPECT_FALSE(untagged.context.trial);

  EXPECT_EQ(db_->Row("SELECT COUNT(*) FROM measurements WHERE result_id = 'r2'"
                     " AND study_id IS NULL AND appraiser IS NULL AND trial IS NULL"),
            std::vector<std::string>{"1"});
}

TEST_P(StudyStoreTest, SchemaRefusesInconsistentTags) {
  // The server validates first (server/measurement_service.cc, CheckStudyTags); the schema backs it.
  const auto attempt = [&](const std::string& study, const std::string& appraiser, std::optional<int> trial) {
    MeasurementRecord record = MakeMeasurement(rng_, "bad", "RH-0001", 1, 99, 0);
    record.context.request_id.clear();
    record.context.study_id = study;
    record.context.appraiser = appraiser;
    record.context.trial = trial;
    return [this, record] { repository_->AddMeasurement(record, nullptr); };
  };
  EXPECT_ANY_THROW(attempt("", "", 2)());    // a trial without a study
  EXPECT_ANY_THROW(attempt("", "A", {})());  // an appraiser without a study
  EXPECT_ANY_THROW(attempt("S", "", 0)());   // trials count from 1
  EXPECT_THROW(repository_->GetMeasurement("bad", false), NotFoundError);
}

TEST_P(StudyStoreTest, StudyRowsComeOldestFirstWithTheirTags) {
  Add("a", "RH-0001", "P-1", "R1", "GRR-1");
  Add("b", "RH-0002", "P-2", "R7", "GRR-1", "", 2);
  Add("c", "RH-0001", "P-1", "R1", "GRR-2");
  Add("d", "RH-0001", "P-1", "R2", "GRR-1", "pos-2");
  const std::vector<MeasurementSummary> rows = repository_->StudyMeasurements("GRR-1");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].result_id, "a");
  EXPECT_EQ(rows[1].result_id, "b");
  EXPECT_EQ(rows[1].part_number, "P-2");
  EXPECT_EQ(rows[1].trial, 2);
  EXPECT_EQ(rows[2].result_id, "d");
  EXPECT_EQ(rows[2].appraiser, "pos-2");
  EXPECT_EQ(rows[2].study_id, "GRR-1");
  EXPECT_TRUE(repository_->StudyMeasurements("GRR-404").empty());
  EXPECT_THROW(repository_->StudyMeasurements(""), std::invalid_argument);

  // Read through the partial index, not by scanning the table (SQLite's plan; PostgreSQL's
  // planner rightly scans a table of four rows).
  if (GetParam() != Backend::kSqlite) return;
  Connection connection(db_->location());
  Statement plan(connection.handle(),
                 "EXPLAIN QUERY PLAN SELECT result_id FROM measurements m WHERE m.study_id = 'GRR-1' "
                 "ORDER BY m.created_at_us, m.measurement_id");
  std::string details;
  while (plan.Step()) details += plan.ColumnText(3) + "; ";
  EXPECT_NE(details.find("measurements_by_study"), std::string::npos) << details;
}

TEST_P(StudyStoreTest, SummariesOfADeviceSpanParts) {
  Add("a", "RH-0001", "P-1", "R1", "");
  Add("b", "RH-0002", "P-1", "R1", "");
  Add("c", "RH-0001", "P-2", "R5", "");
  MeasurementFilter device;
  device.device_id = "RH-0001";
  const std::vector<MeasurementSummary> rows = repository_->Summaries(device);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].part_number, "P-1");
  EXPECT_EQ(rows[1].part_number, "P-2");
  EXPECT_THROW(repository_->Summaries(MeasurementFilter{}), std::invalid_argument);
}

INSTANTIATE_TEST_SUITE_P(Backends, StudyStoreTest, ::testing::Values(Backend::kSqlite, Backend::kPostgres),
                         [](const auto& info) { return testing::BackendName(info.param); });

}  // namespace
}  // namespace rivet::storage
