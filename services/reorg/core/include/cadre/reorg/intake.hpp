// Intake: what the Raft leader does with the inputs that senders send it, before they are in
// the log. Not replicated: a new leader starts with an empty intake and the senders resend
// whatever is not acknowledged, so nothing here needs to survive.
//
//   Intake in{limits};
//   if (auto ack = in.offer(envelope, state, now_ms)) send(*ack);   // a duplicate: ack at once
//   std::vector<Envelope> next = in.take(max, state);                 // in order, ready to propose
//   ...propose(Command{term, utc, next}) ... once it is applied: in.applied(state)
//   in.reset();                                                       // leadership lost
//
// Per sender it keeps the envelopes that arrived and are not yet in the log (bounded), and how
// far its proposals (in flight, not yet applied) reach, so an input is proposed once per term.
// An input is ready when it follows the sender's applied watermark (or its last proposal)
// without a gap; an input of a new incarnation is ready from seq 1. A sender whose next input
// has been missing for `stuck_after_ms` while later ones wait is reported by stuck() (the node
// logs it, and its ack tells the sender how far the service has got).
// Thread-safety: none; the node's loop owns it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg {

struct IntakeLimits {
  std::size_t per_sender = 1024;     // envelopes waiting per sender (more are dropped: the sender resends)
  std::size_t senders = 4096;        // senders with waiting envelopes
  std::size_t total = 1u << 18;      // envelopes waiting in all
  std::int64_t stuck_after_ms = 2000;
};

struct StuckSender {
  std::string source;
  std::uint64_t incarnation = 0;
  std::uint64_t expected = 0;  // the number the service waits for
  std::uint64_t lowest = 0;    // the lowest number waiting behind the gap
  std::size_t waiting = 0;
};

class Intake {
 public:
  explicit Intake(IntakeLimits limits = {}) : limits_(limits) {}

  enum class Offer { kQueued, kDuplicate, kDropped };
  struct OfferResult {
    Offer what = Offer::kQueued;
    std::optional<Ack> ack;  // kDuplicate: the sender's state, to send again now
    std::string reason;      // kDropped: why (a limit)
  };
  [[nodiscard]] OfferResult offer(Envelope e, const ReplicatedState& state, std::int64_t now_ms);
  // Up to `max` inputs ready to be proposed, in arrival order of their senders, each sender's
  // in seq order; they count as proposed until applied() or reset().
  [[nodiscard]] std::vector<Envelope> take(std::size_t max, const ReplicatedState& state);
  // After the state applied commands: drops what it now covers.
  void applied(const ReplicatedState& state);
  // Leadership lost or gained: forget what was proposed (and what waits: it is resent).
  void reset();
  [[nodiscard]] std::vector<StuckSender> stuck(std::int64_t now_ms) const;
  [[nodiscard]] std::size_t waiting() const { return total_; }
  [[nodiscard]] std::size_t senders() const { return by_sender_.size(); }

 private:
  struct Sender {
    std::uint64_t incarnation = 0;
    std::map<std::uint64_t, Envelope> waiting;  // by seq
    std::uint64_t proposed = 0;                 // highest seq proposed in this incarnation, 0: none
    std::int64_t gap_since_ms = -1;             // when the next input was first found missing
    std::uint64_t expected = 1;                 // the next number, as of the last offer or take
  };
  // The next seq the state will apply for this sender and incarnation.
  [[nodiscard]] static std::uint64_t base(const ReplicatedState& state, const std::string& source,
                                          std::uint64_t incarnation);
  IntakeLimits limits_;
  std::map<std::string, Sender> by_sender_;
  std::size_t total_ = 0;
};

}  // namespace cadre::reorg
