// The simulation of raft_sim.hpp on libraft's OWN io: three servers of libraft 0.15's
// raft/fixture.h (its in-memory raft_io, its virtual clock, its network), each with cadre's
// ServiceFsm (through raft::FsmBinding), a minimal leader driver that keeps Replica's rule
// (intake per leader term, a barrier before the first proposal, tried again until it applies,
// acks only from what the leader applied), the same clients ("go" with a unique n, resent until acked), the same fault
// schedules mapped onto the fixture, and the same checker. So one seed can be run on the fixture's
// io and on CadreIo (raft_sim.hpp) and the safety results compared.
//
//   FixtureCluster c{seed};                  // or FixtureCluster{seed, Options{...}}
//   c.run_for(1000);                          // 1 ms steps of virtual time, inputs flowing
//   c.random_fault(); c.run_for(400); ...     // the fault alphabet of raft_sim's Cluster
//   c.calm(); while (!c.converged()) c.run_for(500, false);
//   EXPECT_EQ(c.check_final(), std::vector<std::string>{}) << c.schedule();
//
// How the fixture is driven. A fourth fixture server, in no configuration, ticks every 1 ms (its
// heartbeat timeout) and never takes part in Raft: its tick is this simulation's clock. step()
// fires the fixture's events (raft_fixture_step) up to and including that tick, then runs the
// drivers, the clients and the per-millisecond knobs at that time, as raft_sim's Cluster::step.
// The fault alphabet on the fixture (raft_sim's fault text is kept, so the two schedules of one
// seed compare as text):
//   kill/revive  raft_fixture_kill/revive. NOT a restart: the fixture cannot restart a server on
//                its store (its load() returns every entry it ever stored with start_index =
//                snapshot.index + 1 once a local snapshot exists, and it does not keep the
//                snapshot's configuration_index), so a killed server is frozen with its memory
//                and pending disk writes still complete. A revive of a server that is not dead
//                does nothing, as in raft_sim; a revived server's disk latency is 0 again (a new
//                process in raft_sim).
//   pause        also raft_fixture_kill/revive (no ticks, messages to and from it lost): the
//                fixture has no SIGSTOP; raft_sim drops the messages of a paused replica too.
//   disconnect, isolate, heal
//                raft_fixture_saturate both ways (silent loss, as raft_sim's cut). With
//                Options::partition_by_disconnect, raft_fixture_disconnect instead (the send
//                callback reports RAFT_NOCONNECTION); saturate/desaturate assert that the link is
//                connected, so the links are reconnected around kill, revive and loss.
//   disk_latency raft_fixture_set_disk_latency; a lower value waits until the server has no
//                append pending, since the fixture would complete later appends first (libraft
//                requires appends to complete in order).
//   disk_fault   server i's next write (append, set_term, set_vote, truncate, snapshot_put: what
//                raft_sim's MemoryRaftStore::fail_next fails) fails if it is an append i makes as
//                leader (RAFT_IOERR in the call: a shim on the fixture io's append method arms
//                raft_fixture_io_fault(i, 0, 1) just before it); any other write consumes the
//                fault without failing (IoShim::skipped_faults). Those other failures stop libraft
//                for good (RAFT_UNAVAILABLE), and io_fault alone cannot aim at one call (its
//                countdown counts sends too). On CadreIo every failed write makes the replica exit
//                and restart on its store (CadreIo::write_failure); the fixture cannot restart a
//                server, so here the fault exercises libraft's failed-leader-append path instead.
//                Options::disk_fault_waits_for_leadership keeps the fault armed until i leads
//                (its first leader append is then its barrier).
//   network      per-sender raft_fixture_set_network_latency drawn each ms in [lo, hi]; loss
//                emulated by saturating each directed link for one ms with probability `drop`
//                (the fixture drops saturated messages at delivery).
// The fixture's io->random() ignores min/max and returns a per-server value (1000 + 100 i by
// default; raft asserts it is within [T, 2T], so T = 300 needs it set): it is re-drawn every ms
// in [T, 2T] with raft_fixture_set_randomized_election_timeout, randomized as on CadreIo.
// raft_fixture_step's own checks abort the process on two leaders of one term and assert that a
// stable leader's log only grows (so no failed append of a leader may be reported in a callback:
// the shim fails it in the call). The fixture's snapshot_get leaves configuration_index
// uninitialized in 0.15; harmless here (one configuration, no membership change). Its truncate
// is not safe with appends pending (see shim_truncate): the shim keeps it within its array.
//
// Determinism: same seed and options, same run. The fault draws use one generator exactly as
// raft_sim's Cluster does (including one draw per process start), so the fault schedule equals
// raft_sim's for the same seed unless a raft_sim replica exited and was restarted (that restart
// draws too); the fixture's per-ms knobs use generators of their own.
// Thread-safety: none; one thread runs every cluster (several may live at once; the io shims
// share one table of pending appends).
#pragma once

#include "cadre/reorg/raft/libraft.hpp"

extern "C" {
#include <raft/fixture.h>
}

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cadre/reorg/intake.hpp"
#include "cadre/reorg/raft/consensus.hpp"
#include "cadre/reorg/raft/service_fsm.hpp"
#include "cadre/reorg/replicated.hpp"
#include "raft_sim_check.hpp"
#include "cadre/testing/models.hpp"

