#include "cadre/reorg/dds/reorg_node.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <deque>
#include <cstdio>
#include <set>
#include <span>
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
#include "cadre/reorg/control.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/reorg/journal.hpp"
#include "cadre/reorg/journal/sqlite_journal.hpp"
#include "cadre/reorg/service.hpp"

namespace cadre::reorg::node {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;
using std::chrono::milliseconds;

namespace {

constexpr dds_attach_t kDataToken = 1;

// The liveliness thread's clock (not NodeConfig::clock, which a test may drive from its thread).
std::int64_t steady_ms() {
  return std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
constexpr dds_attach_t kLivenessToken = 2;

template <typename T>
Result<void> lift(Result<T>& r, std::string_view what) {
  if (r) return {};
  return fail(r.error().code, "{}: {}", what, r.error().message);
}

}  // namespace

struct ReorgNode::Impl {
  NodeConfig config;
  std::unique_ptr<SqliteJournal> journal;
  std::optional<ReorgService> service;

  std::optional<cd::Participant> participant;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic;
  std::optional<cd::Topic<cadre_Event>> events_topic;
  std::optional<cd::Topic<cadre_OperatorCommand>> commands_topic;
  std::optional<cd::Topic<cadre_GoalInstance>> goals_topic;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic;
  std::optional<cd::Topic<cadre_Ack>> acks_topic;
  std::optional<cd::Topic<cadre_ReplicaStatus>> replicas_topic;
  std::optional<cd::Topic<cadre_LogBatch>> log_topic;
  std::optional<cd::Topic<cadre_Snapshot>> snapshots_topic;

  std::optional<cd::Reader<cadre_AgentState>> agents_reader;
  std::optional<cd::Reader<cadre_Event>> events_reader;
  std::optional<cd::Reader<cadre_OperatorCommand>> commands_reader;
  std::optional<cd::Reader<cadre_ReplicaStatus>> replicas_reader;
  std::optional<cd::Reader<cadre_LogBatch>> log_reader;
  std::optional<cd::Reader<cadre_Snapshot>> snapshots_reader;
  // Goals, assignments, acks and snapshots are written only by the primary, through writers it
  // creates when it takes over, with ownership strength = its epoch: the newest primary always
  // owns every instance it writes, and a replica that steps down deletes them (open_owned).
  std::optional<cd::Writer<cadre_GoalInstance>> goals_writer;
  std::optional<cd::Writer<cadre_Assignment>> assignments_writer;
  std::optional<cd::Writer<cadre_Ack>> acks_writer;
  std::optional<cd::Writer<cadre_ReplicaStatus>> status_writer;
  std::optional<cd::Writer<cadre_LogBatch>> log_writer;
  std::optional<cd::Writer<cadre_Snapshot>> snapshots_writer;
  std::uint64_t owned_epoch = 0;  // the epoch the owned writers were created for (0: none)
  bool owned_written = false;     // they have written (this replica was primary with them)

  std::unique_ptr<cd::LivelinessTracker> agents_liveness;
  std::unique_ptr<cd::LivelinessTracker> replicas_liveness;
  std::vector<cd::ReadCondition> conditions;
  std::vector<cd::ReadCondition> input_conditions;  // of events_reader and commands_reader, while open
  std::optional<cd::Waitset> waitset;

  std::map<AgentId, Agent> announced;                // latest valid state per agent
  std::map<std::string, ReplicaView> peers;          // other replicas, last status
  std::map<std::uint64_t, LogEntry> pending_entries; // from the primary, by index
  std::deque<Envelope> inbox;                        // events and commands not yet stepped
  // Inputs per step (one batch): adapted so that a step stays within lease/4, between
  // kMinInputsPerStep and kMaxInputsPerStep (liveliness is asserted between steps).
  static constexpr std::size_t kMinInputsPerStep = 32;
  static constexpr std::size_t kMaxInputsPerStep = 8192;
  std::size_t inputs_per_step = kMinInputsPerStep;
  std::optional<wire::SnapshotMessage> pending_snapshot;  // the newest from a primary
  std::map<std::uint64_t, std::uint64_t> written_log;  // log batches this primary still maintains: first -> last index
  std::uint64_t written_entries = 0;                   // entries in them
  std::int64_t last_snapshot_sent_ms = -1000000;
  std::optional<wire::ReplicaStatusMessage> last_status;
  std::int64_t last_assert_ms = 0;
  std::int64_t last_status_ms = 0;
  bool configured = false;

