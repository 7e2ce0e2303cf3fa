// The reorganization service's wire mapping: every mapped type round-trips, and every class of
// bad sample a peer could send is rejected with a reason that names it (no crash, no truncation).
#include "cadre/reorg/dds/mapping.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/control.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg::wire {
namespace {

using ::testing::HasSubstr;

// Replaces a string field of a generated sample (Cyclone-allocated, like everything in it).
void set_string(char*& field, std::string_view v) {
  dds_free(field);
  field = static_cast<char*>(dds_alloc(v.size() + 1));
  std::memcpy(field, v.data(), v.size());
  field[v.size()] = '\0';
}

// Stores a raw integer into an enum or bool field, as a misbehaving peer could.
template <typename E>
void set_raw(E& field, std::int32_t v) {
  if constexpr (sizeof(E) == 1) {
    const auto b = static_cast<std::uint8_t>(v);
    std::memcpy(&field, &b, 1);
  } else {
    std::memcpy(&field, &v, sizeof v);
  }
}

template <typename T>
void expect_rejected(const Result<T>& r, ErrorCode code, std::string_view reason) {
  ASSERT_FALSE(r.has_value()) << "accepted a bad sample; wanted: " << reason;
  EXPECT_EQ(r.error().code, code) << r.error().message;
  EXPECT_THAT(r.error().message, HasSubstr(std::string{reason}));
}

Params every_kind_of_param() {
  return Params{{"flag", Value{true}},
                {"count", Value{std::int64_t{-42}}},
                {"ratio", Value{0.25}},
                {"object", Value{std::string{"obj-3"}}},
                {"position", Value{Point{1.5, -2.0}}},
                {"area", Value{Polygon{{0, 0}, {10, 0}, {10, 10}, {0, 10}}}},
                {"empty_area", Value{Polygon{}}},
                {"empty_text", Value{std::string{}}}};
}

AgentStateMessage an_agent() {
  AgentStateMessage m;
  m.agent.id = AgentId{"patroller-1"};
  m.agent.types = {AgentTypeId{"Patroller"}, AgentTypeId{"Identifier"}};
  m.agent.possesses = {{CapabilityId{"Movement"}, 1.0}, {CapabilityId{"SuspiciousObjectDetection"}, 0.5}};
  m.pose = Pose{3.0, 4.0, 1.25};
  m.status = agent_status::kReady | agent_status::kMoving | 0x800u;  // an unknown bit is kept
  m.heartbeat = 17;
  return m;
}

// --- round trips ----------------------------------------------------------------------------------

TEST(WireMapping, ParamsOfEveryKindRoundTrip) {
  const Params p = every_kind_of_param();
  OwnedSample<cadre_Event> s{cadre_Event_desc};
  to_wire(p, s->params);
  auto back = params_from_wire(s->params);
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, p);
}

TEST(WireMapping, AgentStateRoundTrips) {
  const AgentStateMessage m = an_agent();
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->agent.id, m.agent.id);
  EXPECT_EQ(back->agent.types, m.agent.types);
  EXPECT_EQ(back->agent.possesses, m.agent.possesses);
  EXPECT_EQ(back->pose, m.pose);
  EXPECT_EQ(back->status, m.status);
  EXPECT_EQ(back->heartbeat, m.heartbeat);
}

TEST(WireMapping, AppEventRoundTrips) {
  const EventMessage m{SenderId{"laptop"}, 7, AppEvent{EventClassId{"monitor"}, every_kind_of_param(), GoalId{2}}};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->source, m.source);
  EXPECT_EQ(back->seq, 7u);
  const auto& e = std::get<AppEvent>(back->body);
  EXPECT_EQ(e.cls, EventClassId{"monitor"});
  EXPECT_EQ(e.params, every_kind_of_param());
  EXPECT_EQ(e.pursued, GoalId{2});
  EXPECT_TRUE(std::holds_alternative<AppEvent>(to_input(back->body)));
}

