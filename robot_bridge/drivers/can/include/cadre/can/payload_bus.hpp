// PayloadBus: the host (bridge) side of the payload CAN bus. It starts the nodes (NMT), consumes
// their heartbeats, turns their health into capability values, sends commands and decodes their
// TPDOs into typed readings.
//
//   auto bus = PayloadBus::create(stream, default_payload_config());   // validated config
//   bus->start(now);                                  // NMT start to every configured node
//   BusUpdate u = bus->step(now);                     // drain frames, check heartbeat timeouts
//   bus->capability(kExplosiveDeviceDetection);      // 1.0 once the detector is operational
//   auto seq = bus->request_sample_at(3.5, -1.0, now);   // a TraceReading with this sequence follows
//   auto seq2 = bus->command_gripper(GripperCommandKind::kClose, 60, now);
//
// Health rule: a node is alive when its last heartbeat is at most missed_heartbeats x
// heartbeat_period old. Its capability is 1 when that heartbeat said Operational, the node reports
// no fault (TPDO fault bits or an EMCY not yet reset) and it is alive or only lapsed: silent for
// at most lapse_grace beyond the heartbeat timeout (a gap under load, when the producer or the
// bus is starved for a moment, does not move goals away and back); else 0. So a node that is
// really gone loses its capability missed_heartbeats x heartbeat_period + lapse_grace after its
// last heartbeat (300 ms with the defaults, no grace; cadre-bridge gives its nodes
// devices.can.heartbeat_grace_s, 2 s by default: 2.3 s), and one that says Stopped, resets or
// reports a fault at once. Commands are accepted while a node is alive or lapsed (they may be
// lost with it). Trace detector ->
// "ExplosiveDeviceDetection", gripper -> "ExplosiveDeviceDisposal". A boot-up message from a
// started bus's node is answered with NMT start, so a node that resets comes back by itself.
// PDOs from a node not known to be Operational are dropped (counted). Malformed frames (wrong
// DLC, bad enum), unknown COB-IDs, RTR and EFF frames and bus error frames are counted and
// described in last_problem(); none of them stops the bus.
//
// Time is injected: every call takes `now`; nothing sleeps or reads a clock. step() polls the
// stream (timeout 0) and handles at most kMaxFramesPerStep frames so a flooding bus cannot
// starve the caller. Thread-safety: one thread; the FrameStream must outlive the bus.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/can/canopen.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/can/payload_objects.hpp"
#include "cadre/common/error.hpp"

namespace cadre::can {

using Clock = std::chrono::steady_clock;
using TimePoint = Clock::time_point;

inline constexpr std::string_view kExplosiveDeviceDetection = "ExplosiveDeviceDetection";
inline constexpr std::string_view kExplosiveDeviceDisposal = "ExplosiveDeviceDisposal";

enum class PayloadKind { kTraceDetector, kGripper };
[[nodiscard]] std::string_view to_string(PayloadKind kind);
[[nodiscard]] std::string_view capability_of(PayloadKind kind);

inline constexpr NodeId kDefaultTraceDetectorNode{0x10};
inline constexpr NodeId kDefaultGripperNode{0x11};

struct PayloadNodeConfig {
  PayloadKind kind = PayloadKind::kTraceDetector;
  NodeId id = kDefaultTraceDetectorNode;
  std::chrono::milliseconds heartbeat_period{100};  // the node's producer period
  int missed_heartbeats = 3;                        // not alive after this many silent periods
  // How long past that a lapsed Operational node keeps its capability (0: none; at most 60 s).
  std::chrono::milliseconds lapse_grace{0};
};
struct PayloadBusConfig {
  std::vector<PayloadNodeConfig> nodes;  // at most one node of each kind, distinct ids
};
// A trace detector at 0x10 and a gripper at 0x11, 100 ms heartbeats, lost after 3 periods (no grace).
[[nodiscard]] PayloadBusConfig default_payload_config();
[[nodiscard]] Result<void> validate(const PayloadBusConfig& config);

struct NodeHealth {
  PayloadKind kind = PayloadKind::kTraceDetector;
  NodeId id;
  std::optional<NmtState> state;            // from the last heartbeat
  std::optional<TimePoint> last_heartbeat;
  bool alive = false;                       // a heartbeat within the timeout
  bool fault = false;                       // the node reports a fault
  double capability = 0.0;
};

struct CapabilityChange {
  std::string capability;
  double value = 0.0;
  std::string reason;  // "heartbeat lost", "operational", "fault reported", ...
};
struct NodeEmergency {
  NodeId node;
  Emergency emcy;
};
struct BusUpdate {
  std::vector<TraceReading> traces;
  std::vector<GripperStatus> gripper;
  std::vector<NodeEmergency> emergencies;
  std::vector<CapabilityChange> capability_changes;
  std::vector<std::string> bus_errors;   // decoded error frames
  std::optional<Error> stream_error;     // receiving failed (the stream may be dead)
};

struct BusCounters {
  std::uint64_t frames = 0;            // every frame received
  std::uint64_t heartbeats = 0;
  std::uint64_t pdos = 0;              // TPDOs decoded and delivered
  std::uint64_t emergencies = 0;
  std::uint64_t malformed = 0;         // wrong length or bad content for a known object, bad records
  std::uint64_t unknown_cob_id = 0;    // ids of no configured node/object, RTR, EFF
  std::uint64_t not_operational = 0;   // PDOs dropped because the node is not Operational
  std::uint64_t bus_errors = 0;        // error frames
  std::uint64_t receive_errors = 0;    // stream failures
  std::uint64_t restarts = 0;          // NMT start sent in answer to a boot-up
};

class PayloadBus {
 public:
  static constexpr int kMaxFramesPerStep = 256;

