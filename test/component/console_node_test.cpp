// ConsoleNode (operator_console/dds) on real DDS against a stand-in service in the test: its
// commands carry its incarnation; acks of another incarnation (a previous run of the same stable
// console id) or of an older term do not complete a command; a refusal (min_incarnation) starts a
// new incarnation, renumbers the queued commands from 1 and resends them; their outcomes keep the
// numbers submit() gave. Samples are delivered (acknowledged by the node's reader) before a poll.
// And the console's agent announces the types, possesses and pose it is configured with.
#include "cadre/console/dds/console_node.hpp"

#include <chrono>
#include <optional>
#include <thread>

#include <gtest/gtest.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/testing/dds_domain.hpp"

namespace cadre::console::dds {
namespace {

using namespace std::chrono_literals;
namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

constexpr auto kTimeout = 5s;
constexpr std::uint64_t kInc = 1'734'400'000'000;
const std::string kId = "console/alice@laptop";

wire::AckMessage ack(std::uint64_t term, std::uint64_t incarnation, std::uint64_t applied) {
  wire::AckMessage m;
  m.source = wire::SenderId{kId};
  m.applied = applied;
  m.epoch = term;
  m.replica = wire::ReplicaId{"r1"};
  m.incarnation = incarnation;
  return m;
}

Outgoing reorganize(std::string note) {
  Outgoing o;
  o.note = std::move(note);
  return o;
}

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

class ConsoleNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = cadre::testing::unique_domain_id();
    model_.emplace("", now_ms());
    NodeConfig c;
    c.console_id = kId;
    c.incarnation = kInc;
    c.domain_id = domain_;
    c.resend_ms = 60'000;  // no resends during a test: every write seen is a first send
    auto node = ConsoleNode::create(c, *model_);
    ASSERT_TRUE(node.has_value()) << node.error().message;
    node_ = std::move(*node);
    auto pp = cd::Participant::create(domain_);
    ASSERT_TRUE(pp.has_value());
    pp_.emplace(std::move(*pp));
    acks_topic_.emplace(
        *cd::Topic<cadre_Ack>::create(*pp_, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic()));
    commands_topic_.emplace(*cd::Topic<cadre_OperatorCommand>::create(
        *pp_, cd::kCommandsTopic, cadre_OperatorCommand_desc, cd::profiles::queue_topic()));
    acks_.emplace(*cd::Writer<cadre_Ack>::create(*pp_, *acks_topic_, cd::profiles::replica_writer("r1", 5)));
    commands_.emplace(*cd::Reader<cadre_OperatorCommand>::create(*pp_, *commands_topic_));
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      if (auto n = acks_->matched_readers(); n && *n >= 1) break;
      std::this_thread::sleep_for(5ms);
    }
  }

  void deliver(const wire::AckMessage& m) {
    auto sample = wire::to_wire(m);
    ASSERT_TRUE(acks_->write(*sample).has_value());
    auto acked = acks_->wait_for_acks(std::chrono::duration_cast<cd::Duration>(kTimeout));
    ASSERT_TRUE(acked.has_value() && *acked);
    ASSERT_TRUE(node_->poll(now_ms()).has_value());
  }

  std::optional<wire::CommandMessage> next_command() {
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    while (std::chrono::steady_clock::now() < deadline) {
      std::optional<wire::CommandMessage> got;
      (void)commands_->for_each_taken([&](auto s) {
        if (!s.valid() || got) return;
        if (auto m = wire::from_wire(s.data())) got = std::move(*m);
      });
      if (got) return got;
      std::this_thread::sleep_for(5ms);
    }
    return std::nullopt;
  }

  std::uint32_t domain_ = 0;
  std::optional<Model> model_;
  std::unique_ptr<ConsoleNode> node_;
  std::optional<cd::Participant> pp_;
  std::optional<cd::Topic<cadre_Ack>> acks_topic_;
  std::optional<cd::Topic<cadre_OperatorCommand>> commands_topic_;
  std::optional<cd::Writer<cadre_Ack>> acks_;
  std::optional<cd::Reader<cadre_OperatorCommand>> commands_;
};

TEST_F(ConsoleNodeTest, CommandsCarryTheIncarnationAndOnlyItsAcksComplete) {
  const std::uint64_t n = node_->submit(reorganize("reorganize"));
  ASSERT_TRUE(node_->poll(now_ms()).has_value());
  auto c = next_command();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->console.value(), kId);
  EXPECT_EQ(c->incarnation, kInc);
  EXPECT_EQ(c->seq, 1u);

  deliver(ack(5, kInc - 1, 1));  // the previous run's last ack of this console id
  EXPECT_FALSE(node_->outcome(n)) << "an ack of another incarnation completed the command";
  deliver(ack(6, kInc, 0));
  deliver(ack(5, kInc, 1));  // an older term's
  EXPECT_FALSE(node_->outcome(n)) << "an ack of an older term completed the command";
  deliver(ack(6, kInc, 1));
  auto o = node_->outcome(n);
  ASSERT_TRUE(o.has_value());
  EXPECT_FALSE(o->rejected);
}