  void log(const std::string& line) const { config.log(line); }
  [[nodiscard]] std::int64_t now() const { return config.clock(); }
  [[nodiscard]] std::int64_t period_ms() const { return std::max<std::int64_t>(1, config.lease_ms / 5); }

  Result<void> recover_or_start();
  Result<void> create_entities();
  [[nodiscard]] std::optional<std::string> unfit(const Agent& a) const;
  void take_agents();
  // Events and commands are read by the primary, and by a backup that sees no live primary (it
  // may take over in this step). A backup that follows a live primary has no readers for them:
  // it would drop them (it orders nothing; the senders resend to a new primary), and receiving
  // every input on every backup cost each backup 8 % of its CPU and each sender one send per
  // replica.
  [[nodiscard]] bool wants_inputs() const;
  Result<void> open_inputs();
  Result<void> close_inputs();
  std::vector<Envelope> take_inputs();
  void take_replicas();
  void take_log();
  void take_snapshots();
  static constexpr std::size_t kKeptLogInstances = 4096;
  // The goals writer keeps its final goals (achieved, failed, obviated, removed) registered, so
  // that a reader that joins late gets them from its history, until config.kept_final_goals newer
  // final goals exist; then it unregisters them. (Registered instances made the primary's RSS grow
  // with every goal of a mission.) The core still holds every goal; the new primary of a
  // take-over writes them all again.
  std::deque<std::uint64_t> final_goals;           // registered final goal instances, oldest first
  std::unordered_set<std::uint64_t> final_goal_set;  // the same ids
  Result<void> unregister_old_final_goals();
  Result<void> open_owned(std::uint64_t epoch);
  void close_owned();
  Result<void> publish(const ServiceOutput& out);
  Result<void> forget_replicated_log();
  Result<void> forget_log();  // after stepping down: its entries are not the log any more
  Result<void> unregister_oldest_log();
  Result<void> send_snapshot();
  // The journal gets a snapshot after kSnapshotEvery entries, or kSnapshotEntriesPerGoal entries
  // per goal instance of the state if that is more: a snapshot costs O(state), so this keeps its
  // share O(1) per entry (a quarter of a goal's encoding), and recovery replays at most that many
  // entries after the snapshot. (At one entry per goal, snapshots took 13-20 % of each replica's
  // CPU under the 'cycle' load.)
  static constexpr std::uint64_t kSnapshotEvery = 4096;
  static constexpr std::uint64_t kSnapshotEntriesPerGoal = 4;
  std::uint64_t snapshot_index = 0;
  Result<void> maybe_snapshot();
  Result<void> publish_status(bool force);
  // Sends what the writers' writes left in their packets. Only a Cyclone config that batches
  // writes (Internal/WriteBatch: a step's samples in a few packets per reader) leaves anything;
  // cadre's configs do not set it (measured: no gain beyond the run-to-run spread).
  void flush_writers();
  Result<void> keep_alive();

