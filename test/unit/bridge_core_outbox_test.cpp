// robot_bridge/core outbox: numbering, resend until acknowledged (watermark), persistence across
// a restart (a real file in a temporary folder), failures; incarnations (persisted, acks of
// another incarnation, renewal and renumbering on a refusal, version 1 files); the state
// folder and the state file's lock.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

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
  ASSERT_TRUE(box.acknowledge({box.incarnation(), 3}).has_value());
  EXPECT_EQ(box.pending(), 2u);
  auto due = box.due(kT0);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].seq, 4u);
  EXPECT_EQ(due[1].seq, 5u);
  ASSERT_TRUE(box.acknowledge({box.incarnation(), 2}).has_value()) << "an older watermark is ignored";
  EXPECT_EQ(box.acked(), 3u);
  ASSERT_TRUE(box.acknowledge({box.incarnation(), 5}).has_value());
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
    ASSERT_TRUE(box.acknowledge({box.incarnation(), 1}).has_value());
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
  ASSERT_TRUE(box.acknowledge({box.incarnation(), 41}).has_value());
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
                           R"({"version":1,"sender":"bridge/p1","next_seq":3,"acked":0,"pending":[{"seq":7,"input":{}}]})",
                           R"({"version":2,"sender":"bridge/p1","next_seq":1,"acked":0,"pending":[]})",
                           R"({"version":2,"sender":"bridge/p1","incarnation":0,"next_seq":1,"acked":0,"pending":[]})",
                           R"({"version":3,"sender":"bridge/p1","incarnation":5,"next_seq":1,"acked":0,"pending":[]})"}) {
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

// --- incarnations ----------------------------------------------------------------------------

// A UTC clock the test sets.
struct FakeUtc {
  std::int64_t ms = 1'734'400'000'000;
  [[nodiscard]] std::function<std::int64_t()> clock() {
    return [this] { return ms; };
  }
};

nlohmann::json saved(const MemoryStateStore& store) { return nlohmann::json::parse(store.document.value()); }

TEST(OutboxIncarnation, ANewStateTakesTheUtcClockAndKeepsItAcrossARestart) {
  TempDir dir;
  const std::string path = dir.file("p1.outbox.json");
  FakeUtc utc;
  std::uint64_t first = 0;
  {
    FileStateStore store{path};
    auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
    first = box.incarnation();
    EXPECT_EQ(first, 1'734'400'000'000u);
    (void)*box.enqueue(identify("a"), kT0);
    auto due = box.due(kT0);
    ASSERT_EQ(due.size(), 1u);
    EXPECT_EQ(due[0].incarnation, first) << "what is sent carries the incarnation";
  }
  utc.ms -= 60'000;  // the clock went back; the incarnation is the file's, not the clock's
  FileStateStore store{path};
  auto box = Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  ASSERT_TRUE(box.has_value()) << box.error().message;
  EXPECT_EQ(box->incarnation(), first);
  EXPECT_EQ(box->due(kT0)[0].incarnation, first);
}

TEST(OutboxIncarnation, AnAckOfAnotherIncarnationDropsNothing) {
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  for (int i = 0; i < 3; ++i) (void)*box.enqueue(identify(fmt::format("o{}", i)), kT0);
  for (const std::uint64_t other : {box.incarnation() - 1, box.incarnation() + 1}) {
    auto r = box.acknowledge({other, 3});
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->dropped, 0u);
    EXPECT_FALSE(r->renewal);
    EXPECT_EQ(box.pending(), 3u) << "an ack of incarnation " << other;
  }
  auto mine = box.acknowledge({box.incarnation(), 2});
  ASSERT_TRUE(mine.has_value());
  EXPECT_EQ(mine->dropped, 2u);
  EXPECT_EQ(box.pending(), 1u);
}

