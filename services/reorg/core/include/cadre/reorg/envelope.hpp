// Envelope: one input as a sender sent it, numbered for exactly-once application. The rules
// are in replicated.hpp (ReplicatedState, which includes this header); the old ReplicaLog
// (replica.hpp) uses source, seq and input only. A header of its own because service.hpp, which
// includes replica.hpp, still declares the old protocol's Ack, whose name replicated.hpp reuses.
//
//   Envelope e{"bridge/patroller-1", 7, Input{GoalAchieved{GoalId{12}}}, 1734400000000};
//
// Thread-safety: a plain value.
#pragma once

#include <cstdint>
#include <string>

#include "cadre/reorg/control.hpp"

namespace cadre::reorg {

struct Envelope {
  std::string source;     // the sender: "bridge/patroller-1", "console/op", "reorgd/r1"
  std::uint64_t seq = 0;  // 1, 2, 3, ... per sender and incarnation
  Input input;
  // The sender's incarnation (replicated.hpp); the leader's own ("reorgd/...") carry its term.
  // Last, so that {source, seq, input} still initializes one (incarnation 0).
  std::uint64_t incarnation = 0;
  // Non-empty: not for the organization. A change the leader made outside the state (a Raft
  // membership change an operator asked for), logged with this text when applied; it advances
  // the sender's watermark like any input, so the request is acknowledged exactly once, and its
  // `input` is ignored. note_rejects: the change failed; the ack rejects the input with the note.
  std::string note{};
  bool note_rejects = false;
};

}  // namespace cadre::reorg