  // Liveliness is asserted by a thread of its own every lease/5 while the main loop has made
  // progress (keep_alive) within the last 2 x lease: a replica in a long step on a loaded machine
  // is not declared dead, and a hung loop still is (within 3 x lease); kill -9 and SIGSTOP stop
  // the thread too. The main loop also asserts between its phases.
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

Result<void> ReorgNode::Impl::recover_or_start() {
  auto j = SqliteJournal::open(config.journal_path);
  if (!j) return fail(j.error().code, "journal {}: {}", config.journal_path, j.error().message);
  journal = std::move(*j);
  auto loaded = journal->load();
  if (!loaded) return fail(loaded.error().code, "journal {}: {}", config.journal_path, loaded.error().message);
  ServiceConfig sc{config.replica_id, config.strength, config.grace_ms, config.sync_timeout_ms, config.takeover_ms};
  sc.resend_after_ms = std::max<std::int64_t>(1, config.lease_ms / 2);  // a backup's status comes within that
  if (loaded->snapshot) {
    const std::uint64_t epoch = loaded->epoch;
    const std::size_t entries = loaded->entries.size();
    auto rl = recover(config.org, std::move(*loaded));
    if (!rl) return fail(rl.error().code, "journal {}: recovery failed: {}", config.journal_path, rl.error().message);
    log(fmt::format("recovered from {}: log index {}, {} entries after the snapshot, epoch {}", config.journal_path,
                    rl->last_index(), entries, epoch));
    snapshot_index = rl->last_index() - std::min<std::uint64_t>(rl->last_index(), entries);
    service.emplace(std::move(sc), config.org, std::move(*rl), *journal, epoch);
    return {};
  }
  ControlComponent cc{config.org};
  if (config.team) {
    for (const Agent& a : *config.team) {
      if (auto ok = cc.add_agent(a); !ok) return fail(ok.error().code, "team: {}", ok.error().message);
    }
  }
  ReplicaLog rl{std::move(cc)};
  auto started = rl.start();
  if (!started) return fail(started.error().code, "start: {}", started.error().message);
  if (auto ok = journal->save_snapshot(rl.snapshot(), 0); !ok) {
    return fail(ok.error().code, "journal {}: {}", config.journal_path, ok.error().message);
  }
  log(fmt::format("started organization {} afresh (journal {})", config.org.name, config.journal_path));
  service.emplace(std::move(sc), config.org, std::move(rl), *journal, 0);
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
  CADRE_TRY_EMPLACE(replicas_topic, cd::Topic<cadre_ReplicaStatus>::create(p, cd::kReplicasTopic,
                                                                           cadre_ReplicaStatus_desc,
                                                                           cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(log_topic,
                    cd::Topic<cadre_LogBatch>::create(p, cd::kLogTopic, cadre_LogBatch_desc, cd::profiles::queue_topic()));
  CADRE_TRY_EMPLACE(snapshots_topic, cd::Topic<cadre_Snapshot>::create(p, cd::kSnapshotsTopic, cadre_Snapshot_desc,
                                                                       cd::profiles::owned_topic()));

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
  CADRE_TRY_EMPLACE(log_reader, cd::Reader<cadre_LogBatch>::create(p, *log_topic));
  CADRE_TRY_EMPLACE(snapshots_reader, cd::Reader<cadre_Snapshot>::create(p, *snapshots_topic));

  CADRE_TRY_EMPLACE(log_writer, cd::Writer<cadre_LogBatch>::create(p, *log_topic,
                                                                    cd::profiles::sender_writer("reorgd/" + config.replica_id)));
  CADRE_TRY_EMPLACE(status_writer, cd::Writer<cadre_ReplicaStatus>::create(
                                       p, *replicas_topic, cd::profiles::liveliness_writer(config.replica_id, lease)));
#undef CADRE_TRY_EMPLACE

  auto ws = cd::Waitset::create(p);
  if (!ws) return fail(ws.error().code, "waitset: {}", ws.error().message);
  waitset.emplace(std::move(*ws));
  for (dds_entity_t rd : {agents_reader->handle(), replicas_reader->handle(), log_reader->handle(),
                          snapshots_reader->handle()}) {
    auto rc = cd::ReadCondition::create(rd);
    if (!rc) return fail(rc.error().code, "read condition: {}", rc.error().message);
    conditions.push_back(std::move(*rc));
  }
  for (const auto& rc : conditions) {
    if (auto ok = waitset->attach(rc.handle(), kDataToken); !ok) return ok;
  }
  if (auto ok = waitset->attach(agents_liveness->condition(), kLivenessToken); !ok) return ok;
  if (auto ok = waitset->attach(replicas_liveness->condition(), kLivenessToken); !ok) return ok;
  return open_inputs();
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

bool ReorgNode::Impl::wants_inputs() const {
  if (service->primary()) return true;
  return std::none_of(peers.begin(), peers.end(), [](const auto& p) { return p.second.alive && p.second.primary; });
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

Result<void> ReorgNode::Impl::maybe_snapshot() {
  const std::uint64_t index = service->log().last_index();
  const std::uint64_t every =
      std::max<std::uint64_t>(kSnapshotEvery, kSnapshotEntriesPerGoal * service->log().control().goals().instances().size());
  if (index < snapshot_index + every) return {};
  if (service->log().batch_open()) return {};  // a backup inside a batch: at its end
  if (auto ok = journal->save_snapshot(service->log().snapshot(), service->epoch()); !ok) {
    return fail(ok.error().code, "journal {}: {}", config.journal_path, ok.error().message);
  }
  snapshot_index = index;
  return {};
}

void ReorgNode::Impl::take_agents() {
  for (const cd::LivenessEvent& e : agents_liveness->poll()) {
    log(fmt::format("agent '{}' liveliness {}", e.id, cd::to_string(e.change)));
  }
  auto drained = agents_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;  // no writers / disposed: liveliness says whether it is gone
    auto m = wire::from_wire(s.data());
    if (!m) {
      const char* id = s->agent_id != nullptr ? s->agent_id : "";
      log(fmt::format("ignored agent state from '{}': {}", id, m.error().message));
      return;
    }
    agents_liveness->note_sample(s.publication_handle(), m->agent.id.value());
    // What the organization would reject is refused here, once per announcement: the service
    // is level-triggered and would otherwise journal the same rejected join every iteration.
    if (auto why = unfit(m->agent)) {
      log(fmt::format("ignored agent state from '{}': {}", m->agent.id.value(), *why));
      announced.erase(m->agent.id);
      return;
    }
    announced[m->agent.id] = std::move(m->agent);
  });
  if (!drained) log(fmt::format("agents: {}", drained.error().message));
}

std::vector<Envelope> ReorgNode::Impl::take_inputs() {
  std::vector<Envelope> out;
  if (!events_reader) return out;  // a backup that follows a live primary (wants_inputs)
  // Events and commands are drained the same way: map each valid sample, log what is refused.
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
      out.push_back(wire::to_envelope(*m));
    });
    if (!drained) log(fmt::format("{}s: {}", what, drained.error().message));
  };
  drain(events_reader, "event", [](const auto& sample) { return sample.source_id; });
  drain(commands_reader, "command", [](const auto& sample) { return sample.console_id; });
  return out;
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
    peers[m->replica.value()] = ReplicaView{m->replica.value(), m->epoch, m->primary, m->last_index, m->strength, true,
                                            m->needs_snapshot, ReplicaDigests{m->applied_digest, m->state_digest}};
  });
  if (!drained) log(fmt::format("replicas: {}", drained.error().message));
}

