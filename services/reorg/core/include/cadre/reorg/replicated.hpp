// ReplicatedState: what every cadre-reorgd replica holds, changed only by committed Raft log
// entries (the FSM behind libraft's raft_fsm; services/reorg/raft wires it). Deterministic:
// the same commands in the same order give the same state on every replica; the only clock it
// sees is the one the leader wrote into each command.
//
//   ReplicatedState s = *ReplicatedState::start(org, team, retention);
//   Command c{.term = 3, .time_ms = utc_ms, .inputs = {{"bridge/p1", 7, input, 1734400000000}}};
//   Result<Applied> a = s.apply(c, raft_index);   // acks for c's senders, goals changed, ...
//   std::string bytes = s.snapshot();              // raft_fsm.snapshot
//   auto back = ReplicatedState::restore(org, bytes);   // raft_fsm.restore
//
// Exactly once, per sender (Envelope.source), by (incarnation, seq):
//   - a sender numbers its inputs 1, 2, 3, ... within an incarnation (a number it persists with
//     its counter, e.g. its state's creation time in UTC ms; a new incarnation starts at seq 1);
//   - same incarnation: seq == watermark + 1 is applied (or rejected by the organization, which
//     still advances the watermark, with its reason); seq <= watermark is a duplicate (not
//     applied, acknowledged again); seq > watermark + 1 is a gap (not applied; logged);
//   - a higher incarnation resets the sender's watermark to 0; a lower one is refused;
//   - a sender unseen for retention.sender_expiry_ms (leader time) is forgotten; the state then
//     refuses every incarnation <= its expiry floor (the newest expiry time, or the forgotten
//     record's incarnation when that is higher) from a sender it does not know, so a forgotten
//     sender's old inputs are never applied again; a refused sender starts a new incarnation
//     above the floor (Ack.min_incarnation tells it). Beyond retention.max_senders the least
//     recently seen sender is forgotten the same way. So exactly-once holds for a sender that is
//     not silent for sender_expiry_ms while it holds unacknowledged inputs.
//   - the leader's own observations (sources "reorgd/...", kLeaderSourcePrefix) carry the
//     leader's term as incarnation and seq from 1 in each term, under the same rules, except
//     that the expiry floor (a time) does not apply to them: an unknown leader source is refused
//     below the command's term instead; and a leader source whose incarnation is >= the
//     command's term (the current leader's) is neither expired nor evicted, so a quiet leader's
//     numbering stays valid for its whole term.
// Time: the state's clock is the highest Command::time_ms applied so far (a new leader's clock
// may be behind its predecessor's); expiry and retention use it; the inputs' checks come after
// the expiry at the command's time.
// Bounded: final goal instances (achieved, failed, obviated, removed) leave the live state once
// more than retention.final_goals are kept or they are older than retention.final_age_ms (leader
// time), returned in Applied::archived for the journal's archive table. One that the goal model
// still needs (ControlComponent::forget_final: the one final child per state that a live parent
// keeps, a Failed `before` instance that a live precedence scope keeps, a pinned one, and their
// final ancestors) stays, uncounted, and leaves with the subtree of an ancestor that goes later
// (a pinned one, once unpinned, is counted again through its highest final ancestor).
// Cost of the bookkeeping per command: O(inputs * log senders), plus O(log n) for each sender
// that expires and each final instance that is queued or leaves (GoalTree::forget's cost); no
// scan of the senders or of the goals. The reasoning step costs what ControlComponent::flush does.
// Every replica must use the same Retention (like the organization): it decides the state.
// Thread-safety: none; one owner applies.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "cadre/reorg/control.hpp"
#include "cadre/reorg/objects.hpp"
#include "cadre/reorg/envelope.hpp"  // struct Envelope {source, seq, input, incarnation}

