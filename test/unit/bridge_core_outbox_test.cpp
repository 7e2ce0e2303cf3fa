// robot_bridge/core outbox: numbering, resend until acknowledged (watermark), persistence across
// a restart (a real file in a temporary folder), failures.
#include <chrono>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/bridge/outbox.hpp"

namespace cadre::bridge {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const TimePoint kT0{};

OutboxBody identify(const std::string& object) {
  return reorg::AppEvent{reorg::EventClassId{"identify"},
                         reorg::Params{{"object", reorg::Value{object}}, {"position", reorg::Value{reorg::Point{1.5, -2}}}},
                         reorg::GoalId{4}};
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / fmt::format("cadre-outbox-{}-{}", ::getpid(),
                                                    ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

TEST(Outbox, NumbersFromOneAndSendsEachOnceUntilResendIsDue) {
  MemoryStateStore store;
  auto box = Outbox::open("bridge/p1", store, {.resend_after = 500ms});
  ASSERT_TRUE(box.has_value());
  EXPECT_EQ(*box->enqueue(identify("a"), kT0), 1u);
  EXPECT_EQ(*box->enqueue(reorg::GoalAchieved{reorg::GoalId{4}}, kT0), 2u);
  auto first = box->due(kT0);
  ASSERT_EQ(first.size(), 2u);
  EXPECT_EQ(first[0].sender, "bridge/p1");
  EXPECT_EQ(first[0].seq, 1u);
  EXPECT_FALSE(first[0].resend);
  EXPECT_TRUE(box->due(kT0 + 499ms).empty());
  auto again = box->due(kT0 + 500ms);
  ASSERT_EQ(again.size(), 2u);
  EXPECT_TRUE(again[0].resend);
}

TEST(Outbox, AWatermarkAcknowledgesEverySeqUpToIt) {
  MemoryStateStore store;
  auto box = *Outbox::open("bridge/p1", store);
  for (int i = 0; i < 5; ++i) (void)*box.enqueue(identify(fmt::format("o{}", i)), kT0);
  ASSERT_TRUE(box.acknowledge(3).has_value());
  EXPECT_EQ(box.pending(), 2u);
  auto due = box.due(kT0);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].seq, 4u);
  EXPECT_EQ(due[1].seq, 5u);
  ASSERT_TRUE(box.acknowledge(2).has_value()) << "an older watermark is ignored";
  EXPECT_EQ(box.acked(), 3u);
  ASSERT_TRUE(box.acknowledge(5).has_value());
  EXPECT_EQ(box.pending(), 0u);
  EXPECT_TRUE(box.due(kT0 + 1h).empty());
}

TEST(Outbox, ARestartedBridgeContinuesNumberingAndResendsWhatIsPending) {
  TempDir dir;
  const std::string path = dir.file("p1.outbox.json");
  {
    FileStateStore store{path};
    auto box = *Outbox::open("bridge/p1", store);
    (void)*box.enqueue(identify("a"), kT0);
    (void)*box.enqueue(identify("b"), kT0);
    (void)*box.enqueue(reorg::GoalFailed{reorg::GoalId{9}}, kT0);
    (void)box.due(kT0);
    ASSERT_TRUE(box.acknowledge(1).has_value());
  }  // the bridge dies
  EXPECT_FALSE(fs::exists(path + ".tmp")) << "the temporary file was renamed over the state file";
  FileStateStore store{path};
  auto box = Outbox::open("bridge/p1", store);
  ASSERT_TRUE(box.has_value()) << box.error().message;
  EXPECT_EQ(box->next_seq(), 4u);
  EXPECT_EQ(box->acked(), 1u);
  auto due = box->due(kT0 + 1s);
  ASSERT_EQ(due.size(), 2u) << "pending messages are sent again at once";
  EXPECT_EQ(due[0].seq, 2u);
  const auto& ev = std::get<reorg::AppEvent>(due[0].body);
  EXPECT_EQ(ev.cls.value(), "identify");
  EXPECT_EQ(std::get<std::string>(ev.params.at("object")), "b");
  EXPECT_EQ(std::get<reorg::Point>(ev.params.at("position")), (reorg::Point{1.5, -2}));
  EXPECT_EQ(ev.pursued, reorg::GoalId{4});
  EXPECT_EQ(std::get<reorg::GoalFailed>(due[1].body).goal, reorg::GoalId{9});
  EXPECT_EQ(*box->enqueue(identify("c"), kT0 + 2s), 4u) << "no number is reused";
}

TEST(Outbox, AWatermarkBeyondTheStateMovesNumberingPastIt) {
  MemoryStateStore store;  // e.g. the state file was lost
  auto box = *Outbox::open("bridge/p1", store);
  ASSERT_TRUE(box.acknowledge(41).has_value());
  EXPECT_EQ(*box.enqueue(identify("a"), kT0), 42u);
}

TEST(Outbox, AStateFileOfAnotherSenderIsRefused) {
  MemoryStateStore store;
  {
    auto box = *Outbox::open("bridge/p1", store);
    (void)*box.enqueue(identify("a"), kT0);
  }
  auto other = Outbox::open("bridge/p2", store);
  ASSERT_FALSE(other.has_value());
  EXPECT_EQ(other.error().code, ErrorCode::kConflict);
}

TEST(Outbox, ACorruptStateFileIsRefused) {
  TempDir dir;
  const std::string path = dir.file("bad.json");
  for (const char* text : {"{not json", "[]", R"({"version":1,"sender":"bridge/p1","next_seq":1,"acked":5,"pending":[]})",
                           R"({"version":1,"sender":"bridge/p1","next_seq":3,"acked":0,"pending":[{"seq":7,"input":{}}]})"}) {
    std::ofstream{path} << text;
    FileStateStore store{path};
    auto box = Outbox::open("bridge/p1", store);
    ASSERT_FALSE(box.has_value()) << text;
    EXPECT_EQ(box.error().code, ErrorCode::kInvalidInput) << text;
  }
}

TEST(Outbox, AFailedSaveHandsNothingOutAndKeepsTheNumber) {
  MemoryStateStore store;
  auto box = *Outbox::open("bridge/p1", store);
  store.fail_saves = true;
  auto r = box.enqueue(identify("a"), kT0);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_TRUE(box.due(kT0).empty());
  store.fail_saves = false;
  EXPECT_EQ(*box.enqueue(identify("a"), kT0), 1u);
}

TEST(Outbox, AStateFileInAMissingFolderIsAnIoError) {
  FileStateStore store{"/nonexistent-cadre-dir/x.json"};
  auto box = *Outbox::open("bridge/p1", store);
  auto r = box.enqueue(identify("a"), kT0);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("/nonexistent-cadre-dir/x.json.tmp"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace cadre::bridge
