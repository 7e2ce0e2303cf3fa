// The payload objects (codecs) and PayloadBus against the emulated nodes over a frame pipe.
// Time is a variable advanced by the test; host and nodes step in 10 ms ticks.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>

#include "cadre/can/canopen.hpp"
#include "cadre/can/frame.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/can/payload_objects.hpp"
#include "cadre/can/text_format.hpp"
#include "cadre/can_emulator/payload_nodes.hpp"

namespace cadre::can {
namespace {

using namespace std::chrono_literals;
using ::testing::HasSubstr;
namespace emu = cadre::can_emulator;

// --- codecs ----------------------------------------------------------------------------------

TEST(CanOpen, CobIdsAreFunctionCodePlusNode) {
  EXPECT_EQ(cob_id(FunctionCode::kHeartbeat, NodeId{0x10}), 0x710u);
  EXPECT_EQ(cob_id(FunctionCode::kTpdo1, NodeId{0x11}), 0x191u);
  EXPECT_EQ(cob_id(FunctionCode::kRpdo1, NodeId{0x10}), 0x210u);
  EXPECT_EQ(cob_id(FunctionCode::kEmcy, NodeId{0x11}), 0x091u);
  auto s = split_cob_id(0x711);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->function, FunctionCode::kHeartbeat);
  EXPECT_EQ(s->node, (NodeId{0x11}));
  EXPECT_FALSE(split_cob_id(0x080));  // SYNC
  EXPECT_FALSE(split_cob_id(0x591));  // SDO: not used
  EXPECT_FALSE(split_cob_id(0x711 | CAN_EFF_FLAG));
}

TEST(CanOpen, NmtAndHeartbeatVectors) {
  EXPECT_EQ(format_frame(encode_nmt(NmtCommand::kStart, kAllNodes)), "000#0100");
  EXPECT_EQ(format_frame(encode_nmt(NmtCommand::kResetNode, NodeId{0x11})), "000#8111");
  EXPECT_EQ(format_frame(encode_heartbeat(NodeId{0x10}, NmtState::kPreOperational)), "710#7F");
  const std::uint8_t toggled[] = {0x85};
  EXPECT_EQ(decode_heartbeat(toggled).value(), NmtState::kOperational);
  const std::uint8_t unknown[] = {0x33};
  EXPECT_FALSE(decode_heartbeat(unknown));
  const std::uint8_t bad_nmt[] = {0x03, 0x00};
  EXPECT_THAT(decode_nmt(bad_nmt).error().message, HasSubstr("unknown command specifier 0x03"));
}

TEST(CanPayloadObjects, TraceCommandAndReadingRoundTrip) {
  const TraceCommand c{TraceCommandKind::kSampleAt, 7, 125, -40};
  const auto cb = encode(c);
  auto c2 = decode_trace_command(cb);
  ASSERT_TRUE(c2);
  EXPECT_EQ(c2->x_dm, 125);
  EXPECT_EQ(c2->y_dm, -40);
  EXPECT_EQ(c2->sequence, 7);
  const TraceReading r{650, 90, TraceAlarm::kAlarm, kTraceSaturated, 7, 3, -5};
  const auto rb = encode(r);
  EXPECT_EQ(rb[0], 0x8A);  // 650 = 0x028A, little-endian
  EXPECT_EQ(rb[1], 0x02);
  EXPECT_EQ(decode_trace_reading(rb).value(), r);
}

TEST(CanPayloadObjects, GripperCommandAndStatusRoundTrip) {
  const GripperCommand c{GripperCommandKind::kClose, 60, 9};
  auto c2 = decode_gripper_command(encode(c));
  ASSERT_TRUE(c2);
  EXPECT_EQ(c2->kind, GripperCommandKind::kClose);
  EXPECT_EQ(c2->force_pct, 60);
  const GripperStatus s{GripperState::kHolding, 35, 600, 9, 0};
  EXPECT_EQ(decode_gripper_status(encode(s)).value(), s);
}

TEST(CanPayloadObjects, DecodersRejectWrongLengthsAndValuesByName) {
  const std::uint8_t seven[7] = {};
  EXPECT_THAT(decode_trace_reading(seven).error().message, HasSubstr("7 bytes, expected 8"));
  const std::uint8_t conf[8] = {0, 0, 101, 0, 0, 0, 0, 0};
  EXPECT_THAT(decode_trace_reading(conf).error().message, HasSubstr("confidence 101"));
  const std::uint8_t alarm[8] = {0, 0, 50, 3, 0, 0, 0, 0};
  EXPECT_THAT(decode_trace_reading(alarm).error().message, HasSubstr("alarm level 3"));
  const std::uint8_t state[6] = {7, 0, 0, 0, 0, 0};
  EXPECT_THAT(decode_gripper_status(state).error().message, HasSubstr("unknown state 7"));
  const std::uint8_t faults[6] = {0, 0, 0, 0, 0, 0x80};
  EXPECT_THAT(decode_gripper_status(faults).error().message, HasSubstr("fault bits 0x80"));
  const std::uint8_t cmd[3] = {4, 0, 0};
  EXPECT_THAT(decode_gripper_command(cmd).error().message, HasSubstr("unknown command 4"));
}

TEST(CanPayloadBus, ConfigIsValidated) {
  auto cfg = default_payload_config();
  cfg.nodes[1].id = cfg.nodes[0].id;
  EXPECT_THAT(validate(cfg).error().message, HasSubstr("used twice"));
  cfg = default_payload_config();
  cfg.nodes[0].id = NodeId{0};
  EXPECT_THAT(validate(cfg).error().message, HasSubstr("outside 1..127"));
  cfg = default_payload_config();
  cfg.nodes[1].kind = PayloadKind::kTraceDetector;
  EXPECT_THAT(validate(cfg).error().message, HasSubstr("more than one trace detector"));
  cfg = default_payload_config();
  cfg.nodes[0].missed_heartbeats = 0;
  EXPECT_FALSE(validate(cfg));
  cfg = default_payload_config();
  cfg.nodes[1].lapse_grace = std::chrono::milliseconds{-1};
  EXPECT_THAT(validate(cfg).error().message, HasSubstr("lapse_grace"));
  cfg.nodes[1].lapse_grace = std::chrono::milliseconds{60001};
  EXPECT_FALSE(validate(cfg));
}

// --- the bus with its emulated nodes ----------------------------------------------------------

class PayloadBusTest : public ::testing::Test {
 protected:
  PayloadBusTest()
      : pipe_(make_frame_pipe(StreamFilters{receive_all_filter(), CAN_ERR_MASK}).value()),
        detector_({}, [this](const emu::SampleRequest& r) {
          last_scene_request_ = r;
          return scene_;
        }),
        gripper_({}),
        nodes_(*pipe_.node),
        bus_(PayloadBus::create(*pipe_.host, default_payload_config()).value()) {
    nodes_.attach(detector_);
    nodes_.attach(gripper_);
  }

