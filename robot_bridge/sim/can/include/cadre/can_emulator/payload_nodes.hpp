// Emulated CAN payload nodes for the simulator and the tests: an explosive-trace detector and a
// gripper controller that speak the object layout of robot_bridge/drivers/can (README there),
// on the node end of a frame pipe, or on any FrameStream.
//
//   auto pipe = cadre::can::make_frame_pipe();
//   TraceDetectorEmulator detector({}, [&](const SampleRequest& r) { return world.trace_at(r); });
//   GripperEmulator gripper({});
//   EmulatedCanBus bus(*pipe->node);
//   bus.attach(detector);  bus.attach(gripper);
//   bus.step(now);                 // every simulator tick: answer frames, heartbeats, motion
//   detector.set_silent(true);     // fault knobs: a cut wire ...
//   gripper.set_fault(kGripperStall);   // ... or a reported fault (EMCY + TPDO fault bits)
//
// Behaviour of every node (CANopen-lite): on its first step it sends boot-up (0x700+id, 0x00)
// and enters pre-operational; NMT start / stop / enter pre-operational / reset node / reset
// communication act as in CiA 301 (a reset sends boot-up again); a heartbeat goes out on every
// state change and then every heartbeat period; RPDOs are obeyed only in Operational. Malformed
// RPDOs are counted and ignored.
//
// A silent node is a cut wire: it neither receives nor sends, but its inner state (motion) goes
// on; un-silencing it resumes heartbeats at once. A fault is reported with an EMCY (code 0x5000
// detector / 0x2300 gripper) and in the TPDO's fault bits; clearing it sends EMCY 0 (reset).
//
// Time is injected (each step takes `now`); nothing sleeps. Deterministic: no randomness.
// Thread-safety: one thread drives a bus and its nodes.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "cadre/can/canopen.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/can/payload_objects.hpp"
#include "cadre/common/error.hpp"

namespace cadre::can_emulator {

using can::NodeId;
using can::NmtState;
using TimePoint = can::TimePoint;

class EmulatedNode {
 public:
  EmulatedNode(NodeId id, std::chrono::milliseconds heartbeat_period);
  virtual ~EmulatedNode() = default;
  EmulatedNode(const EmulatedNode&) = delete;
  EmulatedNode& operator=(const EmulatedNode&) = delete;

  [[nodiscard]] NodeId id() const { return id_; }
  // kBootUp until the first step.
  [[nodiscard]] NmtState state() const { return state_; }
  void set_silent(bool silent) { silent_ = silent; }
  [[nodiscard]] bool silent() const { return silent_; }
  // Raise (non-zero) or clear (0) a fault; the node reports it at its next step.
  virtual void set_fault(std::uint8_t bits) = 0;
  [[nodiscard]] std::uint64_t malformed() const { return malformed_; }

  // Called by EmulatedCanBus: one received frame, then one tick per bus step.
  void receive(const can_frame& frame, TimePoint now, std::vector<can_frame>& out);
  void tick(TimePoint now, std::vector<can_frame>& out);

 protected:
  // An RPDO1 for this node while Operational.
  virtual void on_rpdo(std::span<const std::uint8_t> data, TimePoint now, std::vector<can_frame>& out) = 0;
  // Every tick, whatever the state and even when silent (the device keeps moving).
  virtual void on_tick(TimePoint now, bool operational, std::vector<can_frame>& out) = 0;
  // NMT reset node: back to power-on values.
  virtual void on_reset() {}
  void emit(std::vector<can_frame>& out, const can_frame& frame) const;
  void count_malformed() { ++malformed_; }

 private:
  void enter(NmtState state, TimePoint now, std::vector<can_frame>& out);

