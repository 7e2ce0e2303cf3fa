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
// fails validation is logged with its reason and ignored), events, commands, replica statuses
// and log entries, step the service with now_ms from the injected clock, publish goals and
// assignments (write; a withdrawn assignment is disposed), acks, log entries (primary) and the
// own status, and assert the participant's liveliness every lease/5. The primary also re-writes
// its goals and assignments every republish_ms: EXCLUSIVE ownership does not back-fill, so a
// reader that still credits a dead primary's writer when the new primary first writes would
// otherwise miss the instances that do not change (cyclonedds-0.10-notes 4.1).
// An agent is alive while it has a valid announced state and its writer's liveliness is held.
// Log lines and notices go to `log` (stderr by default), one line each.
// Replication: the primary publishes its new log entries on cadre/log and a backup feeds the
// entries it takes to the service in index order. Snapshot transfer (cadre/snapshots) is not
// wired yet: a backup that lags beyond the primary's tail cannot catch up (README).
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
  std::int64_t republish_ms = 1000;  // primary: re-write every goal and assignment this often
  std::string journal_path{};
  std::uint32_t domain_id = 0;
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