  // Steps nodes then host every 10 ms for `d`; returns everything the host reported.
  BusUpdate run_for(std::chrono::milliseconds d) {
    BusUpdate all;
    const auto end = now_ + d;
    do {
      EXPECT_TRUE(nodes_.step(now_));
      BusUpdate u = bus_.step(now_);
      for (auto& x : u.traces) all.traces.push_back(x);
      for (auto& x : u.gripper) all.gripper.push_back(x);
      for (auto& x : u.emergencies) all.emergencies.push_back(x);
      for (auto& x : u.capability_changes) all.capability_changes.push_back(x);
      for (auto& x : u.bus_errors) all.bus_errors.push_back(x);
      if (u.stream_error) all.stream_error = u.stream_error;
      now_ += 10ms;
    } while (now_ < end);
    return all;
  }

  void start_and_settle() {
    ASSERT_TRUE(bus_.start(now_));
    run_for(50ms);
    ASSERT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
    ASSERT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
  }

  // A raw frame from "the bus" (the node end), as a broken or foreign device would send it.
  void inject(const can_frame& f) { ASSERT_TRUE(pipe_.node->send(f)); }

  FramePipe pipe_;
  emu::TraceScene scene_;
  std::optional<emu::SampleRequest> last_scene_request_;
  emu::TraceDetectorEmulator detector_;
  emu::GripperEmulator gripper_;
  emu::EmulatedCanBus nodes_;
  PayloadBus bus_;
  TimePoint now_{std::chrono::seconds{1000}};
};

TEST_F(PayloadBusTest, CapabilitiesAreZeroBeforeAnyHeartbeat) {
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 0.0);
  EXPECT_EQ(bus_.capability("Movement"), 0.0);
}