void ReorgNode::Impl::take_log() {
  auto drained = log_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    // A batch this replica has all of (its own, as the primary, or one sent again) is not
    // decoded. (The primary's reader gets its own writer's batches: 9 % of its CPU.)
    const std::uint32_t n = s->entries._length;
    if (n > 0 && n <= wire::kMaxLogBatch && s->first_index > 0 && s->first_index + (n - 1) <= service->log().last_index()) {
      return;
    }
    auto batch = wire::from_wire(s.data());
    if (!batch) {
      log(fmt::format("ignored log batch {}: {}", s->first_index, batch.error().message));
      return;
    }
    for (LogEntry& e : *batch) {
      if (e.index <= service->log().last_index()) continue;
      // Of two entries for one index (an old primary's and its successor's), the newer epoch's.
      auto it = pending_entries.find(e.index);
      if (it == pending_entries.end()) {
        pending_entries.emplace(e.index, std::move(e));
      } else if (e.epoch > it->second.epoch) {
        it->second = std::move(e);
      }
    }
    // Bounded: a backup this far behind installs a snapshot instead.
    while (pending_entries.size() > kKeptLogInstances * 2) pending_entries.erase(pending_entries.begin());
  });
  if (!drained) log(fmt::format("log: {}", drained.error().message));
}

