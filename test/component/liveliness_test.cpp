// LivelinessTracker against writers that die: in another process (kill -9, SIGSTOP/SIGCONT)
// and in this one (graceful delete). Every loss is reported by the writer's id, also after the
// writer is gone. Measured times are printed, never asserted.
#include <csignal>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "cadre/agents.h"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/liveliness.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/testing/dds_domain.hpp"
#include "component_support.hpp"

namespace cadre::component {
namespace {

using namespace cadre::dds;

constexpr int kPeerLeaseMs = 300;
constexpr int kPeerAssertMs = 60;

class Liveliness : public ::testing::Test {
 protected:
  void SetUp() override {
    auto pp = Participant::create(domain_, named("tracker"));
    ASSERT_TRUE(pp) << pp.error().message;
    pp_.emplace(std::move(*pp));
    auto topic = Topic<cadre_AgentState>::create(*pp_, topic_name_, cadre_AgentState_desc, profiles::state_topic());
    ASSERT_TRUE(topic) << topic.error().message;
    topic_.emplace(std::move(*topic));
    auto ws = Waitset::create(*pp_);
    ASSERT_TRUE(ws) << ws.error().message;
    ws_.emplace(std::move(*ws));
  }
  void TearDown() override {
    if (HasFailure() && log_) std::printf("liveliness events:\n%s", log_->history().c_str());
    log_.reset();
    tracker_.reset();  // before the reader and participant it listens to
    reader_.reset();
    ws_.reset();
    topic_.reset();
    pp_.reset();
  }

  void start_tracking() {
    auto rd = Reader<cadre_AgentState>::create(*pp_, *topic_);
    ASSERT_TRUE(rd) << rd.error().message;
    reader_.emplace(std::move(*rd));
    auto tracker = LivelinessTracker::attach(*pp_, reader_->handle());
    ASSERT_TRUE(tracker) << tracker.error().message;
    tracker_ = std::move(*tracker);
    ASSERT_TRUE(ws_->attach(tracker_->condition(), 7));
    log_.emplace(*tracker_, *ws_);
  }

  // write_ms 0: the peer only asserts its liveliness (after its first write).
  std::vector<std::string> peer_args(const std::string& id, bool user_data = true, int write_ms = 0) const {
    std::vector<std::string> a{CADRE_LIVELINESS_PEER, "agent", std::to_string(domain_), topic_name_, id,
                               std::to_string(kPeerLeaseMs), std::to_string(kPeerAssertMs), std::to_string(write_ms)};
    if (!user_data) a.emplace_back("no-user-data");
    return a;
  }

  std::optional<LivenessEvent> wait_for(LivenessChange c, const std::string& id) { return log_->wait_for(c, id); }

