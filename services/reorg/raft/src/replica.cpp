#include "cadre/reorg/raft/replica.hpp"

#include <fmt/format.h>

namespace cadre::reorg::raft {

Replica::Replica(ReplicaConfig config, Organization org, ReplicatedState initial, RaftStore& store,
                 Transport& transport, CadreIo::Clock clock, CadreIo::Clock utc_clock, Consensus::Log log)
    : config_(std::move(config)),
      clock_(std::move(clock)),
      utc_clock_(std::move(utc_clock)),
      log_(std::move(log)),
      fsm_(std::make_unique<ServiceFsm>(std::move(org), std::move(initial), log_)),
      intake_(config_.intake) {
  consensus_ = std::make_unique<Consensus>(config_.consensus, store, transport, clock_, *fsm_, log_);
}

Replica::~Replica() { consensus_.reset(); }

Result<void> Replica::start() { return consensus_->start(); }

void Replica::offer(Envelope e, ReplicaOutput& out) {
  if (led_term_ == 0) return;
  const std::string source = e.source;
  const std::uint64_t seq = e.seq;
  const std::uint64_t incarnation = e.incarnation;
  auto r = intake_.offer(std::move(e), state(), clock_());
  if (r.what == Intake::Offer::kDuplicate && r.ack && ready_) {
    // The applied state covers it: committed. (Not before the barrier: until then the state may
    // lag behind what the previous leader acknowledged.)
    Ack a = *r.ack;
    a.term = led_term_;
    out.acks.push_back(std::move(a));
  } else if (r.what == Intake::Offer::kDropped) {
    out.log.push_back(fmt::format("dropped input {} from '{}': {}", seq, source, r.reason));
  } else if (config_.unsafe_ack_before_commit && r.what == Intake::Offer::kQueued) {
    out.acks.push_back(Ack{source, incarnation, seq, led_term_, 0, {}, 0});  // WRONG on purpose (tests)
  }
}

void Replica::change_membership(Envelope request, Membership what, const std::string& replica,
                                ReplicaOutput& out) {
  if (led_term_ == 0 || !ready_) return;
  const auto rec = state().sender(request.source);
  const bool same = rec && rec->incarnation == request.incarnation;
  if (same && request.seq <= rec->watermark) {
    out.acks.push_back(Ack{request.source, request.incarnation, rec->watermark, led_term_, 0, {}, 0});
    return;
  }
  // Its turn only: the next number of its sender, and no other change under way.
  if (changing_ || request.seq != (same ? rec->watermark : 0) + 1) return;
  for (const Envelope& n : notes_) {
    if (n.source == request.source && n.seq == request.seq) return;  // made, its note not yet applied
  }
  if (what == Membership::kRemove && replica == config_.consensus.name) {
    // libraft refuses to remove the leader itself: hand leadership over first; the sender
    // resends the request, and the next leader removes this replica.
    if (auto ok = consensus_->transfer("", {}); ok) {
      changing_ = true;
      out.log.push_back(fmt::format("replica {}: remove asked of the leader itself: leadership handed over first",
                                    replica));
      return;
    }
  }
  const char* verb = what == Membership::kAdd ? "add" : what == Membership::kPromote ? "promote" : "remove";
  auto done = [this, term = led_term_, request, verb, replica](Result<std::uint64_t> r) {
    changing_ = false;
    if (led_term_ != term) return;  // the sender resends it to the next leader
    Envelope note = request;
    note.input = Reorganize{};
    if (r) {
      note.note = fmt::format("replica {}: {} done, members now {}", replica, verb, members_text());
    } else {
      note.note = fmt::format("replica {}: {} failed: {}", replica, verb, r.error().message);
      note.note_rejects = true;
    }
    pending_log_.push_back(note.note);
    notes_.push_back(std::move(note));
  };
  Result<void> started = what == Membership::kAdd       ? consensus_->add(replica, done)
                         : what == Membership::kPromote ? consensus_->assign(replica, RAFT_VOTER, done)
                                                        : consensus_->remove(replica, done);
  if (!started) {
    // Refused at once (an unknown or duplicate id, not the leader): the request is answered.
    Envelope note = request;
    note.input = Reorganize{};
    note.note = fmt::format("replica {}: {} refused: {}", replica, verb, started.error().message);
    note.note_rejects = true;
    out.log.push_back(note.note);
    notes_.push_back(std::move(note));
    return;
  }
  changing_ = true;
  out.log.push_back(fmt::format("replica {}: {} under way (asked by {} #{})", replica, verb, request.source,
                                request.seq));
}

std::string Replica::members_text() const {
  std::string s;
  for (const Member& m : consensus_->configuration()) {
    s += fmt::format("{}{}:{}", s.empty() ? "" : ",", m.name,
                     m.role == RAFT_VOTER ? "voter" : m.role == RAFT_STANDBY ? "standby" : "spare");
  }
  return s;
}

void Replica::follow_leadership(ReplicaOutput& out) {
  const bool leader = consensus_->is_leader();
  const std::uint64_t term = consensus_->term();
  if (led_term_ != 0 && (!leader || term != led_term_)) {
    out.log.push_back(fmt::format("replica {} is no longer leader of term {} (term {} now, leader '{}')",
                                  config_.consensus.name, led_term_, term, consensus_->leader_name()));
    out.stepped_down = true;
    intake_.reset();
    notes_.clear();
    changing_ = false;
    barrier_pending_ = false;
    led_term_ = 0;
    ready_ = false;
    publish_all_pending_ = false;
    in_flight_ = 0;
    observing_ = false;
  }
  if (!leader || led_term_ != 0) return;
  led_term_ = term;
  ready_ = false;
  barrier_index_ = 0;
  in_flight_ = 0;
  observing_ = false;
  observation_seq_ = 0;
  changing_ = false;
  intake_.reset();
  out.became_leader = true;
  out.log.push_back(fmt::format("replica {} is leader in term {} (log index {}, applied {})", config_.consensus.name,
                                term, consensus_->last_index(), consensus_->last_applied()));
  barrier(out);
}

// Everything committed before this term is applied once this barrier is: then it publishes. A
// barrier that fails (its entry could not be written) is tried again at the next step while this
// replica still leads the term: a leader that never became ready would acknowledge nothing.
void Replica::barrier(ReplicaOutput& out) {
  const std::uint64_t term = led_term_;
  barrier_pending_ = true;
  auto ok = consensus_->barrier([this, term](Result<std::uint64_t> r) {
    if (led_term_ != term) return;
    barrier_pending_ = false;
    if (!r) {
      pending_log_.push_back(fmt::format("barrier of term {}: {}; trying again", term, r.error().message));
      return;
    }
    ready_ = true;
    barrier_index_ = *r;
    publish_all_pending_ = true;
  });
  if (!ok) {
    barrier_pending_ = false;
    out.log.push_back(fmt::format("barrier of term {}: {}; trying again", term, ok.error().message));
  }
}

std::vector<Envelope> Replica::observe(const AgentView& agents) {
  std::vector<Input> found;
  static const std::map<AgentId, Agent> kNone;
  const auto& announced = agents.announced != nullptr ? *agents.announced : kNone;
  const auto& known = state().control().agents();
  for (const auto& [id, rec] : known) {
    if (rec.live && !(announced.contains(id) && agents.alive.contains(id))) found.emplace_back(AgentLost{id});
  }
  for (const auto& [id, a] : announced) {
    if (!agents.alive.contains(id)) continue;
    auto it = known.find(id);
    if (it == known.end() || !it->second.live) {
      found.emplace_back(AgentJoined{a});
      continue;
    }
    std::set<CapabilityId> caps;
    for (const auto& [c, v] : a.possesses) caps.insert(c);
    for (const auto& [c, v] : it->second.agent.possesses) caps.insert(c);
    for (const auto& c : caps) {
      const double now_v = a.possesses.contains(c) ? a.possesses.at(c) : 0.0;
      const double before = it->second.agent.possesses.contains(c) ? it->second.agent.possesses.at(c) : 0.0;
      if (now_v != before) found.emplace_back(PossessesChanged{a.id, c, now_v});
    }
  }
  std::vector<Envelope> out;
  for (auto& in : found) out.push_back(Envelope{source(), ++observation_seq_, std::move(in), led_term_});
  return out;
}

void Replica::propose(const AgentView& agents, ReplicaOutput& out) {
  if (led_term_ == 0 || !ready_) return;
  while (in_flight_ < config_.max_in_flight) {
    std::vector<Envelope> inputs;
    const bool observation = !observing_ && !(inputs = observe(agents)).empty();
    const std::size_t observed = inputs.size();
    for (auto& n : notes_) inputs.push_back(std::move(n));
    notes_.clear();
    const std::size_t room =
        config_.max_inputs_per_command > observed ? config_.max_inputs_per_command - observed : 0;
    for (auto& e : intake_.take(room, state())) inputs.push_back(std::move(e));
    if (inputs.empty()) return;
    const std::uint64_t term = led_term_;
    const Command c{term, utc_clock_(), std::move(inputs)};
    auto ok = consensus_->propose(encode_command(c), [this, term, observation, observed](Result<std::uint64_t> r) {
      if (led_term_ != term) return;
      if (in_flight_ > 0) --in_flight_;
      if (observation) observing_ = false;
      if (!r) {
        pending_log_.push_back(fmt::format("a command of term {} was not committed: {}", term, r.error().message));
        if (observation) observation_seq_ -= observed;  // proposed again from the same numbers
        intake_.reset();  // its senders resend what is not acknowledged
      }
    });
    if (!ok) {
      out.log.push_back(fmt::format("cannot propose: {}", ok.error().message));
      if (observation) observation_seq_ -= observed;
      intake_.reset();
      return;
    }
    ++in_flight_;
    if (observation) observing_ = true;
  }
}

void Replica::drain(ReplicaOutput& out) {
  const bool restored = fsm_->take_restored();
  if (restored) out.log.push_back(fmt::format("installed a snapshot at log index {}", state().applied_index()));
  for (auto& [index, a] : fsm_->take_applied()) {
    ++out.applied;
    out.log.insert(out.log.end(), a.log.begin(), a.log.end());
    out.notices.insert(out.notices.end(), a.report.notices.begin(), a.report.notices.end());
    out.archived.insert(out.archived.end(), a.archived.begin(), a.archived.end());
    if (led_term_ == 0) continue;
    // Only commands after this term's barrier: this leader proposed them. The results of earlier
    // entries (an old leader's, applied here on catching up) were acknowledged by that leader or
    // will be from the applied state when their senders resend; acking them now would send a
    // sender watermarks below those it already has from this term's duplicate acks.
    if (!ready_ || index <= barrier_index_) continue;
    for (Ack& ack : a.acks) {
      if (ack.source.rfind("reorgd/", 0) == 0) continue;  // the leaders' own observations
      ack.term = led_term_;
      if (!config_.unsafe_ack_before_commit) out.acks.push_back(std::move(ack));
    }
    out.goals_changed.insert(out.goals_changed.end(), a.report.goals.changed.begin(), a.report.goals.changed.end());
    out.assignments_changed = out.assignments_changed || a.report.reorganized || a.report.assignments_changed();
  }
  if (led_term_ != 0) intake_.applied(state());
  if (restored || publish_all_pending_) out.publish_all = led_term_ != 0 && ready_;
  if (out.publish_all) publish_all_pending_ = false;
}

ReplicaOutput Replica::step(const AgentView& agents) {
  ReplicaOutput out;
  consensus_->step();
  follow_leadership(out);
  if (led_term_ != 0 && !ready_ && !barrier_pending_ && consensus_->is_leader()) barrier(out);
  drain(out);
  propose(agents, out);
  consensus_->step();  // what the proposals made due at once (their sends)
  follow_leadership(out);
  drain(out);
  out.log.insert(out.log.end(), pending_log_.begin(), pending_log_.end());
  pending_log_.clear();
  out.term = consensus_->term();
  out.leader = leader();
  if (consensus_->failed()) {
    out.fatal = fmt::format("raft stopped replica {} after an I/O failure: {}", config_.consensus.name,
                            consensus_->error_message());
  } else if (const auto& w = consensus_->io().write_failure()) {
    out.fatal = fmt::format("replica {} could not write its journal: {}", config_.consensus.name, *w);
  }
  return out;
}

}  // namespace cadre::reorg::raft
