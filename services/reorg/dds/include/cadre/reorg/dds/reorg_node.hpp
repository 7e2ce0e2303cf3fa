// ReorgNode: one cadre-reorgd replica on DDS. It owns the participant, the topics, the
// writers and readers (profiles.hpp), the journal and the ReorgService, and runs the loop that
// turns samples and liveliness into ServiceSteps and publishes their outputs.
//
//   ReorgNode node;
//   NodeConfig c{.org = *org, .replica_id = "r1", .strength = 10, .journal_path = "/var/lib/cadre/r1.db"};
//   if (auto ok = node.configure(std::move(c)); !ok) { print(ok.error().message); return 2; }
//   std::atomic<bool> stop{false};                    // a signal handler sets it
//   auto rc = node.run(stop, [] { sd_notify(0, "WATCHDOG=1"); });
//   node.shutdown();
//
// Lifecycle: configure (journal recovery, then DDS entities) -> run (until `stop`) -> shutdown
// (deletes the DDS entities; the journal is already durable). configure may be called once.
// Each loop iteration: wait on the waitset (timeout lease/5), take agent states (a sample that
// fails validation is logged with its reason and ignored), events, commands, replica statuses,
// log entries and snapshots, step the service with now_ms from the injected clock, publish
// goals and assignments (write; a withdrawn assignment is disposed), acks, log entries and
// snapshots (primary) and the own status, and assert the participant's liveliness every lease/5.
// Ownership: goals, assignments, acks and snapshots are written through writers with ownership
// strength = the primary's epoch. A backup keeps silent ones ready at the epoch it would take
// over with (a writer that has not written an instance does not own it), so readers know them
// before a take-over; a replica that steps down deletes the ones it wrote with. So the
// newest primary owns every instance it writes at once (EXCLUSIVE ownership does not back-fill,
// but a take-over writes everything), and a stale primary cannot hold ownership.
// An agent is alive while it has a valid announced state and its writer's liveliness is held.
// Log lines and notices go to `log` (stderr by default), one line each.
// Replication: the primary publishes each step's new log entries as one cadre/log LogBatch
// (unregistering each batch once every live backup has it, or once 4096 newer entries exist) and
// a backup feeds the entries it takes to the service in index order. A backup that lags beyond
// the primary's tail, or that stepped down after a partition (ReplicaStatus.needs_snapshot), gets
// the primary's snapshot on cadre/snapshots (at most one per lease/5) and installs it. Each
// iteration steps 32-8192 inputs (one batch; the rest wait, in order), adapted so that it takes
// at most about lease/4.
// Liveliness: asserted between the phases of an iteration, and by a thread of its own every
// lease/5 while the loop has progressed within 2 x lease (a hung loop is still found).
// Thread-safety: one thread calls configure/run/shutdown; `stop` may be set from anywhere.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::reorg::node {

struct NodeConfig {
  Organization org;
  std::optional<std::vector<Agent>> team{};  // agents known before they announce themselves
  std::string replica_id{};
  std::int32_t strength = 0;
  std::int64_t lease_ms = 500;  // own liveliness lease and agents' expected lease
  std::int64_t grace_ms = 1000;
  std::int64_t sync_timeout_ms = 2000;  // a backup behind for this long stops holding acks back
  std::int64_t takeover_ms = 0;         // a backup takes over this long after the primary's lease expired
  std::string journal_path{};
  std::uint32_t domain_id = 0;
  // The primary's goals writer keeps this many final goals (achieved, failed, obviated, removed)
  // registered, for readers that join late; older ones are unregistered (the core keeps them).
  std::size_t kept_final_goals = 4096;
  std::function<std::int64_t()> clock{};               // ms, monotonic; default steady_clock
  std::function<void(const std::string&)> log{};       // one line; default stderr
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

  [[nodiscard]] bool primary() const;
  [[nodiscard]] std::uint64_t epoch() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::reorg::node