namespace cadre::reorg {

// Sources of the leader's own observations ("reorgd/r1"): incarnation = term, see above.
inline constexpr std::string_view kLeaderSourcePrefix = "reorgd/";
[[nodiscard]] bool is_leader_source(std::string_view source);
// 1 to kMaxSourceLength bytes, none of them a control character (< 0x20 or 0x7f).
[[nodiscard]] bool is_valid_source(std::string_view source);

struct Command {                 // one Raft log entry: the inputs of one leader step, in order
  std::uint64_t term = 0;        // the term of the leader that proposed it
  std::int64_t time_ms = 0;      // the leader's UTC clock when it proposed it
  std::vector<Envelope> inputs;
};
// The Raft log's encoding of a command: command_codec.hpp's binary format (first byte 0xB1).
// Before it, JSON: {"term": 3, "time_ms": 1734400000000, "inputs": [{"source": "bridge/p1",
// "incarnation": 1734400000000, "seq": 7, "input": <codec.hpp encode(Input)>}, ...]}, which
// decode_command still reads (old journals). In both, strings that are not UTF-8 are written
// with U+FFFD in their place (the leader applies what it wrote), and an input that does not
// survive encoding (a NaN) makes the whole command undecodable: the leader checks its inputs
// (decode_input(encode(in))) before it proposes them.
[[nodiscard]] std::string encode_command(const Command& c);
// Either format, by the first byte. Validated and bounded (kMaxCommandBytes,
// kMaxInputsPerCommand, JSON nesting kMaxCommandDepth, sender ids as is_valid_source, seq >= 1,
// no unknown keys or flags, each input as decode_input). Never throws: every problem is an Error
// (kTooLarge beyond the limits, else kInvalidInput) naming where it is ("inputs[3].input: ...").
[[nodiscard]] Result<Command> decode_command(std::string_view bytes);
inline constexpr std::size_t kMaxCommandBytes = 64u << 20;
inline constexpr std::size_t kMaxInputsPerCommand = 65536;
inline constexpr std::size_t kMaxSourceLength = 256;
inline constexpr std::size_t kMaxCommandDepth = 32;  // nested arrays and objects

// start() and restore() refuse (kInvalidInput) final_age_ms < 0, sender_expiry_ms < 1 and
// max_senders < 1.
struct Retention {
  std::size_t final_goals = 4096;            // final goal instances kept in the live state
  std::int64_t final_age_ms = 600'000;       // and for at most this long (leader time; older: gone)
  std::int64_t sender_expiry_ms = 3'600'000; // a sender unseen this long (or longer) is forgotten
  std::size_t max_senders = 65536;           // beyond it, the least recently seen are forgotten
};

struct Ack {
  std::string source;
  // The sender's record after the command; for a sender with no record (refused), the
  // incarnation of its last input and watermark 0.
  std::uint64_t incarnation = 0;
  std::uint64_t watermark = 0;     // every input up to this number (of this incarnation) is applied or rejected
  std::uint64_t term = 0;          // of the command that carried it
  std::uint64_t rejected_seq = 0;  // the last rejected or refused input in the command, 0 if none
  std::string reason;              // why (rejected_seq's)
  // Nonzero when an input was refused for its incarnation: every incarnation <= this is refused
  // (the expiry floor; or the current one - 1 for an older incarnation); a sender whose
  // incarnation is <= it starts a new incarnation above it.
  std::uint64_t min_incarnation = 0;
  auto operator<=>(const Ack&) const = default;
};

struct Applied {
  std::vector<Ack> acks;               // one per sender in the command, in order of first input (its state after it)
  StepReport report;                   // of the one reasoning step the command ends with (empty: nothing applied)
  std::vector<GoalInstance> archived;  // final goal instances that left the live state, in the order they left
  std::vector<std::string> log;        // one line per gap, refusal, rejection and forgotten sender
};

struct SenderRecord {
  std::uint64_t incarnation = 0;
  std::uint64_t watermark = 0;
  std::int64_t last_seen_ms = 0;  // leader time of its last input
  auto operator<=>(const SenderRecord&) const = default;
};

class ReplicatedState {
 public:
  // A new organization with the team's agents, started (ControlComponent::start).
  [[nodiscard]] static Result<ReplicatedState> start(const Organization& org, const std::vector<Agent>& team,
                                                     Retention retention = {});
  // Applies a committed command at log index `index` (> applied_index()). The inputs are checked
  // and applied one by one (a bad one is rejected alone); the organization is reasoned about
  // once, after the last. Fails only on a broken invariant (index not increasing).
  [[nodiscard]] Result<Applied> apply(const Command& c, std::uint64_t index);
  [[nodiscard]] std::string snapshot() const;
  [[nodiscard]] static Result<ReplicatedState> restore(const Organization& org, std::string_view bytes,
                                                       Retention retention = {});