namespace cadre::reorg::fixture_sim {

inline constexpr unsigned kServers = 3;
inline constexpr unsigned kClock = kServers;  // fixture index of the 1 ms clock server

// The organization of raft_sim.hpp's sim_org() (the same definition: its "go" inputs create one
// "Go" goal instance each).
inline Organization sim_org() {
  Organization o;
  o.goals = testing::ModelBuilder{"Root"}
                .goal("Root", Decomposition::kAnd, {"Watch", "Go"})
                .leaf("Watch")
                .leaf("Go", {{"n", ParamType::kInt}})
                .event("go", {{"n", ParamType::kInt}})
                .trigger("Watch", "Go", "go")
                .build();
  o.capabilities = {{CapabilityId{"move"}, "", {}}, {CapabilityId{"ui"}, "", {}}};
  o.roles = {{RoleId{"Mover"}, {CapabilityId{"move"}}, {}, {{GoalClassId{"Go"}, 1.0}}, RcfKind::kMean, "", {}},
             {RoleId{"Watcher"}, {CapabilityId{"ui"}}, {}, {{GoalClassId{"Watch"}, 1.0}}, RcfKind::kMean, "", {}}};
  o.agent_types = {{AgentTypeId{"Robot"}, {{CapabilityId{"move"}, 1.0}}, "", {}},
                   {AgentTypeId{"Laptop"}, {{CapabilityId{"ui"}, 1.0}}, "", {}}};
  return o;
}

struct Options {
  std::size_t clients = 3;
  std::int64_t input_every_ms = 7;
  std::int64_t resend_every_ms = 40;
  unsigned election_timeout_ms = 300;
  unsigned heartbeat_ms = 50;
  unsigned install_snapshot_timeout_ms = 3000;  // ConsensusConfig's default, as raft_sim uses
  unsigned snapshot_threshold = 64;
  unsigned snapshot_trailing = 16;
  std::size_t max_inputs_per_command = 16;  // raft_sim's ReplicaConfig
  std::size_t max_in_flight = 4;
  bool unsafe_ack_before_commit = false;
  // false: no leader driver and no clients (a test drives raft itself, raw_apply()).
  bool drive = true;
  // false: every server keeps the randomized election timeout last set (set_election_timeouts).
  bool randomize_election_timeouts = true;
  bool partition_by_disconnect = false;
  bool disk_fault_waits_for_leadership = false;  // see disk_fault above
};

struct Client {
  std::string source;
  std::uint64_t incarnation = 1;
  std::uint64_t next_seq = 1;
  std::map<std::uint64_t, std::int64_t> unacked;  // seq -> n
  std::set<std::int64_t> acked;
  std::set<std::int64_t> sent;
  std::uint64_t highest_term_seen = 0;
};

// What the shim on a fixture server's raft_io keeps (libraft's io methods are C function
// pointers: the shim finds this through raft->data, which libraft leaves to its user).
struct IoShim {
  raft_fixture* f = nullptr;
  unsigned index = 0;
  int (*append)(raft_io*, raft_io_append*, const raft_entry[], unsigned, raft_io_append_cb) = nullptr;
  int (*snapshot_put)(raft_io*, unsigned, raft_io_snapshot_put*, const raft_snapshot*, raft_io_snapshot_put_cb) = nullptr;
  int (*set_term)(raft_io*, raft_term) = nullptr;
  int (*set_vote)(raft_io*, raft_id) = nullptr;
  int (*truncate)(raft_io*, raft_index) = nullptr;
  std::size_t appends_in_flight = 0;
  std::size_t stored = 0;            // entries in the fixture io's array (it appends them at completion)
  std::uint64_t clamped_truncates = 0;
  bool fail_next_append = false;
  bool wait_for_leadership = false;
  std::uint64_t failed_appends = 0;
  std::uint64_t skipped_faults = 0;  // consumed by a write that is not a leader's append
  // A write that is not a leader's append: it consumes an armed fault without failing.
  void other_write() {
    if (fail_next_append && !wait_for_leadership) {
      fail_next_append = false;
      ++skipped_faults;
    }
  }
};

struct Server {
  std::string name;
  unsigned index = 0;
  std::unique_ptr<raft::ServiceFsm> fsm;
  std::unique_ptr<raft::FsmBinding> binding;
  std::unique_ptr<IoShim> shim;
  // The leader driver (Replica's rule).
  Intake intake;
  std::uint64_t led_term = 0;
  bool ready = false;  // this term's barrier applied
  bool barrier_pending = false;
  std::size_t in_flight = 0;
  // Faults.
  bool dead = false;
  bool paused = false;
  unsigned disk_latency_ms = 0;
  std::optional<unsigned> pending_disk_latency;  // lower than the current one: set once idle
  bool unavailable_noted = false;
};

class FixtureCluster {
 public:
  explicit FixtureCluster(std::uint64_t seed, Options o = {})
      : opt_(o), rng_(seed), net_rng_(seed * 7919 + 1), timeout_rng_(seed * 104729 + 3), seed_(seed) {
    f_ = std::make_unique<raft_fixture>();
    std::memset(f_.get(), 0, sizeof(raft_fixture));  // raft_fixture_initialize leaves n and leader_id (0.15)
    if (raft_fixture_initialize(f_.get()) != 0) throw std::runtime_error("raft_fixture_initialize");
    for (unsigned i = 0; i < kServers; ++i) {
      auto initial = ReplicatedState::start(sim_org(), {laptop(), robot("robot")});
      if (!initial) throw std::runtime_error(initial.error().message);
      Server s;
      s.name = fmt::format("r{}", i + 1);
      s.index = i;
      s.fsm = std::make_unique<raft::ServiceFsm>(sim_org(), std::move(*initial),
                                                 [this, i](const std::string& line) { log(i, line); });
      s.binding = std::make_unique<raft::FsmBinding>();
      raft::bind(*s.binding, *s.fsm);
      s.binding->log = [this, i](const std::string& line) { log(i, line); };
      s.intake = Intake{};
      servers_.push_back(std::move(s));
    }
    for (unsigned i = 0; i < kServers; ++i) {
      if (raft_fixture_grow(f_.get(), &servers_[i].binding->fsm) != 0) throw std::runtime_error("raft_fixture_grow");
      servers_[i].binding->raft = raft_fixture_get(f_.get(), i);
    }
    clock_fsm_.version = 1;
    clock_fsm_.apply = [](raft_fsm*, const raft_buffer*, void**) { return RAFT_INVALID; };
    clock_fsm_.snapshot = [](raft_fsm*, raft_buffer**, unsigned*) { return RAFT_INVALID; };
    clock_fsm_.restore = [](raft_fsm*, raft_buffer*) { return RAFT_INVALID; };
    if (raft_fixture_grow(f_.get(), &clock_fsm_) != 0) throw std::runtime_error("raft_fixture_grow (clock)");
    raft_set_heartbeat_timeout(raft_fixture_get(f_.get(), kClock), 1);  // its election timeout stays 1000

    raft_configuration conf;
    raft_configuration_init(&conf);
    for (unsigned i = 0; i < kServers; ++i) {
      raft_fixture_server& fs = f_->servers[i];
      if (raft_configuration_add(&conf, fs.id, fs.address, RAFT_VOTER) != 0) throw std::runtime_error("configuration");
    }
    for (unsigned i = 0; i < kServers; ++i) {
      struct raft* r = raft_fixture_get(f_.get(), i);
      raft_set_election_timeout(r, opt_.election_timeout_ms);
      raft_set_heartbeat_timeout(r, opt_.heartbeat_ms);
      raft_set_install_snapshot_timeout(r, opt_.install_snapshot_timeout_ms);
      raft_set_snapshot_threshold(r, opt_.snapshot_threshold);
      raft_set_snapshot_trailing(r, opt_.snapshot_trailing);
      raft_set_pre_vote(r, true);
      raft_fixture_set_randomized_election_timeout(f_.get(), i, opt_.election_timeout_ms + 100 * i);
      raft_fixture_set_disk_latency(f_.get(), i, 0);
      install_shim(i);
      if (raft_bootstrap(r, &conf) != 0) throw std::runtime_error("raft_bootstrap");
      servers_[i].shim->stored = 1;  // the bootstrap entry
    }
    raft_configuration_close(&conf);
    draw_per_ms_knobs();
    if (raft_fixture_start(f_.get()) != 0) throw std::runtime_error("raft_fixture_start");
    for (unsigned i = 0; i < kServers; ++i) revive(i);  // as raft_sim: notes, and one draw per process
    if (opt_.drive) {
      for (std::size_t i = 0; i < opt_.clients; ++i) {
        Client c;
        c.source = fmt::format("bridge/c{}", i + 1);
        clients_.push_back(std::move(c));
      }
    }
  }
  ~FixtureCluster() {
    closing_ = true;
    raft_fixture_close(f_.get());  // fires every pending callback (the drivers' too), closes every server
  }
  FixtureCluster(const FixtureCluster&) = delete;
  FixtureCluster& operator=(const FixtureCluster&) = delete;