TEST(WireMapping, AchievedAndFailedEventsRoundTrip) {
  auto achieved = from_wire(*to_wire(EventMessage{SenderId{"r1"}, 1, GoalAchieved{GoalId{5}}}));
  ASSERT_TRUE(achieved) << achieved.error().message;
  EXPECT_EQ(std::get<GoalAchieved>(achieved->body).goal, GoalId{5});
  auto failed = from_wire(*to_wire(EventMessage{SenderId{"r1"}, 2, GoalFailed{GoalId{6}}}));
  ASSERT_TRUE(failed) << failed.error().message;
  EXPECT_EQ(std::get<GoalFailed>(failed->body).goal, GoalId{6});
}

TEST(WireMapping, GoalInstanceRoundTripsWithoutChildren) {
  GoalMessage m;
  m.epoch = 3;
  m.goal = GoalInstance{GoalId{4}, GoalClassId{"PatrolArea"}, every_kind_of_param(), GoalId{2}, {GoalId{9}},
                        GoalState::kActive};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->epoch, 3u);
  EXPECT_EQ(back->goal.id, GoalId{4});
  EXPECT_EQ(back->goal.cls, m.goal.cls);
  EXPECT_EQ(back->goal.params, m.goal.params);
  EXPECT_EQ(back->goal.parent, std::optional<GoalId>{GoalId{2}});
  EXPECT_TRUE(back->goal.children.empty());  // not sent: follows from the parents
  EXPECT_EQ(back->goal.state, GoalState::kActive);
}

TEST(WireMapping, RootGoalHasNoParentAndEveryStateRoundTrips) {
  for (GoalState s : {GoalState::kTriggered, GoalState::kActive, GoalState::kAchieved, GoalState::kFailed,
                      GoalState::kObviated, GoalState::kRemoved}) {
    GoalMessage m{1, GoalInstance{GoalId{1}, GoalClassId{"Root"}, {}, std::nullopt, {}, s}};
    auto back = from_wire(*to_wire(m));
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_FALSE(back->goal.parent.has_value());
    EXPECT_EQ(back->goal.state, s);
  }
}

