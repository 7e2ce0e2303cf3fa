// Wire mapping of the reorganization service: core types <-> the generated IDL types (cadre::idl).
//
//   OwnedSample<cadre_Assignment> w = to_wire(AssignmentMessage{epoch, assignment, goal_class, params});
//   writer.write(*w);
//   ...
//   Result<EventMessage> e = from_wire(loaned_sample.data());
//   if (!e) log("rejected event: {}", e.error().message);   // the reason names the field
//
// to_wire is total: it copies a valid core value into Cyclone-allocated memory (the
// OwnedSample frees it). from_wire validates everything a peer could get wrong and returns a
// Result instead of crashing or truncating:
//   - ids and names (agent, role, capability, goal/event class, sender, replica, object, param
//     names): non-empty, at most kMaxIdLength bytes, no control characters   -> kInvalidInput / kTooLarge
//   - at most kMaxParams parameters with distinct names, kMaxPolygonPoints per polygon,
//     kMaxStringValue bytes per string value, kMaxListLength agent types / capabilities,
//     kMaxTextLength for notes and reasons                                     -> kTooLarge
//   - every double finite; possesses, confidence and SET_POSSESSES values in [0, 1]; potential
//     in [0, kScoreOne]; sequence numbers, goal ids and epochs of goals/assignments >= 1
//   - enum values the IDL defines (an unknown kind, state or class)            -> kInvalidInput
// It does not know the organization: an unknown agent type, event class or goal id, or a
// duplicated sequence number is the service's to reject (ControlComponent::add_agent /
// apply and the per-sender watermark return their own errors).
//
// Generated types stop here: the service converts at once and works on the C++ messages.
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

#include "cadre/agents.h"
#include "cadre/commands.h"
#include "cadre/common.h"
#include "cadre/events.h"
#include "cadre/goals.h"
#include "cadre/objects.h"
#include "cadre/replicas.h"
#include "cadre/raft.h"
#include "cadre/common/error.hpp"
#include "cadre/common/strong_id.hpp"
#include "cadre/dds/sample.hpp"
#include "cadre/reorg/control.hpp"
#include "cadre/reorg/goal_tree.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/reorganizer.hpp"
#include "cadre/reorg/replicated.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::reorg::wire {

using ::cadre::dds::OwnedSample;

inline constexpr std::size_t kMaxIdLength = 256;
inline constexpr std::size_t kMaxParams = 64;
inline constexpr std::size_t kMaxPolygonPoints = 4096;
inline constexpr std::size_t kMaxStringValue = 4096;
inline constexpr std::size_t kMaxListLength = 256;
inline constexpr std::size_t kMaxTextLength = 1024;

using SenderId = StrongId<struct SenderTag>;    // an Event source or an OperatorCommand console
using ReplicaId = StrongId<struct ReplicaTag>;  // a replica of the reorganization service
using ObjectId = StrongId<struct ObjectTag>;    // a reported object

// --- parameters ---------------------------------------------------------------------------------

// Fills `out` (empty, owned by the caller's sample) from p, in name order.
void to_wire(const Params& p, cadre_ParamList& out);
[[nodiscard]] Result<Params> params_from_wire(const cadre_ParamList& in);

// --- agents -------------------------------------------------------------------------------------

struct Pose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
  auto operator<=>(const Pose&) const = default;
};

namespace agent_status {  // AgentStateMessage::status bits (idl/cadre/agents.idl)
inline constexpr std::uint32_t kReady = cadre_AGENT_STATUS_READY;
inline constexpr std::uint32_t kMoving = cadre_AGENT_STATUS_MOVING;
inline constexpr std::uint32_t kEstop = cadre_AGENT_STATUS_ESTOP;
inline constexpr std::uint32_t kDegraded = cadre_AGENT_STATUS_DEGRADED;
inline constexpr std::uint32_t kLeaving = cadre_AGENT_STATUS_LEAVING;
}  // namespace agent_status

// agent.where is not sent (it names a line of the sender's team file).
struct AgentStateMessage {
  Agent agent;
  Pose pose;
  std::uint32_t status = 0;  // agent_status bits; unknown bits are kept
  std::uint64_t heartbeat = 0;
};
[[nodiscard]] OwnedSample<cadre_AgentState> to_wire(const AgentStateMessage& m);
[[nodiscard]] Result<AgentStateMessage> from_wire(const cadre_AgentState& w);

// --- events -------------------------------------------------------------------------------------

using EventBody = std::variant<AppEvent, GoalAchieved, GoalFailed>;
struct EventMessage {
  SenderId source;
  std::uint64_t seq = 0;  // >= 1
  EventBody body;
  std::uint64_t incarnation = 0;  // the sender's (services/reorg/README.md, "Exactly once")
};
[[nodiscard]] Input to_input(const EventBody& body);
// What the ReplicaLog takes (replica.hpp): the sender's id, its number, the input.
[[nodiscard]] Envelope to_envelope(const EventMessage& m);
[[nodiscard]] OwnedSample<cadre_Event> to_wire(const EventMessage& m);
[[nodiscard]] Result<EventMessage> from_wire(const cadre_Event& w);

// --- goals and assignments ----------------------------------------------------------------------