  // --- faults (raft_sim's alphabet, see the header comment) -------------------------------------
  void kill(std::size_t i) {
    note("kill {}", i);
    servers_[i].dead = true;
    update_alive(i);
  }
  void revive(std::size_t i) {
    note("revive {}", i);
    Server& s = servers_[i];
    if (started_[i] && !s.dead) return;
    (void)rng_();  // raft_sim draws the new process's Raft seed here
    started_[i] = true;
    s.dead = false;
    s.paused = false;
    set_disk_latency_now(i, 0);
    s.pending_disk_latency.reset();
    update_alive(i);
  }
  void disconnect(std::size_t a, std::size_t b) {
    note("disconnect {} {}", a, b);
    cut_.insert({a, b});
    cut_.insert({b, a});
    sync_links();
  }
  void isolate(std::size_t a) {
    for (std::size_t b = 0; b < kServers; ++b) {
      if (b != a) disconnect(a, b);
    }
  }
  void heal() {
    note("heal");
    cut_.clear();
    sync_links();
  }
  void pause(std::size_t i, bool on) {
    note("pause {} {}", i, on);
    servers_[i].paused = on;
    update_alive(i);
  }
  void disk_latency(std::size_t i, std::int64_t ms) {
    note("disk_latency {} {}", i, ms);
    Server& s = servers_[i];
    if (s.dead) return;  // raft_sim: a dead replica has no io to set
    const auto v = static_cast<unsigned>(ms);
    if (v >= s.disk_latency_ms || s.shim->appends_in_flight == 0) {
      set_disk_latency_now(i, v);
      s.pending_disk_latency.reset();
    } else {
      s.pending_disk_latency = v;
    }
  }
  void disk_fault(std::size_t i) {
    note("disk_fault {}", i);
    servers_[i].shim->fail_next_append = true;
  }
  void network(std::int64_t lo, std::int64_t hi, double drop) {
    note("network {} {} {}", lo, hi, drop);
    latency_min_ = lo;
    latency_max_ = hi;
    drop_ = drop;
  }
  // A random fault, drawn exactly as raft_sim's Cluster::random_fault draws it.
  void random_fault() {
    const std::size_t i = std::uniform_int_distribution<std::size_t>{0, kServers - 1}(rng_);
    const std::size_t j = (i + 1 + std::uniform_int_distribution<std::size_t>{0, kServers - 2}(rng_)) % kServers;
    switch (std::uniform_int_distribution<int>{0, 9}(rng_)) {
      case 0: kill(i); break;
      case 1: revive(i); break;
      case 2: disconnect(i, j); break;
      case 3: isolate(i); break;
      case 4: heal(); break;
      case 5: pause(i, !servers_[i].paused); break;
      case 6: disk_latency(i, std::uniform_int_distribution<std::int64_t>{0, 60}(rng_)); break;
      case 7: disk_fault(i); break;
      case 8: network(1, std::uniform_int_distribution<std::int64_t>{2, 40}(rng_), std::uniform_real_distribution<double>{0, 0.2}(rng_)); break;
      default: revive(i); heal(); break;
    }
  }
  void calm() {
    note("calm");
    heal();
    network(1, 5, 0.0);
    for (std::size_t i = 0; i < kServers; ++i) {
      if (servers_[i].paused) pause(i, false);
      if (servers_[i].dead) revive(i);
      disk_latency(i, 0);
    }
  }
  // Test knob (not in the schedules): fixed randomized election timeouts (Options::
  // randomize_election_timeouts = false keeps them), each within [T, 2T].
  void set_election_timeouts(const std::array<unsigned, kServers>& ms) {
    for (unsigned i = 0; i < kServers; ++i) raft_fixture_set_randomized_election_timeout(f_.get(), i, ms[i]);
  }