TEST_F(PayloadBusTest, PreOperationalNodesDoNotProvideTheirCapability) {
  run_for(500ms);  // booted, heartbeats flowing, but nobody sent NMT start
  EXPECT_EQ(detector_.state(), NmtState::kPreOperational);
  EXPECT_GT(bus_.counters().heartbeats, 2u);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
}

TEST_F(PayloadBusTest, NmtStartThenHeartbeatsGiveCapabilityOne) {
  run_for(20ms);
  ASSERT_TRUE(bus_.start(now_));
  const BusUpdate u = run_for(50ms);
  EXPECT_EQ(detector_.state(), NmtState::kOperational);
  EXPECT_EQ(gripper_.state(), NmtState::kOperational);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
  ASSERT_EQ(u.capability_changes.size(), 2u);
  EXPECT_EQ(u.capability_changes[0].capability, "ExplosiveDeviceDetection");
  EXPECT_EQ(u.capability_changes[1].capability, "ExplosiveDeviceDisposal");
}

TEST_F(PayloadBusTest, NodesThatBootAfterStartAreStartedByTheirBootUp) {
  ASSERT_TRUE(bus_.start(now_));  // the start goes out before the nodes are powered
  run_for(50ms);
  EXPECT_EQ(bus_.counters().restarts, 2u);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
}

TEST_F(PayloadBusTest, SilencedDetectorLosesItsCapabilityAfterTheTimeoutOnly) {
  start_and_settle();
  detector_.set_silent(true);
  run_for(200ms);  // under 3 periods of 100 ms since the last heartbeat
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
  const BusUpdate u = run_for(300ms);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0) << "the gripper still beats";
  ASSERT_EQ(u.capability_changes.size(), 1u);
  EXPECT_EQ(u.capability_changes[0].capability, "ExplosiveDeviceDetection");
  EXPECT_EQ(u.capability_changes[0].value, 0.0);
  EXPECT_THAT(u.capability_changes[0].reason, HasSubstr("heartbeat lost"));
  EXPECT_FALSE(bus_.request_sample(now_)) << "commands to a lost node are refused";
}

// With a grace (cadre-bridge: devices.can.heartbeat_grace_s): a lapse is no loss until it is over.
PayloadBusConfig graced(std::chrono::milliseconds grace) {
  auto cfg = default_payload_config();
  for (auto& n : cfg.nodes) n.lapse_grace = grace;
  return cfg;
}