  [[nodiscard]] static Result<PayloadBus> create(FrameStream& stream, PayloadBusConfig config);

  // NMT start to every configured node; from now on boot-ups are answered with NMT start.
  [[nodiscard]] Result<void> start(TimePoint now);
  // NMT stop to every node (their capabilities fall to 0 as their heartbeats say Stopped).
  [[nodiscard]] Result<void> stop(TimePoint now);

  // Drains the stream, decodes, then re-evaluates every node's health at `now`.
  BusUpdate step(TimePoint now);

  // Commands; each returns the sequence number the reply will echo. kNotFound when no such node
  // is configured, kConflict when it is not alive and Operational, kInvalidInput for a position
  // outside +-3276.7 m, kIo when sending fails.
  [[nodiscard]] Result<std::uint8_t> request_sample(TimePoint now);
  [[nodiscard]] Result<std::uint8_t> request_sample_at(double x_m, double y_m, TimePoint now);
  [[nodiscard]] Result<std::uint8_t> request_self_test(TimePoint now);
  [[nodiscard]] Result<std::uint8_t> command_gripper(GripperCommandKind kind, std::uint8_t force_pct,
                                                     TimePoint now);

  // As of the last step(). 0 for a capability no configured node provides.
  [[nodiscard]] double capability(std::string_view name) const;
  // `alive` is evaluated at `now`; `capability` is the last step()'s.
  [[nodiscard]] std::vector<NodeHealth> health(TimePoint now) const;
  [[nodiscard]] const BusCounters& counters() const { return counters_; }
  [[nodiscard]] const std::optional<TraceReading>& last_trace() const { return last_trace_; }
  [[nodiscard]] const std::optional<GripperStatus>& last_gripper() const { return last_gripper_; }
  [[nodiscard]] const std::string& last_problem() const { return last_problem_; }

 private:
  struct Node {
    PayloadNodeConfig config;
    std::optional<NmtState> state;
    std::optional<TimePoint> last_heartbeat;
    bool fault = false;
    bool emcy_fault = false;
    std::uint8_t next_sequence = 0;
    double capability = 0.0;
  };
  PayloadBus(FrameStream& stream, PayloadBusConfig config);

  void handle(const can_frame& frame, TimePoint now, BusUpdate& update);
  void problem(std::uint64_t& counter, std::string text);
  [[nodiscard]] Node* find(NodeId id);
  [[nodiscard]] Node* find(PayloadKind kind);
  [[nodiscard]] bool alive(const Node& node, TimePoint now) const;
  // Alive, or silent for at most lapse_grace beyond the heartbeat timeout.
  [[nodiscard]] bool held(const Node& node, TimePoint now) const;
  [[nodiscard]] Result<Node*> ready(PayloadKind kind, TimePoint now);
  [[nodiscard]] Result<std::uint8_t> send_trace(TraceCommand command, TimePoint now);
  [[nodiscard]] Result<void> send_nmt_all(NmtCommand command);

  FrameStream* stream_;
  std::vector<Node> nodes_;
  bool started_ = false;
  BusCounters counters_;
  std::optional<TraceReading> last_trace_;
  std::optional<GripperStatus> last_gripper_;
  std::string last_problem_;
};

}  // namespace cadre::can
