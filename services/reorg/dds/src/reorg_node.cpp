#include "cadre/reorg/dds/reorg_node.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cstdio>
#include <deque>
#include <set>
#include <thread>
#include <unordered_set>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/liveliness.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/control.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/reorg/journal/sqlite_raft_store.hpp"
#include "cadre/reorg/raft/replica.hpp"

namespace cadre::reorg::node {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;
using std::chrono::milliseconds;

namespace {

constexpr dds_attach_t kDataToken = 1;
constexpr dds_attach_t kLivenessToken = 2;
constexpr std::size_t kMaxRaftPayload = 512u << 20;

// The liveliness thread's clock (not NodeConfig::clock, which a test may drive from its thread).
std::int64_t steady_ms() {
  return std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// An unbounded Raft term as an int32 ownership strength that never goes backwards: the term
// itself up to INT32_MAX, then INT32_MAX (2^31 elections: at one a second, 68 years).
std::int32_t strength_of(std::uint64_t term) {
  return static_cast<std::int32_t>(std::min<std::uint64_t>(term, INT32_MAX));
}

const char* role_name(int role) {
  switch (role) {
    case RAFT_VOTER: return "voter";
    case RAFT_STANDBY: return "standby";
    case RAFT_SPARE: return "spare";
    default: return "?";
  }
}

// Raft's messages on cadre/raft: one sample per message, keyed by destination.
class DdsTransport final : public raft::Transport {
 public:
  DdsTransport(std::uint64_t self, const cd::Writer<cadre_RaftMessage>& writer) : self_(self), writer_(writer) {}
  Result<void> send(std::uint64_t to, std::string bytes) override {
    cd::OwnedSample<cadre_RaftMessage> s{cadre_RaftMessage_desc};
    s->to = to;
    s->from = self_;
    s->payload._length = static_cast<std::uint32_t>(bytes.size());
    s->payload._maximum = static_cast<std::uint32_t>(bytes.size());
    s->payload._release = true;
    s->payload._buffer = static_cast<std::uint8_t*>(dds_alloc(std::max<std::size_t>(bytes.size(), 1)));
    if (!bytes.empty()) std::memcpy(s->payload._buffer, bytes.data(), bytes.size());
    return writer_.write(*s);
  }

 private:
  std::uint64_t self_;
  const cd::Writer<cadre_RaftMessage>& writer_;
};

}  // namespace

struct ReorgNode::Impl {
  NodeConfig config;
  std::unique_ptr<raft::SqliteRaftStore> store;
  std::optional<ReplicatedState> initial;  // until the Replica takes it
  std::unique_ptr<DdsTransport> transport;
  std::unique_ptr<raft::Replica> replica;
  std::uint64_t self_id = 0;

  std::optional<cd::Participant> participant;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic;
  std::optional<cd::Topic<cadre_Event>> events_topic;
  std::optional<cd::Topic<cadre_OperatorCommand>> commands_topic;
  std::optional<cd::Topic<cadre_GoalInstance>> goals_topic;
  std::optional<cd::Topic<cadre_ObjectReport>> objects_topic;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic;
  std::optional<cd::Topic<cadre_Ack>> acks_topic;
  std::optional<cd::Topic<cadre_ReplicaStatus>> replicas_topic;
  std::optional<cd::Topic<cadre_RaftMessage>> raft_topic;

  std::optional<cd::Reader<cadre_AgentState>> agents_reader;
  std::optional<cd::Reader<cadre_Event>> events_reader;
  std::optional<cd::Reader<cadre_OperatorCommand>> commands_reader;
  std::optional<cd::Reader<cadre_ReplicaStatus>> replicas_reader;
  std::optional<cd::Reader<cadre_RaftMessage>> raft_reader;
  std::optional<cd::Writer<cadre_GoalInstance>> goals_writer;
  std::optional<cd::Writer<cadre_Assignment>> assignments_writer;
  std::optional<cd::Writer<cadre_Ack>> acks_writer;
  std::optional<cd::Writer<cadre_ObjectReport>> objects_writer;  // the leader's: the team's object table
  std::optional<cd::Writer<cadre_ReplicaStatus>> status_writer;
  std::optional<cd::Writer<cadre_RaftMessage>> raft_writer;
  // A follower's writers for the term after the one it follows (LeaderWriters::term), idle: readers
  // match them long before a failover, so a leader of that term publishes at once instead of
  // waiting for discovery and a heartbeat/NACK round (the tail of the failover time). An idle
  // writer owns no instance (exclusive ownership goes to writers that wrote one), so a strength
  // above the live leader's changes nothing until this replica leads and writes.
  struct LeaderWriters {
    std::uint64_t term = 0;
    cd::Writer<cadre_GoalInstance> goals;
    cd::Writer<cadre_Assignment> assignments;
    cd::Writer<cadre_Ack> acks;
  };
  std::optional<LeaderWriters> standby;
  bool writers_in_advance = false;  // this term's writers were the standby ones

  std::unique_ptr<cd::LivelinessTracker> agents_liveness;
  std::unique_ptr<cd::LivelinessTracker> replicas_liveness;
  std::vector<cd::ReadCondition> conditions;
  std::vector<cd::ReadCondition> input_conditions;  // of events_reader and commands_reader, while leader
  std::optional<cd::Waitset> waitset;

  std::map<AgentId, Agent> announced;  // latest valid state per agent
  std::map<std::string, wire::ReplicaStatusMessage> peers;

