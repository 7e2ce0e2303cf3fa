// Replica: one cadre-reorgd replica without its transport: the Raft server (Consensus), the
// service's state machine (ServiceFsm over ReplicatedState) and, while it leads, the leader's
// work: intake of the senders' inputs, the agents it observes, proposals, and the acks and
// changes that committed commands produce. cadre-reorgd's DDS node (services/reorg/dds) and the
// deterministic simulations (test/unit/raft_sim_test.cpp) drive the same class.
//
//   Replica r{config, org, *ReplicatedState::start(org, team), store, transport, clock, utc_clock};
//   r.start();
//   ...each loop iteration:
//   r.deliver(bytes);                          // Raft messages for this replica
//   for (auto& e : inputs) r.offer(e, out);    // the leader's intake; duplicates acked at once
//   auto out = r.step(agents);                 // Raft, leadership, proposals, what got applied
//   send(out.acks); publish(out.goals_changed / out.publish_all); archive(out.archived);
//
// The rule this class exists for: an ack leaves only for an input whose command was applied
// after Raft committed it (or, for a duplicate, that the applied state already covers). A
// leader acks the results of its own commands only (those after its term's barrier), so that a
// sender's acks from one leader never go back.
// `unsafe_ack_before_commit` breaks that rule on purpose (acks at proposal time, as the old
// protocol did), so that a test can show its checker catches the loss.
// Thread-safety: none; one thread owns it.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "cadre/reorg/intake.hpp"
#include "cadre/reorg/raft/consensus.hpp"
#include "cadre/reorg/raft/service_fsm.hpp"

namespace cadre::reorg::raft {

struct ReplicaConfig {
  ConsensusConfig consensus;  // its name is this replica's
  std::size_t max_inputs_per_command = 4096;
  std::size_t max_in_flight = 4;  // commands proposed and not yet applied
  IntakeLimits intake{};
  bool unsafe_ack_before_commit = false;  // tests only: see above
};

// What the leader sees of the agents: their latest announced states and which are alive.
struct AgentView {
  const std::map<AgentId, Agent>* announced = nullptr;
  std::set<AgentId> alive;
};

struct ReplicaOutput {
  std::uint64_t term = 0;
  bool leader = false;          // leader with a current state (its barrier applied): publishes
  bool became_leader = false;   // in this step (the adapter opens its writers, with the term)
  bool stepped_down = false;    // in this step (the adapter closes them)
  bool publish_all = false;     // leader: publish every goal and assignment now
  std::vector<Ack> acks;        // leader: to send (term = the leader's)
  std::vector<GoalId> goals_changed;
  bool assignments_changed = false;
  std::vector<GoalInstance> archived;  // every replica: final goals its state let go
  std::vector<std::string> log;
  std::vector<Notice> notices;
  std::size_t applied = 0;      // commands applied in this step
  // Raft stopped this replica (Consensus::failed): the process must exit and be restarted.
  std::optional<std::string> fatal;
};

class Replica {
 public:
  Replica(ReplicaConfig config, Organization org, ReplicatedState initial, RaftStore& store, Transport& transport,
          CadreIo::Clock clock, CadreIo::Clock utc_clock, Consensus::Log log = {});
  // The Raft server goes first: closing it fires pending callbacks, which use the other members.
  ~Replica();
  Replica(const Replica&) = delete;
  Replica& operator=(const Replica&) = delete;
  [[nodiscard]] Result<void> start();
  void deliver(std::string_view bytes) { consensus_->deliver(bytes); }
  // The leader's intake (ignored, and nothing acked, on a follower: the sender resends).
  void offer(Envelope e, ReplicaOutput& out);
  // An operator's Raft membership change (request's source, seq and incarnation number it like
  // any input): the leader makes it (add: as a spare, promote: to voter, remove), one at a time,
  // then logs a note input that advances the sender's watermark (rejecting it, with libraft's
  // reason, if the change failed), so it is acknowledged once, after commit. A duplicate of an
  // applied request is acknowledged again; one that arrives while another change is under way
  // waits for the sender to resend it.
  enum class Membership { kAdd, kPromote, kRemove };
  void change_membership(Envelope request, Membership what, const std::string& replica, ReplicaOutput& out);
  [[nodiscard]] ReplicaOutput step(const AgentView& agents);
  void close() { consensus_->close(); }

  [[nodiscard]] bool leader() const { return led_term_ != 0 && ready_; }
  [[nodiscard]] std::uint64_t term() const { return consensus_->term(); }
  [[nodiscard]] const ReplicatedState& state() const { return fsm_->state(); }
  [[nodiscard]] Consensus& consensus() { return *consensus_; }
  [[nodiscard]] const Consensus& consensus() const { return *consensus_; }
  [[nodiscard]] const Intake& intake() const { return intake_; }
  [[nodiscard]] std::vector<StuckSender> stuck(std::int64_t now_ms) const { return intake_.stuck(now_ms); }
  [[nodiscard]] std::string source() const { return "reorgd/" + config_.consensus.name; }

 private:
  void follow_leadership(ReplicaOutput& out);
  void barrier(ReplicaOutput& out);
  void propose(const AgentView& agents, ReplicaOutput& out);
  void drain(ReplicaOutput& out);
  std::vector<Envelope> observe(const AgentView& agents);
  [[nodiscard]] std::string members_text() const;

  ReplicaConfig config_;
  CadreIo::Clock clock_;
  CadreIo::Clock utc_clock_;
  Consensus::Log log_;
  std::unique_ptr<ServiceFsm> fsm_;
  std::unique_ptr<Consensus> consensus_;
  Intake intake_;
  std::uint64_t led_term_ = 0;  // the term this replica leads (0: it does not)
  bool ready_ = false;          // that term's barrier has applied
  std::uint64_t barrier_index_ = 0;  // its log index
  bool publish_all_pending_ = false;
  bool barrier_pending_ = false;  // this term's barrier is proposed and not yet applied
  std::size_t in_flight_ = 0;
  bool observing_ = false;      // an observation command is in flight
  std::uint64_t observation_seq_ = 0;
  std::vector<std::string> pending_log_;  // from callbacks, for the next output
  bool changing_ = false;                 // a membership change is under way
  std::vector<Envelope> notes_;           // membership notes to propose
};

}  // namespace cadre::reorg::raft