  // --- running ---------------------------------------------------------------------------------
  void run_for(std::int64_t ms, bool send_inputs = true) {
    const std::int64_t until = now_ + ms;
    while (now_ < until) step(send_inputs);
  }
  void step(bool send_inputs) {
    advance_to(now_ + 1);
    now_ += 1;
    draw_per_ms_knobs();
    std::vector<std::pair<Ack, std::size_t>> acks;
    for (unsigned i = 0; i < kServers; ++i) {
      Server& s = servers_[i];
      if (!alive(i)) continue;
      if (s.pending_disk_latency && s.shim->appends_in_flight == 0) {
        set_disk_latency_now(i, *s.pending_disk_latency);
        s.pending_disk_latency.reset();
      }
      if (raft_state(raft(i)) == RAFT_UNAVAILABLE && !s.unavailable_noted) {
        s.unavailable_noted = true;
        const char* why = raft_errmsg(raft(i));
        log(i, fmt::format("raft stopped (RAFT_UNAVAILABLE for good: the fixture cannot restart it): {}",
                           why != nullptr && why[0] != '\0' ? why : "no message"));
      }
      if (!opt_.drive) continue;
      follow_leadership(s);
      if (s.led_term != 0 && !s.ready && !s.barrier_pending && raft_state(raft(i)) == RAFT_LEADER) barrier(s);
      drain(s, acks);
      propose(s);
    }
    check_leaders();
    for (const auto& [a, i] : acks) on_ack(a, i);
    if (!opt_.drive) return;
    if (send_inputs && now_ % opt_.input_every_ms == 0) {
      Client& c = clients_[static_cast<std::size_t>(now_ / opt_.input_every_ms) % clients_.size()];
      const std::int64_t n = next_n_++;
      c.unacked[c.next_seq++] = n;
      c.sent.insert(n);
    }
    if (now_ % opt_.resend_every_ms == 0) resend();
  }
  void resend() {
    for (Client& c : clients_) {
      const auto unacked = c.unacked;  // acks may arrive (and erase) while it is offered
      for (const auto& [seq, n] : unacked) {
        for (unsigned i = 0; i < kServers; ++i) {
          if (!alive(i)) continue;
          std::vector<std::pair<Ack, std::size_t>> acks;
          offer(servers_[i], Envelope{c.source, seq, AppEvent{EventClassId{"go"}, {{"n", n}}, GoalId{2}}, c.incarnation}, acks);
          for (const auto& [a, k] : acks) on_ack(a, k);
        }
      }
    }
  }
  // Proposes `c` on server i with raft_apply, outside the driver (Options::drive = false).
  [[nodiscard]] int raw_apply(std::size_t i, const Command& c) { return apply(i, c, 0); }  // 0: not the driver's