TEST_F(PayloadBusTest, WithAGraceASilencedNodeLosesItsCapabilityAfterTheTimeoutAndTheGraceOnly) {
  bus_ = PayloadBus::create(*pipe_.host, graced(2000ms)).value();
  start_and_settle();
  detector_.set_silent(true);
  BusUpdate u = run_for(500ms);  // past the 300 ms heartbeat timeout: not alive, only lapsed
  EXPECT_FALSE(bus_.health(now_)[0].alive);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0) << "a lapse shorter than the grace keeps it";
  EXPECT_TRUE(u.capability_changes.empty());
  EXPECT_TRUE(bus_.request_sample(now_)) << "a lapsed node is still commanded";
  u = run_for(1700ms);  // 2.2 s silent: not yet 300 ms + 2 s
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
  u = run_for(200ms);   // 2.4 s: over
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0) << "the gripper still beats";
  ASSERT_EQ(u.capability_changes.size(), 1u);
  EXPECT_EQ(u.capability_changes[0].value, 0.0);
  EXPECT_THAT(u.capability_changes[0].reason, HasSubstr("heartbeat lost"));
  EXPECT_THAT(u.capability_changes[0].reason, HasSubstr("2000 ms grace"));
  EXPECT_FALSE(bus_.request_sample(now_)) << "commands to a lost node are refused";
}

// Under load (sim11, 17 Dec, load average 16) the heartbeats lapsed for a moment every few seconds
// and each lapse moved the DefuseIED goal away and back. Gaps shorter than the grace are no loss.
TEST_F(PayloadBusTest, WithAGraceRepeatedHeartbeatGapsDoNotLowerTheCapability) {
  bus_ = PayloadBus::create(*pipe_.host, graced(2000ms)).value();
  start_and_settle();
  std::vector<CapabilityChange> changes;
  for (int i = 0; i < 4; ++i) {
    gripper_.set_silent(true);
    BusUpdate u = run_for(1500ms);  // five times the 300 ms heartbeat timeout
    changes.insert(changes.end(), u.capability_changes.begin(), u.capability_changes.end());
    gripper_.set_silent(false);
    u = run_for(500ms);
    changes.insert(changes.end(), u.capability_changes.begin(), u.capability_changes.end());
  }
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
  EXPECT_TRUE(changes.empty()) << changes.size() << " changes, the first: " << changes.front().reason;
}

TEST_F(PayloadBusTest, WithAGraceAStoppedNodeStillLosesItsCapabilityAtOnce) {
  bus_ = PayloadBus::create(*pipe_.host, graced(2000ms)).value();
  start_and_settle();
  ASSERT_TRUE(bus_.stop(now_));
  run_for(200ms);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 0.0);
}

TEST_F(PayloadBusTest, ReturningHeartbeatRestoresTheCapability) {
  start_and_settle();
  gripper_.set_silent(true);
  run_for(1s);
  ASSERT_EQ(bus_.capability(kExplosiveDeviceDisposal), 0.0);
  gripper_.set_silent(false);
  const BusUpdate u = run_for(50ms);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
  ASSERT_EQ(u.capability_changes.size(), 1u);
  EXPECT_EQ(u.capability_changes[0].value, 1.0);
}

TEST_F(PayloadBusTest, TraceSampleAtAPositionRoundTrips) {
  start_and_settle();
  scene_ = emu::TraceScene{true, 1.0};
  auto seq = bus_.request_sample_at(3.5, -1.2, now_);
  ASSERT_TRUE(seq) << seq.error().message;
  const BusUpdate u = run_for(20ms);
  ASSERT_EQ(u.traces.size(), 1u);
  const TraceReading& r = u.traces[0];
  EXPECT_EQ(r.sequence, *seq);
  EXPECT_EQ(r.alarm, TraceAlarm::kAlarm);
  EXPECT_EQ(r.concentration_ppb, 1200);
  EXPECT_GE(r.confidence_pct, 50);
  ASSERT_TRUE(last_scene_request_);
  EXPECT_DOUBLE_EQ(*last_scene_request_->x_m, 3.5);
  EXPECT_DOUBLE_EQ(*last_scene_request_->y_m, -1.2);
  EXPECT_EQ(bus_.last_trace(), r);
}