  [[nodiscard]] std::uint64_t applied_index() const { return applied_index_; }
  [[nodiscard]] const ControlComponent& control() const { return control_; }
  // The team's objects (the organization's ObjectPolicy; empty without one).
  [[nodiscard]] const ObjectTable& objects() const { return objects_; }
  [[nodiscard]] const std::map<std::string, SenderRecord>& senders() const { return senders_; }
  [[nodiscard]] std::optional<SenderRecord> sender(const std::string& source) const;
  [[nodiscard]] std::uint64_t expiry_floor() const { return expiry_floor_; }
  [[nodiscard]] const Retention& retention() const { return retention_; }
  [[nodiscard]] std::int64_t clock_ms() const { return clock_ms_; }
  // Final goal instances counted against the retention (at most final_goals after apply()); the
  // tree may hold a few more that the goal model still needs (see above).
  [[nodiscard]] std::size_t retained_finals() const { return queued_.size(); }
  // Those instances with the leader time they became final, oldest first.
  [[nodiscard]] std::vector<std::pair<GoalId, std::int64_t>> retained() const;

 private:
  explicit ReplicatedState(ControlComponent c, Retention r) : control_(std::move(c)), retention_(r) {}
  struct InCommand;
  void intake(const Envelope& e, std::uint64_t term, Applied& out, InCommand& in);
  [[nodiscard]] Result<void> defer_refined(const Input& input);
  std::map<std::string, SenderRecord>::iterator admit(const Envelope& e, std::uint64_t term, Applied& out);
  void forget_sender(std::map<std::string, SenderRecord>::iterator it, Applied& out, std::string_view why);
  [[nodiscard]] bool exempt(const std::string& source, const SenderRecord& r, std::uint64_t term) const;
  void expire_senders(std::uint64_t term, Applied& out);
  void touch(SenderRecord& r, const std::string& source);
  void note_finals(const std::vector<GoalId>& changed);
  void requeue(const std::vector<GoalId>& unpinned);
  void retain(Applied& out);

  ControlComponent control_;
  Retention retention_;
  ObjectTable objects_;
  std::uint64_t applied_index_ = 0;
  std::int64_t clock_ms_ = 0;  // the highest leader time applied (0 before the first command)
  std::map<std::string, SenderRecord> senders_;
  std::set<std::pair<std::int64_t, std::string>> by_seen_;  // (last_seen_ms, source) of senders_
  std::uint64_t expiry_floor_ = 0;
  // Final goal instances still in the live state, oldest first, with the leader time they
  // became final; an entry whose id is no longer in queued_ left with an ancestor's subtree and
  // is skipped.
  std::deque<std::pair<GoalId, std::int64_t>> finals_;
  std::set<GoalId> queued_;
};

// 64-bit FNV-1a over a canonical walk (as replica.hpp's digests): equal on replicas at equal
// applied_index; never 0. O(size of the state).
struct StateDigests {
  std::uint64_t senders = 0;   // the sender records, in source order, and the expiry floor
  std::uint64_t state = 0;     // goal instances, agents, assignments, in id order (walked as
                               // ReplicaDigests::state), then next_goal_id, the pins and role
                               // restrictions, goal pins and potentials when assigned
  std::uint64_t retained = 0;  // the applied index, the clock and retained(), in order
  auto operator<=>(const StateDigests&) const = default;
};
[[nodiscard]] StateDigests digests(const ReplicatedState& s);

}  // namespace cadre::reorg
