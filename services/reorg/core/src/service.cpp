#include "cadre/reorg/service.hpp"

#include <algorithm>

#include "cadre/reorg/codec.hpp"

namespace cadre::reorg {

ReorgService::ReorgService(ServiceConfig config, Organization org, ReplicaLog log, Journal& journal,
                           std::uint64_t epoch)
    : config_(std::move(config)), org_(std::move(org)), log_(std::move(log)), journal_(journal), epoch_(epoch) {}

ReplicaView ReorgService::status() const {
  const bool current = digest_index_ == log_.last_index() && !log_.batch_open();
  return {config_.replica_id, epoch_, primary_, log_.last_index(), config_.strength, true, needs_snapshot_,
          current ? digests_ : ReplicaDigests{}};
}

const ReplicaDigests& ReorgService::digests_now() {
  if (digest_index_ != log_.last_index()) {
    digests_ = digests(log_);
    digest_index_ = log_.last_index();
  }
  return digests_;
}

// A backup at the index the live primary it follows reports digests for compares its own with
// them, once per index. Both are then on a batch boundary (the primary's status always is).
void ReorgService::check_digests(const ServiceStep& in, ServiceOutput& out) {
  if (config_.digest_quiet_ms <= 0 || needs_snapshot_ || log_.batch_open()) return;
  for (const ReplicaView& p : in.peers) {
    if (!p.alive || !p.primary || p.id == config_.replica_id || p.epoch != followed_epoch_) continue;
    if (p.digests == ReplicaDigests{} || p.last_index != log_.last_index() || checked_index_ == p.last_index) continue;
    checked_index_ = p.last_index;
    const ReplicaDigests& own = digests_now();
    if (own == p.digests) continue;
    needs_snapshot_ = true;
    out.log.push_back(fmt::format(
        "replica {} differs from primary {} at log index {} (state digest {:016x}, primary's {:016x}; applied "
        "{:016x}, primary's {:016x}): waiting for its snapshot",
        config_.replica_id, p.id, p.last_index, own.state, p.digests.state, own.applied, p.digests.applied));
  }
}

void ReorgService::elect(const ServiceStep& in, ServiceOutput& out) {
  const bool primary_visible = std::any_of(in.peers.begin(), in.peers.end(), [&](const ReplicaView& p) {
    return p.alive && p.primary && p.id != config_.replica_id;
  });
  // Losing a primary that was alive is evidence enough (its lease expired): elect after
  // takeover_ms. Never having seen one (a start, a restart) waits grace_ms, so that replicas
  // starting together find each other before one of them takes over.
  if (primary_ || primary_visible) {
    no_primary_since_.reset();
    saw_primary_ = primary_visible;
  } else if (!no_primary_since_) {
    no_primary_since_ = in.now_ms;
    wait_ms_ = saw_primary_ ? config_.takeover_ms : config_.grace_ms;
    saw_primary_ = false;
  }
  const bool grace_elapsed = no_primary_since_ && in.now_ms - *no_primary_since_ >= wait_ms_;
  const ElectionDecision d = decide(status(), in.peers, grace_elapsed);
  if (d.what == ElectionDecision::What::kBecomePrimary) {
    primary_ = true;
    epoch_ = d.epoch;
    followed_epoch_ = epoch_;
    needs_snapshot_ = false;
    out.took_over = true;
    no_primary_since_.reset();
    out.log.push_back(fmt::format("replica {} is primary in epoch {} at log index {}", config_.replica_id, epoch_,
                                  log_.last_index()));
  } else if (d.what == ElectionDecision::What::kStepDown) {
    primary_ = false;
    epoch_ = std::max(epoch_, d.epoch);
    // What it ordered on its own since the partition is not in the winner's log: its state is
    // replaced by the winner's snapshot, and acks it still held back are never sent.
    needs_snapshot_ = true;
    held_acks_.clear();
    out.log.push_back(fmt::format("replica {} steps down: {} is primary in epoch {}; waiting for its snapshot",
                                  config_.replica_id, d.leader, d.epoch));
  } else if (!primary_ && d.epoch > epoch_) {
    epoch_ = d.epoch;
  }
  // A backup replays a primary's entries only onto a log it knows agrees with that primary's:
  // the one it installed from that primary's snapshot. Following a primary of another epoch
  // (after a take-over, a restart or a healed partition) starts with that snapshot.
  const bool leader_is_primary = std::any_of(in.peers.begin(), in.peers.end(), [&](const ReplicaView& p) {
    return p.alive && p.primary && p.id == d.leader;
  });
  if (!primary_ && leader_is_primary && d.leader != config_.replica_id && d.epoch != followed_epoch_ &&
      !needs_snapshot_) {
    needs_snapshot_ = true;
    out.log.push_back(fmt::format("replica {} follows {} in epoch {}: waiting for its snapshot", config_.replica_id,
                                  d.leader, d.epoch));
  }
}

Result<ServiceOutput> ReorgService::step(const ServiceStep& in) {
  ServiceOutput out;
  elect(in, out);
  if (out.took_over) {
    if (auto ok = journal_.save_epoch(epoch_); !ok) return std::unexpected(ok.error());
  }
  auto ok = primary_ ? as_primary(in, out) : as_backup(in, out);
  if (!ok) return std::unexpected(ok.error());
  if (!primary_) check_digests(in, out);
  if (quiet_index_ != log_.last_index()) {
    quiet_index_ = log_.last_index();
    quiet_since_ms_ = in.now_ms;
  }
  if (config_.digest_quiet_ms > 0 && !log_.batch_open() && digest_index_ != log_.last_index() &&
      in.now_ms - quiet_since_ms_ >= config_.digest_quiet_ms) {
    (void)digests_now();
  }
  out.primary = primary_;
  out.epoch = epoch_;
  return out;
}

Result<void> ReorgService::as_backup(const ServiceStep& in, ServiceOutput& out) {
  const bool wanted = in.snapshot && in.snapshot_epoch >= epoch_ &&
                      (needs_snapshot_ || in.snapshot->last_index > log_.last_index());
  if (wanted) {
    auto restored = ReplicaLog::restore(org_, *in.snapshot);
    if (!restored) return std::unexpected(restored.error());
    log_ = std::move(*restored);
    digest_index_.reset();  // of the state it replaced
    checked_index_.reset();
    epoch_ = std::max(epoch_, in.snapshot_epoch);
    followed_epoch_ = in.snapshot_epoch;
    needs_snapshot_ = false;
    if (auto ok = journal_.save_snapshot(log_.snapshot(), epoch_); !ok) return ok;
    out.log.push_back(fmt::format("installed the primary's snapshot at log index {}", log_.last_index()));
  }
  std::vector<LogEntry> applied;
  if (needs_snapshot_) return {};
  for (const auto& e : in.entries) {
    if (e.index <= log_.last_index()) continue;  // already have it
    if (e.epoch < epoch_) continue;              // from a primary that has been superseded
    auto r = log_.replay(e);
    if (!r) {
      out.log.push_back(fmt::format("cannot replay entry {}: {}; waiting for a snapshot", e.index, r.error().message));
      needs_snapshot_ = true;
      break;
    }
    applied.push_back(e);
  }
  return journal_.append(applied);
}

std::vector<Envelope> ReorgService::observe_agents(const ServiceStep& in) {
  const std::string self = "reorgd/" + config_.replica_id;
  std::uint64_t seq = log_.watermark(self);
  std::vector<Envelope> out;
  const auto& known = log_.control().agents();
  for (const auto& [id, rec] : known) {
    if (rec.live && !in.alive.contains(id)) out.push_back({self, ++seq, AgentLost{id}});
  }
  std::vector<Agent> states = in.agent_states;
  std::sort(states.begin(), states.end(), [](const Agent& a, const Agent& b) { return a.id < b.id; });
  for (const auto& a : states) {
    if (!in.alive.contains(a.id)) continue;
    auto it = known.find(a.id);
    if (it == known.end() || !it->second.live) {
      out.push_back({self, ++seq, AgentJoined{a}});
      continue;
    }
    std::set<CapabilityId> caps;
    for (const auto& [c, v] : a.possesses) caps.insert(c);
    for (const auto& [c, v] : it->second.agent.possesses) caps.insert(c);
    for (const auto& c : caps) {
      const double now = a.possesses.contains(c) ? a.possesses.at(c) : 0.0;
      const double before = it->second.agent.possesses.contains(c) ? it->second.agent.possesses.at(c) : 0.0;
      if (now != before) out.push_back({self, ++seq, PossessesChanged{a.id, c, now}});
    }
  }
  return out;
}

Result<void> ReorgService::as_primary(const ServiceStep& in, ServiceOutput& out) {
  // Agents' own announcements first, then what senders asked for, in arrival order.
  // One step is one batch: the organization is reasoned about once, after all of them.
  std::vector<Envelope> batch = observe_agents(in);
  batch.insert(batch.end(), in.envelopes.begin(), in.envelopes.end());
  std::map<std::string, Ack> acks;
  if (out.took_over) (void)log_.close_batch();  // a batch the old primary left open ends here
  log_.open_batch();
  for (const auto& e : batch) {
    IntakeResult r = log_.submit(e, epoch_);
    out.replicate.insert(out.replicate.end(), r.logged.begin(), r.logged.end());
    if (r.what == Intake::kRefused) {
      out.log.push_back(fmt::format("refused input {} from '{}': {}", e.seq, e.source, r.reason));
      continue;
    }
    Ack& ack = acks[e.source];
    ack.source = e.source;
    ack.epoch = epoch_;
    ack.watermark = log_.watermark(e.source);
    if (r.what == Intake::kRejected) {
      ack.rejected_seq = e.seq;
      ack.reason = r.reason;
      out.log.push_back(fmt::format("rejected input {} from '{}': {}", e.seq, e.source, r.reason));
    }
  }
  StepReport report = log_.close_batch();
  out.notices.insert(out.notices.end(), report.notices.begin(), report.notices.end());
  if (!out.replicate.empty()) out.replicate.back().closes_batch = true;
  // Durable before anyone hears of it; acknowledged once the backups have it too.
  if (auto ok = journal_.append(out.replicate); !ok) return ok;
  for (auto& [source, ack] : acks) {
    if (source.rfind("reorgd/", 0) != 0) held_acks_.push_back({std::move(ack), log_.last_index()});
  }
  release_acks(in, out);
  // Backups that lag beyond what the tail holds, or whose log diverged, need the whole state.
  for (const auto& p : in.peers) {
    if (!p.alive || p.primary) continue;
    if (p.needs_snapshot || !log_.holds_entries_after(p.last_index)) out.send_snapshot = true;
  }
  if (!out.send_snapshot) {
    // A backup behind what this step sends is usually only behind what is in flight to it: it is
    // sent the entries it lacks again only when its index has stood still for resend_after_ms.
    // (Sending them again at every step had each entry sent and decoded two or three times.)
    const std::uint64_t first_new = out.replicate.empty() ? log_.last_index() : out.replicate.front().index - 1;
    std::uint64_t lagging = first_new;
    for (const auto& p : in.peers) {
      if (!p.alive || p.primary) {
        standstill_.erase(p.id);
        continue;
      }
      auto [it, fresh] = standstill_.try_emplace(p.id, Standstill{p.last_index, in.now_ms});
      if (!fresh && it->second.index != p.last_index) it->second = {p.last_index, in.now_ms};
      if (p.last_index < first_new && in.now_ms - it->second.since_ms >= config_.resend_after_ms) {
        lagging = std::min(lagging, p.last_index);
        it->second.since_ms = in.now_ms;
      }
    }
    if (lagging < first_new) out.replicate = log_.entries_after(lagging);
  }
  publish_changes(out, report, out.took_over);
  return {};
}

void ReorgService::release_acks(const ServiceStep& in, ServiceOutput& out) {
  if (held_acks_.empty()) return;
  // The highest index every live backup in step has; a backup that lags an ack for longer than
  // sync_timeout_ms, or waits for a snapshot, is left out until it is back in step.
  std::uint64_t confirmed = log_.last_index();
  for (const auto& p : in.peers) {
    if (p.id == config_.replica_id || p.primary) continue;
    const bool in_step = p.alive && !p.needs_snapshot && p.last_index >= held_acks_.front().index;
    if (!p.alive) {
      behind_since_.erase(p.id);
      excluded_.erase(p.id);
      continue;
    }
    if (in_step) {
      behind_since_.erase(p.id);
      if (excluded_.erase(p.id) != 0) out.log.push_back(fmt::format("backup {} is in step again", p.id));
    } else if (!behind_since_.contains(p.id)) {
      behind_since_[p.id] = in.now_ms;
    }
    const bool late = behind_since_.contains(p.id) && in.now_ms - behind_since_.at(p.id) >= config_.sync_timeout_ms;
    if (late) {
      if (excluded_.insert(p.id).second) {
        out.log.push_back(fmt::format("backup {} is not in step (log index {}, needs snapshot: {}); acks no longer "
                                      "wait for it",
                                      p.id, p.last_index, p.needs_snapshot));
      }
      continue;
    }
    confirmed = std::min(confirmed, p.needs_snapshot ? std::uint64_t{0} : p.last_index);  // a diverged log counts as none
  }
  std::map<std::string, Ack> merged;
  while (!held_acks_.empty() && held_acks_.front().index <= confirmed) {
    Ack& a = held_acks_.front().ack;
    auto [it, fresh] = merged.try_emplace(a.source, a);
    if (!fresh) {
      it->second.watermark = std::max(it->second.watermark, a.watermark);
      it->second.epoch = a.epoch;
      if (a.rejected_seq != 0) {
        it->second.rejected_seq = a.rejected_seq;
        it->second.reason = a.reason;
      }
    }
    held_acks_.pop_front();
  }
  for (auto& [source, ack] : merged) out.acks.push_back(std::move(ack));
}

void ReorgService::publish_changes(ServiceOutput& out, const StepReport& report, bool everything) {
  if (everything) {
    published_goals_.clear();
    published_assignments_.clear();
  }
  const GoalTree& tree = log_.control().goals();
  auto publish_goal = [&](const GoalInstance& g) {
    auto it = published_goals_.find(g.id);
    if (it == published_goals_.end() || it->second != g.state) {
      out.goals.push_back(g);
      published_goals_[g.id] = g.state;
    }
  };
  if (everything) {
    for (const auto& [id, g] : tree.instances()) publish_goal(g);
  } else {
    for (GoalId id : report.goals.changed) {
      if (const GoalInstance* g = tree.find(id)) publish_goal(*g);
    }
  }
  // Assignments change only when the batch reorganized or withdrew some: then compare the
  // component's (in goal order) with what was published (in goal order), in one pass.
  if (!everything && !report.reorganized && report.withdrawn.empty()) return;
  std::vector<Assignment> now = log_.control().assignments();
  if (!std::is_sorted(now.begin(), now.end(), [](const Assignment& x, const Assignment& y) { return x.goal < y.goal; })) {
    std::sort(now.begin(), now.end(), [](const Assignment& x, const Assignment& y) { return x.goal < y.goal; });
  }
  std::map<GoalId, Assignment> published;
  auto pub = published_assignments_.begin();
  for (const Assignment& a : now) {
    while (pub != published_assignments_.end() && pub->first < a.goal) out.withdrawn.push_back((pub++)->first);
    const bool same = pub != published_assignments_.end() && pub->first == a.goal && pub->second == a;
    if (pub != published_assignments_.end() && pub->first == a.goal) ++pub;
    if (!same) out.assignments.push_back(a);
    published.emplace_hint(published.end(), a.goal, a);
  }
  for (; pub != published_assignments_.end(); ++pub) out.withdrawn.push_back(pub->first);
  published_assignments_ = std::move(published);
}

}  // namespace cadre::reorg