  // led_term != 0 while this replica leads that term with its owned writers open.
  std::uint64_t led_term = 0;
  bool ready = false;  // the Replica's state is current in led_term: it publishes
  std::map<GoalId, GoalState> published_goals;
  std::map<GoalId, Assignment> published_assignments;
  std::map<std::string, wire::ObjectReportMessage> published_objects;  // by object id
  std::size_t objects_seen = 0;  // table size and merges when last published
  std::uint64_t objects_merged_seen = 0;
  // Registered final goal instances, oldest first: the ids in final_goal_set are the registered
  // ones; an id unregistered meanwhile (archived) stays in the deque until it reaches the front.
  std::deque<std::uint64_t> final_goals;
  std::unordered_set<std::uint64_t> final_goal_set;
  // The last ack written per sender in this term (incarnation, watermark): write_ack.
  std::map<std::string, std::pair<std::uint64_t, std::uint64_t>> acked;
  static constexpr std::size_t kMaxAckedSenders = 65'536;
  std::int64_t last_stuck_log_ms = 0;

  // Digests: computed once the applied index has stood still digest_quiet_ms.
  static constexpr std::int64_t kDigestQuietMs = 250;
  std::uint64_t quiet_index = 0;
  std::int64_t quiet_since_ms = 0;
  std::optional<std::uint64_t> digest_index;
  StateDigests digest_value{};
  std::optional<std::uint64_t> compared_index;
  std::uint64_t divergences = 0;

  std::optional<wire::ReplicaStatusMessage> last_status;
  std::int64_t last_status_ms = 0;
  std::int64_t last_assert_ms = 0;
  bool configured = false;

  void log(const std::string& line) const { config.log(line); }
  [[nodiscard]] std::int64_t now() const { return config.clock(); }
  [[nodiscard]] std::int64_t period_ms() const { return std::max<std::int64_t>(1, config.lease_ms / 5); }
  [[nodiscard]] const ReplicatedState& state() const { return replica->state(); }
  [[nodiscard]] raft::Consensus& consensus() const { return replica->consensus(); }

  Result<void> open_journal();
  Result<void> create_entities();
  Result<void> start_raft();
  [[nodiscard]] std::optional<std::string> unfit(const Agent& a) const;
  void take_raft();
  void take_agents();
  void take_replicas();
  Result<void> take_inputs(raft::ReplicaOutput& out);
  Result<LeaderWriters> leader_writers(std::uint64_t term) const;
  Result<void> prepare_standby(std::uint64_t term);
  Result<void> become_leader(std::uint64_t term);
  void step_down();
  Result<void> open_inputs();
  Result<void> close_inputs();
  Result<void> publish(raft::ReplicaOutput& out);
  Result<void> publish_all();
  Result<void> publish_goals(const std::vector<GoalId>& changed);
  Result<void> publish_assignments();
  Result<void> write_goal(const GoalInstance& g);
  Result<void> unregister_goal(std::uint64_t id);
  Result<void> write_ack(const Ack& a);
  Result<void> publish_objects(bool goals_changed);
  Result<void> publish_status(bool force);
  void check_digests();
  void log_stuck();
  void flush_writers();
  Result<void> keep_alive();

