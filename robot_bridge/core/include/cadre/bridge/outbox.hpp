// The bridge's outbox: events (and goal outcomes) go to the organization with the sender's id,
// its incarnation and a sequence number 1, 2, 3, ... within it, are resent until acknowledged,
// and survive a restart.
//
//   prepare_state_dir("/var/lib/cadre");                                   // exists and is writable
//   FileStateStore store{"/var/lib/cadre/patroller-1.outbox.json"};
//   store.lock();                                                          // one process per state file
//   auto box = Outbox::open("bridge/patroller-1", store, {.resend_after = 500ms});
//   auto seq = box->enqueue(reorg::AppEvent{cls, params, goal}, now);     // persisted first
//   for (const Outgoing& o : box->due(now)) write(o);                     // new ones, and resends
//   auto r = box->acknowledge({ack.incarnation, ack.applied, ack.min_incarnation});
//   if (r->renewal) log("new incarnation {}", r->renewal->to);            // pending renumbered from 1
//
// Semantics (services/reorg/core/include/cadre/reorg/replicated.hpp, and sender.hpp here): the
// service applies an input when it is of the sender's incarnation and its number is the
// watermark + 1, and holds later ones until the gap is filled; an Ack's watermark covers every
// seq <= watermark (applied or rejected) of the Ack's incarnation. So the outbox must never reuse
// a number within an incarnation and never lose an unacknowledged message: losing one leaves a
// gap that stalls every later one. Hence the state file holds the incarnation, the next number,
// the watermark and every unacknowledged message, and enqueue() writes it (atomically: temporary
// file, fsync, rename, fsync of the folder) before the message is handed out. A restarted bridge
// reopens the file, keeps its incarnation, continues numbering and resends what is pending.
// Incarnations: a new state (no file) takes the UTC clock in ms (OutboxOptions::utc_ms). An ack
// of another incarnation drops nothing. An ack whose min_incarnation is nonzero and >= ours says
// the service refused our inputs (it forgot us, or knows a newer incarnation of our id); they
// were not applied, so acknowledge() starts a new incarnation above min_incarnation, the ack's
// incarnation and ours (next_incarnation), renumbers the pending messages from 1 in order, marks
// them unsent and persists all that before due() hands any of them out again (a failed write
// leaves the old incarnation in place and fails). A watermark at or beyond next_seq in our
// incarnation (the file is older than the service's view) moves next_seq past it.
// Old files: version 1 (no incarnation, written before cadre-reorgd ran on Raft) is read and
// upgraded at open(): it is given a new incarnation, its pending messages are renumbered from 1
// and the upgraded state is written before open() returns (upgraded() says so).
// Errors: open() fails on a malformed file, an unknown version or one of another sender
// (kInvalidInput / kConflict), or when the upgrade cannot be written; enqueue() fails, handing
// nothing out, when the state cannot be written.
// Thread-safety: none (one owner). Time is injected (now, and OutboxOptions::utc_ms).
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "cadre/bridge/role_behaviour.hpp"
#include "cadre/bridge/sender.hpp"
#include "cadre/common/error.hpp"
#include "cadre/reorg/control.hpp"

