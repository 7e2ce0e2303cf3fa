// ServiceFsm: cadre's state machine for Raft: committed commands (replicated.hpp Command,
// encoded) applied to the ReplicatedState, snapshots of it, and what each application did, for
// the node to publish (the leader) and archive (every replica).
//
//   ServiceFsm fsm{org, *ReplicatedState::start(org, team, retention), log};
//   Consensus c{config, store, transport, clock, fsm};
//   for (auto& [index, applied] : fsm.take_applied()) publish(applied);
//   if (fsm.take_restored()) publish_everything();
//
// A command that does not decode (never written by a cadre leader) is logged and skipped at its
// index on every replica alike, so the states stay equal.
// Thread-safety: none; the thread that owns the Consensus.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "cadre/reorg/raft/consensus.hpp"
#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg::raft {

class ServiceFsm final : public StateMachine {
 public:
  using Log = std::function<void(const std::string&)>;
  ServiceFsm(Organization org, ReplicatedState initial, Log log = {});

  void apply(std::uint64_t index, std::string_view command) override;
  std::string snapshot() override;
  Result<void> restore(std::string_view bytes) override;

  [[nodiscard]] const ReplicatedState& state() const { return state_; }
  // What the commands applied since the last call did, in index order.
  [[nodiscard]] std::vector<std::pair<std::uint64_t, Applied>> take_applied();
  // Whether a snapshot replaced the state since the last call.
  [[nodiscard]] bool take_restored();
  [[nodiscard]] std::uint64_t skipped() const { return skipped_; }

 private:
  Organization org_;
  ReplicatedState state_;
  Log log_;
  std::vector<std::pair<std::uint64_t, Applied>> applied_;
  bool restored_ = false;
  std::uint64_t skipped_ = 0;
};

}  // namespace cadre::reorg::raft