TEST(WireMapping, AssignmentRoundTripsWithItsGoalsClassAndParams) {
  const AssignmentMessage m{9, Assignment{AgentId{"r2"}, RoleId{"Patroller"}, GoalId{12}, 750'000},
                            GoalClassId{"PatrolArea"}, every_kind_of_param()};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(back->epoch, 9u);
  EXPECT_EQ(back->assignment, m.assignment);
  EXPECT_EQ(back->goal_class, m.goal_class);
  EXPECT_EQ(back->params, m.params);
}

TEST(WireMapping, ObjectReportRoundTrips) {
  const ObjectReportMessage m{ObjectId{"obj-3"}, Point{2.5, 7.0}, ObjectClass::kSuspicious, 0.8,
                              AgentId{"patroller-1"}, true};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
}

TEST(WireMapping, AckRoundTrips) {
  const AckMessage m{SenderId{"r1"}, 12, 4, ReplicaId{"reorg-a"}, 11, "unknown event class 'jump'", 1734400000000, 0};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
}

TEST(WireMapping, ReplicaStatusRoundTrips) {
  const ReplicaStatusMessage m{ReplicaId{"reorg-b"}, 5, true, 1234, 0xdeadbeefcafef00dULL, 42, ReplicaId{"reorg-a"},
                               1240, {"reorg-a:voter", "reorg-b:voter", "reorg-c:spare"}};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
}

CommandMessage command(CommandKind kind, Input input) {
  CommandMessage c;
  c.console = SenderId{"console-1"};
  c.seq = 3;
  c.kind = kind;
  c.input = std::move(input);
  c.note = "from the test";
  if (kind == CommandKind::kIdentify) c.identification = Identification{ObjectId{"obj-3"}, ObjectClass::kIed};
  return c;
}

TEST(WireMapping, EveryCommandKindRoundTrips) {
  const AppEvent ev{EventClassId{"monitor"}, {{"area", Value{Polygon{{0, 0}, {1, 0}, {1, 1}}}}}, GoalId{1}};
  const std::vector<CommandMessage> all = {
      command(CommandKind::kMonitor, ev),
      command(CommandKind::kIdentify, AppEvent{EventClassId{"defuse"}, {{"object", Value{std::string{"obj-3"}}}}, GoalId{8}}),
      command(CommandKind::kRaise, ev),
      command(CommandKind::kAchieved, GoalAchieved{GoalId{4}}),
      command(CommandKind::kFailed, GoalFailed{GoalId{5}}),
      command(CommandKind::kSetPossesses, PossessesChanged{AgentId{"r1"}, CapabilityId{"Movement"}, 0.3}),
      command(CommandKind::kDecommission, Decommission{AgentId{"r1"}}),
      command(CommandKind::kReadmit, Readmit{AgentId{"r1"}}),
      command(CommandKind::kPin, PinGoal{GoalId{6}, AgentId{"r2"}}),
      command(CommandKind::kUnpin, UnpinGoal{GoalId{6}}),
      command(CommandKind::kForbid, ForbidRole{RoleId{"Defuser"}, AgentId{"r2"}}),
      command(CommandKind::kAllow, AllowRole{RoleId{"Defuser"}, AgentId{"r2"}}),
      command(CommandKind::kReorganize, Reorganize{ReorgMode::kFull}),
      command(CommandKind::kReorganize, Reorganize{ReorgMode::kPartial}),
  };
  for (const CommandMessage& c : all) {
    SCOPED_TRACE(std::string{to_string(c.kind)});
    auto back = from_wire(*to_wire(c));
    ASSERT_TRUE(back) << back.error().message;
    EXPECT_EQ(back->console, c.console);
    EXPECT_EQ(back->seq, c.seq);
    EXPECT_EQ(back->kind, c.kind);
    EXPECT_EQ(describe(back->input), describe(c.input));
    EXPECT_EQ(back->input.index(), c.input.index());
    EXPECT_EQ(back->identification, c.identification);
    EXPECT_EQ(back->note, c.note);
  }
}

TEST(WireMapping, AppEventCommandCarriesItsParams) {
  const Params p = every_kind_of_param();
  auto back = from_wire(*to_wire(command(CommandKind::kRaise, AppEvent{EventClassId{"patrol"}, p, GoalId{3}})));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(std::get<AppEvent>(back->input).params, p);
}

TEST(WireMapping, LimitsThemselvesAreAccepted) {
  Params p;
  for (std::size_t i = 0; i < kMaxParams - 1; ++i) p.emplace("p" + std::to_string(i), Value{std::int64_t{1}});
  p.emplace("area", Value{Polygon(kMaxPolygonPoints, Point{1, 1})});
  AgentStateMessage m = an_agent();
  m.agent.id = AgentId{std::string(kMaxIdLength, 'a')};
  auto agent = from_wire(*to_wire(m));
  ASSERT_TRUE(agent) << agent.error().message;
  auto event = from_wire(*to_wire(EventMessage{SenderId{"r1"}, 1, AppEvent{EventClassId{"e"}, p, GoalId{1}}}));
  ASSERT_TRUE(event) << event.error().message;
}

TEST(WireMapping, EventsAndCommandsBecomeEnvelopes) {
  const Envelope e = to_envelope(EventMessage{SenderId{"r1"}, 4, GoalAchieved{GoalId{2}}, 1734400000123});
  EXPECT_EQ(e.source, "r1");
  EXPECT_EQ(e.seq, 4u);
  EXPECT_EQ(e.incarnation, 1734400000123u);
  auto wire_back = from_wire(*to_wire(EventMessage{SenderId{"r1"}, 4, GoalAchieved{GoalId{2}}, 77}));
  ASSERT_TRUE(wire_back) << wire_back.error().message;
  EXPECT_EQ(wire_back->incarnation, 77u);
  EXPECT_TRUE(std::holds_alternative<GoalAchieved>(e.input));
  CommandMessage c;
  c.console = SenderId{"console-1"};
  c.seq = 9;
  c.kind = CommandKind::kDecommission;
  c.input = Decommission{AgentId{"r2"}};
  c.incarnation = 5;
  const Envelope ce = to_envelope(c);
  EXPECT_EQ(ce.source, "console-1");
  EXPECT_EQ(ce.seq, 9u);
  EXPECT_EQ(ce.incarnation, 5u);
  auto cback = from_wire(*to_wire(c));
  ASSERT_TRUE(cback) << cback.error().message;
  EXPECT_EQ(cback->incarnation, 5u);
  EXPECT_TRUE(std::holds_alternative<Decommission>(ce.input));
}

// --- bad samples -----------------------------------------------------------------------------------

TEST(WireMappingRejects, AnEmptyAgentId) {
  auto s = to_wire(an_agent());
  set_string(s->agent_id, "");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "agent_id is empty");
}