void ReorgNode::Impl::take_snapshots() {
  auto drained = snapshots_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    auto m = wire::from_wire(s.data());
    if (!m) {
      log(fmt::format("ignored snapshot: {}", m.error().message));
      return;
    }
    if (m->from.value() == config.replica_id) return;
    if (!pending_snapshot || m->epoch > pending_snapshot->epoch ||
        (m->epoch == pending_snapshot->epoch && m->snapshot.last_index > pending_snapshot->snapshot.last_index)) {
      pending_snapshot = std::move(*m);
    }
  });
  if (!drained) log(fmt::format("snapshots: {}", drained.error().message));
}

// The primary keeps a log instance registered (so a backup that starts late receives it from
// the writer's history) until every live backup has it or it falls out of the core's tail; a
// backup that lags further gets a snapshot instead.
Result<void> ReorgNode::Impl::forget_replicated_log() {
  std::uint64_t everyone = service->log().last_index();
  for (const auto& [id, v] : peers) {
    if (v.alive && !v.primary && !v.needs_snapshot) everyone = std::min(everyone, v.last_index);
  }
  while (!written_log.empty() &&
         (written_log.begin()->second <= everyone || written_entries > kKeptLogInstances)) {
    if (auto ok = unregister_oldest_log(); !ok) return ok;
  }
  return {};
}

Result<void> ReorgNode::Impl::unregister_oldest_log() {
  cd::OwnedSample<cadre_LogBatch> key{cadre_LogBatch_desc};  // only the key matters
  const auto oldest = written_log.begin();
  key->first_index = oldest->first;
  if (auto ok = log_writer->unregister(*key); !ok) return ok;
  written_entries -= oldest->second - oldest->first + 1;
  written_log.erase(oldest);
  return {};
}

Result<void> ReorgNode::Impl::forget_log() {
  while (!written_log.empty()) {
    if (auto ok = unregister_oldest_log(); !ok) return ok;
  }
  return {};
}

Result<void> ReorgNode::Impl::send_snapshot() {
  const std::int64_t t = now();
  if (t - last_snapshot_sent_ms < std::max<std::int64_t>(1, config.lease_ms / 5)) return {};  // one per lease/5
  wire::SnapshotMessage m{wire::ReplicaId{config.replica_id}, service->epoch(), service->log().snapshot()};
  auto w = wire::to_wire(m);
  if (auto ok = snapshots_writer->write(*w); !ok) return ok;
  last_snapshot_sent_ms = t;
  log(fmt::format("sent a snapshot at log index {} to the backups that need it", m.snapshot.last_index));
  return {};
}

Result<void> ReorgNode::Impl::open_owned(std::uint64_t epoch) {
  close_owned();
  const auto strength = static_cast<std::int32_t>(std::min<std::uint64_t>(epoch, INT32_MAX));
  const auto owned = cd::profiles::replica_writer(config.replica_id, strength);
  const cd::Participant& p = *participant;
  auto g = cd::Writer<cadre_GoalInstance>::create(p, *goals_topic, owned);
  if (!g) return fail(g.error().code, "goals writer: {}", g.error().message);
  auto a = cd::Writer<cadre_Assignment>::create(p, *assignments_topic, owned);
  if (!a) return fail(a.error().code, "assignments writer: {}", a.error().message);
  auto k = cd::Writer<cadre_Ack>::create(p, *acks_topic, owned);
  if (!k) return fail(k.error().code, "acks writer: {}", k.error().message);
  auto s = cd::Writer<cadre_Snapshot>::create(p, *snapshots_topic, owned);
  if (!s) return fail(s.error().code, "snapshots writer: {}", s.error().message);
  goals_writer.emplace(std::move(*g));
  assignments_writer.emplace(std::move(*a));
  acks_writer.emplace(std::move(*k));
  snapshots_writer.emplace(std::move(*s));
  owned_epoch = epoch;
  return {};
}

void ReorgNode::Impl::close_owned() {
  final_goals.clear();
  final_goal_set.clear();
  snapshots_writer.reset();
  acks_writer.reset();
  assignments_writer.reset();
  goals_writer.reset();
  owned_epoch = 0;
}