  // --- checks (raft_sim's checker, the same logic) ---------------------------------------------
  [[nodiscard]] std::vector<std::string> check_final() const {
    std::vector<std::string> problems = problems_;
    std::optional<std::pair<std::uint64_t, StateDigests>> first;
    for (const Server& s : servers_) {
      sim::check_replica(s.name, s.fsm->state(), clients_, first, problems);
    }
    return problems;
  }
  [[nodiscard]] bool converged() const {
    std::optional<std::uint64_t> idx;
    for (unsigned i = 0; i < kServers; ++i) {
      if (!alive(i)) return false;
      const std::uint64_t a = servers_[i].fsm->state().applied_index();
      if (idx && *idx != a) return false;
      idx = a;
    }
    for (const Client& c : clients_) {
      if (!c.unacked.empty()) return false;
    }
    return true;
  }
  // libraft 0.15's heartbeat match (README / notes §11.7): followers whose match index on the
  // current leader is false: the follower's entry at that index has another term, or is missing.
  // The leader then drops the follower's rejections as stale, and the follower stays behind
  // while the leader has nothing new to send.
  [[nodiscard]] std::vector<std::size_t> false_matches() const {
    std::vector<std::size_t> out;
    const std::optional<std::size_t> l = leader();
    if (!l) return out;
    struct raft* lr = raft(*l);
    for (unsigned j = 0; j < kServers; ++j) {
      if (j == *l) continue;
      struct raft* fr = raft(j);
      const unsigned k = configuration_position(lr, fr->id);
      if (k >= lr->configuration.n) continue;
      const raft_index m = lr->leader_state.progress[k].match_index;
      if (m == 0) continue;
      const raft_term leader_term = term_of(lr->log, m);
      const raft_term follower_term = term_of(fr->log, m);
      if (leader_term != 0 && follower_term != leader_term && !(follower_term == 0 && fr->log.snapshot.last_index >= m)) {
        out.push_back(j);
      }
    }
    return out;
  }
  [[nodiscard]] std::string schedule() const {
    std::string s = fmt::format("seed {}:", seed_);
    for (const auto& f : faults_) s += "\n  " + f;
    return s;
  }
  [[nodiscard]] std::string recent_logs(std::size_t n = 40) const {
    std::string s;
    for (unsigned i = 0; i < kServers; ++i) {
      struct raft* r = raft(i);
      raft_id leader_id = 0;
      const char* leader_address = nullptr;
      raft_leader(r, &leader_id, &leader_address);
      s += fmt::format("{}: {}term {} state {} leader {} last {} commit {} applied {} state {} failed appends {} skipped faults {} clamped truncates {}\n",
                       servers_[i].name, alive(i) ? "" : "(down) ", r->current_term, raft_state_name(raft_state(r)),
                       leader_id == 0 ? std::string{"-"} : fmt::format("r{}", leader_id), raft_last_index(r),
                       r->commit_index, raft_last_applied(r), servers_[i].fsm->state().applied_index(),
                       servers_[i].shim->failed_appends, servers_[i].shim->skipped_faults,
                       servers_[i].shim->clamped_truncates);
    }
    for (std::size_t j : false_matches()) s += fmt::format("false match on the leader for r{}\n", j + 1);
    for (std::size_t i = logs_.size() > n ? logs_.size() - n : 0; i < logs_.size(); ++i) s += logs_[i] + "\n";
    return s;
  }
  [[nodiscard]] std::size_t acked() const {
    std::size_t k = 0;
    for (const Client& c : clients_) k += c.acked.size();
    return k;
  }
  [[nodiscard]] std::size_t terms_seen() const { return leader_of_term_.size(); }
  [[nodiscard]] const std::map<std::int64_t, std::size_t>& acked_by() const { return acked_by_; }
  [[nodiscard]] std::int64_t next_n() const { return next_n_; }
  [[nodiscard]] std::int64_t now() const { return now_; }
  [[nodiscard]] std::vector<Server>& servers() { return servers_; }
  [[nodiscard]] struct raft* raft(std::size_t i) const { return raft_fixture_get(f_.get(), static_cast<unsigned>(i)); }
  [[nodiscard]] raft_fixture* fixture() { return f_.get(); }
  [[nodiscard]] bool alive(std::size_t i) const { return !servers_[i].dead && !servers_[i].paused; }
  // The live server with the highest term that is in the leader state.
  [[nodiscard]] std::optional<std::size_t> leader() const {
    std::optional<std::size_t> out;
    for (unsigned i = 0; i < kServers; ++i) {
      if (!alive(i) || raft_state(raft(i)) != RAFT_LEADER) continue;
      if (!out || raft(i)->current_term > raft(*out)->current_term) out = i;
    }
    return out;
  }
  // The leader's driver leads this term but its barrier has not applied (so it proposes nothing).
  [[nodiscard]] bool leader_not_ready() const {
    const std::optional<std::size_t> l = leader();
    return l && servers_[*l].led_term == raft(*l)->current_term && !servers_[*l].ready;
  }
  [[nodiscard]] std::size_t applies_done() const { return applies_done_; }  // raw_apply callbacks with status 0

  // libraft's term of the entry at `index` in `log` (log.c logTermOf), 0 if it has none.
  static raft_term term_of(const raft_log& l, raft_index index) {
    if (index == 0) return 0;
    if (index == l.snapshot.last_index) return l.snapshot.last_term;
    const std::size_t n = l.front <= l.back ? l.back - l.front : l.size - l.front + l.back;
    if (index <= l.offset || index > l.offset + n) return 0;
    return l.entries[(l.front + static_cast<std::size_t>(index - 1 - l.offset)) % l.size].term;
  }

 private:
  template <typename Req>
  struct Request {
    Req req{};
    FixtureCluster* owner = nullptr;
    std::size_t server = 0;
    std::uint64_t term = 0;
  };

