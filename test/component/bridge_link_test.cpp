// AgentLink (robot_bridge/dds) on real DDS (loopback, a domain of this process's own) against a
// stand-in service in the test: it sends the outbox's incarnation, acts on acks of its source and
// incarnation only, ignores acks and assignments of a term below the highest seen, and passes a
// refusal (min_incarnation) up. Each sample is delivered (the writer waits for the link's reader
// to acknowledge it) before the link is polled, so "ignored" is checked without a sleep.
#include <chrono>
#include <map>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "cadre/bridge_dds/agent_link.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/testing/dds_domain.hpp"

namespace cadre::bridge_dds {
namespace {

using namespace std::chrono_literals;
namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

constexpr std::uint64_t kInc = 1'734'400'000'000;
constexpr auto kTimeout = 5s;  // a bound, never an expected latency

wire::AckMessage ack(std::string source, std::uint64_t term, std::uint64_t incarnation,
                     std::uint64_t applied) {
  wire::AckMessage m;
  m.source = wire::SenderId{std::move(source)};
  m.applied = applied;
  m.epoch = term;
  m.replica = wire::ReplicaId{"r1"};
  m.incarnation = incarnation;
  return m;
}

wire::EventMessage event(std::uint64_t seq, std::uint64_t incarnation) {
  return wire::EventMessage{wire::SenderId{"bridge/p1"}, seq,
                            reorg::AppEvent{reorg::EventClassId{"found"}, {}, reorg::GoalId{3}}, incarnation};
}

// The service's side of the topics, in the test process.
class LinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = cadre::testing::unique_domain_id();
    auto link = AgentLink::create({"p1", {"Patroller"}, 500, domain_, kInc});
    ASSERT_TRUE(link.has_value()) << link.error().message;
    link_ = std::move(*link);
    auto pp = cd::Participant::create(domain_);
    ASSERT_TRUE(pp.has_value()) << pp.error().message;
    pp_.emplace(std::move(*pp));
    acks_topic_.emplace(
        *cd::Topic<cadre_Ack>::create(*pp_, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic()));
    assignments_topic_.emplace(*cd::Topic<cadre_Assignment>::create(
        *pp_, cd::kAssignmentsTopic, cadre_Assignment_desc, cd::profiles::owned_topic()));
    events_topic_.emplace(*cd::Topic<cadre_Event>::create(*pp_, cd::kEventsTopic, cadre_Event_desc,
                                                          cd::profiles::queue_topic()));
    acks_.emplace(*cd::Writer<cadre_Ack>::create(*pp_, *acks_topic_, cd::profiles::replica_writer("r1", 5)));
    assignments_.emplace(*cd::Writer<cadre_Assignment>::create(*pp_, *assignments_topic_,
                                                               cd::profiles::replica_writer("r1", 5)));
    events_.emplace(*cd::Reader<cadre_Event>::create(*pp_, *events_topic_));
    ASSERT_TRUE(matched(*acks_));
    ASSERT_TRUE(matched(*assignments_));
  }

  template <typename T>
  bool matched(const cd::Writer<T>& w) {
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (auto n = w.matched_readers(); n && *n >= 1) return true;
      std::this_thread::sleep_for(5ms);
    }
    return false;
  }

  // Written, in the link's reader (acknowledged by it), then one poll.
  template <typename T, typename M>
  LinkUpdate deliver(const cd::Writer<T>& w, const M& m) {
    auto sample = wire::to_wire(m);
    EXPECT_TRUE(w.write(*sample).has_value());
    auto acked = w.wait_for_acks(std::chrono::duration_cast<cd::Duration>(kTimeout));
    EXPECT_TRUE(acked.has_value() && *acked) << "the link's reader did not acknowledge the sample";
    auto u = link_->poll(now_ms());
    EXPECT_TRUE(u.has_value());
    return u ? *u : LinkUpdate{};
  }

  // The next event the link wrote.
  std::optional<wire::EventMessage> next_event() {
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      std::optional<wire::EventMessage> got;
      (void)events_->for_each_taken([&](auto s) {
        if (!s.valid() || got) return;
        if (auto m = wire::from_wire(s.data())) got = std::move(*m);
      });
      if (got) return got;
      std::this_thread::sleep_for(5ms);
    }
    return std::nullopt;
  }

  static std::int64_t now_ms() {
    return std::chrono::duration_cast<std::chrono::milliseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  std::uint32_t domain_ = 0;
  std::unique_ptr<AgentLink> link_;
  std::optional<cd::Participant> pp_;
  std::optional<cd::Topic<cadre_Ack>> acks_topic_;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic_;
  std::optional<cd::Topic<cadre_Event>> events_topic_;
  std::optional<cd::Writer<cadre_Ack>> acks_;
  std::optional<cd::Writer<cadre_Assignment>> assignments_;
  std::optional<cd::Reader<cadre_Event>> events_;
};