Result<void> ReorgNode::Impl::unregister_old_final_goals() {
  while (final_goals.size() > config.kept_final_goals) {
    // Only the key matters to an unregister; the strings are set so that nothing is NULL.
    cd::OwnedSample<cadre_GoalInstance> key{cadre_GoalInstance_desc};
    key->goal_id = final_goals.front();
    key->goal_class = dds_string_dup("");
    if (auto ok = goals_writer->unregister(*key); !ok) return ok;
    final_goal_set.erase(final_goals.front());
    final_goals.pop_front();
  }
  return {};
}

Result<void> ReorgNode::Impl::publish(const ServiceOutput& out) {
  const std::uint64_t epoch = out.epoch;
  for (const GoalInstance& g : out.goals) {
    wire::GoalMessage m{epoch, g};
    auto w = wire::to_wire(m);
    if (auto ok = goals_writer->write(*w); !ok) return ok;
    if (is_final(g.state) && final_goal_set.insert(g.id.value).second) final_goals.push_back(g.id.value);
  }
  if (auto ok = unregister_old_final_goals(); !ok) return ok;
  const GoalTree& tree = service->log().control().goals();
  for (const Assignment& a : out.assignments) {
    wire::AssignmentMessage m{epoch, a, {}, {}};
    if (const GoalInstance* g = tree.find(a.goal)) {
      m.goal_class = g->cls;
      m.params = g->params;
    }
    auto w = wire::to_wire(m);
    if (auto ok = assignments_writer->write(*w); !ok) return ok;
  }
  for (const GoalId& g : out.withdrawn) {
    // Only the key matters to a dispose; the strings are set so that nothing is NULL.
    cd::OwnedSample<cadre_Assignment> key{cadre_Assignment_desc};
    key->goal_id = g.value;
    key->epoch = epoch;
    key->agent_id = dds_string_dup("");
    key->role_id = dds_string_dup("");
    key->goal_class = dds_string_dup("");
    if (auto ok = assignments_writer->dispose(*key); !ok) return ok;
    // Readers have seen it disposed; the writer need not keep the instance any more.
    if (auto ok = assignments_writer->unregister(*key); !ok) return ok;
  }
  for (const Ack& a : out.acks) {
    auto w = wire::to_wire(wire::AckMessage{wire::SenderId{a.source}, a.watermark, a.epoch,
                                            wire::ReplicaId{config.replica_id}, a.rejected_seq, a.reason});
    if (auto ok = acks_writer->write(*w); !ok) return ok;
  }
  // The step's entries in batches of at most kMaxLogBatch: one write each. (Entries re-sent to
  // a lagging backup may overlap earlier batches; readers take each index once.)
  const std::span<const LogEntry> entries{out.replicate};
  for (std::size_t from = 0; from < entries.size(); from += wire::kMaxLogBatch) {
    const auto chunk = entries.subspan(from, std::min(wire::kMaxLogBatch, entries.size() - from));
    auto w = wire::to_wire(chunk);
    if (auto ok = log_writer->write(*w); !ok) return ok;
    const std::uint64_t first = chunk.front().index;
    const std::uint64_t last = chunk.back().index;
    auto [it, fresh] = written_log.try_emplace(first, last);
    if (!fresh) {
      written_entries -= it->second - it->first + 1;
      it->second = last;
    }
    written_entries += last - first + 1;
  }
  if (out.send_snapshot) {
    if (auto ok = send_snapshot(); !ok) return ok;
  }
  return forget_replicated_log();
}

void ReorgNode::Impl::flush_writers() {
  auto flush = [](const auto& w) {
    if (w) w->flush();
  };
  flush(log_writer);
  flush(acks_writer);
  flush(goals_writer);
  flush(assignments_writer);
  flush(snapshots_writer);
  flush(status_writer);
}