  template <typename... A>
  void note(fmt::format_string<A...> f, A&&... a) {
    faults_.push_back(fmt::format("t={} ", now_) + fmt::format(f, std::forward<A>(a)...));
  }
  void log(std::size_t i, const std::string& line) { logs_.push_back(fmt::format("{} r{}: {}", now_, i + 1, line)); }
  static Agent robot(const std::string& id) { return {AgentId{id}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}; }
  static Agent laptop() { return {AgentId{"laptop"}, {AgentTypeId{"Laptop"}}, {{CapabilityId{"ui"}, 1.0}}, {}}; }
  static const char* raft_state_name(int s) {
    switch (s) {
      case RAFT_FOLLOWER: return "follower";
      case RAFT_CANDIDATE: return "candidate";
      case RAFT_LEADER: return "leader";
      default: return "unavailable";
    }
  }
  static unsigned configuration_position(struct raft* r, raft_id id) {
    for (unsigned k = 0; k < r->configuration.n; ++k) {
      if (r->configuration.servers[k].id == id) return k;
    }
    return r->configuration.n;
  }

  // --- the fixture ------------------------------------------------------------------------------
  // Fires fixture events up to and including the clock server's tick at `t`.
  void advance_to(std::int64_t t) {
    for (;;) {
      raft_fixture_event* ev = raft_fixture_step(f_.get());
      if (ev->type == RAFT_FIXTURE_TICK && ev->server_index == kClock &&
          static_cast<std::int64_t>(raft_fixture_time(f_.get())) >= t) {
        return;
      }
    }
  }
  static IoShim& shim(raft_io* io) { return *static_cast<IoShim*>(static_cast<struct raft*>(io->data)->data); }
  static int shim_append(raft_io* io, raft_io_append* req, const raft_entry entries[], unsigned n, raft_io_append_cb cb) {
    IoShim& s = shim(io);
    if (s.fail_next_append && raft_state(raft_fixture_get(s.f, s.index)) == RAFT_LEADER) {
      s.fail_next_append = false;
      raft_fixture_io_fault(s.f, s.index, 0, 1);  // this very call fails (RAFT_IOERR), then no more
    } else {
      s.other_write();
    }
    const int rv = s.append(io, req, entries, n, cb);
    if (rv != 0) {
      ++s.failed_appends;
      return rv;
    }
    ++s.appends_in_flight;
    pending_appends()[req] = PendingAppend{&s, req->cb, n};  // the fixture set req->cb = cb
    req->cb = &append_done;
    return 0;
  }
  struct PendingAppend {
    IoShim* shim = nullptr;
    raft_io_append_cb cb = nullptr;
    unsigned n = 0;
  };
  // Appends the shims wait for, by request (raft's request is all the callback gets). Shared by
  // every cluster of the thread: see Thread-safety.
  static std::map<raft_io_append*, PendingAppend>& pending_appends() {
    static std::map<raft_io_append*, PendingAppend> m;
    return m;
  }
  static void append_done(raft_io_append* req, int status) {
    auto it = pending_appends().find(req);
    const PendingAppend p = it->second;
    pending_appends().erase(it);
    --p.shim->appends_in_flight;
    p.shim->stored += p.n;  // ioFlushAppend copied the entries into its array before this callback
    req->cb = p.cb;
    if (p.cb != nullptr) p.cb(req, status);
  }
  static int shim_snapshot_put(raft_io* io, unsigned trailing, raft_io_snapshot_put* req, const raft_snapshot* snap,
                               raft_io_snapshot_put_cb cb) {
    IoShim& s = shim(io);
    s.other_write();
    return s.snapshot_put(io, trailing, req, snap, cb);
  }
  static int shim_set_term(raft_io* io, raft_term term) {
    shim(io).other_write();
    return shim(io).set_term(io, term);
  }
  static int shim_set_vote(raft_io* io, raft_id id) {
    shim(io).other_write();
    return shim(io).set_vote(io, id);
  }
  // The fixture's truncate keeps index - 1 entries of its array by copying them, even when it has
  // fewer (appends still pending): it then reads past the array and later frees garbage
  // (raft_fixture_close crashed, seed 916). Its array is never read back (no restarts), so a
  // truncate beyond it is made a no-op on it.
  static int shim_truncate(raft_io* io, raft_index index) {
    IoShim& s = shim(io);
    s.other_write();
    raft_index exact = index;
    if (index > s.stored + 1) {
      exact = s.stored + 1;
      ++s.clamped_truncates;
    }
    const int rv = s.truncate(io, exact);
    if (rv == 0) s.stored = std::min<std::size_t>(s.stored, static_cast<std::size_t>(exact - 1));
    return rv;
  }
  void install_shim(unsigned i) {
    Server& s = servers_[i];
    s.shim = std::make_unique<IoShim>();
    s.shim->f = f_.get();
    s.shim->index = i;
    s.shim->wait_for_leadership = opt_.disk_fault_waits_for_leadership;
    raft_io& io = f_->servers[i].io;
    s.shim->append = io.append;
    s.shim->snapshot_put = io.snapshot_put;
    s.shim->set_term = io.set_term;
    s.shim->set_vote = io.set_vote;
    s.shim->truncate = io.truncate;
    io.set_term = &shim_set_term;
    io.set_vote = &shim_set_vote;
    io.truncate = &shim_truncate;
    io.append = &shim_append;
    io.snapshot_put = &shim_snapshot_put;
    raft_fixture_get(f_.get(), i)->data = s.shim.get();
  }
  void set_disk_latency_now(std::size_t i, unsigned ms) {
    servers_[i].disk_latency_ms = ms;
    raft_fixture_set_disk_latency(f_.get(), static_cast<unsigned>(i), ms);
  }
  void draw_per_ms_knobs() {
    for (unsigned i = 0; i < kServers; ++i) {
      const auto lat = std::uniform_int_distribution<std::int64_t>{latency_min_, latency_max_}(net_rng_);
      raft_fixture_set_network_latency(f_.get(), i, static_cast<unsigned>(lat));
      if (opt_.randomize_election_timeouts) {
        raft_fixture_set_randomized_election_timeout(
            f_.get(), i, std::uniform_int_distribution<unsigned>{opt_.election_timeout_ms, 2 * opt_.election_timeout_ms}(timeout_rng_));
      }
    }
    for (unsigned a = 0; a < kServers; ++a) {
      for (unsigned b = 0; b < kServers; ++b) {
        lossy_[a][b] = a != b && drop_ > 0 && std::uniform_real_distribution<double>{0, 1}(net_rng_) < drop_;
      }
    }
    sync_links();
  }
  // Every directed link between the three servers as the faults want it: saturated (messages
  // lost) when either end is down, for one ms of loss, or when cut (unless cuts disconnect).
  void sync_links() {
    for (unsigned a = 0; a < kServers; ++a) {
      for (unsigned b = 0; b < kServers; ++b) {
        if (a == b) continue;
        const bool cut = cut_.contains({a, b});
        const bool saturated = !alive(a) || !alive(b) || lossy_[a][b] || (cut && !opt_.partition_by_disconnect);
        const bool connected = !(cut && opt_.partition_by_disconnect);
        if (raft_fixture_saturated(f_.get(), a, b) != saturated) {
          if (!connected_[a][b]) {  // (de)saturate assert a connected link
            raft_fixture_reconnect(f_.get(), a, b);
            connected_[a][b] = true;
          }
          if (saturated) {
            raft_fixture_saturate(f_.get(), a, b);
          } else {
            raft_fixture_desaturate(f_.get(), a, b);
          }
        }
        if (connected_[a][b] != connected) {
          if (connected) {
            raft_fixture_reconnect(f_.get(), a, b);
          } else {
            raft_fixture_disconnect(f_.get(), a, b);
          }
          connected_[a][b] = connected;
        }
      }
    }
  }
  void update_alive(std::size_t i) {
    const auto u = static_cast<unsigned>(i);
    if (raft_fixture_alive(f_.get(), u) == alive(i)) return;
    for (unsigned j = 0; j < kServers; ++j) {  // kill/revive (de)saturate every link of i: connect them first
      if (j == u) continue;
      if (!connected_[u][j]) raft_fixture_reconnect(f_.get(), u, j);
      if (!connected_[j][u]) raft_fixture_reconnect(f_.get(), j, u);
      connected_[u][j] = connected_[j][u] = true;
    }
    if (alive(i)) {
      raft_fixture_revive(f_.get(), u);
    } else {
      raft_fixture_kill(f_.get(), u);
    }
    sync_links();
  }