TEST_F(PayloadBusTest, SampleWithNothingWithinReachReadsBackground) {
  start_and_settle();
  scene_ = emu::TraceScene{false, 0.0};
  auto first = bus_.request_sample(now_);
  ASSERT_TRUE(first);
  auto second = bus_.request_sample(now_);
  ASSERT_TRUE(second);
  EXPECT_NE(*first, *second);
  const BusUpdate u = run_for(20ms);
  ASSERT_EQ(u.traces.size(), 2u);
  EXPECT_EQ(u.traces[0].alarm, TraceAlarm::kNone);
  EXPECT_EQ(u.traces[1].sequence, *second);
  EXPECT_FALSE(last_scene_request_->x_m.has_value());
}

TEST_F(PayloadBusTest, SamplePositionOutOfRangeIsRefused) {
  start_and_settle();
  auto r = bus_.request_sample_at(4000.0, 0.0, now_);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
}

TEST_F(PayloadBusTest, GripperCloseThenOpenRoundTrips) {
  start_and_settle();
  auto close = bus_.command_gripper(GripperCommandKind::kClose, 60, now_);
  ASSERT_TRUE(close);
  run_for(3s);  // a full stroke takes 2 s
  ASSERT_TRUE(bus_.last_gripper());
  EXPECT_EQ(bus_.last_gripper()->state, GripperState::kClosed);
  EXPECT_EQ(bus_.last_gripper()->position_pct, 0);
  EXPECT_EQ(bus_.last_gripper()->sequence, *close);

  auto open = bus_.command_gripper(GripperCommandKind::kOpen, 0, now_);
  ASSERT_TRUE(open);
  const BusUpdate u = run_for(3s);
  EXPECT_EQ(bus_.last_gripper()->state, GripperState::kOpen);
  EXPECT_EQ(bus_.last_gripper()->position_pct, 100);
  EXPECT_EQ(bus_.last_gripper()->sequence, *open);
  bool saw_opening = false;
  for (const auto& s : u.gripper) saw_opening |= s.state == GripperState::kOpening;
  EXPECT_TRUE(saw_opening);
}

TEST_F(PayloadBusTest, GripperClosingOnAnObjectHoldsIt) {
  start_and_settle();
  gripper_.set_object(40);
  ASSERT_TRUE(bus_.command_gripper(GripperCommandKind::kClose, 50, now_));
  run_for(3s);
  EXPECT_EQ(bus_.last_gripper()->state, GripperState::kHolding);
  EXPECT_EQ(bus_.last_gripper()->position_pct, 40);
  EXPECT_EQ(bus_.last_gripper()->force_dn, 500);  // 50 % of 100 N
}

TEST_F(PayloadBusTest, ReportedFaultZeroesTheCapabilityAndClearingRestoresIt) {
  start_and_settle();
  gripper_.set_fault(kGripperStall);
  BusUpdate u = run_for(200ms);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 0.0);
  ASSERT_FALSE(u.emergencies.empty());
  EXPECT_EQ(u.emergencies[0].emcy.error_code, kEmcyCurrent);
  ASSERT_FALSE(u.capability_changes.empty());
  EXPECT_THAT(u.capability_changes[0].reason, HasSubstr("fault"));
  gripper_.set_fault(0);
  run_for(200ms);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
}

TEST_F(PayloadBusTest, DetectorFaultShowsInTheReading) {
  start_and_settle();
  detector_.set_fault(kTraceFault);
  run_for(20ms);
  ASSERT_TRUE(bus_.request_sample(now_));
  const BusUpdate u = run_for(20ms);
  ASSERT_EQ(u.traces.size(), 1u);
  EXPECT_TRUE(u.traces[0].fault());
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
}

TEST_F(PayloadBusTest, NmtStopTakesCapabilitiesAwayButHeartbeatsGoOn) {
  start_and_settle();
  ASSERT_TRUE(bus_.stop(now_));
  run_for(200ms);
  EXPECT_EQ(detector_.state(), NmtState::kStopped);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
  const auto health = bus_.health(now_);
  EXPECT_TRUE(health[0].alive);
  EXPECT_EQ(health[0].state, NmtState::kStopped);
}

