// Every cadre topic, writer -> reader on loopback with its profile QoS: the C++ message that
// goes in (to_wire) is the one that comes out (from_wire) in another participant.
#include <string>

#include <gtest/gtest.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/testing/dds_domain.hpp"
#include "component_support.hpp"

namespace cadre::component {
namespace {

using namespace cadre::dds;
using namespace cadre::reorg;
using namespace cadre::reorg::wire;

class Topics : public ::testing::Test {
 protected:
  void SetUp() override {
    auto w = Participant::create(domain_, named("writer-side"));
    ASSERT_TRUE(w) << w.error().message;
    writer_pp_.emplace(std::move(*w));
    auto r = Participant::create(domain_, named("reader-side"));
    ASSERT_TRUE(r) << r.error().message;
    reader_pp_.emplace(std::move(*r));
    auto ws = Waitset::create(*reader_pp_);
    ASSERT_TRUE(ws) << ws.error().message;
    ws_.emplace(std::move(*ws));
  }
  void TearDown() override {
    ws_.reset();
    reader_pp_.reset();
    writer_pp_.reset();
  }

  // Writes `message` and returns what the other participant's reader maps back.
  template <typename T, typename Message>
  std::optional<Message> round_trip(std::string_view base, const dds_topic_descriptor_t& desc, const Qos& topic_qos,
                                    const Qos& writer_qos, const Message& message) {
    const std::string name = testing::unique_topic_name(base);
    auto wt = Topic<T>::create(*writer_pp_, name, desc, topic_qos);
    auto rt = Topic<T>::create(*reader_pp_, name, desc, topic_qos);
    EXPECT_TRUE(wt && rt);
    if (!wt || !rt) return std::nullopt;
    auto reader = Reader<T>::create(*reader_pp_, *rt);
    auto writer = Writer<T>::create(*writer_pp_, *wt, writer_qos);
    EXPECT_TRUE(reader && writer);
    if (!reader || !writer) return std::nullopt;
    auto rc = ReadCondition::create(reader->handle());
    EXPECT_TRUE(rc && ws_->attach(rc->handle(), 1));

    EXPECT_TRUE(writer->write(*to_wire(message)));
    auto got = take_first(*reader, *ws_, *rc, [](const SampleRef<T>& s) -> std::optional<Message> {
      if (!s.valid()) return std::nullopt;
      auto m = from_wire(s.data());
      EXPECT_TRUE(m) << m.error().message;
      if (!m) return std::nullopt;
      return std::move(*m);
    });
    EXPECT_TRUE(ws_->detach(rc->handle()));
    return got;
  }

