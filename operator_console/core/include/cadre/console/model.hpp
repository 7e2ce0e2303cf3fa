// What the operator console knows about the team: agents, goals (with their state), assignments,
// objects, pending identification requests, replicas, its own commands in flight, and a bounded
// stream of events (agent lost, reorganized, object found, identification requested, ...).
// Fed by the DDS adapter (or a test) with plain C++ values; no DDS, no clock: every update
// takes `now_ms`, so the same updates give the same model and the same views (golden tests).
//
// The organization's names it acts on (which goal `monitor` is raised on, which goals name an
// object, which goal is a request for the operator, which event answers it, which goals the map
// draws) are the organization file's `console:` section (Vocabulary, config/README.md), never
// written here. A part the section leaves out makes the commands that need it fail with a
// message that says so (unavailable()), and the views show less.
//
//   auto file = reorg::config::load_organization_file("config/organizations/ied.yaml");
//   Model m{"laptop", 0, file->console.value_or(Vocabulary{}), "config/organizations/ied.yaml"};
//   m.on_replica({"r1", 1025, true, true}, now);
//   m.on_goal({1025, goal}, now);  m.on_assignment({1025, a, cls, params}, now);
//   m.settle(now);                 // compares assignments with the last settle: "reorganized"
//   Result<Outgoing> out = plan(m, parse_command("identify o1 ied").value());
//
// Epochs (ARCHITECTURE invariant 2): goals and assignments of an epoch older than the highest
// seen are ignored; the first sample of a newer epoch drops everything held from older ones
// (the new primary writes all of its state at take-over).
// Thread-safety: none; one thread owns it.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/console/command.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/control.hpp"
#include "cadre/reorg/goal_tree.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::console {

// The organization's names the console acts on: its file's `console:` section.
using Vocabulary = reorg::config::ConsoleSection;

// The commands and views a vocabulary leaves out, one line each ("identify: no console.identify
// in the organization file"); empty when it has every part.
[[nodiscard]] std::vector<std::string> unavailable(const Vocabulary& v);

enum class ObjectClass { kUnknown, kSuspicious, kIed, kInert };
[[nodiscard]] std::string_view to_string(ObjectClass c);

struct Pose {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

struct AgentInfo {
  std::string id;
  std::vector<std::string> types;
  std::map<std::string, double> possesses;
  Pose pose;
  std::uint32_t status = 0;  // AGENT_STATUS_* bits (idl/cadre/agents.idl)
  bool alive = true;
};

struct GoalInfo {
  std::uint64_t epoch = 0;
  reorg::GoalInstance goal;  // children are rebuilt by the model from the parents
};

struct AssignmentInfo {
  std::uint64_t epoch = 0;
  reorg::Assignment assignment;
  std::string goal_class;
  reorg::Params params;
};

struct ObjectReportInfo {
  std::string object;
  reorg::Point position;
  ObjectClass classification = ObjectClass::kUnknown;
  double confidence = 0.0;
  std::string reported_by;
  bool pending_identification = false;
};

struct ReplicaInfo {
  std::string id;
  std::uint64_t epoch = 0;
  bool primary = false;
  bool alive = true;
};

struct AckInfo {
  std::uint64_t applied = 0;
  std::uint64_t epoch = 0;
  std::string replica;
  std::uint64_t rejected_seq = 0;
  std::string rejected_reason;
};

// An object as the console shows it: from reports and from the goals that carry it.
struct ObjectView {
  std::string id;
  std::optional<reorg::Point> position;
  ObjectClass classification = ObjectClass::kSuspicious;
  std::string state;  // "identifying", "awaiting operator", "ied: defusing", "defused", "inert", ...
  std::string reported_by;
  double confidence = 0.0;
};

// A HumanIdentification goal that is Active: the operator's answer is awaited.
struct IdentificationRequest {
  std::uint64_t goal = 0;
  std::string object;
  std::optional<reorg::Point> position;
  std::string holder;  // the agent assigned to it ("" none)
};

enum class EventKind {
  kAgentJoined, kAgentLost, kAgentBack, kReorganized, kObjectFound, kIdentificationRequested,
  kGoal, kPrimary, kNoPrimary, kAcked, kRejected,
  kIncarnation  // the service refused the console's incarnation; a new one, commands renumbered
};
[[nodiscard]] std::string_view to_string(EventKind k);

struct ConsoleEvent {
  std::uint64_t n = 0;     // 1, 2, 3, ... in this console
  std::int64_t at_ms = 0;  // since the model started
  EventKind kind = EventKind::kGoal;
  std::string text;
};

class Model {
 public:
  static constexpr std::size_t kMaxEvents = 500;

  // agent_id: the console's own agent ("" when it announces none); start_ms: the time origin;
  // vocabulary: the organization's console section (empty: none); source: where it was read
  // (for messages: "config/organizations/ied.yaml").
  Model(std::string agent_id, std::int64_t start_ms, Vocabulary vocabulary = {}, std::string source = {});

  void on_agent(const AgentInfo& a, std::int64_t now_ms);
  void on_agent_lost(const std::string& id, std::int64_t now_ms);
  void on_goal(const GoalInfo& g, std::int64_t now_ms);
  void on_assignment(const AssignmentInfo& a, std::int64_t now_ms);
  void on_assignment_withdrawn(std::uint64_t goal, std::int64_t now_ms);
  void on_object(const ObjectReportInfo& o, std::int64_t now_ms);
  void on_replica(const ReplicaInfo& r, std::int64_t now_ms);
  void on_replica_lost(const std::string& id, std::int64_t now_ms);
  // Ends one batch of updates: assignment changes since the last settle become one
  // "reorganized" event, new objects "object found", new requests "identification requested".
  void settle(std::int64_t now_ms);
  // A line of the console's own (acked, rejected, sent): into the event stream.
  void note(EventKind kind, std::string text, std::int64_t now_ms);