TEST(WireMappingRejects, AMissingStringAsEmpty) {
  auto s = to_wire(an_agent());
  dds_free(s->agent_id);
  s->agent_id = nullptr;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "agent_id is empty");
}

TEST(WireMappingRejects, AnOversizedId) {
  auto s = to_wire(an_agent());
  set_string(s->agent_id, std::string(kMaxIdLength + 1, 'x'));
  expect_rejected(from_wire(*s), ErrorCode::kTooLarge, "agent_id is 257 bytes long (limit 256)");
}

TEST(WireMappingRejects, AControlCharacterInAnId) {
  auto s = to_wire(an_agent());
  set_string(s->agent_id, "robot\n1");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "agent_id contains control character 0x0a");
}

TEST(WireMappingRejects, PossessesAboveOne) {
  auto s = to_wire(an_agent());
  s->capabilities._buffer[0].possesses = 1.5;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "possesses of 'Movement' = 1.5 is outside [0, 1]");
}

TEST(WireMappingRejects, PossessesBelowZero) {
  auto s = to_wire(an_agent());
  s->capabilities._buffer[1].possesses = -0.1;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "outside [0, 1]");
}

TEST(WireMappingRejects, PossessesNotANumber) {
  auto s = to_wire(an_agent());
  s->capabilities._buffer[0].possesses = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "possesses of 'Movement' is not a finite number");
}

TEST(WireMappingRejects, ADuplicatedCapability) {
  auto s = to_wire(an_agent());
  set_string(s->capabilities._buffer[1].capability, "Movement");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "capability 'Movement' appears twice");
}

TEST(WireMappingRejects, AnAgentWithoutTypes) {
  AgentStateMessage m = an_agent();
  m.agent.types.clear();
  expect_rejected(from_wire(*to_wire(m)), ErrorCode::kInvalidInput, "types is empty");
}

TEST(WireMappingRejects, TooManyAgentTypes) {
  AgentStateMessage m = an_agent();
  m.agent.types.clear();
  for (std::size_t i = 0; i <= kMaxListLength; ++i) m.agent.types.emplace_back("T" + std::to_string(i));
  expect_rejected(from_wire(*to_wire(m)), ErrorCode::kTooLarge, "types has 257 elements (limit 256)");
}

TEST(WireMappingRejects, APoseThatIsNotFinite) {
  auto s = to_wire(an_agent());
  s->pose.theta = std::numeric_limits<double>::infinity();
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "pose.theta is not a finite number");
}

TEST(WireMappingRejects, ASequenceLengthWithoutABuffer) {
  auto s = to_wire(an_agent());
  dds_free(s->capabilities._buffer[0].capability);
  dds_free(s->capabilities._buffer[1].capability);
  dds_free(s->capabilities._buffer);
  s->capabilities._buffer = nullptr;  // _length stays 2
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "capabilities has length 2 but no buffer");
  s->capabilities._length = 0;  // Cyclone frees _maximum elements of a buffer
  s->capabilities._maximum = 0;
}

