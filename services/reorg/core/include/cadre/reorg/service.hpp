// ReorgService: what one cadre-reorgd replica does, as deterministic steps with no DDS in sight.
// The DDS adapter (services/reorg/dds) turns samples and liveliness into a ServiceStep, calls
// step(), and publishes the ServiceOutput.
//
//   ReorgService svc{config, org, std::move(log), journal, recovered_epoch};
//   ServiceOutput out = *svc.step(ServiceStep{.now_ms = t, .alive = {...}, .agent_states = {...},
//                                             .envelopes = {...}, .peers = {...}});
//   publish(out.assignments); dispose(out.withdrawn); send(out.acks); replicate(out.replicate);
//
// Primary: turns what the agents announce into inputs (level-triggered: an agent in the model
// that is not alive is lost, an alive one that the model lacks joins, a changed capability is a
// possesses change), submits them and the senders' envelopes to the ReplicaLog, writes the new
// entries to the journal, then acknowledges them and publishes what changed. After taking over
// it publishes everything under its new epoch.
// Backup: replays the primary's entries (or installs its snapshot), journals them, and publishes
// nothing but its status. Election: decide() in replica.hpp, `takeover_ms` (0) after the
// primary it saw alive lost its liveliness, or `grace_ms` after starting without seeing one.
// Nothing is acknowledged before the journal has it (invariant 1 and 5), nor before every live
// backup in step reports (ReplicaView::last_index) that it has journaled it too: the backup that
// takes over has the longest log (decide()), so no acknowledged input is lost with the primary.
// A backup that falls behind for sync_timeout_ms (waiting for a snapshot counts as behind) is
// left out of that rule (and logged) until it catches up.
// A backup replays entries only from the primary whose snapshot it installed: whenever it
// follows a primary of another epoch (after a take-over, a restart, or a healed partition in
// which it led or followed another primary) it first asks for that primary's snapshot
// (needs_snapshot) and replays nothing until it has it. So a tail that an old primary journaled
// but never replicated cannot survive in a backup's log. While it waits it is the last choice
// in an election (decide()).
// Thread-safety: none; one owner steps it.
#pragma once

#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cadre/reorg/journal.hpp"
#include "cadre/reorg/replica.hpp"

namespace cadre::reorg {

struct ServiceConfig {
  std::string replica_id;
  std::int32_t strength = 0;
  std::int64_t grace_ms = 1000;   // no primary seen since start for this long -> elect
  // An ack waits until every live backup has the entries it covers (so a take-over loses no
  // acknowledged input); a backup that has not caught up for this long stops holding acks back.
  std::int64_t sync_timeout_ms = 2000;
  std::int64_t takeover_ms = 0;   // a live primary lost (its lease expired) this long ago -> elect
  // A backup that lags behind what a step sends gets the entries it lacks again once its index
  // has stood still this long (before that they are taken to be in flight), and then again after
  // each further such interval while it does not move.
  std::int64_t resend_after_ms = 250;
  // The digests of the state (replica.hpp, O(every goal instance kept)) are computed once the log
  // index has stood still this long, and reported in status() while it stays there; 0: never.
  // So they cost nothing under a steady load. A backup also computes them when the live primary
  // it follows reports digests at the backup's own index: a difference means it diverged, and it
  // asks for the primary's snapshot.
  std::int64_t digest_quiet_ms = 250;
};

struct Ack {
  std::string source;
  std::uint64_t watermark = 0;  // every input up to this number is applied (or rejected)
  std::uint64_t epoch = 0;
  std::uint64_t rejected_seq = 0;  // the newest rejected input in this batch, 0 if none
  std::string reason;
  auto operator<=>(const Ack&) const = default;
};

struct ServiceStep {
  std::int64_t now_ms = 0;
  std::set<AgentId> alive;                  // agents whose liveliness the adapter sees now
  std::vector<Agent> agent_states;          // latest announced state of (some) alive agents
  std::vector<Envelope> envelopes;          // events and commands, in arrival order
  std::vector<ReplicaView> peers;           // the other replicas as last seen (alive flag)
  std::vector<LogEntry> entries;            // from the primary, for a backup
  std::optional<ReplicaLog::Snapshot> snapshot;  // from the primary, for a backup that lags
  std::uint64_t snapshot_epoch = 0;
};

struct ServiceOutput {
  bool primary = false;
  std::uint64_t epoch = 0;
  bool took_over = false;
  std::vector<LogEntry> replicate;          // primary: new entries for the backups
  bool send_snapshot = false;               // primary: a live backup lags beyond the kept tail
  std::vector<Ack> acks;
  std::vector<GoalInstance> goals;          // changed goal instances (all after a take-over)
  std::vector<Assignment> assignments;      // new or changed (all after a take-over)
  std::vector<GoalId> withdrawn;            // assignments to dispose
  std::vector<Notice> notices;
  std::vector<std::string> log;             // one line per rejected or refused input, with why
};

class ReorgService {
 public:
  ReorgService(ServiceConfig config, Organization org, ReplicaLog log, Journal& journal, std::uint64_t epoch);

  [[nodiscard]] Result<ServiceOutput> step(const ServiceStep& in);
  [[nodiscard]] ReplicaView status() const;
  [[nodiscard]] const ReplicaLog& log() const { return log_; }
  [[nodiscard]] bool primary() const { return primary_; }
  [[nodiscard]] std::uint64_t epoch() const { return epoch_; }

 private:
  void elect(const ServiceStep& in, ServiceOutput& out);
  Result<void> as_backup(const ServiceStep& in, ServiceOutput& out);
  Result<void> as_primary(const ServiceStep& in, ServiceOutput& out);
  std::vector<Envelope> observe_agents(const ServiceStep& in);
  void publish_changes(ServiceOutput& out, const StepReport& report, bool everything);
  void release_acks(const ServiceStep& in, ServiceOutput& out);
  const ReplicaDigests& digests_now();
  void check_digests(const ServiceStep& in, ServiceOutput& out);

  ServiceConfig config_;
  Organization org_;
  ReplicaLog log_;
  Journal& journal_;
  std::uint64_t epoch_ = 0;
  bool primary_ = false;
  std::optional<std::int64_t> no_primary_since_;
  bool saw_primary_ = false;      // a live primary was visible until no_primary_since_
  std::int64_t wait_ms_ = 0;      // grace_ms or takeover_ms, whichever applies
  std::map<GoalId, GoalState> published_goals_;
  std::map<GoalId, Assignment> published_assignments_;
  bool needs_snapshot_ = false;
  std::uint64_t followed_epoch_ = 0;  // the primary whose log this one's agrees with (own when primary)
  struct HeldAck {
    Ack ack;
    std::uint64_t index = 0;  // the log index every live backup must have before it goes out
  };
  std::deque<HeldAck> held_acks_;                      // in log order
  std::map<std::string, std::int64_t> behind_since_;   // backup id -> when it first lagged an ack
  std::set<std::string> excluded_;                     // backups left out of the ack rule, logged once
  struct Standstill {
    std::uint64_t index = 0;   // the backup's index as last reported
    std::int64_t since_ms = 0; // when it was first reported, or when its entries were last sent again
  };
  std::map<std::string, Standstill> standstill_;      // backup id -> how long its index has not moved
  std::optional<std::uint64_t> digest_index_;  // the log index digests_ are of
  ReplicaDigests digests_{};
  std::uint64_t quiet_index_ = 0;               // the log index as of quiet_since_ms_
  std::int64_t quiet_since_ms_ = 0;             // when the log index last changed
  std::optional<std::uint64_t> checked_index_;  // the primary's index last compared with
};

}  // namespace cadre::reorg