// goal.children is not sent: it follows from the parents (from_wire leaves it empty).
struct GoalMessage {
  std::uint64_t epoch = 0;  // >= 1
  GoalInstance goal;
};
[[nodiscard]] OwnedSample<cadre_GoalInstance> to_wire(const GoalMessage& m);
[[nodiscard]] Result<GoalMessage> from_wire(const cadre_GoalInstance& w);

struct AssignmentMessage {
  std::uint64_t epoch = 0;  // >= 1
  Assignment assignment;
  GoalClassId goal_class;   // of assignment.goal, so a robot needs nothing else
  Params params;
};
[[nodiscard]] OwnedSample<cadre_Assignment> to_wire(const AssignmentMessage& m);
[[nodiscard]] Result<AssignmentMessage> from_wire(const cadre_Assignment& w);

// --- objects ------------------------------------------------------------------------------------

enum class ObjectClass { kUnknown, kSuspicious, kIed, kInert };
[[nodiscard]] std::string_view to_string(ObjectClass c);

struct ObjectReportMessage {
  ObjectId object;
  Point position;
  ObjectClass classification = ObjectClass::kUnknown;
  double confidence = 0.0;  // [0, 1]
  AgentId reported_by;
  bool pending_identification = false;
  bool operator==(const ObjectReportMessage&) const = default;
};
[[nodiscard]] OwnedSample<cadre_ObjectReport> to_wire(const ObjectReportMessage& m);
[[nodiscard]] Result<ObjectReportMessage> from_wire(const cadre_ObjectReport& w);

// --- operator commands and acks -----------------------------------------------------------------

enum class CommandKind {
  kMonitor, kIdentify, kRaise, kAchieved, kFailed, kSetPossesses, kDecommission, kReadmit,
  kPin, kUnpin, kForbid, kAllow, kReorganize,
  kAddReplica, kPromoteReplica, kRemoveReplica  // Raft membership: `replica`; the input is unused
};
[[nodiscard]] constexpr bool is_membership(CommandKind k) {
  return k == CommandKind::kAddReplica || k == CommandKind::kPromoteReplica || k == CommandKind::kRemoveReplica;
}
[[nodiscard]] std::string_view to_string(CommandKind k);

struct Identification {
  ObjectId object;
  ObjectClass classification = ObjectClass::kUnknown;
  bool operator==(const Identification&) const = default;
};

// `input` is what the command asks of the Control Component, by kind:
//   kMonitor, kIdentify, kRaise -> AppEvent; kAchieved -> GoalAchieved; kFailed -> GoalFailed;
//   kSetPossesses -> PossessesChanged; kDecommission -> Decommission; kReadmit -> Readmit;
//   kPin -> PinGoal; kUnpin -> UnpinGoal; kForbid -> ForbidRole; kAllow -> AllowRole;
//   kReorganize -> Reorganize.
// to_wire requires that pairing (a mismatch is a bug: CADRE_EXPECTS); from_wire builds it.
struct CommandMessage {
  SenderId console;
  std::uint64_t seq = 0;  // >= 1
  CommandKind kind = CommandKind::kReorganize;
  Input input = Reorganize{};
  std::optional<Identification> identification;  // kIdentify only (required there)
  std::string note;
  std::uint64_t incarnation = 0;  // the console's
  std::string replica;            // kAddReplica, kPromoteReplica, kRemoveReplica: the replica's name
};
[[nodiscard]] bool input_fits(CommandKind kind, const Input& input);
[[nodiscard]] Envelope to_envelope(const CommandMessage& m);
[[nodiscard]] OwnedSample<cadre_OperatorCommand> to_wire(const CommandMessage& m);
[[nodiscard]] Result<CommandMessage> from_wire(const cadre_OperatorCommand& w);

struct AckMessage {
  SenderId source;
  std::uint64_t applied = 0;       // every seq <= applied is applied or rejected
  std::uint64_t epoch = 0;
  ReplicaId replica;
  std::uint64_t rejected_seq = 0;  // the last rejected seq, <= applied; 0: none
  std::string rejected_reason;
  std::uint64_t incarnation = 0;      // the sender's incarnation the watermark is of
  std::uint64_t min_incarnation = 0;  // nonzero: refused; start an incarnation above this
  bool operator==(const AckMessage&) const = default;
};
[[nodiscard]] OwnedSample<cadre_Ack> to_wire(const AckMessage& m);
[[nodiscard]] Result<AckMessage> from_wire(const cadre_Ack& w);

// --- replicas -----------------------------------------------------------------------------------

struct ReplicaStatusMessage {
  ReplicaId replica;
  std::uint64_t epoch = 0;       // its Raft term
  bool primary = false;          // the Raft leader, publishing
  std::uint64_t last_index = 0;  // applied to its state
  std::uint64_t applied_digest = 0;
  std::uint64_t state_digest = 0;
  ReplicaId leader{};            // the leader it knows ("" if none)
  std::uint64_t commit_index = 0;
  std::vector<std::string> members;  // "name:voter|standby|spare"
  bool operator==(const ReplicaStatusMessage&) const = default;
};
[[nodiscard]] OwnedSample<cadre_ReplicaStatus> to_wire(const ReplicaStatusMessage& m);
[[nodiscard]] Result<ReplicaStatusMessage> from_wire(const cadre_ReplicaStatus& w);

}  // namespace cadre::reorg::wire