TEST_F(ConsoleNodeTest, ARefusalRenumbersTheQueuedCommandsUnderANewIncarnation) {
  const std::uint64_t first = node_->submit(reorganize("first"));
  const std::uint64_t second = node_->submit(reorganize("second"));
  ASSERT_TRUE(node_->poll(now_ms()).has_value());
  auto c = next_command();
  ASSERT_TRUE(c.has_value());
  ASSERT_EQ(c->seq, 1u);

  wire::AckMessage refusal = ack(5, kInc, 0);
  constexpr std::uint64_t kFloor = 4'000'000'000'000;  // the service's expiry floor (2096: above the clock)
  refusal.min_incarnation = kFloor;
  refusal.rejected_reason = "the sender is not known";
  deliver(refusal);
  EXPECT_EQ(node_->incarnation(), kFloor + 1) << "above the floor, which is above the clock";
  EXPECT_FALSE(node_->outcome(first)) << "a refused command is neither applied nor rejected";
  c = next_command();  // sent again at once, under the new incarnation
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->incarnation, kFloor + 1);
  EXPECT_EQ(c->seq, 1u);
  EXPECT_EQ(c->note, "first");

  deliver(ack(5, kFloor + 1, 1));
  auto o = node_->outcome(first);
  ASSERT_TRUE(o.has_value());
  EXPECT_FALSE(o->rejected);
  EXPECT_EQ(o->seq, first);
  c = next_command();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->seq, 2u);
  EXPECT_EQ(c->note, "second");
  wire::AckMessage rejected = ack(5, kFloor + 1, 2);
  rejected.rejected_seq = 2;
  rejected.rejected_reason = "no such goal";
  deliver(rejected);
  o = node_->outcome(second);
  ASSERT_TRUE(o.has_value());
  EXPECT_TRUE(o->rejected);
  EXPECT_EQ(o->reason, "no such goal");
  bool noted = false;
  for (const auto& e : model_->events()) noted = noted || e.kind == EventKind::kIncarnation;
  EXPECT_TRUE(noted) << "the renewal is shown to the operator";
}

// The console's agent announces the types, possesses and pose it is given (the app: the
// organization's console.agent_type, that type's possesses, --pose); the model knows whether it
// has a pose (the map leaves it out without one).
TEST(ConsoleNodeAgent, TheConsolesAgentAnnouncesItsTypePossessesAndPose) {
  const std::uint32_t domain = cadre::testing::unique_domain_id();
  Model model{"laptop", now_ms()};
  NodeConfig c;
  c.console_id = kId;
  c.incarnation = kInc;
  c.domain_id = domain;
  c.agent_id = "laptop";
  c.agent_types = {"Operator"};
  c.possesses = {{"Talk", 1.0}, {"Map", 0.5}};
  c.pose = Pose{3.5, -2.0, 0.25};
  auto node = ConsoleNode::create(c, model);
  ASSERT_TRUE(node.has_value()) << node.error().message;
  ASSERT_TRUE(model.own_pose().has_value());
  EXPECT_EQ(model.own_pose()->x, 3.5);

  auto pp = cd::Participant::create(domain);
  ASSERT_TRUE(pp.has_value());
  auto topic = cd::Topic<cadre_AgentState>::create(*pp, cd::kAgentsTopic, cadre_AgentState_desc,
                                                   cd::profiles::state_topic());
  ASSERT_TRUE(topic.has_value());
  auto reader = cd::Reader<cadre_AgentState>::create(*pp, *topic);
  ASSERT_TRUE(reader.has_value());
  std::optional<wire::AgentStateMessage> seen;
  const auto until = std::chrono::steady_clock::now() + kTimeout;  // a bound, never an expected latency
  while (!seen && std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE((*node)->poll(now_ms()).has_value());
    (void)reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      if (auto m = wire::from_wire(s.data()); m && m->agent.id.value() == "laptop") seen = std::move(*m);
    });
    std::this_thread::sleep_for(20ms);
  }
  ASSERT_TRUE(seen.has_value()) << "the console's agent was not announced";
  EXPECT_EQ(seen->pose.x, 3.5);
  EXPECT_EQ(seen->pose.y, -2.0);
  EXPECT_EQ(seen->pose.theta, 0.25);
  ASSERT_EQ(seen->agent.types.size(), 1u);
  EXPECT_EQ(seen->agent.types[0].value(), "Operator");
  EXPECT_EQ(seen->agent.possesses.size(), 2u);
  EXPECT_EQ(seen->agent.possesses.at(cadre::reorg::CapabilityId{"Map"}), 0.5);

  // Without a pose: the model is told so.
  Model bare{"laptop-2", now_ms()};
  c.agent_id = "laptop-2";
  c.console_id = kId + "/2";
  c.pose.reset();
  auto other = ConsoleNode::create(c, bare);
  ASSERT_TRUE(other.has_value()) << other.error().message;
  EXPECT_FALSE(bare.own_pose().has_value());
}

}  // namespace
}  // namespace cadre::console::dds