  const std::uint32_t domain_ = testing::unique_domain_id();
  const std::string topic_name_ = testing::unique_topic_name("cadre/agents");
  std::optional<Participant> pp_;
  std::optional<Topic<cadre_AgentState>> topic_;
  std::optional<Waitset> ws_;
  std::optional<Reader<cadre_AgentState>> reader_;
  std::unique_ptr<LivelinessTracker> tracker_;
  std::optional<LivenessLog> log_;
};

TEST_F(Liveliness, AWriterProcessKilledWithSigkillIsReportedLostByItsId) {
  start_tracking();
  ChildProcess peer{peer_args("robot-kill")};
  auto seen = wait_for(LivenessChange::kSeen, "robot-kill");
  ASSERT_TRUE(seen) << "the peer never became alive";
  EXPECT_TRUE(tracker_->is_alive("robot-kill"));

  log_->skip();  // only what follows the kill counts
  const auto t0 = Clock::now();
  ASSERT_TRUE(peer.signal(SIGKILL));
  auto lost = wait_for(LivenessChange::kLost, "robot-kill");
  const double ms = ms_since(t0);
  ASSERT_TRUE(lost) << "no loss reported";
  EXPECT_EQ(lost->publication, seen->publication);
  EXPECT_FALSE(tracker_->is_alive("robot-kill"));
  RecordProperty("lost_after_sigkill_ms", std::to_string(ms));
  std::printf("[ measured ] lease %d ms, assert every %d ms: lost %.1f ms after SIGKILL\n", kPeerLeaseMs,
              kPeerAssertMs, ms);
}

TEST_F(Liveliness, AWriterWithoutUserDataIsNamedByItsFirstSamplesKey) {
  start_tracking();
  auto rc = ReadCondition::create(reader_->handle());
  ASSERT_TRUE(rc);
  ASSERT_TRUE(ws_->attach(rc->handle(), 1));
  ChildProcess peer{peer_args("robot-anon", /*user_data=*/false)};

  // The writer is seen before its id is known: the event has its handle and no id.
  auto key = take_first(*reader_, *ws_, *rc, [&](const SampleRef<cadre_AgentState>& s) -> std::optional<std::string> {
    if (!s.valid()) return std::nullopt;
    tracker_->note_sample(s.publication_handle(), s->agent_id);
    return std::string{s->agent_id};
  });
  ASSERT_EQ(key, std::optional<std::string>{"robot-anon"});
  ASSERT_TRUE(wait_for(LivenessChange::kSeen, "robot-anon"));

  log_->skip();
  ASSERT_TRUE(peer.signal(SIGKILL));
  auto lost = wait_for(LivenessChange::kLost, "robot-anon");
  ASSERT_TRUE(lost);
  EXPECT_EQ(tracker_->id_of(lost->publication), std::optional<std::string>{"robot-anon"});
}

// The peer also writes its state every 240 ms, as a bridge does: measured on Cyclone 0.10.2, a
// MANUAL_BY_PARTICIPANT writer whose lease expired while its process was stopped is sometimes
// (about 1 in 6 under CPU load) not reported alive again by dds_assert_liveliness alone, for as
// long as we waited (30 s), while its next dds_write always brings it back.
TEST_F(Liveliness, AStoppedWriterProcessIsLostAndRegainedWhenContinued) {
  start_tracking();
  ChildProcess peer{peer_args("robot-stop", /*user_data=*/true, /*write_ms=*/240)};
  auto seen = wait_for(LivenessChange::kSeen, "robot-stop");
  ASSERT_TRUE(seen);

  log_->skip();  // only what follows the stop counts
  const auto t0 = Clock::now();
  ASSERT_TRUE(peer.signal(SIGSTOP));
  auto lost = wait_for(LivenessChange::kLost, "robot-stop");
  const double lost_ms = ms_since(t0);
  ASSERT_TRUE(peer.signal(SIGCONT));
  const auto t1 = Clock::now();
  ASSERT_TRUE(lost) << "a stopped writer was not reported lost";
  auto regained = wait_for(LivenessChange::kRegained, "robot-stop");
  const double regained_ms = ms_since(t1);
  ASSERT_TRUE(regained) << "a continued writer was not reported regained";
  EXPECT_EQ(regained->publication, seen->publication);  // the same writer came back
  EXPECT_TRUE(tracker_->is_alive("robot-stop"));
  std::printf("[ measured ] lost %.1f ms after SIGSTOP, regained %.1f ms after SIGCONT\n", lost_ms, regained_ms);
}

TEST_F(Liveliness, AWriterDeletedGracefullyIsReportedLostByItsCachedId) {
  start_tracking();
  auto other = Participant::create(domain_, named("writer"));
  ASSERT_TRUE(other);
  auto topic = Topic<cadre_AgentState>::create(*other, topic_name_, cadre_AgentState_desc, profiles::state_topic());
  ASSERT_TRUE(topic);
  auto writer = Writer<cadre_AgentState>::create(*other, *topic, profiles::liveliness_writer("robot-bye", 1s));
  ASSERT_TRUE(writer);
  ASSERT_TRUE(wait_for(LivenessChange::kSeen, "robot-bye"));

  ASSERT_TRUE(writer->reset());  // alive -1, not_alive 0: Cyclone no longer knows whose it was
  auto lost = wait_for(LivenessChange::kLost, "robot-bye");
  ASSERT_TRUE(lost);
  EXPECT_FALSE(tracker_->id_of(lost->publication).has_value());  // forgotten once removed
}

TEST_F(Liveliness, WritersMatchedBeforeTheTrackerIsAttachedAreTracked) {
  auto writer = Writer<cadre_AgentState>::create(*pp_, *topic_, profiles::liveliness_writer("robot-early", 1s));
  ASSERT_TRUE(writer);
  start_tracking();  // the local writer matched inside dds_create_reader, before the listener
  ASSERT_TRUE(wait_for(LivenessChange::kSeen, "robot-early"));
  ASSERT_TRUE(writer->reset());
  EXPECT_TRUE(wait_for(LivenessChange::kLost, "robot-early"));
}

TEST_F(Liveliness, ARestartedAgentIsRegainedUnderItsId) {
  start_tracking();
  {
    ChildProcess first{peer_args("robot-again")};
    ASSERT_TRUE(wait_for(LivenessChange::kSeen, "robot-again"));
    ASSERT_TRUE(first.signal(SIGKILL));
    ASSERT_TRUE(wait_for(LivenessChange::kLost, "robot-again"));
  }
  ChildProcess second{peer_args("robot-again")};
  auto regained = wait_for(LivenessChange::kRegained, "robot-again");
  ASSERT_TRUE(regained) << "a new writer with a known id is a regain, not a first sight";
}

}  // namespace
}  // namespace cadre::component
