// The save policy of Calibrate and CalibrateBatch on its own: the acceptance
// limits, the drift limit in force, the record a save appends, and a save
// into a real SQLite tool library.
#include "server/save_policy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "store/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

// An OK result of robot r1, tool gun: RMS 0.05 mm, largest residual 0.12 mm.
v1::Result GoodResult() {
  v1::Result result;
  result.set_status(v1::STATUS_OK);
  result.set_robot("r1");
  result.set_tool("gun");
  result.set_source("gun.csv");
  result.set_method(v1::METHOD_MULTI_APPROACH);
  result.mutable_tcp()->set_x(1.5);
  result.mutable_tcp()->set_y(-2.0);
  result.mutable_tcp()->set_z(120.25);
  for (int i = 0; i < 9; ++i) result.add_tcp_covariance(i % 4 == 0 ? 0.01 : 0);
  result.set_pose_count(12);
  result.set_inlier_count(11);
  result.set_rms_residual_mm(0.05);
  result.set_mean_residual_mm(0.04);
  result.set_max_residual_mm(0.12);
  result.set_max_orientation_spread_deg(42.0);
  return result;
}

v1::CalibrateRequest SaveRequest(double max_rms_mm = 0.0,
                                 double max_residual_mm = 0.0) {
  v1::CalibrateRequest request;
  request.set_request_id("req-7");
  v1::SaveRequest* save = request.mutable_save();
  save->set_save(true);
  save->set_note("after the tool change");
  save->set_max_rms_mm(max_rms_mm);
  save->set_max_residual_mm(max_residual_mm);
  return request;
}

TEST(AcceptanceRefusal, AnOkResultWithoutLimitsIsAccepted) {
  EXPECT_EQ(AcceptanceRefusal(SaveRequest().save(), GoodResult()), "");
}

TEST(AcceptanceRefusal, OnlyOkResultsAreSaved) {
  v1::Result result = GoodResult();
  result.set_status(v1::STATUS_UNDERDETERMINED);
  EXPECT_EQ(AcceptanceRefusal(SaveRequest().save(), result),
            "not saved: status UNDERDETERMINED");
}

TEST(AcceptanceRefusal, ARecordNeedsARobotAndATool) {
  for (const bool robot : {false, true}) {
    v1::Result result = GoodResult();
    (robot ? result.mutable_robot() : result.mutable_tool())->clear();
    EXPECT_EQ(AcceptanceRefusal(SaveRequest().save(), result),
              "not saved: the problem names no robot or no tool");
  }
}

TEST(AcceptanceRefusal, ResidualsAtTheLimitPassAndAboveItDoNot) {
  EXPECT_EQ(AcceptanceRefusal(SaveRequest(0.05, 0.12).save(), GoodResult()),
            "");
  EXPECT_EQ(AcceptanceRefusal(SaveRequest(0.04).save(), GoodResult()),
            "not saved: RMS residual 0.05 mm over the limit 0.04 mm");
  EXPECT_EQ(AcceptanceRefusal(SaveRequest(0.0, 0.1).save(), GoodResult()),
            "not saved: largest residual 0.12 mm over the limit 0.1 mm");
  // Both over: the RMS is named.
  EXPECT_EQ(AcceptanceRefusal(SaveRequest(0.01, 0.01).save(), GoodResult()),
            "not saved: RMS residual 0.05 mm over the limit 0.01 mm");
}

TEST(AcceptanceRefusal, ANonFiniteResidualIsOverAnyLimit) {
  v1::Result result = GoodResult();
  result.set_rms_residual_mm(std::numeric_limits<double>::quiet_NaN());
  EXPECT_NE(AcceptanceRefusal(SaveRequest(1e9).save(), result), "");
  // Without a limit nothing is compared.
  EXPECT_EQ(AcceptanceRefusal(SaveRequest().save(), result), "");
}

TEST(EffectiveDriftLimit, EachValueTheRequestSetsReplacesTheDefault) {
  const DriftLimitValues defaults{1.0, 5.0};
  v1::DriftLimit requested;
  DriftLimitValues limit = EffectiveDriftLimit(requested, defaults);
  EXPECT_EQ(limit.max_mm, 1.0);
  EXPECT_EQ(limit.max_sigmas, 5.0);
  requested.set_max_mm(0.25);
  limit = EffectiveDriftLimit(requested, defaults);
  EXPECT_EQ(limit.max_mm, 0.25);
  EXPECT_EQ(limit.max_sigmas, 5.0);
  requested.set_max_sigmas(3.0);
  requested.set_max_mm(-1.0);  // Not > 0: the default stays.
  limit = EffectiveDriftLimit(requested, defaults);
  EXPECT_EQ(limit.max_mm, 1.0);
  EXPECT_EQ(limit.max_sigmas, 3.0);
}

TEST(RecordOf, CarriesTheResultAndTheRequestsNoteAndId) {
  const v1::ToolRecord record = RecordOf(SaveRequest(), GoodResult());
  EXPECT_EQ(record.robot(), "r1");
  EXPECT_EQ(record.tool(), "gun");
  EXPECT_EQ(record.kind(), v1::RECORD_KIND_CALIBRATION);
  EXPECT_EQ(record.tcp().z(), 120.25);
  EXPECT_EQ(record.tcp_covariance_size(), 9);
  EXPECT_EQ(record.method(), v1::METHOD_MULTI_APPROACH);
  EXPECT_EQ(record.pose_count(), 12);
  EXPECT_EQ(record.inlier_count(), 11);
  EXPECT_EQ(record.rms_residual_mm(), 0.05);
  EXPECT_EQ(record.mean_residual_mm(), 0.04);
  EXPECT_EQ(record.max_residual_mm(), 0.12);
  EXPECT_EQ(record.max_orientation_spread_deg(), 42.0);
  EXPECT_EQ(record.note(), "after the tool change");
  EXPECT_EQ(record.request_id(), "req-7");
  EXPECT_EQ(record.source(), "gun.csv");
  EXPECT_EQ(record.revision(), 0);  // The store assigns it.

  v1::Result cad = GoodResult();
  cad.set_method(v1::METHOD_DIRECT_CAD);
  EXPECT_EQ(RecordOf(SaveRequest(), cad).kind(), v1::RECORD_KIND_CAD);
}