  // The pose the console's own agent announces (--pose); nullopt: none, and the map leaves it out.
  void set_own_pose(std::optional<Pose> pose);
  [[nodiscard]] const std::optional<Pose>& own_pose() const { return own_pose_; }

  [[nodiscard]] const std::string& agent_id() const { return agent_id_; }
  [[nodiscard]] const Vocabulary& vocabulary() const { return vocabulary_; }
  [[nodiscard]] const std::string& source() const { return source_; }
  // "NAME: unavailable: the organization file (SOURCE) has no console.PART (config/README.md)".
  [[nodiscard]] Error unavailable_error(std::string_view name, std::string_view part) const;
  [[nodiscard]] const std::map<std::string, AgentInfo>& agents() const { return agents_; }
  [[nodiscard]] const std::map<std::uint64_t, GoalInfo>& goals() const { return goals_; }
  [[nodiscard]] const std::map<std::uint64_t, AssignmentInfo>& assignments() const { return assignments_; }
  [[nodiscard]] const std::map<std::string, ReplicaInfo>& replicas() const { return replicas_; }
  [[nodiscard]] const std::deque<ConsoleEvent>& events() const { return events_; }
  [[nodiscard]] std::uint64_t epoch() const { return epoch_; }
  // The live primary of the highest epoch, if any.
  [[nodiscard]] std::optional<ReplicaInfo> primary() const;
  [[nodiscard]] std::vector<ObjectView> objects() const;
  [[nodiscard]] std::vector<IdentificationRequest> requests() const;
  [[nodiscard]] std::vector<std::uint64_t> children_of(std::uint64_t goal) const;  // id order
  // Goals of this class in the Active set.
  [[nodiscard]] std::vector<std::uint64_t> active_of(std::string_view goal_class) const;
  // Changes whenever anything the views show changes.
  [[nodiscard]] std::uint64_t version() const { return version_; }
  [[nodiscard]] std::int64_t since_start(std::int64_t now_ms) const { return now_ms - start_ms_; }

 private:
  void push(EventKind kind, std::string text, std::int64_t now_ms);
  void adopt_epoch(std::uint64_t epoch, std::int64_t now_ms);

  std::string agent_id_;
  std::int64_t start_ms_ = 0;
  Vocabulary vocabulary_;
  std::string source_;
  std::optional<Pose> own_pose_;
  std::uint64_t epoch_ = 0;
  std::map<std::string, AgentInfo> agents_;
  std::map<std::uint64_t, GoalInfo> goals_;
  std::map<std::uint64_t, AssignmentInfo> assignments_;
  std::map<std::string, ObjectReportInfo> reports_;
  std::map<std::string, ReplicaInfo> replicas_;
  std::deque<ConsoleEvent> events_;
  std::uint64_t next_event_ = 1;
  std::uint64_t version_ = 0;
  bool had_primary_ = false;
  // At the last settle: goal -> "agent/role", objects and requests seen.
  std::map<std::uint64_t, std::string> settled_assignments_;
  std::set<std::string> settled_objects_;
  std::set<std::uint64_t> settled_requests_;
  std::set<std::string> lost_since_settle_;
};

// What a command asks the service to do: the core Input of the wire's CommandMessage
// (services/reorg/dds mapping.hpp), built here so the DDS side only copies it.
enum class OutKind {
  kMonitor, kIdentify, kRaise, kAchieved, kFailed, kSetPossesses, kDecommission, kReadmit,
  kPin, kUnpin, kForbid, kAllow, kReorganize,
  kAddReplica, kPromoteReplica, kRemoveReplica  // `replica`; the input is unused
};
struct Outgoing {
  OutKind kind = OutKind::kReorganize;
  reorg::Input input = reorg::Reorganize{};
  std::optional<std::pair<std::string, ObjectClass>> identification;  // kIdentify
  std::string note;  // what the operator typed, or why the console sent it
  std::string replica;  // kAddReplica, kPromoteReplica, kRemoveReplica
};

// Checks a sent command against what the console knows and builds what to send (the names are
// the vocabulary's; the IED organization's in parentheses):
//   monitor   -> AppEvent monitor.event {area_param: area, monitor.params} while pursuing an Active
//                monitor.goal (monitor {area} on InteractWithUser), the console's own if it holds one
//   identify OBJ ied   -> kIdentify: AppEvent identify.answer on the object's Active identify.goal,
//                         with the goal's values of the event's parameters (defuse {object, position}
//                         on HumanIdentification)
//   identify OBJ inert -> kAchieved: that identify.goal achieved (no IED)
//   possesses/decommission/readmit/pin/unpin/forbid/allow/achieved/failed/reorganize -> 1:1
// Errors (nothing is sent): the vocabulary has no console.monitor / console.identify, no Active
// monitor.goal yet, unknown object, no pending request for the object, unknown agent or goal.
// Precondition: is_sent(command).
[[nodiscard]] Result<Outgoing> plan(const Model& model, const Command& command, const std::string& note);

// The console's area divider (when its agent plays AreaDivider): `parts` vertical strips of the
// polygon's bounding box, clipped to nothing (rectangles), named A, B, C, ... (then A2, ...).
struct Subarea {
  std::string id;
  reorg::Polygon area;
};
[[nodiscard]] std::vector<Subarea> divide_area(const reorg::Polygon& area, std::size_t parts);

}  // namespace cadre::console