namespace cadre::bridge {

// What a bridge sends (services/reorg/dds's EventBody): an application event or a goal outcome.
using OutboxBody = std::variant<reorg::AppEvent, reorg::GoalAchieved, reorg::GoalFailed>;

// A port for the outbox's state: a small document saved whole.
class StateStore {
 public:
  virtual ~StateStore() = default;
  // nullopt when nothing was saved yet.
  [[nodiscard]] virtual Result<std::optional<std::string>> load() = 0;
  [[nodiscard]] virtual Result<void> save(const std::string& document) = 0;
};

// A file replaced atomically: PATH.tmp written and fsynced, renamed over PATH, folder fsynced.
class FileStateStore final : public StateStore {
 public:
  explicit FileStateStore(std::string path) : path_(std::move(path)) {}
  ~FileStateStore() override;
  FileStateStore(const FileStateStore&) = delete;
  FileStateStore& operator=(const FileStateStore&) = delete;
  [[nodiscard]] Result<std::optional<std::string>> load() override;
  [[nodiscard]] Result<void> save(const std::string& document) override;
  // Takes an exclusive lock (flock) on PATH.lock for the store's life, so two processes never
  // number one sender's inputs: kConflict when another process holds it, kIo when it cannot be made.
  [[nodiscard]] Result<void> lock();
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  int lock_fd_ = -1;
};

// Where cadre-bridge and cadre-test-agent keep their state by default: it survives a reboot
// (systemd's StateDirectory=cadre creates it), unlike /tmp.
inline constexpr const char* kDefaultStateDir = "/var/lib/cadre";
// Creates `dir` (and its parents) when missing and checks that a file can be created
// and removed in it. kIo, naming the folder and the reason, when it cannot.
[[nodiscard]] Result<void> prepare_state_dir(const std::string& dir);
// `name` when it is absolute, else `dir`/`name`.
[[nodiscard]] std::string state_path(const std::string& dir, const std::string& name);

// In memory, failing on demand (tests).
class MemoryStateStore final : public StateStore {
 public:
  [[nodiscard]] Result<std::optional<std::string>> load() override { return document; }
  [[nodiscard]] Result<void> save(const std::string& d) override {
    if (fail_saves) return fail(ErrorCode::kIo, "state store: saving failed (injected)");
    document = d;
    ++saves;
    return {};
  }
  std::optional<std::string> document;
  bool fail_saves = false;
  int saves = 0;
};

struct OutboxOptions {
  std::chrono::milliseconds resend_after{500};
  std::size_t max_pending = 4096;  // enqueue fails (kTooLarge) beyond this many unacknowledged
  std::function<std::int64_t()> utc_ms = utc_ms_now;  // the UTC clock new incarnations come from
};

struct Outgoing {
  std::string sender;
  std::uint64_t incarnation = 0;
  std::uint64_t seq = 0;
  OutboxBody body;
  bool resend = false;  // sent before (in this incarnation)
};

// A new incarnation started because the service refused the old one.
struct Renewal {
  std::uint64_t from = 0;
  std::uint64_t to = 0;
  std::uint64_t above = 0;      // what it had to be above (min_incarnation, the ack's and ours)
  std::size_t renumbered = 0;   // pending messages, now 1..renumbered
};

struct AckResult {
  std::size_t dropped = 0;         // pending messages the ack covered
  std::optional<Renewal> renewal;  // set when the ack refused our incarnation
};

class Outbox {
 public:
  // `store` must outlive the outbox.
  [[nodiscard]] static Result<Outbox> open(std::string sender, StateStore& store, OutboxOptions options = {});

  [[nodiscard]] Result<std::uint64_t> enqueue(OutboxBody body, TimePoint now);
  // Messages never sent and those sent resend_after or longer ago, in sequence order; marks them sent at `now`.
  [[nodiscard]] std::vector<Outgoing> due(TimePoint now);
  // Of our incarnation: drops every pending seq <= watermark (older watermarks change nothing).
  // Of another incarnation: nothing. Refused (min_incarnation != 0 and >= ours): a new
  // incarnation, the pending renumbered from 1 and persisted (see above). Fails when the state
  // cannot be written (after a refusal: nothing changed).
  [[nodiscard]] Result<AckResult> acknowledge(const SenderAck& ack);

  [[nodiscard]] const std::string& sender() const { return sender_; }
  [[nodiscard]] std::uint64_t incarnation() const { return incarnation_; }
  [[nodiscard]] bool upgraded() const { return upgraded_; }  // open() upgraded a version 1 file
  [[nodiscard]] std::uint64_t next_seq() const { return next_seq_; }
  [[nodiscard]] std::uint64_t acked() const { return acked_; }
  [[nodiscard]] std::size_t pending() const { return pending_.size(); }

 private:
  struct Pending {
    OutboxBody body;
    std::optional<TimePoint> sent_at;
  };
  Outbox(std::string sender, StateStore& store, OutboxOptions options)
      : sender_(std::move(sender)), store_(&store), options_(options) {}
  [[nodiscard]] Result<void> persist() const;
  [[nodiscard]] Result<Renewal> renew(std::uint64_t above);

  std::string sender_;
  StateStore* store_;
  OutboxOptions options_;
  std::uint64_t incarnation_ = 0;
  bool upgraded_ = false;
  std::uint64_t next_seq_ = 1;
  std::uint64_t acked_ = 0;
  std::map<std::uint64_t, Pending> pending_;
};

}  // namespace cadre::bridge