TEST(OutboxIncarnation, ARefusalStartsANewIncarnationAboveItAndRenumbersThePendingFromOne) {
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  const std::uint64_t old = box.incarnation();
  for (int i = 1; i <= 5; ++i) (void)*box.enqueue(identify(fmt::format("o{}", i)), kT0);
  (void)box.due(kT0);
  ASSERT_TRUE(box.acknowledge({old, 2}).has_value());  // o1, o2 applied; o3..o5 pending as 3..5

  const std::uint64_t floor = old + 10'000;  // the service's expiry floor, above our clock
  auto r = box.acknowledge({old, 0, floor});
  ASSERT_TRUE(r.has_value()) << r.error().message;
  ASSERT_TRUE(r->renewal.has_value());
  EXPECT_EQ(r->renewal->from, old);
  EXPECT_EQ(r->renewal->to, floor + 1) << "above min_incarnation, though the clock is below it";
  EXPECT_EQ(r->renewal->renumbered, 3u);
  EXPECT_EQ(box.incarnation(), floor + 1);
  EXPECT_EQ(box.acked(), 0u);
  EXPECT_EQ(box.next_seq(), 4u);

  // Persisted before anything is handed out.
  const auto j = saved(store);
  EXPECT_EQ(j["incarnation"], floor + 1);
  EXPECT_EQ(j["next_seq"], 4);
  ASSERT_EQ(j["pending"].size(), 3u);
  EXPECT_EQ(j["pending"][0]["seq"], 1);

  auto due = box.due(kT0 + 1ms);  // not resend_after later: they are new in this incarnation
  ASSERT_EQ(due.size(), 3u);
  for (std::size_t i = 0; i < due.size(); ++i) {
    EXPECT_EQ(due[i].seq, i + 1);
    EXPECT_EQ(due[i].incarnation, floor + 1);
    EXPECT_FALSE(due[i].resend);
    EXPECT_EQ(std::get<std::string>(std::get<reorg::AppEvent>(due[i].body).params.at("object")),
              fmt::format("o{}", i + 3))
        << "in their old order";
  }
  EXPECT_EQ(*box.enqueue(identify("o6"), kT0), 4u);
  ASSERT_TRUE(box.acknowledge({floor + 1, 4}).has_value());
  EXPECT_EQ(box.pending(), 0u) << "the new incarnation's acks count";
}

TEST(OutboxIncarnation, ARefusalOfExactlyOurIncarnationRenews) {
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  const std::uint64_t old = box.incarnation();
  (void)*box.enqueue(identify("a"), kT0);
  utc.ms += 5;
  auto r = box.acknowledge({old, 0, old});  // every incarnation <= min_incarnation is refused
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->renewal.has_value());
  EXPECT_EQ(box.incarnation(), old + 5) << "the clock, being above";
}

TEST(OutboxIncarnation, ANewIncarnationIsAboveTheAcksIncarnationToo) {
  // "older than the current": the service sends min_incarnation = current - 1 and its current
  // incarnation; reusing the current one would make our seq 1 a duplicate of its seq 1.
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  const std::uint64_t current = box.incarnation() + 500;
  (void)*box.enqueue(identify("a"), kT0);
  auto r = box.acknowledge({current, 7, current - 1});
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->renewal.has_value());
  EXPECT_EQ(box.incarnation(), current + 1);
  EXPECT_EQ(box.pending(), 1u) << "the other incarnation's watermark dropped nothing";
}

TEST(OutboxIncarnation, AStaleRefusalOfAnOlderIncarnationChangesNothing) {
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  (void)*box.enqueue(identify("a"), kT0);
  const std::uint64_t mine = box.incarnation();
  const int saves = store.saves;
  auto r = box.acknowledge({mine - 10, 0, mine - 1});  // refused our previous incarnation, late
  ASSERT_TRUE(r.has_value());
  EXPECT_FALSE(r->renewal);
  EXPECT_EQ(box.incarnation(), mine);
  EXPECT_EQ(box.next_seq(), 2u);
  EXPECT_EQ(store.saves, saves);
}

TEST(OutboxIncarnation, ARenewalThatCannotBeWrittenChangesNothingAndSendsNothingNew) {
  MemoryStateStore store;
  FakeUtc utc;
  auto box = *Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  const std::uint64_t old = box.incarnation();
  (void)*box.enqueue(identify("a"), kT0);
  (void)*box.enqueue(identify("b"), kT0);
  (void)box.due(kT0);
  store.fail_saves = true;
  auto r = box.acknowledge({old, 0, old + 100});
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_EQ(box.incarnation(), old);
  EXPECT_EQ(box.next_seq(), 3u);
  EXPECT_TRUE(box.due(kT0 + 1ms).empty()) << "nothing is handed out under an incarnation not on disk";
  auto resent = box.due(kT0 + 1s);
  ASSERT_EQ(resent.size(), 2u);
  EXPECT_EQ(resent[0].incarnation, old);
  store.fail_saves = false;
  auto again = box.acknowledge({old, 0, old + 100});  // the next refusal tries again
  ASSERT_TRUE(again.has_value());
  EXPECT_TRUE(again->renewal.has_value());
}