TEST(RecordOf, KeepsEachPosesResidualWithItsOutlierFlag) {
  v1::Result result = GoodResult();
  for (int i = 0; i < 3; ++i) {
    v1::PoseResidual* residual = result.add_residuals();
    residual->set_index(i);
    residual->set_id("p" + std::to_string(i));
    residual->set_distance_mm(0.01 * (i + 1));
    residual->set_outlier(i == 2);
  }
  const v1::ToolRecord record = RecordOf(SaveRequest(), result);
  ASSERT_EQ(record.residuals_size(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(record.residuals(i).SerializeAsString(),
              result.residuals(i).SerializeAsString());
  }
  EXPECT_TRUE(record.residuals(2).outlier());
}

TEST(DriftText, NamesTheFirstRecordAndADriftOverTheLimit) {
  v1::Drift drift;
  EXPECT_EQ(DriftText(drift), "first record");
  drift.set_has_previous(true);
  drift.set_distance_mm(0.1234);
  drift.set_sigmas(1.46);
  EXPECT_EQ(DriftText(drift), "drift 0.123 mm (1.5 sigma)");
  drift.set_exceeds_limit(true);
  EXPECT_EQ(DriftText(drift), "drift 0.123 mm (1.5 sigma) OVER LIMIT");
}

class SavePolicyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        OpenSqliteStore((dir_.path() / "tools.db").string());
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
  }

  testing::ScopedTempDir dir_{"tcpcal-save-policy-test"};
  std::unique_ptr<SqliteStore> store_;
};

TEST_F(SavePolicyTest, AnAcceptedResultIsSavedWithItsRevisionAndDrift) {
  const SavePolicy policy(store_.get(), DriftLimitValues{1.0, 0.0});
  const v1::SaveOutcome first = policy.Apply(SaveRequest(), GoodResult());
  ASSERT_TRUE(first.saved()) << first.reason();
  EXPECT_EQ(first.reason(), "");
  EXPECT_EQ(first.record().revision(), 1);
  EXPECT_FALSE(first.record().drift().has_previous());

  // 2 mm away: over the server's default of 1 mm. (Each save its own
  // request id: a repeated id is a retry, answered with the first record.)
  v1::Result moved = GoodResult();
  moved.mutable_tcp()->set_x(3.5);
  v1::CalibrateRequest second_request = SaveRequest();
  second_request.set_request_id("req-8");
  const v1::SaveOutcome second = policy.Apply(second_request, moved);
  ASSERT_TRUE(second.saved()) << second.reason();
  EXPECT_EQ(second.record().revision(), 2);
  EXPECT_NEAR(second.record().drift().distance_mm(), 2.0, 1e-12);
  EXPECT_TRUE(second.record().drift().exceeds_limit());

  // A retry of the first save adds nothing and answers its record.
  const v1::SaveOutcome retry = policy.Apply(SaveRequest(), moved);
  ASSERT_TRUE(retry.saved()) << retry.reason();
  EXPECT_EQ(retry.record().revision(), 1);

  // The request's own limit of 5 mm wins over the default.
  v1::CalibrateRequest lenient = SaveRequest();
  lenient.set_request_id("req-9");
  lenient.mutable_save()->mutable_drift_limit()->set_max_mm(5.0);
  const v1::SaveOutcome third = policy.Apply(lenient, GoodResult());
  ASSERT_TRUE(third.saved()) << third.reason();
  EXPECT_FALSE(third.record().drift().exceeds_limit());

  absl::StatusOr<v1::ToolRecord> current = store_->Get("r1", "gun");
  ASSERT_TRUE(current.ok()) << current.status();
  EXPECT_EQ(current->revision(), 3);
  EXPECT_EQ(current->note(), "after the tool change");
  EXPECT_EQ(current->request_id(), "req-9");
}

TEST_F(SavePolicyTest, ARefusedResultIsNotSaved) {
  const SavePolicy policy(store_.get(), DriftLimitValues{});
  const v1::SaveOutcome outcome = policy.Apply(SaveRequest(0.01), GoodResult());
  EXPECT_FALSE(outcome.saved());
  EXPECT_EQ(outcome.reason(),
            "not saved: RMS residual 0.05 mm over the limit 0.01 mm");
  EXPECT_FALSE(outcome.has_record());
  EXPECT_EQ(outcome.error_code(), 0);  // refused by its limits, not failed
  EXPECT_EQ(store_->Get("r1", "gun").status().code(),
            absl::StatusCode::kNotFound);
}

TEST_F(SavePolicyTest, TheStoresRefusalIsTheReason) {
  const SavePolicy policy(store_.get(), DriftLimitValues{});
  v1::Result result = GoodResult();
  result.mutable_tcp()->set_y(std::numeric_limits<double>::infinity());
  const v1::SaveOutcome outcome = policy.Apply(SaveRequest(), result);
  EXPECT_FALSE(outcome.saved());
  EXPECT_EQ(outcome.reason().rfind("not saved: tool library: ", 0), 0u)
      << outcome.reason();
  EXPECT_NE(outcome.error_code(), 0);
}

}  // namespace
}  // namespace tcpcal