EventMessage an_event(Params p = {}) {
  return EventMessage{SenderId{"r1"}, 7, AppEvent{EventClassId{"identify"}, std::move(p), GoalId{3}}};
}

TEST(WireMappingRejects, TooManyParams) {
  Params p;
  for (std::size_t i = 0; i <= kMaxParams; ++i) p.emplace("p" + std::to_string(i), Value{true});
  expect_rejected(from_wire(*to_wire(an_event(p))), ErrorCode::kTooLarge, "params has 65 elements (limit 64)");
}

TEST(WireMappingRejects, ADuplicatedParamName) {
  auto s = to_wire(an_event({{"a", Value{true}}, {"b", Value{false}}}));
  set_string(s->params._buffer[1].name, "a");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "param 'a' appears twice");
}

TEST(WireMappingRejects, AnOversizedPolygon) {
  auto s = to_wire(an_event({{"area", Value{Polygon(kMaxPolygonPoints + 1, Point{0, 0})}}}));
  expect_rejected(from_wire(*s), ErrorCode::kTooLarge, "param 'area': polygon has 4097 elements (limit 4096)");
}

TEST(WireMappingRejects, AnOversizedStringValue) {
  auto s = to_wire(an_event({{"object", Value{std::string(kMaxStringValue + 1, 'o')}}}));
  expect_rejected(from_wire(*s), ErrorCode::kTooLarge, "param 'object': string value is 4097 bytes long");
}

TEST(WireMappingRejects, ARealParamThatIsNotFinite) {
  auto s = to_wire(an_event({{"ratio", Value{std::numeric_limits<double>::quiet_NaN()}}}));
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "param 'ratio': real value is not a finite number");
}

TEST(WireMappingRejects, APolygonPointThatIsNotFinite) {
  auto s = to_wire(an_event({{"area", Value{Polygon{{0, 0}, {std::numeric_limits<double>::infinity(), 1}}}}}));
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "polygon point 1 has a coordinate that is not a finite");
}

TEST(WireMappingRejects, AnUnknownParamKind) {
  auto s = to_wire(an_event({{"a", Value{std::int64_t{1}}}}));
  set_raw(s->params._buffer[0].value._d, 99);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "param 'a': unknown parameter kind 99");
  set_raw(s->params._buffer[0].value._d, cadre_PARAM_INT);  // so it is freed as what it holds
}

TEST(WireMappingRejects, ABooleanThatIsNeitherTrueNorFalse) {
  auto s = to_wire(an_event({{"flag", Value{true}}}));
  set_raw(s->params._buffer[0].value._u.b, 2);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "param 'flag': bool value is not a boolean (2)");
}

TEST(WireMappingRejects, AnUnknownEventKind) {
  auto s = to_wire(an_event());
  set_raw(s->kind, 3);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "event r1#7: unknown event kind 3");
}

TEST(WireMappingRejects, SequenceNumberZero) {
  auto s = to_wire(an_event());
  s->seq = 0;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "seq is 0 (must be >= 1)");
}

TEST(WireMappingRejects, AnEventWithoutItsPursuedGoal) {
  auto s = to_wire(an_event());
  s->pursued_goal = 0;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "pursued_goal is 0");
}

TEST(WireMappingRejects, AnAppEventWithoutEventClass) {
  auto s = to_wire(an_event());
  set_string(s->event_class, "");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "event r1#7: event_class is empty");
}

TEST(WireMappingRejects, AnUnknownGoalState) {
  auto s = to_wire(GoalMessage{1, GoalInstance{GoalId{2}, GoalClassId{"G"}, {}, GoalId{1}, {}, GoalState::kActive}});
  set_raw(s->state, 6);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "goal 2: unknown goal state 6");
}

