// The bridge's outbox: events (and goal outcomes) go to the organization with the sender's id
// and a sequence number 1, 2, 3, ..., are resent until acknowledged, and survive a restart.
//
//   FileStateStore store{"/var/lib/cadre/patroller-1.outbox.json"};
//   auto box = Outbox::open("bridge/patroller-1", store, {.resend_after = 500ms});
//   auto seq = box->enqueue(reorg::AppEvent{cls, params, goal}, now);     // persisted first
//   for (const Outgoing& o : box->due(now)) write(o);                     // new ones, and resends
//   box->acknowledge(ack.watermark);                                       // drops every seq <= it
//
// Semantics (as services/reorg's ReplicaLog): the service applies an input when its number is
// the sender's watermark + 1 and holds later ones until the gap is filled; an Ack's watermark
// covers every seq <= watermark (applied or rejected). So the outbox must never reuse a number
// and never lose an unacknowledged message: losing one leaves a gap that stalls every later one.
// Hence the state file holds the next number, the watermark and every unacknowledged message,
// and enqueue() writes it (atomically: temporary file, fsync, rename, fsync of the folder)
// before the message is handed out. A restarted bridge reopens the file, continues numbering
// and resends what is pending. A watermark at or beyond next_seq (the file was lost or is older
// than the service's view) moves next_seq past it, so numbers are not reused from then on.
// Errors: open() fails on a malformed file or one of another sender (kInvalidInput /
// kConflict); enqueue() fails, handing nothing out, when the state cannot be written.
// Thread-safety: none (one owner). Time is injected.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "cadre/bridge/role_behaviour.hpp"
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
  [[nodiscard]] Result<std::optional<std::string>> load() override;
  [[nodiscard]] Result<void> save(const std::string& document) override;
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
};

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
};

struct Outgoing {
  std::string sender;
  std::uint64_t seq = 0;
  OutboxBody body;
  bool resend = false;  // sent before
};

class Outbox {
 public:
  // `store` must outlive the outbox.
  [[nodiscard]] static Result<Outbox> open(std::string sender, StateStore& store, OutboxOptions options = {});

  [[nodiscard]] Result<std::uint64_t> enqueue(OutboxBody body, TimePoint now);
  // Messages never sent and those sent resend_after or longer ago, in sequence order; marks them sent at `now`.
  [[nodiscard]] std::vector<Outgoing> due(TimePoint now);
  // Drops every pending seq <= watermark. Older watermarks are ignored.
  [[nodiscard]] Result<void> acknowledge(std::uint64_t watermark);

  [[nodiscard]] const std::string& sender() const { return sender_; }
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

  std::string sender_;
  StateStore* store_;
  OutboxOptions options_;
  std::uint64_t next_seq_ = 1;
  std::uint64_t acked_ = 0;
  std::map<std::uint64_t, Pending> pending_;
};

}  // namespace cadre::bridge
