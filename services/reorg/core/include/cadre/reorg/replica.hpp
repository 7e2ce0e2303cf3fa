// One replica of the reorganization service, as deterministic steps: exactly-once intake of
// inputs, the ordered log that backups replay, and the election rule.
//
//   ReplicaLog log{ControlComponent{org}};             // + agents, then log.start()
//   IntakeResult r = log.submit({"bridge/p1", 7, input}, epoch);   // primary: new input
//   for (const LogEntry& e : r.logged) publish(e);                 // backups: log.replay(e)
//   ElectionDecision d = decide(self, peers, grace_elapsed);
//
// Exactly once: each sender numbers its inputs 1, 2, 3, ...; an input is applied when its
// number is the sender's watermark + 1. Lower numbers are duplicates (acknowledged again,
// not applied); higher ones wait in a bounded buffer until the gap is filled. An input that the
// organization rejects still advances the watermark (with its reason), so a sender never
// resends it forever. Every applied or rejected input becomes the next LogEntry; backups that
// replay the same entries hold the same state (the Control Component is deterministic).
//
// Election (decide): a primary that sees another live primary with a higher (epoch,
// strength, id) steps down; a backup that sees no live primary, once the grace period after
// losing it has passed, takes over when it is the best live candidate by (not waiting for a
// snapshot, log index, strength, id), with next_epoch() above every epoch it has seen. So the replica with the longest
// log wins and no acknowledged input is lost.
// Thread-safety: none; one owner steps it.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cadre/reorg/control.hpp"

namespace cadre::reorg {

struct Envelope {
  std::string source;     // the sender: "bridge/patroller-1", "console/op", "reorgd/r1"
  std::uint64_t seq = 0;  // 1, 2, 3, ... per sender
  Input input;
};

struct LogEntry {
  std::uint64_t index = 0;  // 1, 2, 3, ... across all senders
  std::uint64_t epoch = 0;  // of the primary that ordered it
  Envelope envelope;
  // The organization is reasoned about (and reorganized) after this entry: it is the last of a
  // batch (ReplicaLog::close_batch). A batch also ends before an entry of another epoch.
  bool closes_batch = true;
  // envelope.input as JSON text (codec.hpp encode), written once where the entry is made (intake)
  // or kept as it arrived (the wire), so that the journal and the log topic do not encode it
  // again. Empty: not encoded yet; input_json() below encodes it then.
  std::string input_json{};
};
// The entry's input as JSON text: input_json, or encode(envelope.input) when that is empty.
[[nodiscard]] std::string input_json(const LogEntry& e);

enum class Intake { kApplied, kRejected, kDuplicate, kBuffered, kRefused };
[[nodiscard]] std::string_view to_string(Intake i);

struct IntakeResult {
  Intake what = Intake::kApplied;  // what happened to the submitted envelope
  std::string reason;              // for kRejected and kRefused
  std::vector<LogEntry> logged;    // entries this call appended (buffered ones may follow it)
  std::vector<StepReport> reports; // outside a batch: one per applied entry, same order
};

class ReplicaLog {
 public:
  static constexpr std::size_t kMaxBufferedPerSource = 256;
  static constexpr std::size_t kMaxSourceLength = 256;

  explicit ReplicaLog(ControlComponent control);

  [[nodiscard]] Result<StepReport> start() { return control_.start(); }
  // Primary: an envelope from a sender, ordered under `epoch`.
  [[nodiscard]] IntakeResult submit(const Envelope& e, std::uint64_t epoch);
  // Batches (ControlComponent::defer): inputs submitted between open_batch() and close_batch()
  // are checked and ordered one by one, but the organization is reasoned about once, at
  // close_batch(), which marks the batch's last entry closes_batch and reports for the batch.
  // Outside a batch every entry is a batch of its own. close_batch() with nothing deferred
  // reports nothing; a new primary calls it to end a batch its predecessor left open.
  void open_batch() { in_batch_ = true; }
  [[nodiscard]] StepReport close_batch();
  // Inputs deferred and not yet reasoned about (a backup that has part of a batch).
  [[nodiscard]] bool batch_open() const { return control_.has_deferred(); }
  // Backup: the primary's next entry; index must be last_index() + 1 (kConflict otherwise).
  [[nodiscard]] Result<StepReport> replay(const LogEntry& e);