  const std::uint32_t domain_ = testing::unique_domain_id();
  std::optional<Participant> writer_pp_;
  std::optional<Participant> reader_pp_;
  std::optional<Waitset> ws_;
};

const Params kParams{{"area", Value{Polygon{{0, 0}, {10, 0}, {10, 10}}}},
                     {"object", Value{std::string{"obj-3"}}},
                     {"position", Value{Point{1, 2}}},
                     {"count", Value{std::int64_t{3}}},
                     {"ratio", Value{0.5}},
                     {"flag", Value{true}}};

TEST_F(Topics, AgentStateRoundTrips) {
  AgentStateMessage m;
  m.agent = Agent{AgentId{"patroller-1"}, {AgentTypeId{"Patroller"}}, {{CapabilityId{"Movement"}, 0.75}}, {}};
  m.pose = Pose{1, 2, 0.5};
  m.status = agent_status::kReady;
  m.heartbeat = 9;
  auto got = round_trip<cadre_AgentState>(kAgentsTopic, cadre_AgentState_desc, profiles::state_topic(),
                                          profiles::liveliness_writer("patroller-1"), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->agent.id, m.agent.id);
  EXPECT_EQ(got->agent.types, m.agent.types);
  EXPECT_EQ(got->agent.possesses, m.agent.possesses);
  EXPECT_EQ(got->pose, m.pose);
  EXPECT_EQ(got->heartbeat, 9u);
}

TEST_F(Topics, EventRoundTrips) {
  const EventMessage m{SenderId{"patroller-1"}, 4, AppEvent{EventClassId{"identify"}, kParams, GoalId{7}}};
  auto got = round_trip<cadre_Event>(kEventsTopic, cadre_Event_desc, profiles::queue_topic(),
                                     profiles::sender_writer("patroller-1"), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->source, m.source);
  EXPECT_EQ(got->seq, 4u);
  EXPECT_EQ(std::get<AppEvent>(got->body).params, kParams);
  EXPECT_EQ(std::get<AppEvent>(got->body).pursued, GoalId{7});
}

TEST_F(Topics, GoalInstanceRoundTrips) {
  const GoalMessage m{2, GoalInstance{GoalId{7}, GoalClassId{"PatrolArea"}, kParams, GoalId{3}, {}, GoalState::kActive}};
  auto got = round_trip<cadre_GoalInstance>(kGoalsTopic, cadre_GoalInstance_desc, profiles::owned_topic(),
                                            profiles::replica_writer("reorg-a", 10), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->epoch, 2u);
  EXPECT_EQ(got->goal.id, GoalId{7});
  EXPECT_EQ(got->goal.params, kParams);
  EXPECT_EQ(got->goal.parent, std::optional<GoalId>{GoalId{3}});
  EXPECT_EQ(got->goal.state, GoalState::kActive);
}

TEST_F(Topics, AssignmentRoundTrips) {
  const AssignmentMessage m{2, Assignment{AgentId{"patroller-1"}, RoleId{"Patroller"}, GoalId{7}, 1'000'000},
                            GoalClassId{"PatrolArea"}, kParams};
  auto got = round_trip<cadre_Assignment>(kAssignmentsTopic, cadre_Assignment_desc, profiles::owned_topic(),
                                          profiles::replica_writer("reorg-a", 10), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->assignment, m.assignment);
  EXPECT_EQ(got->params, kParams);
}

TEST_F(Topics, OperatorCommandRoundTrips) {
  CommandMessage m;
  m.console = SenderId{"console-1"};
  m.seq = 12;
  m.kind = CommandKind::kIdentify;
  m.input = AppEvent{EventClassId{"defuse"}, kParams, GoalId{9}};
  m.identification = Identification{ObjectId{"obj-3"}, ObjectClass::kIed};
  m.note = "looks like one";
  auto got = round_trip<cadre_OperatorCommand>(kCommandsTopic, cadre_OperatorCommand_desc, profiles::queue_topic(),
                                               profiles::sender_writer("console-1"), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->kind, CommandKind::kIdentify);
  EXPECT_EQ(std::get<AppEvent>(got->input).params, kParams);
  EXPECT_EQ(got->identification, m.identification);
  EXPECT_EQ(got->note, m.note);
}

TEST_F(Topics, AckRoundTrips) {
  const AckMessage m{SenderId{"patroller-1"}, 4, 2, ReplicaId{"reorg-a"}, 3, "unknown event class 'x'", 1734400000000, 0};
  auto got = round_trip<cadre_Ack>(kAcksTopic, cadre_Ack_desc, profiles::owned_topic(),
                                   profiles::replica_writer("reorg-a", 10), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, m);
}

TEST_F(Topics, ObjectReportRoundTrips) {
  const ObjectReportMessage m{ObjectId{"obj-3"}, Point{4, 5}, ObjectClass::kSuspicious, 0.6, AgentId{"patroller-1"},
                              true};
  auto got = round_trip<cadre_ObjectReport>(kObjectsTopic, cadre_ObjectReport_desc, profiles::state_topic(),
                                            profiles::sender_writer("patroller-1"), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, m);
}

TEST_F(Topics, ReplicaStatusRoundTrips) {
  const ReplicaStatusMessage m{ReplicaId{"reorg-a"}, 3, true, 40, 0x1234, 0x5678, ReplicaId{"reorg-a"}, 41,
                               {"reorg-a:voter", "reorg-b:voter"}};
  auto got = round_trip<cadre_ReplicaStatus>(kReplicasTopic, cadre_ReplicaStatus_desc, profiles::state_topic(),
                                             profiles::liveliness_writer("reorg-a"), m);
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, m);
}

}  // namespace
}  // namespace cadre::component