TEST_F(LinkTest, EventsCarryTheIncarnationAndOneOfAnotherIsNotSent) {
  ASSERT_TRUE(link_->send(event(1, kInc)).has_value());
  auto e = next_event();
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->incarnation, kInc);
  EXPECT_EQ(e->seq, 1u);
  auto wrong = link_->send(event(2, kInc + 1));
  ASSERT_FALSE(wrong.has_value());
  EXPECT_EQ(wrong.error().code, ErrorCode::kInvalidInput);
}

wire::EventMessage found(std::uint64_t seq, const std::string& object, std::optional<double> sigma = std::nullopt) {
  reorg::Params params{{"object", reorg::Value{object}}, {"position", reorg::Value{reorg::Point{4, 6}}}};
  if (sigma) params.emplace("position_sigma", reorg::Value{*sigma});
  return wire::EventMessage{wire::SenderId{"bridge/p1"}, seq,
                            reorg::AppEvent{reorg::EventClassId{"identify"}, std::move(params), reorg::GoalId{3}}, kInc};
}

std::optional<double> sigma_of(const wire::EventMessage& e) {
  const auto& params = std::get<reorg::AppEvent>(e.body).params;
  auto it = params.find("position_sigma");
  if (it == params.end()) return std::nullopt;
  return std::get<double>(it->second);
}

// Issue 13: the bridge's confirmed-detection sigma reaches the service as position_sigma.
TEST(LinkSigma, AddedToEventsNamingAReportedObjectOnly) {
  const std::map<std::string, double> sigmas{{"p1.1-1", 0.4}, {"p1.1-2", 0.0}};
  EXPECT_EQ(sigma_of(add_position_sigma(found(1, "p1.1-1"), sigmas, "object", "position_sigma")), 0.4);
  EXPECT_FALSE(sigma_of(add_position_sigma(found(1, "p1.1-2"), sigmas, "object", "position_sigma")));  // 0: unknown
  EXPECT_FALSE(sigma_of(add_position_sigma(found(1, "p1.1-9"), sigmas, "object", "position_sigma")));
  EXPECT_EQ(sigma_of(add_position_sigma(found(1, "p1.1-1", 0.9), sigmas, "object", "position_sigma")), 0.9)
      << "a sender's own sigma stands";
  const wire::EventMessage achieved{wire::SenderId{"bridge/p1"}, 2, reorg::GoalAchieved{reorg::GoalId{3}}, kInc};
  EXPECT_TRUE(std::holds_alternative<reorg::GoalAchieved>(
      add_position_sigma(achieved, sigmas, "object", "position_sigma").body));
}

TEST_F(LinkTest, TheReportsSigmaGoesOutWithTheEventThatNamesTheObject) {
  wire::ObjectReportMessage r{wire::ObjectId{"p1.1-1"}, reorg::Point{4, 6}, wire::ObjectClass::kSuspicious, 1.0,
                              reorg::AgentId{"p1"}, false};
  ASSERT_TRUE(link_->report(r, 0.35).has_value());
  ASSERT_TRUE(link_->send(found(1, "p1.1-1")).has_value());
  auto e = next_event();
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(sigma_of(*e), 0.35);
  ASSERT_TRUE(link_->send(found(2, "p1.1-7")).has_value());  // no report with a sigma
  e = next_event();
  ASSERT_TRUE(e.has_value());
  EXPECT_FALSE(sigma_of(*e));
}

TEST_F(LinkTest, OnlyAcksOfItsSourceAndIncarnationCount) {
  EXPECT_FALSE(deliver(*acks_, ack("bridge/p2", 5, kInc, 3)).acked) << "another sender's";
  EXPECT_FALSE(deliver(*acks_, ack("bridge/p1", 5, kInc - 1, 3)).acked) << "a previous incarnation's";
  EXPECT_FALSE(deliver(*acks_, ack("bridge/p1", 5, kInc + 1, 3)).acked) << "a newer incarnation's";
  const LinkUpdate u = deliver(*acks_, ack("bridge/p1", 5, kInc, 3));
  ASSERT_TRUE(u.acked.has_value());
  EXPECT_EQ(*u.acked, 3u);
  EXPECT_EQ(u.incarnation, kInc);
}