TEST(WireMappingRejects, AGoalWithoutEpoch) {
  auto s = to_wire(GoalMessage{0, GoalInstance{GoalId{2}, GoalClassId{"G"}, {}, GoalId{1}, {}, GoalState::kActive}});
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "goal 2: epoch is 0");
}

TEST(WireMappingRejects, AGoalThatIsItsOwnParent) {
  auto s = to_wire(GoalMessage{1, GoalInstance{GoalId{2}, GoalClassId{"G"}, {}, GoalId{2}, {}, GoalState::kActive}});
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "goal 2: is its own parent");
}

TEST(WireMappingRejects, APotentialAboveOne) {
  auto s = to_wire(AssignmentMessage{1, Assignment{AgentId{"r1"}, RoleId{"R"}, GoalId{3}, kScoreOne + 1},
                                     GoalClassId{"G"}, {}});
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "potential 1000001 is outside [0, 1000000]");
}

TEST(WireMappingRejects, ANegativePotential) {
  auto s = to_wire(AssignmentMessage{1, Assignment{AgentId{"r1"}, RoleId{"R"}, GoalId{3}, -1}, GoalClassId{"G"}, {}});
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "is outside [0, 1000000]");
}

TEST(WireMappingRejects, AnAssignmentWithoutRole) {
  auto s = to_wire(AssignmentMessage{1, Assignment{AgentId{"r1"}, RoleId{"R"}, GoalId{3}, 5}, GoalClassId{"G"}, {}});
  set_string(s->role_id, "");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "assignment of goal 3: role_id is empty");
}

TEST(WireMappingRejects, AnUnknownCommandKind) {
  auto s = to_wire(command(CommandKind::kReorganize, Reorganize{}));
  set_raw(s->kind, 42);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "command console-1#3: unknown command kind 42");
}

TEST(WireMappingRejects, SetPossessesOutsideTheUnitInterval) {
  auto s = to_wire(command(CommandKind::kSetPossesses, PossessesChanged{AgentId{"r1"}, CapabilityId{"M"}, 0.5}));
  s->value = 2.0;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "(set-possesses): value = 2 is outside [0, 1]");
}

TEST(WireMappingRejects, AnIdentificationWithoutObject) {
  auto s = to_wire(command(CommandKind::kIdentify, AppEvent{EventClassId{"defuse"}, {}, GoalId{8}}));
  set_string(s->object_id, "");
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "(identify): object_id is empty");
}

TEST(WireMappingRejects, AnUnknownObjectClassification) {
  auto s = to_wire(ObjectReportMessage{ObjectId{"o"}, Point{0, 0}, ObjectClass::kIed, 1.0, AgentId{"r1"}, false});
  set_raw(s->classification, 4);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "object report 'o': unknown object classification 4");
}

TEST(WireMappingRejects, AConfidenceOutsideTheUnitInterval) {
  auto s = to_wire(ObjectReportMessage{ObjectId{"o"}, Point{0, 0}, ObjectClass::kIed, 1.0, AgentId{"r1"}, false});
  s->confidence = 1.01;
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "confidence = 1.01 is outside [0, 1]");
}

TEST(WireMappingRejects, AnOversizedNote) {
  CommandMessage c = command(CommandKind::kReorganize, Reorganize{});
  c.note = std::string(kMaxTextLength + 1, 'n');
  expect_rejected(from_wire(*to_wire(c)), ErrorCode::kTooLarge, "note is 1025 bytes long (limit 1024)");
}

TEST(WireMapping, ARefusalAckNamesASeqBeyondTheWatermark) {
  const AckMessage m{SenderId{"r1"}, 0, 4, ReplicaId{"a"}, 5, "forgotten: start above 2000", 100, 2000};
  auto back = from_wire(*to_wire(m));
  ASSERT_TRUE(back) << back.error().message;
  EXPECT_EQ(*back, m);
}

