// The service's robot-model cache on its own, over a real SQLite library
// and a clock of the test's own: what is read from the store, when again,
// and what is refused.
#include "server/model_cache.h"

#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>

#include "io/robot_model_file.h"
#include "store/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

using Clock = ModelCache::Clock;

class ModelCacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    absl::StatusOr<std::unique_ptr<SqliteStore>> store =
        OpenSqliteStore((dir_.path() / "models.db").string());
    ASSERT_TRUE(store.ok()) << store.status();
    store_ = *std::move(store);
    absl::StatusOr<v1::RobotModel> ur5e =
        ReadRobotModelFile(TCPCAL_DATASETS_DIR "/joints/robots/ur5e.dh.json");
    ASSERT_TRUE(ur5e.ok()) << ur5e.status();
    ur5e_ = *std::move(ur5e);
    absl::StatusOr<v1::RobotModel> kr6 = ReadRobotModelFile(
        TCPCAL_DATASETS_DIR "/joints/robots/kr6r900sixx.urdf");
    ASSERT_TRUE(kr6.ok()) << kr6.status();
    kr6_ = *std::move(kr6);
    ASSERT_NE(ur5e_.name(), kr6_.name());  // Tells the two apart.
  }

  void Save(const std::string& name, const v1::RobotModel& model) {
    ASSERT_TRUE(
        store_->SaveModel(name, model.SerializeAsString(), "test").ok());
  }

  // A cache on the test's clock, which moves only when the test says.
  std::unique_ptr<ModelCache> Cache() {
    return std::make_unique<ModelCache>(store_.get(), std::chrono::seconds(1),
                                        [this] { return now_; });
  }

  testing::ScopedTempDir dir_{"tcpcal-model-cache-test"};
  std::unique_ptr<SqliteStore> store_;
  v1::RobotModel ur5e_;
  v1::RobotModel kr6_;
  Clock::time_point now_{};
};

TEST_F(ModelCacheTest, GivesTheStoredModelAsAChain) {
  Save("cell-1", ur5e_);
  std::unique_ptr<ModelCache> cache = Cache();
  absl::StatusOr<std::shared_ptr<const KinematicChain>> chain =
      cache->LookUp("cell-1");
  ASSERT_TRUE(chain.ok()) << chain.status();
  EXPECT_EQ((*chain)->joints.size(), 6u);
}

TEST_F(ModelCacheTest, KeepsAChainForTheTtlThenReadsTheStoreAgain) {
  Save("cell-1", ur5e_);
  std::unique_ptr<ModelCache> cache = Cache();
  absl::StatusOr<std::shared_ptr<const KinematicChain>> first =
      cache->LookUp("cell-1");
  ASSERT_TRUE(first.ok()) << first.status();

  // A new revision behind the cache's back (another server on the file):
  // not seen before the ttl is over.
  Save("cell-1", kr6_);
  now_ += std::chrono::milliseconds(999);
  absl::StatusOr<std::shared_ptr<const KinematicChain>> cached =
      cache->LookUp("cell-1");
  ASSERT_TRUE(cached.ok()) << cached.status();
  EXPECT_EQ(cached->get(), first->get());

  now_ += std::chrono::milliseconds(1);
  absl::StatusOr<std::shared_ptr<const KinematicChain>> fresh =
      cache->LookUp("cell-1");
  ASSERT_TRUE(fresh.ok()) << fresh.status();
  EXPECT_NE(fresh->get(), first->get());
  EXPECT_EQ((*fresh)->name, kr6_.name());
}

TEST_F(ModelCacheTest, ForgetMakesTheNextLookUpReadTheStore) {
  Save("cell-1", ur5e_);
  std::unique_ptr<ModelCache> cache = Cache();
  ASSERT_TRUE(cache->LookUp("cell-1").ok());
  Save("cell-1", kr6_);
  cache->Forget("cell-1");
  absl::StatusOr<std::shared_ptr<const KinematicChain>> chain =
      cache->LookUp("cell-1");
  ASSERT_TRUE(chain.ok()) << chain.status();
  EXPECT_EQ((*chain)->name, kr6_.name());
}

TEST_F(ModelCacheTest, AnUnknownOrDeletedModelIsNotFound) {
  std::unique_ptr<ModelCache> cache = Cache();
  EXPECT_EQ(cache->LookUp("nobody").status().code(),
            absl::StatusCode::kNotFound);

  Save("cell-1", ur5e_);
  ASSERT_TRUE(cache->LookUp("cell-1").ok());
  ASSERT_TRUE(store_->DeleteModel("cell-1", "gone").ok());
  now_ += std::chrono::seconds(1);
  EXPECT_EQ(cache->LookUp("cell-1").status().code(),
            absl::StatusCode::kNotFound);
  // Saved again: found again at once (a miss is not cached).
  Save("cell-1", ur5e_);
  EXPECT_TRUE(cache->LookUp("cell-1").ok());
}

TEST_F(ModelCacheTest, StoredBytesThatAreNotAModelAreRefused) {
  ASSERT_TRUE(store_->SaveModel("junk", "\xff\xff\xff", "").ok());
  std::unique_ptr<ModelCache> cache = Cache();
  const absl::Status status = cache->LookUp("junk").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(status.message(), "robot model 'junk' revision 1 does not parse");
}

TEST_F(ModelCacheTest, AStoredModelThatIsNotAChainNamesTheField) {
  v1::RobotModel bad = ur5e_;
  bad.mutable_joints(2)->set_axis_x(0);
  bad.mutable_joints(2)->set_axis_y(0);
  bad.mutable_joints(2)->set_axis_z(0);
  Save("bent", bad);
  std::unique_ptr<ModelCache> cache = Cache();
  const absl::Status status = cache->LookUp("bent").status();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("robot_model.joints[2].axis"),
            std::string::npos)
      << status.message();
}

}  // namespace
}  // namespace tcpcal