  NodeId id_;
  std::chrono::milliseconds heartbeat_period_;
  NmtState state_ = NmtState::kBootUp;
  bool booted_ = false;
  bool silent_ = false;
  bool was_silent_ = false;
  TimePoint next_heartbeat_{};
  std::uint64_t malformed_ = 0;
};

// What the simulated world says about a sample: is an IED within the sensor's reach?
struct SampleRequest {
  std::optional<double> x_m;  // set for "sample at x, y"
  std::optional<double> y_m;
  std::uint8_t sequence = 0;
};
struct TraceScene {
  bool ied_within_reach = false;
  double strength = 1.0;  // 0..1: how strong the trace is (distance, wind), when within reach
};
using TraceSceneFn = std::function<TraceScene(const SampleRequest&)>;

struct TraceDetectorConfig {
  NodeId id = can::kDefaultTraceDetectorNode;
  std::chrono::milliseconds heartbeat_period{100};
  std::uint16_t background_ppb = 2;   // reading with nothing within reach
  std::uint16_t peak_ppb = 1200;      // reading at strength 1
  std::uint16_t alarm_ppb = 500;      // at or above: alarm, else trace (when within reach)
  std::int8_t temperature_c = 25;
};

// Replies to every sample (RPDO1 kSample / kSampleAt / kSelfTest) with one TPDO1 at once.
class TraceDetectorEmulator final : public EmulatedNode {
 public:
  TraceDetectorEmulator(TraceDetectorConfig config, TraceSceneFn scene);
  // Bits of can::kTraceFault etc. (kTraceFault is forced on for any non-zero value).
  void set_fault(std::uint8_t bits) override;
  [[nodiscard]] std::uint32_t samples() const { return samples_; }
  [[nodiscard]] const std::optional<SampleRequest>& last_request() const { return last_request_; }

 private:
  void on_rpdo(std::span<const std::uint8_t> data, TimePoint now, std::vector<can_frame>& out) override;
  void on_tick(TimePoint now, bool operational, std::vector<can_frame>& out) override;
  void on_reset() override;

  TraceDetectorConfig config_;
  TraceSceneFn scene_;
  std::uint8_t fault_ = 0;
  std::optional<std::uint8_t> pending_emcy_fault_;  // a fault change not yet announced
  std::uint32_t samples_ = 0;
  std::optional<SampleRequest> last_request_;
};

struct GripperConfig {
  NodeId id = can::kDefaultGripperNode;
  std::chrono::milliseconds heartbeat_period{100};
  std::chrono::milliseconds status_period{100};  // TPDO1 while Operational, besides on changes
  double speed_pct_per_s = 50.0;                  // full stroke in 2 s
  double rated_force_n = 100.0;                   // force at 100 %
  std::uint8_t initial_position_pct = 100;        // starts open
};

class GripperEmulator final : public EmulatedNode {
 public:
  explicit GripperEmulator(GripperConfig config);
  // Bits of can::kGripperOverCurrent / kGripperStall / kGripperOverTemperature.
  void set_fault(std::uint8_t bits) override;
  // An object between the jaws that closing stops at (position %), or none.
  void set_object(std::optional<std::uint8_t> width_pct) { object_pct_ = width_pct; }
  [[nodiscard]] can::GripperStatus status() const;

 private:
  void on_rpdo(std::span<const std::uint8_t> data, TimePoint now, std::vector<can_frame>& out) override;
  void on_tick(TimePoint now, bool operational, std::vector<can_frame>& out) override;
  void on_reset() override;
  void publish(std::vector<can_frame>& out, TimePoint now);

  GripperConfig config_;
  double position_pct_;
  double target_pct_;
  can::GripperState state_ = can::GripperState::kIdle;
  std::uint8_t force_pct_ = 0;  // the commanded force limit
  std::uint8_t sequence_ = 0;
  std::uint8_t faults_ = 0;
  std::optional<std::uint8_t> pending_emcy_fault_;
  std::optional<std::uint8_t> object_pct_;
  std::optional<TimePoint> last_tick_;
  TimePoint next_status_{};
  can::GripperState published_state_ = can::GripperState::kIdle;
};

// The virtual bus on one FrameStream end: each step drains the received frames, hands each to
// every attached node, ticks them and sends what they produced, in order.
class EmulatedCanBus {
 public:
  explicit EmulatedCanBus(can::FrameStream& stream) : stream_(&stream) {}
  void attach(EmulatedNode& node) { nodes_.push_back(&node); }
  // kIo when the stream fails (the frames produced so far are lost). Bad records (kInvalidInput)
  // are counted in malformed() and skipped.
  [[nodiscard]] Result<void> step(TimePoint now);
  [[nodiscard]] std::uint64_t frames_in() const { return frames_in_; }
  [[nodiscard]] std::uint64_t frames_out() const { return frames_out_; }
  [[nodiscard]] std::uint64_t malformed() const { return malformed_; }

 private:
  can::FrameStream* stream_;
  std::vector<EmulatedNode*> nodes_;
  std::uint64_t frames_in_ = 0;
  std::uint64_t frames_out_ = 0;
  std::uint64_t malformed_ = 0;
};

}  // namespace cadre::can_emulator