TEST(OutboxIncarnation, AVersion1FileIsUpgradedToANewIncarnationWithItsPendingRenumbered) {
  TempDir dir;
  const std::string path = dir.file("p1.outbox.json");
  {
    MemoryStateStore mem;  // a version 1 file: the pending inputs, as that version wrote them
    auto box = *Outbox::open("bridge/p1", mem);
    (void)*box.enqueue(identify("x"), kT0);
    (void)*box.enqueue(identify("b"), kT0);
    (void)*box.enqueue(reorg::GoalFailed{reorg::GoalId{9}}, kT0);
    auto j = saved(mem);
    j["version"] = 1;
    j.erase("incarnation");
    j["next_seq"] = 8;
    j["acked"] = 5;
    j["pending"][0]["seq"] = 6;
    j["pending"][1]["seq"] = 7;
    j["pending"].erase(2);
    std::ofstream{path} << j.dump();
  }
  FakeUtc utc;
  FileStateStore store{path};
  auto box = Outbox::open("bridge/p1", store, {.utc_ms = utc.clock()});
  ASSERT_TRUE(box.has_value()) << box.error().message;
  EXPECT_TRUE(box->upgraded());
  EXPECT_EQ(box->incarnation(), static_cast<std::uint64_t>(utc.ms));
  EXPECT_EQ(box->acked(), 0u);
  EXPECT_EQ(box->next_seq(), 3u);
  auto due = box->due(kT0);
  ASSERT_EQ(due.size(), 2u);
  EXPECT_EQ(due[0].seq, 1u);
  EXPECT_EQ(std::get<std::string>(std::get<reorg::AppEvent>(due[0].body).params.at("object")), "x");
  EXPECT_EQ(due[1].seq, 2u);

  std::stringstream text;
  text << std::ifstream{path}.rdbuf();
  const auto j = nlohmann::json::parse(text.str());
  EXPECT_EQ(j["version"], 2) << "the upgrade is written at open";
  EXPECT_EQ(j["incarnation"], utc.ms);
  FileStateStore again{path};
  auto reopened = Outbox::open("bridge/p1", again, {.utc_ms = utc.clock()});
  ASSERT_TRUE(reopened.has_value());
  EXPECT_FALSE(reopened->upgraded());
  EXPECT_EQ(reopened->incarnation(), box->incarnation());
}

TEST(OutboxIncarnation, NextIncarnationIsTheClockButAboveWhatItMustExceed) {
  EXPECT_EQ(next_incarnation(5000), 5000u);
  EXPECT_EQ(next_incarnation(5000, 4999), 5000u);
  EXPECT_EQ(next_incarnation(5000, 5000), 5001u);
  EXPECT_EQ(next_incarnation(5000, 9000), 9001u);
  EXPECT_EQ(next_incarnation(0), 1u) << "never 0";
  EXPECT_EQ(next_incarnation(-7), 1u);
}

// --- the state folder and the lock ------------------------------------------------------------

TEST(StateDir, AMissingFolderIsCreatedWithItsParents) {
  TempDir dir;
  const std::string nested = dir.file("var/lib/cadre");
  ASSERT_TRUE(prepare_state_dir(nested).has_value());
  EXPECT_TRUE(fs::is_directory(nested));
  EXPECT_TRUE(fs::is_empty(nested)) << "the writability probe is removed";
}

TEST(StateDir, AFolderThatCannotBeCreatedIsAnIoErrorNamingIt) {
  TempDir dir;
  const std::string file = dir.file("a-file");
  std::ofstream{file} << "x";
  auto r = prepare_state_dir(file + "/cadre");  // ENOTDIR, also for root
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find(file + "/cadre"), std::string::npos) << r.error().message;
  auto not_dir = prepare_state_dir(file);
  ASSERT_FALSE(not_dir.has_value());
  EXPECT_EQ(not_dir.error().code, ErrorCode::kIo);
}

TEST(StateDir, AFolderThatCannotBeWrittenIsAnIoError) {
  if (::geteuid() == 0) {
    // root writes anywhere but on a read-only file system: /proc is one on every Linux.
    auto r = prepare_state_dir("/proc/self");
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().code, ErrorCode::kIo);
    EXPECT_NE(r.error().message.find("cannot write"), std::string::npos) << r.error().message;
    return;
  }
  TempDir dir;
  const std::string ro = dir.file("ro");
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  auto r = prepare_state_dir(ro);
  fs::permissions(ro, fs::perms::owner_all);
  ASSERT_FALSE(r.has_value());
  EXPECT_EQ(r.error().code, ErrorCode::kIo);
  EXPECT_NE(r.error().message.find("cannot write"), std::string::npos) << r.error().message;
}

TEST(StateDir, RelativeNamesAreUnderTheFolderAndAbsoluteOnesStay) {
  EXPECT_EQ(state_path("/var/lib/cadre", "p1.outbox.json"), "/var/lib/cadre/p1.outbox.json");
  EXPECT_EQ(state_path("/var/lib/cadre", "/srv/p1.json"), "/srv/p1.json");
}

TEST(StateDir, OneProcessAtATimeHoldsAStateFile) {
  TempDir dir;
  const std::string path = dir.file("p1.outbox.json");
  {
    FileStateStore first{path};
    ASSERT_TRUE(first.lock().has_value());
    FileStateStore second{path};  // flock is per open file: like another process's
    auto r = second.lock();
    ASSERT_FALSE(r.has_value()) << "two holders of one state file";
    EXPECT_EQ(r.error().code, ErrorCode::kConflict);
    EXPECT_NE(r.error().message.find("in use by another process"), std::string::npos) << r.error().message;
  }
  FileStateStore again{path};
  EXPECT_TRUE(again.lock().has_value()) << "released with its store";
}

}  // namespace
}  // namespace cadre::bridge
