// ReorgNode: one cadre-reorgd replica on DDS. The replicas form a Raft cluster (libraft, over
// services/reorg/raft); the Raft leader is the one that orders inputs, publishes goals,
// assignments and acks. It owns the participant, the topics, the readers and writers
// (profiles.hpp), the Raft store (the SQLite journal) and the Consensus, and runs the loop.
//
//   ReorgNode node;
//   NodeConfig c{.org = *org, .replica_id = "r1", .replicas = {"r1", "r2", "r3"},
//                .journal_path = "/var/lib/cadre/r1.db"};
//   if (auto ok = node.configure(std::move(c)); !ok) { print(ok.error().message); return 2; }
//   std::atomic<bool> stop{false};                    // a signal handler sets it
//   auto rc = node.run(stop, [] { sd_notify(0, "WATCHDOG=1"); });
//   node.shutdown();
//
// Lifecycle: configure (the journal, the state from its snapshot and log, then DDS and Raft)
// -> run (until `stop`) -> shutdown. configure may be called once.
// Each loop iteration: wait on the waitset (at most until Raft's next tick), hand the cadre/raft
// messages addressed to this replica to Raft, run Raft's due completions and ticks, take agent
// states, and then:
//   - every replica: archives the final goals its state let go (the journal's goal_archive) and
//     publishes its status (cadre/replicas: term, leader, applied and commit index, digests);
//   - the leader, after a barrier in its term (its state then holds everything committed):
//     publishes every goal and assignment under its term, then per iteration proposes one
//     command (the agents' joins, losses and capability changes it observes, and the senders'
//     inputs the Intake has ready; at most `max_in_flight` commands uncommitted), and once a
//     command is applied sends the acks and publishes what changed. Nothing is acknowledged
//     before it is committed (applied after a majority stored it).
// Ownership: goals, assignments and acks are written through writers with ownership strength =
// the leader's term (saturated at INT32_MAX, so it never goes backwards), created when it
// becomes leader and deleted when it steps down; samples carry the term (their `epoch`), and
// readers act on the highest term they have seen.
// An agent is alive while it has a valid announced state and its writer's liveliness is held.
// Log lines and notices go to `log` (stderr by default), one line each.
// Thread-safety: one thread calls configure/run/shutdown; `stop` may be set from anywhere.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg::node {

struct NodeConfig {
  Organization org;
  std::optional<std::vector<Agent>> team{};  // agents known before they announce themselves
  std::string replica_id{};
  // The Raft cluster's members for a new journal (a journal that has one keeps its own); must
  // contain replica_id. 3 tolerates one failure; 2 tolerates none (said at start).
  std::vector<std::string> replicas{};
  // A replica that joins a running cluster: its new journal gets no configuration of its own; it
  // waits until the leader adds it (an operator's add-replica command) and sends it the log.
  bool join = false;
  std::int64_t lease_ms = 500;           // own liveliness lease and agents' expected lease
  unsigned election_timeout_ms = 300;    // Raft: randomized in [T, 2T]
  unsigned heartbeat_ms = 50;            // Raft: the leader's heartbeat period
  unsigned raft_tick_ms = 10;            // Raft: libraft's timers are checked this often (0: each heartbeat)
  std::string journal_path{};
  std::uint32_t domain_id = 0;
  Retention retention{};
  // The leader's goals writer keeps this many final goals registered, for readers that join
  // late; older ones are unregistered (the state keeps them until its retention lets them go).
  std::size_t kept_final_goals = 4096;
  // The journal's goal archive keeps about this many of the newest archived goals (0: all).
  std::uint64_t archived_goals = 100'000;
  std::size_t max_inputs_per_command = 4096;
  std::size_t max_in_flight = 4;  // commands proposed and not yet applied
  // A follower keeps idle goals/assignments/acks writers for the next term, already matched by
  // every reader, so that a new leader of that term publishes without waiting for discovery.
  bool standby_writers = true;
  // Fault injection only (cadre-reorgd: CADRE_UNSAFE_ACK_BEFORE_COMMIT=1): acks at intake, before
  // commit, as the old protocol did, to show that the system tests catch the loss.
  bool unsafe_ack_before_commit = false;
  std::function<std::int64_t()> clock{};      // ms, monotonic; default steady_clock
  std::function<std::int64_t()> utc_clock{};  // ms since the epoch, for commands; default system_clock
  std::function<void(const std::string&)> log{};  // one line; default stderr
};

class ReorgNode {
 public:
  ReorgNode();
  ~ReorgNode();
  ReorgNode(const ReorgNode&) = delete;
  ReorgNode& operator=(const ReorgNode&) = delete;

  [[nodiscard]] Result<void> configure(NodeConfig config);
  // Loops until `stop` is true. Fails only when DDS or the journal fails (the service cannot
  // make progress); a bad sample is logged, never an error.
  [[nodiscard]] Result<void> run(const std::atomic<bool>& stop, const std::function<void()>& on_iteration = {});
  // One loop iteration (run() calls it); exposed for tests.
  [[nodiscard]] Result<void> iterate();
  void shutdown();

  [[nodiscard]] bool primary() const;       // the Raft leader, with its state published
  [[nodiscard]] std::uint64_t epoch() const;  // the current Raft term
  [[nodiscard]] std::uint64_t applied_index() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::reorg::node