TEST(WireMappingRejects, AnAckRejectingBeyondItsWatermark) {
  auto s = to_wire(AckMessage{SenderId{"r1"}, 4, 1, ReplicaId{"a"}, 5, "?"});
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "rejected_seq 5 is beyond the watermark 4");
}

TEST(WireMappingRejects, AReplicaPrimaryFlagThatIsNotABoolean) {
  auto s = to_wire(ReplicaStatusMessage{ReplicaId{"a"}, 1, true, 0, 0, 0, ReplicaId{"a"}, 0, {}});
  set_raw(s->primary, 7);
  expect_rejected(from_wire(*s), ErrorCode::kInvalidInput, "primary is not a boolean (7)");
}

TEST(WireMappingRejects, AnOversizedKeyWithoutEchoingIt) {
  auto s = to_wire(an_event());
  set_string(s->source_id, std::string(100'000, 'k'));
  auto r = from_wire(*s);
  expect_rejected(r, ErrorCode::kTooLarge, "source_id is 100000 bytes long");
  EXPECT_LT(r.error().message.size(), 200u);  // the log line stays short
}

Organization tiny_org() {
  Organization org;
  org.name = "tiny";
  org.goals = testing::ModelBuilder{"Root"}
                  .goal("Root", testing::Decomposition::kAnd, {"Interact", "Patrol"})
                  .leaf("Interact")
                  .leaf("Patrol", {{"zone", ParamType::kString}})
                  .event("patrol", {{"zone", ParamType::kString}})
                  .trigger("Interact", "Patrol", "patrol")
                  .build();
  org.capabilities = {{CapabilityId{"ui"}, "", {}}};
  org.roles = {{RoleId{"Operator"}, {CapabilityId{"ui"}}, {}, {{GoalClassId{"Interact"}, 1.0}}, RcfKind::kMean, "", {}}};
  org.agent_types = {{AgentTypeId{"Laptop"}, {{CapabilityId{"ui"}, 1.0}}, "", {}}};
  return org;
}

TEST(WireMappingThenOrganization, RejectsAnUnknownAgentType) {
  AgentStateMessage m = an_agent();
  m.agent.types = {AgentTypeId{"Submarine"}};
  auto mapped = from_wire(*to_wire(m));
  ASSERT_TRUE(mapped) << mapped.error().message;
  ControlComponent cc{tiny_org()};
  auto r = cc.add_agent(mapped->agent);
  ASSERT_FALSE(r);
  EXPECT_THAT(r.error().message, HasSubstr("Submarine"));
}

TEST(WireMappingThenOrganization, RejectsAnUnknownEventClassAndAnUnknownGoal) {
  ControlComponent cc{tiny_org()};
  ASSERT_TRUE(cc.add_agent(Agent{AgentId{"laptop"}, {AgentTypeId{"Laptop"}}, {{CapabilityId{"ui"}, 1.0}}, {}}));
  ASSERT_TRUE(cc.start());
  auto unknown_class = from_wire(*to_wire(
      EventMessage{SenderId{"laptop"}, 1, AppEvent{EventClassId{"jump"}, {}, cc.goals().active_leaves().front()}}));
  ASSERT_TRUE(unknown_class) << unknown_class.error().message;
  auto r1 = cc.apply(to_input(unknown_class->body));
  ASSERT_FALSE(r1);
  EXPECT_THAT(r1.error().message, HasSubstr("jump"));

  auto unknown_goal = from_wire(*to_wire(EventMessage{SenderId{"laptop"}, 2, GoalAchieved{GoalId{999}}}));
  ASSERT_TRUE(unknown_goal) << unknown_goal.error().message;
  auto r2 = cc.apply(to_input(unknown_goal->body));
  ASSERT_FALSE(r2);
  EXPECT_THAT(r2.error().message, HasSubstr("999"));
}

}  // namespace
}  // namespace cadre::reorg::wire