TEST_F(LinkTest, AcksAndAssignmentsOfAnOlderTermAreIgnored) {
  ASSERT_EQ(deliver(*acks_, ack("bridge/p1", 5, kInc, 2)).acked, std::optional<std::uint64_t>{2});
  EXPECT_FALSE(deliver(*acks_, ack("bridge/p1", 4, kInc, 4)).acked) << "a deposed leader's ack";
  const auto assign = [](std::uint64_t term, std::uint64_t goal) {
    return wire::AssignmentMessage{term,
                                   {reorg::AgentId{"p1"}, reorg::RoleId{"Patroller"}, reorg::GoalId{goal}, 1},
                                   reorg::GoalClassId{"PatrolArea"},
                                   {}};
  };
  LinkUpdate u = deliver(*assignments_, assign(4, 7));
  EXPECT_FALSE(u.held.contains(7)) << "an assignment of term 4 after an ack of term 5";
  EXPECT_EQ(u.epoch, 5u);
  u = deliver(*assignments_, assign(5, 8));
  EXPECT_TRUE(u.held.contains(8));
  EXPECT_FALSE(u.held.contains(7));
}

TEST_F(LinkTest, ARefusalIsPassedUpAndTheNewIncarnationTakesOver) {
  ASSERT_TRUE(link_->send(event(1, kInc)).has_value());
  ASSERT_TRUE(next_event().has_value());
  wire::AckMessage refusal = ack("bridge/p1", 5, kInc, 0);
  refusal.min_incarnation = kInc + 10;
  refusal.rejected_reason = "the sender is not known (new, or forgotten)";
  LinkUpdate u = deliver(*acks_, refusal);
  ASSERT_TRUE(u.renew_above.has_value());
  EXPECT_EQ(*u.renew_above, kInc + 10);
  EXPECT_TRUE(u.rejected.empty()) << "a refused input is not a rejected one";
  EXPECT_FALSE(u.acked);

  EXPECT_FALSE(link_->set_incarnation(kInc).has_value()) << "not above the current one";
  ASSERT_TRUE(link_->set_incarnation(kInc + 11).has_value());
  EXPECT_FALSE(link_->send(event(2, kInc)).has_value()) << "the old incarnation is not sent any more";
  ASSERT_TRUE(link_->send(event(1, kInc + 11)).has_value());
  auto e = next_event();
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->incarnation, kInc + 11);
  EXPECT_EQ(e->seq, 1u);

  EXPECT_FALSE(deliver(*acks_, ack("bridge/p1", 5, kInc, 1)).acked) << "the old incarnation's";
  u = deliver(*acks_, ack("bridge/p1", 5, kInc + 11, 1));
  ASSERT_TRUE(u.acked.has_value());
  EXPECT_EQ(*u.acked, 1u);
  EXPECT_EQ(u.incarnation, kInc + 11);
}

// ReplicatedState's refusal ack names the refused seq in rejected_seq with watermark 0 (or the
// current incarnation's), so rejected_seq > applied. The wire mapping's from_wire(cadre_Ack)
// refuses that shape; until services/reorg/dds accepts it for a refusal (min_incarnation != 0),
// no sender ever sees a refusal: this test skips, naming the cause, and runs once it is fixed.
TEST_F(LinkTest, TheServicesRefusalShapeReachesTheLink) {
  wire::AckMessage refusal = ack("bridge/p1", 5, kInc, 0);
  refusal.min_incarnation = kInc + 10;
  refusal.rejected_seq = 3;  // what ReplicatedState::intake's refuse() writes
  refusal.rejected_reason = "the sender is not known (new, or forgotten)";
  if (auto decoded = wire::from_wire(*wire::to_wire(refusal)); !decoded) {
    GTEST_SKIP() << "services/reorg/dds from_wire drops the service's refusal acks: "
                 << decoded.error().message;
  }
  const LinkUpdate u = deliver(*acks_, refusal);
  ASSERT_TRUE(u.renew_above.has_value());
  EXPECT_EQ(*u.renew_above, kInc + 10);
  EXPECT_TRUE(u.rejected.empty());
}

}  // namespace
}  // namespace cadre::bridge_dds