  [[nodiscard]] std::uint64_t last_index() const { return last_index_; }
  [[nodiscard]] std::uint64_t watermark(const std::string& source) const;
  [[nodiscard]] const std::map<std::string, std::uint64_t>& watermarks() const { return watermarks_; }
  // Why the sender's input number `seq` was rejected, if it was one of the recent rejections.
  [[nodiscard]] std::optional<std::string> rejection(const std::string& source, std::uint64_t seq) const;
  [[nodiscard]] const ControlComponent& control() const { return control_; }
  // The entries after `index` still held in memory (for a backup that lags); empty when older.
  [[nodiscard]] std::vector<LogEntry> entries_after(std::uint64_t index) const;
  // Whether entries_after(index) would give every entry after `index` (none missing), without the copies.
  [[nodiscard]] bool holds_entries_after(std::uint64_t index) const;

  struct Snapshot {
    ControlState state;
    std::uint64_t last_index = 0;
    std::map<std::string, std::uint64_t> watermarks;
  };
  [[nodiscard]] Snapshot snapshot() const;
  [[nodiscard]] static Result<ReplicaLog> restore(const Organization& org, Snapshot s);

 private:
  StepReport apply_entry(const LogEntry& e, std::string* reason);
  bool in_batch_ = false;
  std::uint64_t batch_epoch_ = 0;  // of the entries deferred in the open batch

  ControlComponent control_;
  std::uint64_t last_index_ = 0;
  std::map<std::string, std::uint64_t> watermarks_;
  std::map<std::string, std::map<std::uint64_t, Envelope>> buffered_;
  std::map<std::pair<std::string, std::uint64_t>, std::string> rejections_;  // recent, bounded
  std::deque<LogEntry> tail_;                                                 // recent, bounded
};

// --- digests --------------------------------------------------------------------------------
// Two replicas at the same log index, on a batch boundary, hold the same state (the Control
// Component is deterministic), so their digests are equal; a difference means that one of them
// diverged. 64-bit FNV-1a over a canonical walk of the state: stable across runs, processes
// and machines of one byte order, not a cryptographic hash. Never 0 (0 means "none").
struct ReplicaDigests {
  std::uint64_t applied = 0;  // the per-sender watermarks, in sender order
  std::uint64_t state = 0;    // goal instances (id, class, state, parent, parameters), agents
                              // (id, live, decommissioned, possesses) and assignments, in id order
  auto operator<=>(const ReplicaDigests&) const = default;
};
// O(size of the state): computed now and then (ReorgService), not at every step.
[[nodiscard]] ReplicaDigests digests(const ReplicaLog& log);

// --- election -------------------------------------------------------------------------------
struct ReplicaView {
  std::string id;
  std::uint64_t epoch = 0;
  bool primary = false;
  std::uint64_t last_index = 0;
  std::int32_t strength = 0;
  bool alive = true;
  bool needs_snapshot = false;  // its log diverged or lags beyond the primary's tail: send the state
  ReplicaDigests digests{};     // of its state at last_index; {0, 0} when not computed at that index
};

// Epochs are unique across replicas: epoch = term * kEpochSlots + slot, where the slot is the
// replica's strength (0 .. kEpochSlots - 1; replicas of one team have distinct strengths). Two
// replicas that take over in the same term on two sides of a partition get different epochs,
// so every reader that follows "the highest epoch only" follows exactly one of them.
inline constexpr std::uint64_t kEpochSlots = 1024;
[[nodiscard]] std::uint64_t next_epoch(std::uint64_t highest_seen, std::int32_t strength);

struct ElectionDecision {
  enum class What { kStay, kBecomePrimary, kStepDown };
  What what = What::kStay;
  std::uint64_t epoch = 0;  // kBecomePrimary: the new epoch; kStepDown: the winner's
  std::string leader;       // the primary to follow, when known
};

[[nodiscard]] ElectionDecision decide(const ReplicaView& self, const std::vector<ReplicaView>& peers,
                                      bool grace_elapsed);

}  // namespace cadre::reorg