  // --- the leader driver: Replica's rule --------------------------------------------------------
  void follow_leadership(Server& s) {
    struct raft* r = raft(s.index);
    const bool leader = raft_state(r) == RAFT_LEADER;
    const std::uint64_t term = r->current_term;
    if (s.led_term != 0 && (!leader || term != s.led_term)) {
      log(s.index, fmt::format("no longer leader of term {} (term {} now)", s.led_term, term));
      s.intake.reset();
      s.led_term = 0;
      s.ready = false;
      s.barrier_pending = false;
      s.in_flight = 0;
    }
    if (!leader || s.led_term != 0) return;
    s.led_term = term;
    s.ready = false;
    s.in_flight = 0;
    s.intake.reset();
    log(s.index, fmt::format("leader in term {} (log index {}, applied {})", term, raft_last_index(r), raft_last_applied(r)));
    barrier(s);
  }
  // Everything committed before this term is applied once this barrier is. One that fails is
  // tried again at the next step while the term lasts (Replica::barrier).
  void barrier(Server& s) {
    const std::uint64_t term = s.led_term;
    auto* b = new Request<struct raft_barrier>{};
    b->req.data = b;
    b->owner = this;
    b->server = s.index;
    b->term = term;
    s.barrier_pending = true;
    if (const int rv = raft_barrier(raft(s.index), &b->req, &barrier_cb); rv != 0) {
      delete b;
      s.barrier_pending = false;
      log(s.index, fmt::format("barrier of term {}: {}; trying again", term, raft_strerror(rv)));
    }
  }
  static void barrier_cb(struct raft_barrier* req, int status) {
    auto* b = static_cast<Request<struct raft_barrier>*>(req->data);
    FixtureCluster& c = *b->owner;
    Server& s = c.servers_[b->server];
    if (!c.closing_ && s.led_term == b->term) {
      s.barrier_pending = false;
      if (status != 0) {
        c.log(b->server, fmt::format("barrier of term {}: {}; trying again", b->term, raft_strerror(status)));
      } else {
        s.ready = true;
      }
    }
    delete b;
  }
  void propose(Server& s) {
    if (s.led_term == 0 || !s.ready) return;
    while (s.in_flight < opt_.max_in_flight) {
      std::vector<Envelope> inputs = s.intake.take(opt_.max_inputs_per_command, s.fsm->state());
      if (inputs.empty()) return;
      const Command c{s.led_term, 1'700'000'000'000 + now_, std::move(inputs)};
      if (const int rv = apply(s.index, c, s.led_term); rv != 0) {
        log(s.index, fmt::format("cannot propose: {}", raft_strerror(rv)));
        s.intake.reset();
        return;
      }
      ++s.in_flight;
    }
  }
  // raft_apply of `c` on server i; `term` is the driver's term for it (0: outside the driver).
  // Returns libraft's code; on an error nothing is left allocated.
  int apply(std::size_t i, const Command& c, std::uint64_t term) {
    const std::string bytes = encode_command(c);
    raft_buffer buf;
    buf.len = bytes.size();
    buf.base = raft_malloc(std::max<std::size_t>(bytes.size(), 1));
    std::memcpy(buf.base, bytes.data(), bytes.size());
    auto* a = new Request<struct raft_apply>{};
    a->req.data = a;
    a->owner = this;
    a->server = i;
    a->term = term;
    const int rv = raft_apply(raft(i), &a->req, &buf, 1, &apply_cb);
    if (rv != 0) {
      raft_free(buf.base);
      delete a;
    }
    return rv;
  }
  static void apply_cb(struct raft_apply* req, int status, void* /*result*/) {
    auto* a = static_cast<Request<struct raft_apply>*>(req->data);
    FixtureCluster& c = *a->owner;
    Server& s = c.servers_[a->server];
    if (a->term == 0) {
      if (status == 0) ++c.applies_done_;
    } else if (!c.closing_ && s.led_term == a->term) {
      if (s.in_flight > 0) --s.in_flight;
      if (status != 0) {
        c.log(a->server, fmt::format("a command of term {} was not committed: {}", a->term, raft_strerror(status)));
        s.intake.reset();  // its senders resend what is not acknowledged
      }
    }
    delete a;
  }
  void drain(Server& s, std::vector<std::pair<Ack, std::size_t>>& acks) {
    if (s.fsm->take_restored()) log(s.index, fmt::format("installed a snapshot at log index {}", s.fsm->state().applied_index()));
    for (auto& [index, a] : s.fsm->take_applied()) {
      if (s.led_term == 0) continue;
      for (Ack& ack : a.acks) {
        if (is_leader_source(ack.source)) continue;  // the leaders' own observations (none here)
        ack.term = s.led_term;
        if (!opt_.unsafe_ack_before_commit) acks.emplace_back(std::move(ack), s.index);
      }
    }
    if (s.led_term != 0) s.intake.applied(s.fsm->state());
  }
  void offer(Server& s, Envelope e, std::vector<std::pair<Ack, std::size_t>>& acks) {
    if (s.led_term == 0) return;
    const std::string source = e.source;
    const std::uint64_t seq = e.seq;
    const std::uint64_t incarnation = e.incarnation;
    auto r = s.intake.offer(std::move(e), s.fsm->state(), now_);
    if (r.what == Intake::Offer::kDuplicate && r.ack) {
      Ack a = *r.ack;  // the applied state covers it: committed
      a.term = s.led_term;
      acks.emplace_back(std::move(a), s.index);
    } else if (r.what == Intake::Offer::kDropped) {
      log(s.index, fmt::format("dropped input {} from '{}': {}", seq, source, r.reason));
    } else if (opt_.unsafe_ack_before_commit && r.what == Intake::Offer::kQueued) {
      acks.emplace_back(Ack{source, incarnation, seq, s.led_term, 0, {}, 0}, s.index);  // WRONG on purpose (tests)
    }
  }

