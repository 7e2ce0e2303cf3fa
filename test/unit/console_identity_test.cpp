// operator_console/core identity: the console's sender id is stable (console/<user>@<host>) and
// one running console holds it at a time (flock); a second one at once gets the next slot.
#include <filesystem>
#include <optional>
#include <unistd.h>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/console/identity.hpp"

namespace cadre::console {
namespace {

namespace fs = std::filesystem;

class ConsoleIdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = (fs::temp_directory_path() /
            fmt::format("cadre-console-id-{}-{}", ::getpid(),
                        ::testing::UnitTest::GetInstance()->current_test_info()->name()))
               .string();
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_;
};

TEST(ConsoleIdDefault, IsConsoleUserAtHost) {
  EXPECT_EQ(default_console_id("alice", "laptop"), "console/alice@laptop");
  EXPECT_EQ(default_console_id("", ""), "console/unknown@unknown");
  EXPECT_FALSE(current_user().empty());
  EXPECT_FALSE(current_host().empty());
}

TEST_F(ConsoleIdTest, TheSameIdIsTakenAgainByTheNextRun) {
  std::string first;
  {
    auto id = ConsoleId::acquire(dir_, "console/alice@laptop", false);
    ASSERT_TRUE(id.has_value()) << id.error().message;
    first = id->id();
    EXPECT_EQ(first, "console/alice@laptop");
  }  // the run ends
  auto again = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  ASSERT_TRUE(again.has_value());
  EXPECT_EQ(again->id(), first) << "a stable id: the service's sender table holds one entry";
}

TEST_F(ConsoleIdTest, ConsolesRunningAtOnceGetDistinctSlots) {
  auto a = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  auto b = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  auto c = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->id(), "console/alice@laptop");
  EXPECT_EQ(b->id(), "console/alice@laptop/2");
  EXPECT_EQ(c->id(), "console/alice@laptop/3");
  { ConsoleId gone = std::move(*b); }  // the second console exits
  auto d = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->id(), "console/alice@laptop/2") << "the freed slot, not a new id";
}

TEST_F(ConsoleIdTest, AnExactIdInUseIsAConflict) {
  auto a = ConsoleId::acquire(dir_, "console/ops", true);
  ASSERT_TRUE(a.has_value());
  auto b = ConsoleId::acquire(dir_, "console/ops", true);
  ASSERT_FALSE(b.has_value());
  EXPECT_EQ(b.error().code, ErrorCode::kConflict);
  EXPECT_NE(b.error().message.find("console/ops"), std::string::npos) << b.error().message;
}

TEST_F(ConsoleIdTest, WhenEverySlotIsTakenItIsAConflict) {
  std::vector<ConsoleId> held;
  for (std::size_t i = 0; i < kMaxSlots; ++i) {
    auto id = ConsoleId::acquire(dir_, "console/bob@h", false);
    ASSERT_TRUE(id.has_value()) << i;
    held.push_back(std::move(*id));
  }
  auto more = ConsoleId::acquire(dir_, "console/bob@h", false);
  ASSERT_FALSE(more.has_value());
  EXPECT_EQ(more.error().code, ErrorCode::kConflict);
}

TEST_F(ConsoleIdTest, IdsThatLookAlikeInAFileNameDoNotShareALock) {
  auto a = ConsoleId::acquire(dir_, "console/a_b", true);
  auto b = ConsoleId::acquire(dir_, "console/a/b", true);
  auto c = ConsoleId::acquire(dir_, "console/a%2Fb", true);
  EXPECT_TRUE(a.has_value());
  EXPECT_TRUE(b.has_value());
  EXPECT_TRUE(c.has_value());
}

TEST_F(ConsoleIdTest, AnIdTheServiceWouldRefuseIsInvalid) {
  for (const std::string& bad : {std::string{}, std::string{"console/\x01"}, std::string(300, 'x')}) {
    auto id = ConsoleId::acquire(dir_, bad, true);
    ASSERT_FALSE(id.has_value());
    EXPECT_EQ(id.error().code, ErrorCode::kInvalidInput);
  }
}

TEST_F(ConsoleIdTest, ALockFolderOfAnotherUserIsRefused) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs root to make a folder another user owns";
  fs::create_directories(dir_);
  ASSERT_EQ(::chown(dir_.c_str(), 65534, 65534), 0);
  auto id = ConsoleId::acquire(dir_, "console/alice@laptop", false);
  ASSERT_FALSE(id.has_value());
  EXPECT_EQ(id.error().code, ErrorCode::kIo);
  EXPECT_NE(id.error().message.find("owned by uid 65534"), std::string::npos) << id.error().message;
}

}  // namespace
}  // namespace cadre::console
