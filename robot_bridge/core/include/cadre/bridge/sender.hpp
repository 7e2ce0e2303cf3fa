// The sender's side of cadre's exactly-once rules (the service's side is
// services/reorg/core/include/cadre/reorg/replicated.hpp): incarnations, and which acks a sender
// acts on. Shared by everything that sends inputs to cadre-reorgd: the bridge's Outbox and
// AgentLink (so cadre-bridge and cadre-test-agent) and the operator console.
//
//   std::uint64_t inc = next_incarnation(utc_ms_now());           // a new sender state
//   AckGate gate{"bridge/p1", inc};
//   if (!gate.admit_term(assignment.epoch)) continue;             // an older leader's sample
//   AckDecision d = gate.take(AckView{.source = ack.source, .term = ack.epoch, ...});
//   if (d.kind == AckDecision::kRefused) { inc = next_incarnation(utc_ms_now(), d.renew_above);
//   gate.renew(inc); ... }
//
// The rules (a sender numbers its inputs 1, 2, 3, ... within an incarnation; a new incarnation
// starts at 1 again):
//   - Terms only grow. A sample (ack or assignment) of a term below the highest seen is an older
//     leader's and is ignored; one gate holds the highest term of both.
//   - An ack of another source is not ours. An ack whose min_incarnation is nonzero and >= our
//     incarnation says our inputs were refused (not applied): start a new incarnation above
//     renew_above and send the still unacknowledged inputs again, renumbered from 1. renew_above
//     is also >= the ack's incarnation, because for "older than the current" the service's
//     min_incarnation is the current one - 1, and reusing the current one would make our new
//     seq 1 a duplicate of its seq 1 (acknowledged, never applied).
//   - Otherwise only an ack of our incarnation counts; its watermark covers every seq <= it
//     (applied or rejected); a watermark at or below the one seen already adds nothing.
//   - rejected_seq is reported with a new watermark when it is above the previous watermark and
//     the ack refused nothing (min_incarnation 0): the service puts refused and rejected inputs in
//     the same field, so with a refusal in the same command it cannot be told which it is.
// Thread-safety: none (one owner). Pure: no clock, no I/O.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>

namespace cadre::bridge {

// A new incarnation: `utc_ms` (the UTC clock in milliseconds), but at least `above` + 1 and at least 1.
[[nodiscard]] std::uint64_t next_incarnation(std::int64_t utc_ms, std::uint64_t above = 0);
// The system's UTC clock in milliseconds (for next_incarnation).
[[nodiscard]] std::int64_t utc_ms_now();

// An Ack as the sender reads it (services/reorg/dds AckMessage: epoch -> term, applied -> watermark).
struct AckView {
  std::string_view source{};
  std::uint64_t term = 0;
  std::uint64_t incarnation = 0;
  std::uint64_t watermark = 0;
  std::uint64_t rejected_seq = 0;
  std::string_view reason{};
  std::uint64_t min_incarnation = 0;
};

struct AckDecision {
  enum Kind {
    kIgnored,    // another source, an older term, another incarnation, or nothing new
    kWatermark,  // our incarnation's watermark moved up to `watermark`
    kRefused,    // our incarnation was refused: start one above `renew_above`
  };
  Kind kind = kIgnored;
  std::string_view why{};          // kIgnored: which rule
  std::uint64_t watermark = 0;     // kWatermark
  std::uint64_t rejected_seq = 0;  // kWatermark: a newly rejected seq (<= watermark), 0 if none
  std::string_view reason{};       // of rejected_seq
  std::uint64_t renew_above = 0;   // kRefused: >= min_incarnation, the ack's incarnation and ours
};

// What a sender takes from an ack once a gate has let it through (the Outbox's input).
struct SenderAck {
  std::uint64_t incarnation = 0;  // the incarnation `watermark` is of
  std::uint64_t watermark = 0;
  std::uint64_t min_incarnation = 0;  // nonzero and >= the sender's incarnation: refused
};

class AckGate {
 public:
  AckGate(std::string source, std::uint64_t incarnation)
      : source_(std::move(source)), incarnation_(incarnation) {}

  // Raises the highest term seen to `term`; false when `term` is below it (ignore the sample).
  [[nodiscard]] bool admit_term(std::uint64_t term);
  [[nodiscard]] AckDecision take(const AckView& ack);
  // The sender now sends under `incarnation` (above the previous one): its watermark is 0.
  void renew(std::uint64_t incarnation);

  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] std::uint64_t incarnation() const { return incarnation_; }
  [[nodiscard]] std::uint64_t watermark() const { return watermark_; }
  [[nodiscard]] std::uint64_t highest_term() const { return highest_term_; }

 private:
  std::string source_;
  std::uint64_t incarnation_;
  std::uint64_t watermark_ = 0;
  std::uint64_t highest_term_ = 0;
};

}  // namespace cadre::bridge