  // --- the checker's bookkeeping (raft_sim's) ---------------------------------------------------
  void check_leaders() {
    for (unsigned i = 0; i < kServers; ++i) {
      struct raft* r = raft(i);
      if (raft_state(r) != RAFT_LEADER) continue;
      auto [it, fresh] = leader_of_term_.try_emplace(r->current_term, i);
      if (!fresh && it->second != i) {
        problems_.push_back(fmt::format("two leaders in term {}: r{} and r{}", r->current_term, it->second + 1, i + 1));
      }
    }
  }
  void on_ack(const Ack& a, std::size_t server) {
    for (Client& c : clients_) {
      if (c.source != a.source || c.incarnation != a.incarnation) continue;
      if (a.term < c.highest_term_seen) continue;  // an older leader's
      c.highest_term_seen = a.term;
      for (auto it = c.unacked.begin(); it != c.unacked.end() && it->first <= a.watermark;) {
        c.acked.insert(it->second);
        acked_by_[it->second] = server;
        it = c.unacked.erase(it);
      }
    }
  }

  Options opt_;
  std::mt19937_64 rng_;          // the fault draws (raft_sim's Cluster::rng_)
  std::mt19937_64 net_rng_;      // per-ms latency and loss
  std::mt19937_64 timeout_rng_;  // per-ms randomized election timeouts
  std::uint64_t seed_;
  std::int64_t now_ = 0;
  std::unique_ptr<raft_fixture> f_;
  raft_fsm clock_fsm_{};
  std::vector<Server> servers_;
  std::array<bool, kServers> started_{};
  std::set<std::pair<std::size_t, std::size_t>> cut_;
  bool connected_[kServers][kServers] = {{true, true, true}, {true, true, true}, {true, true, true}};
  bool lossy_[kServers][kServers] = {};
  std::int64_t latency_min_ = 1, latency_max_ = 5;
  double drop_ = 0.0;
  std::vector<Client> clients_;
  std::int64_t next_n_ = 1;
  std::map<std::int64_t, std::size_t> acked_by_;
  std::map<std::uint64_t, std::size_t> leader_of_term_;
  std::vector<std::string> problems_;
  std::vector<std::string> faults_;
  std::vector<std::string> logs_;
  std::size_t applies_done_ = 0;
  bool closing_ = false;
};

}  // namespace cadre::reorg::fixture_sim