Result<void> ReorgNode::Impl::publish_status(bool force) {
  const ReplicaView v = service->status();
  wire::ReplicaStatusMessage m{wire::ReplicaId{v.id}, v.epoch, v.primary, v.last_index, v.digests.applied,
                               v.digests.state, v.strength, v.needs_snapshot};
  const std::int64_t t = now();
  // A changed status at once; an unchanged one now and then (it also renews liveliness).
  if (!force && last_status && *last_status == m && t - last_status_ms < 1000) return {};
  auto w = wire::to_wire(m);
  if (auto ok = status_writer->write(*w); !ok) return ok;
  last_status = m;
  last_status_ms = t;
  return {};
}

ReorgNode::ReorgNode() : impl_(std::make_unique<Impl>()) {}
ReorgNode::~ReorgNode() { shutdown(); }

Result<void> ReorgNode::configure(NodeConfig config) {
  if (impl_->configured) return fail(ErrorCode::kConflict, "ReorgNode::configure: already configured");
  if (config.replica_id.empty()) return fail(ErrorCode::kInvalidInput, "replica id: must not be empty");
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  if (config.journal_path.empty()) return fail(ErrorCode::kInvalidInput, "journal: a path is required");
  if (!config.clock) {
    config.clock = [] {
      return std::chrono::duration_cast<milliseconds>(std::chrono::steady_clock::now().time_since_epoch()).count();
    };
  }
  if (!config.log) {
    config.log = [](const std::string& line) {
      std::fprintf(stderr, "%s\n", line.c_str());
      std::fflush(stderr);
    };
  }
  impl_->config = std::move(config);
  if (auto ok = impl_->recover_or_start(); !ok) return ok;
  if (auto ok = impl_->create_entities(); !ok) {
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
  auto fired = n.waitset->wait(milliseconds{n.period_ms()});
  if (!fired) return fail(fired.error().code, "waitset: {}", fired.error().message);
  n.progress_ms.store(steady_ms());

  n.take_agents();
  if (n.wants_inputs()) {
    if (auto ok = n.open_inputs(); !ok) return fail(ok.error().code, "inputs: {}", ok.error().message);
  } else if (n.events_reader) {
    if (auto ok = n.close_inputs(); !ok) return fail(ok.error().code, "inputs: {}", ok.error().message);
  }
  ServiceStep in;
  for (auto& e : n.take_inputs()) n.inbox.push_back(std::move(e));
  n.take_replicas();
  n.take_log();
  n.take_snapshots();
  in.now_ms = n.now();
  for (const auto& [id, agent] : n.announced) {
    if (n.agents_liveness->is_alive(id.value())) {
      in.alive.insert(id);
      in.agent_states.push_back(agent);
    }
  }
  for (auto& [id, view] : n.peers) {
    view.alive = n.replicas_liveness->is_alive(id);
    in.peers.push_back(view);
  }
  // A backup replays the primary's entries in index order, without gaps. They stay pending until
  // the service has them: one waiting for a snapshot replays the ones after it afterwards.
  std::uint64_t next = n.service->log().last_index() + 1;
  // As many as the primary would step at once (inputs_per_step), so that a step stays short.
  for (auto it = n.pending_entries.lower_bound(next);
       it != n.pending_entries.end() && it->first == next && in.entries.size() < n.inputs_per_step; ++it) {
    in.entries.push_back(it->second);
    ++next;
  }
  // At most inputs_per_step inputs per step, so that one step stays short (liveliness is
  // asserted between steps); the rest wait in the inbox, in arrival order.
  const std::size_t batch = std::min(n.inbox.size(), n.inputs_per_step);
  in.envelopes.assign(n.inbox.begin(), n.inbox.begin() + static_cast<std::ptrdiff_t>(batch));

  if (n.pending_snapshot && !n.service->primary()) {
    in.snapshot = n.pending_snapshot->snapshot;
    in.snapshot_epoch = n.pending_snapshot->epoch;
    n.pending_snapshot.reset();
  }

  const std::int64_t step_start = n.now();
  auto out = n.service->step(in);
  if (!out) return fail(out.error().code, "step: {}", out.error().message);
  // Fewer inputs next time if this step took over lease/4; more if it was full and took less
  // than lease/10 (a step's reasoning costs O(goals) once, then little per input).
  const std::int64_t took = n.now() - step_start;
  if (took * 4 > n.config.lease_ms) {
    n.inputs_per_step = std::max(Impl::kMinInputsPerStep, n.inputs_per_step / 2);
  } else if ((batch == n.inputs_per_step || in.entries.size() == n.inputs_per_step) && took * 10 < n.config.lease_ms) {
    n.inputs_per_step = std::min(Impl::kMaxInputsPerStep, n.inputs_per_step * 2);
  }
  n.pending_entries.erase(n.pending_entries.begin(), n.pending_entries.upper_bound(n.service->log().last_index()));
  if (out->primary) {
    n.inbox.erase(n.inbox.begin(), n.inbox.begin() + static_cast<std::ptrdiff_t>(batch));
  } else {
    n.inbox.clear();  // a backup orders nothing; the senders resend to the primary
  }
  if (auto ok = n.keep_alive(); !ok) return ok;
  for (const std::string& line : out->log) n.log(line);
  for (const Notice& notice : out->notices) {
    n.log(fmt::format("notice {} ({}): {}", notice.on, notice.action, notice.text));
  }
  if (out->took_over) n.log(fmt::format("primary now, epoch {}", out->epoch));
  if (out->primary) {
    if (n.owned_epoch != out->epoch) {
      if (auto ok = n.open_owned(out->epoch); !ok) return ok;
    }
    n.owned_written = true;
    if (auto ok = n.publish(*out); !ok) return ok;
    n.flush_writers();
  } else {
    if (n.owned_written) {
      n.close_owned();  // stepped down: the new primary's writers own everything
      n.owned_written = false;
      if (auto ok = n.forget_log(); !ok) return ok;
    }
    // A backup keeps (silent) writers ready with the strength of the epoch it would take over
    // with, so that readers have discovered them before a take-over: the first samples then
    // arrive at once instead of after a discovery round (measured: ~200 ms in 1 take-over of 5).
    std::uint64_t seen = n.service->epoch();
    for (const auto& [id, v] : n.peers) seen = std::max(seen, v.epoch);
    const std::uint64_t predicted = next_epoch(seen, n.config.strength);
    if (n.owned_epoch != predicted) {
      if (auto ok = n.open_owned(predicted); !ok) return ok;
    }
  }
  if (auto ok = n.keep_alive(); !ok) return ok;
  if (auto ok = n.maybe_snapshot(); !ok) return ok;
  if (auto ok = n.publish_status(false); !ok) return ok;
  n.flush_writers();
  return n.keep_alive();
}

// Liveliness is asserted between the phases of an iteration (step, publish, journal snapshot)
// whenever lease/5 has passed, so that no single long phase of a loaded replica lets it lapse.
Result<void> ReorgNode::Impl::keep_alive() {
  const std::int64_t t = now();
  progress_ms.store(steady_ms());
  if (t - last_assert_ms < period_ms()) return {};
  if (auto ok = participant->assert_liveliness(); !ok) return ok;
  last_assert_ms = t;
  return {};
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
  n.waitset.reset();
  n.conditions.clear();
  n.input_conditions.clear();
  n.agents_liveness.reset();  // before the participant
  n.replicas_liveness.reset();
  n.status_writer.reset();
  n.log_writer.reset();
  n.close_owned();
  n.snapshots_reader.reset();
  n.log_reader.reset();
  n.replicas_reader.reset();
  n.commands_reader.reset();
  n.events_reader.reset();
  n.agents_reader.reset();
  n.snapshots_topic.reset();
  n.log_topic.reset();
  n.replicas_topic.reset();
  n.acks_topic.reset();
  n.assignments_topic.reset();
  n.goals_topic.reset();
  n.commands_topic.reset();
  n.events_topic.reset();
  n.agents_topic.reset();
  if (n.participant) {
    (void)n.participant->reset();
    n.participant.reset();
  }
  n.configured = false;
}

bool ReorgNode::primary() const { return impl_->service && impl_->service->primary(); }
std::uint64_t ReorgNode::epoch() const { return impl_->service ? impl_->service->epoch() : 0; }

}  // namespace cadre::reorg::node