  std::atomic<std::int64_t> progress_ms{0};
  std::atomic<bool> stop_liveliness{false};
  std::thread liveliness_thread;
  void start_liveliness_thread();
  void stop_liveliness_thread();
};

void ReorgNode::Impl::start_liveliness_thread() {
  progress_ms.store(steady_ms());
  stop_liveliness.store(false);
  liveliness_thread = std::thread([this] {
    const dds_entity_t pp = participant->handle();
    const std::int64_t gate = 2 * config.lease_ms;
    while (!stop_liveliness.load()) {
      if (steady_ms() - progress_ms.load() < gate) (void)dds_assert_liveliness(pp);
      for (std::int64_t slept = 0; slept < period_ms() && !stop_liveliness.load(); slept += 5) {
        std::this_thread::sleep_for(milliseconds{5});
      }
    }
  });
}

void ReorgNode::Impl::stop_liveliness_thread() {
  stop_liveliness.store(true);
  if (liveliness_thread.joinable()) liveliness_thread.join();
}

Result<void> ReorgNode::Impl::open_journal() {
  auto s = raft::SqliteRaftStore::open(config.journal_path);
  if (!s) return fail(s.error().code, "journal {}: {}", config.journal_path, s.error().message);
  store = std::move(*s);
  store->set_archive_retention(config.archived_goals);
  auto first = ReplicatedState::start(config.org, config.team.value_or(std::vector<Agent>{}), config.retention);
  if (!first) return fail(first.error().code, "start: {}", first.error().message);
  initial.emplace(std::move(*first));
  return {};
}

Result<void> ReorgNode::Impl::start_raft() {
  raft::ReplicaConfig rc;
  rc.consensus.name = config.replica_id;
  if (!config.join) {
    for (const auto& r : config.replicas) rc.consensus.members.push_back({r, RAFT_VOTER});
  }
  rc.consensus.election_timeout_ms = config.election_timeout_ms;
  rc.consensus.heartbeat_timeout_ms = config.heartbeat_ms;
  rc.consensus.tick_ms = config.raft_tick_ms;
  rc.consensus.seed = raft::server_id(config.replica_id) ^ static_cast<std::uint64_t>(steady_ms());
  rc.max_inputs_per_command = config.max_inputs_per_command;
  rc.max_in_flight = config.max_in_flight;
  rc.unsafe_ack_before_commit = config.unsafe_ack_before_commit;
  self_id = raft::server_id(config.replica_id);
  transport = std::make_unique<DdsTransport>(self_id, *raft_writer);
  replica = std::make_unique<raft::Replica>(rc, config.org, std::move(*initial), *store, *transport, config.clock,
                                            config.utc_clock, config.log);
  initial.reset();
  if (auto ok = replica->start(); !ok) {
    return fail(ok.error().code, "raft (journal {}): {}", config.journal_path, ok.error().message);
  }
  std::string members;
  std::size_t voters = 0;
  for (const raft::Member& m : consensus().configuration()) {
    members += fmt::format("{}{}:{}", members.empty() ? "" : ",", m.name, role_name(m.role));
    if (m.role == RAFT_VOTER) ++voters;
  }
  log(fmt::format("replica {}: journal {} at log index {}, term {}, members {}", config.replica_id, config.journal_path,
                  consensus().last_index(), consensus().term(), members));
  if (config.join && consensus().configuration().empty()) {
    log(fmt::format("replica {} waits to be added to the cluster (cadre-console: replica add {})", config.replica_id,
                    config.replica_id));
  } else if (voters == 2) {
    log("warning: 2 voting replicas are not fault tolerant: a majority is both, so losing either stops the service");
  } else if (voters == 1) {
    log("warning: a single voting replica: no fault tolerance (a majority of one)");
  }
  return {};
}

Result<void> ReorgNode::Impl::create_entities() {
  const cd::Duration lease = milliseconds{config.lease_ms};
  cd::ParticipantOptions po;
  po.name = "cadre-reorgd/" + config.replica_id;
  po.user_data = "reorgd/" + config.replica_id;
  auto pp = cd::Participant::create(config.domain_id, po);
  if (!pp) return fail(pp.error().code, "participant (domain {}): {}", config.domain_id, pp.error().message);
  participant.emplace(std::move(*pp));
  const cd::Participant& p = *participant;

#define CADRE_TRY_EMPLACE(slot, expr)                                   \
  do {                                                                  \
    auto r_ = (expr);                                                   \
    if (!r_) return fail(r_.error().code, "{}", r_.error().message);    \
    (slot).emplace(std::move(*r_));                                     \
  } while (false)

  CADRE_TRY_EMPLACE(agents_topic, cd::Topic<cadre_AgentState>::create(p, cd::kAgentsTopic, cadre_AgentState_desc,
                                                                       cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(events_topic,
                    cd::Topic<cadre_Event>::create(p, cd::kEventsTopic, cadre_Event_desc, cd::profiles::queue_topic()));
  CADRE_TRY_EMPLACE(commands_topic, cd::Topic<cadre_OperatorCommand>::create(p, cd::kCommandsTopic,
                                                                             cadre_OperatorCommand_desc,
                                                                             cd::profiles::queue_topic()));
  CADRE_TRY_EMPLACE(goals_topic, cd::Topic<cadre_GoalInstance>::create(p, cd::kGoalsTopic, cadre_GoalInstance_desc,
                                                                       cd::profiles::owned_topic()));
  CADRE_TRY_EMPLACE(assignments_topic,
                    cd::Topic<cadre_Assignment>::create(p, cd::kAssignmentsTopic, cadre_Assignment_desc,
                                                        cd::profiles::owned_topic()));
  CADRE_TRY_EMPLACE(acks_topic,
                    cd::Topic<cadre_Ack>::create(p, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic()));
  CADRE_TRY_EMPLACE(objects_topic, cd::Topic<cadre_ObjectReport>::create(p, cd::kObjectsTopic, cadre_ObjectReport_desc,
                                                                         cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(replicas_topic, cd::Topic<cadre_ReplicaStatus>::create(p, cd::kReplicasTopic,
                                                                           cadre_ReplicaStatus_desc,
                                                                           cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(raft_topic, cd::Topic<cadre_RaftMessage>::create(p, cd::kRaftTopic, cadre_RaftMessage_desc,
                                                                      cd::profiles::raft_topic()));

  CADRE_TRY_EMPLACE(agents_reader, cd::Reader<cadre_AgentState>::create(p, *agents_topic));
  {
    auto t = cd::LivelinessTracker::attach(p, agents_reader->handle());
    if (!t) return fail(t.error().code, "agents liveliness: {}", t.error().message);
    agents_liveness = std::move(*t);
  }
  CADRE_TRY_EMPLACE(replicas_reader, cd::Reader<cadre_ReplicaStatus>::create(p, *replicas_topic));
  {
    auto t = cd::LivelinessTracker::attach(p, replicas_reader->handle());
    if (!t) return fail(t.error().code, "replicas liveliness: {}", t.error().message);
    replicas_liveness = std::move(*t);
  }
  CADRE_TRY_EMPLACE(raft_reader, cd::Reader<cadre_RaftMessage>::create(p, *raft_topic));
  CADRE_TRY_EMPLACE(raft_writer, cd::Writer<cadre_RaftMessage>::create(p, *raft_topic));
  CADRE_TRY_EMPLACE(status_writer, cd::Writer<cadre_ReplicaStatus>::create(
                                       p, *replicas_topic, cd::profiles::liveliness_writer(config.replica_id, lease)));
#undef CADRE_TRY_EMPLACE

  auto ws = cd::Waitset::create(p);
  if (!ws) return fail(ws.error().code, "waitset: {}", ws.error().message);
  waitset.emplace(std::move(*ws));
  for (dds_entity_t rd : {agents_reader->handle(), replicas_reader->handle(), raft_reader->handle()}) {
    auto rc = cd::ReadCondition::create(rd);
    if (!rc) return fail(rc.error().code, "read condition: {}", rc.error().message);
    conditions.push_back(std::move(*rc));
  }
  for (const auto& rc : conditions) {
    if (auto ok = waitset->attach(rc.handle(), kDataToken); !ok) return ok;
  }
  if (auto ok = waitset->attach(agents_liveness->condition(), kLivenessToken); !ok) return ok;
  if (auto ok = waitset->attach(replicas_liveness->condition(), kLivenessToken); !ok) return ok;
  return {};
}

Result<void> ReorgNode::Impl::open_inputs() {
  if (events_reader) return {};
  auto events = cd::Reader<cadre_Event>::create(*participant, *events_topic);
  if (!events) return fail(events.error().code, "{}", events.error().message);
  auto commands = cd::Reader<cadre_OperatorCommand>::create(*participant, *commands_topic);
  if (!commands) return fail(commands.error().code, "{}", commands.error().message);
  for (dds_entity_t rd : {events->handle(), commands->handle()}) {
    auto rc = cd::ReadCondition::create(rd);
    if (!rc) return fail(rc.error().code, "read condition: {}", rc.error().message);
    if (auto ok = waitset->attach(rc->handle(), kDataToken); !ok) return ok;
    input_conditions.push_back(std::move(*rc));
  }
  events_reader.emplace(std::move(*events));
  commands_reader.emplace(std::move(*commands));
  return {};
}

Result<void> ReorgNode::Impl::close_inputs() {
  for (const auto& rc : input_conditions) {
    if (auto ok = waitset->detach(rc.handle()); !ok) return ok;
  }
  input_conditions.clear();
  commands_reader.reset();
  events_reader.reset();
  return {};
}

std::optional<std::string> ReorgNode::Impl::unfit(const Agent& a) const {
  if (a.types.empty()) return std::string{"it has no agent type"};
  for (const auto& t : a.types) {
    if (config.org.find_type(t) == nullptr) return fmt::format("unknown agent type '{}'", t.value());
  }
  for (const auto& [cap, v] : a.possesses) {
    if (config.org.find_capability(cap) == nullptr) return fmt::format("unknown capability '{}'", cap.value());
  }
  return std::nullopt;
}

void ReorgNode::Impl::take_raft() {
  auto drained = raft_reader->for_each_taken([&](auto s) {
    if (!s.valid() || s->to != self_id) return;
    if (s->payload._length > kMaxRaftPayload || (s->payload._length > 0 && s->payload._buffer == nullptr)) {
      log(fmt::format("ignored a raft message of {} bytes from {:016x}", s->payload._length, s->from));
      return;
    }
    replica->deliver(std::string_view{reinterpret_cast<const char*>(s->payload._buffer),  // NOLINT: bytes
                                        s->payload._length});
  });
  if (!drained) log(fmt::format("raft: {}", drained.error().message));
}

void ReorgNode::Impl::take_agents() {
  for (const cd::LivenessEvent& e : agents_liveness->poll()) {
    log(fmt::format("agent '{}' liveliness {}", e.id, cd::to_string(e.change)));
  }
  auto drained = agents_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    auto m = wire::from_wire(s.data());
    if (!m) {
      const char* id = s->agent_id != nullptr ? s->agent_id : "";
      log(fmt::format("ignored agent state from '{}': {}", id, m.error().message));
      return;
    }
    agents_liveness->note_sample(s.publication_handle(), m->agent.id.value());
    // What the organization would reject is refused here, once per announcement: the leader
    // observes level-triggered and would otherwise propose the same rejected join again.
    if (auto why = unfit(m->agent)) {
      log(fmt::format("ignored agent state from '{}': {}", m->agent.id.value(), *why));
      announced.erase(m->agent.id);
      return;
    }
    announced[m->agent.id] = std::move(m->agent);
  });
  if (!drained) log(fmt::format("agents: {}", drained.error().message));
}

void ReorgNode::Impl::take_replicas() {
  for (const cd::LivenessEvent& e : replicas_liveness->poll()) {
    if (e.id != config.replica_id) log(fmt::format("replica '{}' liveliness {}", e.id, cd::to_string(e.change)));
  }
  auto drained = replicas_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    auto m = wire::from_wire(s.data());
    if (!m) {
      log(fmt::format("ignored replica status: {}", m.error().message));
      return;
    }
    if (m->replica.value() == config.replica_id) return;
    replicas_liveness->note_sample(s.publication_handle(), m->replica.value());
    peers[m->replica.value()] = std::move(*m);
  });
  if (!drained) log(fmt::format("replicas: {}", drained.error().message));
}

Result<void> ReorgNode::Impl::take_inputs(raft::ReplicaOutput& out) {
  if (!events_reader) return {};
  auto drain = [&](auto& reader, const char* what, auto sender_of) {
    auto drained = reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) {
        const char* sender = sender_of(s.data());
        log(fmt::format("ignored {} {} from '{}': {}", what, s->seq, sender != nullptr ? sender : "",
                        m.error().message));
        return;
      }
      if constexpr (std::is_same_v<std::decay_t<decltype(*m)>, wire::CommandMessage>) {
        if (wire::is_membership(m->kind)) {
          using M = raft::Replica::Membership;
          const M change = m->kind == wire::CommandKind::kAddReplica       ? M::kAdd
                         : m->kind == wire::CommandKind::kPromoteReplica ? M::kPromote
                                                                         : M::kRemove;
          replica->change_membership(wire::to_envelope(*m), change, m->replica, out);
          return;
        }
      }
      replica->offer(wire::to_envelope(*m), out);
    });
    if (!drained) log(fmt::format("{}s: {}", what, drained.error().message));
  };
  drain(events_reader, "event", [](const auto& sample) { return sample.source_id; });
  drain(commands_reader, "command", [](const auto& sample) { return sample.console_id; });
  return {};
}

Result<ReorgNode::Impl::LeaderWriters> ReorgNode::Impl::leader_writers(std::uint64_t term) const {
  const auto owned = cd::profiles::replica_writer(config.replica_id, strength_of(term));
  const cd::Participant& p = *participant;
  auto g = cd::Writer<cadre_GoalInstance>::create(p, *goals_topic, owned);
  if (!g) return fail(g.error().code, "goals writer: {}", g.error().message);
  auto a = cd::Writer<cadre_Assignment>::create(p, *assignments_topic, owned);
  if (!a) return fail(a.error().code, "assignments writer: {}", a.error().message);
  auto k = cd::Writer<cadre_Ack>::create(p, *acks_topic, owned);
  if (!k) return fail(k.error().code, "acks writer: {}", k.error().message);
  return LeaderWriters{term, std::move(*g), std::move(*a), std::move(*k)};
}

// A follower keeps idle writers for the next term ready (see LeaderWriters); a leader none.
// Made for term t + 1 while it follows a known leader of term t, and kept while no leader is
// known: a candidate has already moved to t + 1 (or beyond, after a split vote) by the time
// it wins, and a standby set for a term it does not win is simply not used (become_leader).
Result<void> ReorgNode::Impl::prepare_standby(std::uint64_t term) {
  if (led_term != 0 || !config.standby_writers) {
    standby.reset();
    return {};
  }
  if (term == 0 || (standby && standby->term == term + 1)) return {};
  if (standby && consensus().leader_name().empty()) return {};  // an election: keep it
  standby.reset();
  auto w = leader_writers(term + 1);
  if (!w) return std::unexpected(w.error());
  standby.emplace(std::move(*w));
  return {};
}

Result<void> ReorgNode::Impl::become_leader(std::uint64_t term) {
  std::optional<LeaderWriters> w;
  if (standby && standby->term == term) w.emplace(std::move(*standby));  // matched already
  standby.reset();
  writers_in_advance = w.has_value();
  if (!w) {
    auto fresh = leader_writers(term);
    if (!fresh) return std::unexpected(fresh.error());
    w.emplace(std::move(*fresh));
  }
  auto o = cd::Writer<cadre_ObjectReport>::create(*participant, *objects_topic,
                                                  cd::profiles::sender_writer(config.replica_id));
  if (!o) return fail(o.error().code, "objects writer: {}", o.error().message);
  goals_writer.emplace(std::move(w->goals));
  assignments_writer.emplace(std::move(w->assignments));
  acks_writer.emplace(std::move(w->acks));
  objects_writer.emplace(std::move(*o));
  published_objects.clear();
  objects_seen = 0;
  objects_merged_seen = 0;
  if (auto ok = open_inputs(); !ok) return ok;
  led_term = term;
  ready = false;
  return {};
}

void ReorgNode::Impl::step_down() {
  // The new leader's writers own every instance it writes; this replica's stop here.
  final_goals.clear();
  final_goal_set.clear();
  acked.clear();
  objects_writer.reset();
  acks_writer.reset();
  assignments_writer.reset();
  goals_writer.reset();
  (void)close_inputs();
  led_term = 0;
  ready = false;
}

Result<void> ReorgNode::Impl::write_goal(const GoalInstance& g) {
  auto w = wire::to_wire(wire::GoalMessage{led_term, g});
  if (auto ok = goals_writer->write(*w); !ok) return ok;
  if (is_final(g.state) && final_goal_set.insert(g.id.value).second) final_goals.push_back(g.id.value);
  while (final_goal_set.size() > config.kept_final_goals) {
    const std::uint64_t oldest = final_goals.front();
    final_goals.pop_front();
    if (!final_goal_set.contains(oldest)) continue;
    if (auto ok = unregister_goal(oldest); !ok) return ok;
  }
  // Ids archived meanwhile leave the deque in one pass once they are half of it (amortized O(1)).
  if (final_goals.size() > 2 * final_goal_set.size() + 64) {
    std::erase_if(final_goals, [&](std::uint64_t id) { return !final_goal_set.contains(id); });
  }
  return {};
}

Result<void> ReorgNode::Impl::unregister_goal(std::uint64_t id) {
  // Only the key matters to an unregister; the strings are set so that nothing is NULL.
  cd::OwnedSample<cadre_GoalInstance> key{cadre_GoalInstance_desc};
  key->goal_id = id;
  key->goal_class = dds_string_dup("");
  final_goal_set.erase(id);
  published_goals.erase(GoalId{id});
  return goals_writer->unregister(*key);
}

// A sender's acks from this leader never go back: one lower than the last written for the same
// incarnation (results drained after a duplicate's ack from a later state) says nothing new.
Result<void> ReorgNode::Impl::write_ack(const Ack& a) {
  if (!acks_writer) return {};
  if (a.min_incarnation == 0) {
    auto [it, fresh] = acked.try_emplace(a.source, a.incarnation, a.watermark);
    if (!fresh) {
      auto& [incarnation, watermark] = it->second;
      if (incarnation == a.incarnation && a.watermark < watermark) return {};
      incarnation = a.incarnation;
      watermark = a.watermark;
    }
    if (acked.size() > kMaxAckedSenders) {
      std::erase_if(acked, [&](const auto& e) { return !state().sender(e.first).has_value(); });
      if (acked.size() > kMaxAckedSenders) acked.clear();  // (more live senders than the table holds)
    }
  }
  auto w = wire::to_wire(wire::AckMessage{wire::SenderId{a.source}, a.watermark, led_term,
                                          wire::ReplicaId{config.replica_id}, a.rejected_seq, a.reason, a.incarnation,
                                          a.min_incarnation});
  return acks_writer->write(*w);
}

Result<void> ReorgNode::Impl::publish_all() {
  published_goals.clear();
  published_assignments.clear();
  for (const auto& [id, g] : state().control().goals().instances()) {
    if (auto ok = write_goal(g); !ok) return ok;
    published_goals[id] = g.state;
  }
  return publish_assignments();
}

Result<void> ReorgNode::Impl::publish_goals(const std::vector<GoalId>& changed) {
  const GoalTree& tree = state().control().goals();
  for (GoalId id : changed) {
    const GoalInstance* g = tree.find(id);
    if (g == nullptr) continue;
    auto it = published_goals.find(id);
    if (it != published_goals.end() && it->second == g->state) continue;
    if (auto ok = write_goal(*g); !ok) return ok;
    published_goals[id] = g->state;
  }
  return {};
}

// The component's assignments (in goal order) against what was published (in goal order), in one pass.
Result<void> ReorgNode::Impl::publish_assignments() {
  std::vector<Assignment> now_a = state().control().assignments();
  auto by_goal = [](const Assignment& x, const Assignment& y) { return x.goal < y.goal; };
  if (!std::is_sorted(now_a.begin(), now_a.end(), by_goal)) std::sort(now_a.begin(), now_a.end(), by_goal);
  const GoalTree& tree = state().control().goals();
  std::vector<GoalId> withdrawn;
  std::map<GoalId, Assignment> published;
  auto pub = published_assignments.begin();
  for (const Assignment& a : now_a) {
    while (pub != published_assignments.end() && pub->first < a.goal) withdrawn.push_back((pub++)->first);
    const bool same = pub != published_assignments.end() && pub->first == a.goal && pub->second == a;
    if (pub != published_assignments.end() && pub->first == a.goal) ++pub;
    if (!same) {
      wire::AssignmentMessage m{led_term, a, {}, {}};
      if (const GoalInstance* g = tree.find(a.goal)) {
        m.goal_class = g->cls;
        m.params = g->params;
      }
      auto w = wire::to_wire(m);
      if (auto ok = assignments_writer->write(*w); !ok) return ok;
    }
    published.emplace_hint(published.end(), a.goal, a);
  }
  for (; pub != published_assignments.end(); ++pub) withdrawn.push_back(pub->first);
  published_assignments = std::move(published);
  for (const GoalId& g : withdrawn) {
    // Only the key matters to a dispose; the strings are set so that nothing is NULL.
    cd::OwnedSample<cadre_Assignment> key{cadre_Assignment_desc};
    key->goal_id = g.value;
    key->epoch = led_term;
    key->agent_id = dds_string_dup("");
    key->role_id = dds_string_dup("");
    key->goal_class = dds_string_dup("");
    if (auto ok = assignments_writer->dispose(*key); !ok) return ok;
    if (auto ok = assignments_writer->unregister(*key); !ok) return ok;  // readers have seen it disposed
  }
  return {};
}

// The team's object table (the organization's `objects:`) on cadre/objects, one report per
// object as the table has it: its refined position, its last reporter, and whether a live goal
// still works on it (suspicious) or none does any more (unknown to the service: the goals'
// outcome says what it was). Written when the table or the goals changed, and only what differs.
Result<void> ReorgNode::Impl::publish_objects(bool goals_changed) {
  const ObjectTable& table = state().objects();
  if (!objects_writer || !table.policy() || table.objects().empty()) return {};
  if (!goals_changed && table.objects().size() == objects_seen && table.merged() == objects_merged_seen) return {};
  objects_seen = table.objects().size();
  objects_merged_seen = table.merged();
  // The objects that a live goal carries.
  std::set<std::string, std::less<>> worked_on;
  const std::string& id_param = table.policy()->id_param;
  for (const auto& [id, g] : state().control().goals().instances()) {
    if (is_final(g.state)) continue;
    auto it = g.params.find(id_param);
    if (it == g.params.end()) continue;
    if (const auto* name = std::get_if<std::string>(&it->second)) worked_on.insert(*name);
  }
  for (const auto& [n, o] : table.objects()) {
    wire::ObjectReportMessage m;
    m.object = wire::ObjectId{o.id};
    m.position = o.position;
    m.classification = worked_on.contains(o.id) ? wire::ObjectClass::kSuspicious : wire::ObjectClass::kUnknown;
    m.confidence = 0.0;
    const std::string_view reporter = o.last_reporter;
    m.reported_by = AgentId{std::string{reporter.starts_with("bridge/") ? reporter.substr(7) : reporter}};
    auto it = published_objects.find(o.id);
    if (it != published_objects.end() && it->second == m) continue;
    auto w = wire::to_wire(m);
    if (auto ok = objects_writer->write(*w); !ok) return ok;
    published_objects.insert_or_assign(o.id, std::move(m));
  }
  // Objects the table let go (the oldest, beyond kMaxObjects) leave the record too.
  if (published_objects.size() > table.objects().size()) {
    std::erase_if(published_objects, [&](const auto& e) { return !table.contains(e.first); });
  }
  return {};
}

// What a step produced: archived goals (every replica); acks, goals and assignments (the leader).
Result<void> ReorgNode::Impl::publish(raft::ReplicaOutput& out) {
  for (const std::string& line : out.log) log(line);
  for (const Notice& notice : out.notices) log(fmt::format("notice {} ({}): {}", notice.on, notice.action, notice.text));
  if (!out.archived.empty()) {
    std::vector<std::pair<std::uint64_t, std::string>> docs;
    docs.reserve(out.archived.size());
    for (const GoalInstance& g : out.archived) docs.emplace_back(g.id.value, encode(g).dump());
    if (auto ok = store->archive_goals(docs); !ok) {
      return fail(ok.error().code, "journal {}: archive: {}", config.journal_path, ok.error().message);
    }
  }
  if (out.stepped_down && led_term != 0) step_down();
  if (out.became_leader || (led_term != 0 && out.term != led_term)) {
    if (led_term != 0) step_down();
    if (auto ok = become_leader(out.term); !ok) return ok;
  }
  if (auto ok = prepare_standby(out.term); !ok) return ok;
  if (led_term == 0) return {};
  for (const Ack& a : out.acks) {
    if (auto ok = write_ack(a); !ok) return ok;
  }
  if (!out.leader) return {};
  ready = true;
  for (const GoalInstance& g : out.archived) {
    if (auto ok = unregister_goal(g.id.value); !ok) return ok;
  }
  if (out.publish_all) {
    log(fmt::format("leader of term {}: publishing {} goals and {} assignments ({})", led_term,
                    state().control().goals().instances().size(), state().control().assignments().size(),
                    writers_in_advance ? "writers opened in the previous term" : "writers opened now"));
    if (auto ok = publish_all(); !ok) return ok;
    return publish_objects(true);
  }
  if (auto ok = publish_goals(out.goals_changed); !ok) return ok;
  if (auto ok = out.assignments_changed ? publish_assignments() : Result<void>{}; !ok) return ok;
  return publish_objects(!out.goals_changed.empty());
}

void ReorgNode::Impl::check_digests() {
  const std::uint64_t index = state().applied_index();
  const std::int64_t t = now();
  if (quiet_index != index) {
    quiet_index = index;
    quiet_since_ms = t;
    return;
  }
  if (t - quiet_since_ms < kDigestQuietMs) return;
  if (digest_index != index) {
    digest_value = digests(state());
    digest_index = index;
  }
  if (led_term != 0) return;
  // A follower at the index for which the leader reports digests compares its own, once.
  for (const auto& [id, p] : peers) {
    if (!p.primary || p.last_index != index || p.state_digest == 0 || compared_index == index) continue;
    compared_index = index;
    if (p.state_digest == digest_value.state && p.applied_digest == digest_value.senders) continue;
    ++divergences;
    log(fmt::format("error: replica {} differs from leader {} at log index {} (state digest {:016x}, leader's "
                    "{:016x}; senders {:016x}, leader's {:016x})",
                    config.replica_id, id, index, digest_value.state, p.state_digest, digest_value.senders,
                    p.applied_digest));
  }
}

void ReorgNode::Impl::log_stuck() {
  if (led_term == 0) return;
  const std::int64_t t = now();
  if (t - last_stuck_log_ms < 10'000) return;
  auto stuck = replica->stuck(t);
  if (stuck.empty()) return;
  last_stuck_log_ms = t;
  for (const StuckSender& s : stuck) {
    log(fmt::format("sender '{}' (incarnation {}): waiting for its input {}; {} later inputs wait from {} on",
                    s.source, s.incarnation, s.expected, s.waiting, s.lowest));
    if (auto rec = state().sender(s.source); rec && rec->incarnation == s.incarnation) {
      (void)write_ack(Ack{s.source, s.incarnation, rec->watermark, led_term, 0, {}, 0});
    }
  }
}

Result<void> ReorgNode::Impl::publish_status(bool force) {
  wire::ReplicaStatusMessage m;
  m.replica = wire::ReplicaId{config.replica_id};
  m.epoch = consensus().term();
  m.primary = led_term != 0 && ready;
  m.last_index = state().applied_index();
  m.commit_index = consensus().commit_index();
  m.leader = wire::ReplicaId{consensus().leader_name()};
  if (digest_index == m.last_index) {
    m.applied_digest = digest_value.senders;
    m.state_digest = digest_value.state;
  }
  for (const raft::Member& mem : consensus().configuration()) m.members.push_back(mem.name + ":" + role_name(mem.role));
  const std::int64_t t = now();
  // A changed status at once; an unchanged one now and then (it also renews liveliness).
  if (!force && last_status && *last_status == m && t - last_status_ms < 1000) return {};
  auto w = wire::to_wire(m);
  if (auto ok = status_writer->write(*w); !ok) return ok;
  last_status = std::move(m);
  last_status_ms = t;
  return {};
}

void ReorgNode::Impl::flush_writers() {
  auto flush = [](const auto& w) {
    if (w) w->flush();
  };
  flush(raft_writer);
  flush(acks_writer);
  flush(goals_writer);
  flush(assignments_writer);
  flush(status_writer);
}

// Liveliness is asserted between the phases of an iteration whenever lease/5 has passed.
Result<void> ReorgNode::Impl::keep_alive() {
  const std::int64_t t = now();
  progress_ms.store(steady_ms());
  if (t - last_assert_ms < period_ms()) return {};
  if (auto ok = participant->assert_liveliness(); !ok) return ok;
  last_assert_ms = t;
  return {};
}

ReorgNode::ReorgNode() : impl_(std::make_unique<Impl>()) {}
ReorgNode::~ReorgNode() { shutdown(); }

Result<void> ReorgNode::configure(NodeConfig config) {
  if (impl_->configured) return fail(ErrorCode::kConflict, "ReorgNode::configure: already configured");
  if (config.replica_id.empty()) return fail(ErrorCode::kInvalidInput, "replica id: must not be empty");
  if (config.replicas.empty()) config.replicas = {config.replica_id};
  if (config.join) config.replicas = {config.replica_id};
  if (std::find(config.replicas.begin(), config.replicas.end(), config.replica_id) == config.replicas.end()) {
    return fail(ErrorCode::kInvalidInput, "replicas: the list does not name this replica '{}'", config.replica_id);
  }
  {
    std::set<std::uint64_t> ids;
    for (const auto& r : config.replicas) {
      if (r.empty() || r.size() > 64) return fail(ErrorCode::kInvalidInput, "replicas: '{}' is not a replica name", r);
      if (!ids.insert(raft::server_id(r)).second) {
        return fail(ErrorCode::kInvalidInput, "replicas: '{}' is named twice (or collides with another name)", r);
      }
    }
  }
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  if (config.election_timeout_ms < 2 * config.heartbeat_ms || config.heartbeat_ms == 0) {
    return fail(ErrorCode::kInvalidInput, "raft: the election timeout ({} ms) must be at least twice the heartbeat ({} ms)",
                config.election_timeout_ms, config.heartbeat_ms);
  }
  if (config.journal_path.empty()) return fail(ErrorCode::kInvalidInput, "journal: a path is required");
  if (!config.clock) {
    config.clock = [] {
      return std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  if (!config.utc_clock) {
    config.utc_clock = [] {
      return std::chrono::duration_cast<milliseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    };
  }
  if (!config.log) {
    config.log = [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
      std::fflush(stderr);
    };
  }
  impl_->config = std::move(config);
  if (auto ok = impl_->open_journal(); !ok) return ok;
  if (auto ok = impl_->create_entities(); !ok) {
    shutdown();
    return ok;
  }
  if (auto ok = impl_->start_raft(); !ok) {
    shutdown();
    return ok;
  }
  impl_->configured = true;
  impl_->start_liveliness_thread();
  auto ok = impl_->publish_status(true);
  impl_->flush_writers();
  return ok;
}

Result<void> ReorgNode::iterate() {
  Impl& n = *impl_;
  if (!n.configured) return fail(ErrorCode::kConflict, "ReorgNode: not configured");
  const std::int64_t wait = std::clamp<std::int64_t>(n.consensus().next_due_ms() - n.now(), 1, n.period_ms());
  auto fired = n.waitset->wait(milliseconds{wait});
  if (!fired) return fail(fired.error().code, "waitset: {}", fired.error().message);
  n.progress_ms.store(steady_ms());

  n.take_raft();
  n.take_agents();
  n.take_replicas();
  raft::ReplicaOutput early;  // acks for duplicates, taken before the step
  if (auto ok = n.take_inputs(early); !ok) return ok;
  raft::AgentView view{&n.announced, {}};
  for (const auto& [id, a] : n.announced) {
    if (n.agents_liveness->is_alive(id.value())) view.alive.insert(id);
  }
  raft::ReplicaOutput out = n.replica->step(view);
  if (out.fatal) {
    for (const std::string& line : out.log) n.log(line);
    return fail(ErrorCode::kIo, "{}", *out.fatal);  // cadre-reorgd exits 1; systemd restarts it
  }
  // The duplicates' acks (from the state before the step) after the step's own.
  out.acks.insert(out.acks.end(), early.acks.begin(), early.acks.end());
  out.log.insert(out.log.begin(), early.log.begin(), early.log.end());
  if (auto ok = n.keep_alive(); !ok) return ok;
  if (auto ok = n.publish(out); !ok) return ok;
  n.check_digests();
  n.log_stuck();
  if (auto ok = n.publish_status(false); !ok) return ok;
  n.flush_writers();
  return n.keep_alive();
}

Result<void> ReorgNode::run(const std::atomic<bool>& stop, const std::function<void()>& on_iteration) {
  while (!stop.load()) {
    if (auto ok = iterate(); !ok) return ok;
    if (on_iteration) on_iteration();
  }
  return {};
}

void ReorgNode::shutdown() {
  Impl& n = *impl_;
  n.stop_liveliness_thread();  // before the participant it asserts
  if (n.replica) n.replica->close();
  n.waitset.reset();
  n.conditions.clear();
  n.input_conditions.clear();
  n.agents_liveness.reset();  // before the participant
  n.replicas_liveness.reset();
  n.status_writer.reset();
  n.standby.reset();
  n.acks_writer.reset();
  n.objects_writer.reset();
  n.assignments_writer.reset();
  n.goals_writer.reset();
  n.raft_writer.reset();
  n.raft_reader.reset();
  n.replicas_reader.reset();
  n.commands_reader.reset();
  n.events_reader.reset();
  n.agents_reader.reset();
  n.raft_topic.reset();
  n.replicas_topic.reset();
  n.acks_topic.reset();
  n.assignments_topic.reset();
  n.goals_topic.reset();
  n.objects_topic.reset();
  n.commands_topic.reset();
  n.events_topic.reset();
  n.agents_topic.reset();
  if (n.participant) {
    (void)n.participant->reset();
    n.participant.reset();
  }
  n.replica.reset();
  n.transport.reset();
  n.configured = false;
}

bool ReorgNode::primary() const { return impl_->led_term != 0 && impl_->ready; }
std::uint64_t ReorgNode::epoch() const { return impl_->replica ? impl_->replica->term() : 0; }
std::uint64_t ReorgNode::applied_index() const { return impl_->replica ? impl_->replica->state().applied_index() : 0; }

}  // namespace cadre::reorg::node