TEST_F(PayloadBusTest, ANodeResetComesBackOperationalByItself) {
  start_and_settle();
  const auto restarts = bus_.counters().restarts;
  ASSERT_TRUE(pipe_.host->send(encode_nmt(NmtCommand::kResetNode, kDefaultTraceDetectorNode)));
  run_for(50ms);
  EXPECT_EQ(detector_.state(), NmtState::kOperational);
  EXPECT_EQ(bus_.counters().restarts - restarts, 1u);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0);
}

TEST_F(PayloadBusTest, MalformedFramesFromTheBusAreCountedAndIgnored) {
  start_and_settle();
  const auto before = bus_.counters();
  inject(make_frame(0x190, {1, 2, 3}));                    // trace TPDO with a wrong DLC
  inject(make_frame(0x191, {9, 0, 0, 0, 0, 0}));           // gripper state 9: no such state
  inject(make_frame(0x710, {0x05, 0x00}));                 // heartbeat with 2 bytes
  inject(make_frame(0x091, {0x00, 0x23}));                 // short EMCY
  inject(make_frame(0x1A5, {1, 2, 3, 4, 5, 6, 7, 8}));     // TPDO1 of node 0x25: nobody configured
  inject(make_frame(0x612, {}));                           // SDO: not used
  inject(make_frame(CAN_EFF_FLAG | 0x00000710, {0x05}));   // EFF lookalike
  inject(make_remote_frame(0x710, 1));                     // RTR (node guarding): not used
  inject(make_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, {0, 0, 0, 0, 0, 0, 0, 0}));
  const BusUpdate u = run_for(20ms);
  const auto& c = bus_.counters();
  EXPECT_EQ(c.malformed - before.malformed, 4u);
  EXPECT_EQ(c.unknown_cob_id - before.unknown_cob_id, 4u);
  EXPECT_EQ(c.bus_errors - before.bus_errors, 1u);
  ASSERT_EQ(u.bus_errors.size(), 1u);
  EXPECT_EQ(u.bus_errors[0], "bus-off");
  EXPECT_TRUE(u.traces.empty());
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 1.0) << "junk does not change health";
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDisposal), 1.0);
  // and the bus still works
  ASSERT_TRUE(bus_.request_sample(now_));
  EXPECT_EQ(run_for(20ms).traces.size(), 1u);
}

TEST_F(PayloadBusTest, MalformedRpdosAreIgnoredByTheEmulatedNodes) {
  start_and_settle();
  ASSERT_TRUE(pipe_.host->send(make_frame(0x210, {1, 2})));
  ASSERT_TRUE(pipe_.host->send(make_frame(0x211, {9, 0, 0})));
  const BusUpdate u = run_for(20ms);
  EXPECT_EQ(detector_.malformed(), 1u);
  EXPECT_EQ(gripper_.malformed(), 1u);
  EXPECT_TRUE(u.traces.empty());
}

TEST_F(PayloadBusTest, PdosFromANodeNotOperationalAreDropped) {
  run_for(50ms);  // pre-operational, heartbeats known
  inject(make_frame(0x190, encode(TraceReading{})));
  run_for(20ms);
  EXPECT_EQ(bus_.counters().not_operational, 1u);
  EXPECT_FALSE(bus_.last_trace());
}

TEST_F(PayloadBusTest, ADeadStreamIsReportedNotCrashedOn) {
  start_and_settle();
  pipe_.node.reset();
  const BusUpdate u = bus_.step(now_);
  ASSERT_TRUE(u.stream_error);
  EXPECT_THAT(u.stream_error->message, HasSubstr("closed"));
  now_ += 1s;
  bus_.step(now_);
  EXPECT_EQ(bus_.capability(kExplosiveDeviceDetection), 0.0);
}

}  // namespace
}  // namespace cadre::can
