// Assignable causes in storage (migration 12), on both backends (a real SQLite file, a real
// PostgreSQL server): append-only records of a measurement, the latest in force (a withdrawal is
// a record of its own), refused for an unknown result or without reason or actor, and the
// measurement itself untouched.
#include <gtest/gtest.h>

#include "storage/testing/backend_test.h"
#include "storage/testing/test_records.h"
#include "tests/test_util.h"

namespace rivet::storage {
namespace {

using testing::MakeCalibration;
using testing::MakeMeasurement;

class AssignableCauseStoreTest : public testing::BackendTest {
 protected:
  void SetUp() override {
    BackendTest::SetUp();
    if (IsSkipped()) return;
    repository_ = db_->Open();
    repository_->AddCalibration(MakeCalibration("RH-0001"), true, testing::kTestActor);
    std::mt19937_64 rng = rivet::testing::MakeRng();
    for (const char* id : {"r-1", "r-2", "r-3"}) {
      MeasurementRecord record = MakeMeasurement(rng, id, "RH-0001", 1, static_cast<int>(id[2] - '0'), 10);
      record.context.request_id.clear();
      repository_->AddMeasurement(record, nullptr);
    }
  }

  static AssignableCauseRecord Flag(const std::string& result_id, bool flagged, const std::string& reason) {
    AssignableCauseRecord record;
    record.result_id = result_id;
    record.flagged = flagged;
    record.reason = reason;
    record.flagged_by = "cn:quality-1";
    return record;
  }

  std::unique_ptr<Repository> repository_;
};

TEST_P(AssignableCauseStoreTest, FlagsAreAppendOnlyAndTheLatestIsInForce) {
  EXPECT_TRUE(repository_->AssignableCausesInForce({"r-1", "r-2", "r-3"}).empty());
  const MeasurementRecord before = repository_->GetMeasurement("r-2", true);
  const AssignableCauseRecord flag = repository_->AddAssignableCause(Flag("r-2", true, "worn nosepiece"));
  EXPECT_GT(flag.flag_id, 0);
  EXPECT_EQ(flag.device_id, "RH-0001");  // the measurement's, copied
  EXPECT_GT(flag.flagged_at_us, 0);
  repository_->AddAssignableCause(Flag("r-3", true, "dirty lens"));
  const AssignableCauseRecord withdrawn =
      repository_->AddAssignableCause(Flag("r-3", false, "the lens was clean: re-inspected"));
  EXPECT_GT(withdrawn.flag_id, flag.flag_id);

  // In force, in the order asked; r-1 has none.
  const std::vector<AssignableCauseRecord> in_force =
      repository_->AssignableCausesInForce({"r-3", "r-1", "r-2"});
  ASSERT_EQ(in_force.size(), 2u);
  EXPECT_EQ(in_force[0].result_id, "r-3");
  EXPECT_FALSE(in_force[0].flagged);
  EXPECT_EQ(in_force[0].reason, "the lens was clean: re-inspected");
  EXPECT_EQ(in_force[1].result_id, "r-2");
  EXPECT_TRUE(in_force[1].flagged);
  EXPECT_EQ(in_force[1].flagged_by, "cn:quality-1");
  // Every record kept, newest first: who flagged and who withdrew.
  const std::vector<AssignableCauseRecord> history = repository_->ListAssignableCauses("r-3");
  ASSERT_EQ(history.size(), 2u);
  EXPECT_FALSE(history[0].flagged);
  EXPECT_TRUE(history[1].flagged);
  EXPECT_EQ(history[1].reason, "dirty lens");

  // The measurement is not changed by its flag.
  const MeasurementRecord after = repository_->GetMeasurement("r-2", true);
  EXPECT_EQ(after.created_at_us, before.created_at_us);
  EXPECT_EQ(after.result.statistics.mean_height_um, before.result.statistics.mean_height_um);
  EXPECT_EQ(after.result.points.size(), before.result.points.size());

  EXPECT_THROW(db_->Execute("UPDATE assignable_causes SET flagged = 0"), std::runtime_error);
  EXPECT_THROW(db_->Execute("DELETE FROM assignable_causes"), std::runtime_error);
  EXPECT_EQ(Count("assignable_causes"), 3);
}

TEST_P(AssignableCauseStoreTest, RefusedFlagsStoreNothing) {
  EXPECT_THROW(repository_->AddAssignableCause(Flag("r-9", true, "no such result")), NotFoundError);
  EXPECT_THROW(repository_->AddAssignableCause(Flag("r-1", true, "")), std::invalid_argument);
  AssignableCauseRecord anonymous = Flag("r-1", true, "worn nosepiece");
  anonymous.flagged_by.clear();
  EXPECT_THROW(repository_->AddAssignableCause(anonymous), std::invalid_argument);
  EXPECT_EQ(Count("assignable_causes"), 0);
}

INSTANTIATE_TEST_SUITE_P(Backends, AssignableCauseStoreTest, testing::kBackends, testing::BackendTestName);

}  // namespace
}  // namespace rivet::storage
