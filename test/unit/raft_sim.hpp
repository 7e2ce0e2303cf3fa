// A deterministic cluster of cadre-reorgd replicas for the simulation tests: each replica is the
// real raft::Replica (Consensus over CadreIo, ServiceFsm, the leader's Intake), with a
// MemoryRaftStore and an in-memory network on a simulated clock. Clients send inputs that
// create one goal instance each ("go" with a unique n) and resend until acknowledged, and the
// checker states the safety properties of issue 12. A schedule is a seed: the same seed gives the
// same run, and a failure prints the seed and the fault schedule that led to it.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <stdexcept>
#include <tuple>

#include "cadre/reorg/raft/replica.hpp"
#include "cadre/testing/models.hpp"
#include "raft_sim_check.hpp"

namespace cadre::reorg::sim {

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

struct Net {
  struct Msg {
    std::int64_t at = 0;
    std::uint64_t order = 0;
    std::uint64_t from = 0, to = 0;
    std::string bytes;
  };
  std::vector<Msg> queue;  // kept sorted by (at, order)
  std::set<std::pair<std::uint64_t, std::uint64_t>> cut;  // directional links that lose everything
  std::int64_t latency_min = 1, latency_max = 5;
  double drop = 0.0;
  std::mt19937_64 rng{1};
  std::uint64_t next_order = 0;
  std::int64_t* now = nullptr;
  void push(std::uint64_t from, std::uint64_t to, std::string bytes) {
    if (cut.contains({from, to})) return;
    if (drop > 0 && std::uniform_real_distribution<double>{0, 1}(rng) < drop) return;
    const std::int64_t lat = std::uniform_int_distribution<std::int64_t>{latency_min, latency_max}(rng);
    Msg m{*now + lat, next_order++, from, to, std::move(bytes)};
    auto at = std::upper_bound(queue.begin(), queue.end(), m, [](const Msg& a, const Msg& b) {
      return std::tie(a.at, a.order) < std::tie(b.at, b.order);
    });
    queue.insert(at, std::move(m));
  }
};

class SimTransport final : public raft::Transport {
 public:
  SimTransport(Net& net, std::uint64_t self) : net_(net), self_(self) {}
  Result<void> send(std::uint64_t to, std::string bytes) override {
    net_.push(self_, to, std::move(bytes));
    return {};
  }

 private:
  Net& net_;
  std::uint64_t self_;
};

struct Server {
  std::string name;
  std::uint64_t id = 0;
  std::unique_ptr<raft::MemoryRaftStore> store;
  std::unique_ptr<SimTransport> transport;
  std::unique_ptr<raft::Replica> replica;  // null while killed
  bool paused = false;
};

struct Client {
  std::string source;
  std::uint64_t incarnation = 1;
  std::uint64_t next_seq = 1;
  std::map<std::uint64_t, std::int64_t> unacked;  // seq -> n
  std::set<std::int64_t> acked;                   // the n of acknowledged inputs
  std::set<std::int64_t> sent;
  std::uint64_t highest_term_seen = 0;
  std::uint64_t highest_watermark = 0;  // of the acks it took (its incarnation, terms >= the highest seen)
};

struct Options {
  std::size_t servers = 3;
  std::size_t clients = 3;
  std::int64_t input_every_ms = 7;
  std::int64_t resend_every_ms = 40;
  unsigned election_timeout_ms = 300;
  unsigned heartbeat_ms = 50;
  unsigned snapshot_threshold = 64;  // small, so that snapshots and their installs happen
  unsigned snapshot_trailing = 16;
  bool unsafe_ack_before_commit = false;
  bool clamp_heartbeat_match = true;
};

class Cluster {
 public:
  explicit Cluster(std::uint64_t seed, Options o = {}) : opt_(o), rng_(seed), seed_(seed) {
    net_.now = &now_;
    net_.rng.seed(seed * 7919 + 1);
    for (std::size_t i = 0; i < o.servers; ++i) {
      Server s;
      s.name = fmt::format("r{}", i + 1);
      s.id = raft::server_id(s.name);
      s.store = std::make_unique<raft::MemoryRaftStore>();
      servers_.push_back(std::move(s));
    }
    for (std::size_t i = 0; i < servers_.size(); ++i) revive(i);
    for (std::size_t i = 0; i < o.clients; ++i) { Client c; c.source = fmt::format("bridge/c{}", i + 1); clients_.push_back(std::move(c)); }
  }

  // --- faults ----------------------------------------------------------------------------------
  void kill(std::size_t i) {
    note("kill {}", i);
    if (servers_[i].replica) servers_[i].replica->close();
    servers_[i].replica.reset();
  }
  // A fresh process on the same store (nothing in memory survives).
  void revive(std::size_t i) {
    note("revive {}", i);
    Server& s = servers_[i];
    if (s.replica) return;
    raft::ReplicaConfig rc;
    rc.consensus.name = s.name;
    for (const Server& m : servers_) rc.consensus.members.push_back({m.name, RAFT_VOTER});
    rc.consensus.election_timeout_ms = opt_.election_timeout_ms;
    rc.consensus.heartbeat_timeout_ms = opt_.heartbeat_ms;
    rc.consensus.snapshot_threshold = opt_.snapshot_threshold;
    rc.consensus.snapshot_trailing = opt_.snapshot_trailing;
    rc.consensus.seed = rng_();
    rc.unsafe_ack_before_commit = opt_.unsafe_ack_before_commit;
    rc.max_inputs_per_command = 16;
    s.transport = std::make_unique<SimTransport>(net_, s.id);
    auto initial = ReplicatedState::start(sim_org(), {laptop(), robot("robot")});
    if (!initial) throw std::runtime_error(initial.error().message);
    s.replica = std::make_unique<raft::Replica>(
        rc, sim_org(), std::move(*initial), *s.store, *s.transport, [this] { return now_; },
        [this] { return 1'700'000'000'000 + now_; }, [this, i](const std::string& line) { logs_.push_back(fmt::format("{} r{}: {}", now_, i + 1, line)); });
    s.replica->consensus().io().clamp_heartbeat_match = opt_.clamp_heartbeat_match;
    if (auto ok = s.replica->start(); !ok) throw std::runtime_error("start: " + ok.error().message);
    s.paused = false;
  }
  void disconnect(std::size_t a, std::size_t b) {
    note("disconnect {} {}", a, b);
    net_.cut.insert({servers_[a].id, servers_[b].id});
    net_.cut.insert({servers_[b].id, servers_[a].id});
  }
  void isolate(std::size_t a) {
    for (std::size_t b = 0; b < servers_.size(); ++b) {
      if (b != a) disconnect(a, b);
    }
  }
  void heal() {
    note("heal");
    net_.cut.clear();
  }
  void pause(std::size_t i, bool on) {
    note("pause {} {}", i, on);
    servers_[i].paused = on;
    if (servers_[i].replica) servers_[i].replica->consensus().io().paused = on;
  }
  void disk_latency(std::size_t i, std::int64_t ms) {
    note("disk_latency {} {}", i, ms);
    if (servers_[i].replica) servers_[i].replica->consensus().io().disk_latency_ms = ms;
  }
  void disk_fault(std::size_t i) {
    note("disk_fault {}", i);
    servers_[i].store->fail_next = true;
  }
  void network(std::int64_t lo, std::int64_t hi, double drop) {
    note("network {} {} {}", lo, hi, drop);
    net_.latency_min = lo;
    net_.latency_max = hi;
    net_.drop = drop;
  }
  // A random fault, as the schedules draw them.
  void random_fault() {
    const std::size_t i = std::uniform_int_distribution<std::size_t>{0, servers_.size() - 1}(rng_);
    const std::size_t j = (i + 1 + std::uniform_int_distribution<std::size_t>{0, servers_.size() - 2}(rng_)) % servers_.size();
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
    for (std::size_t i = 0; i < servers_.size(); ++i) {
      if (servers_[i].paused) pause(i, false);
      if (!servers_[i].replica) revive(i);
      disk_latency(i, 0);
    }
  }

  // --- running ---------------------------------------------------------------------------------
  void run_for(std::int64_t ms, bool send_inputs = true) {
    const std::int64_t until = now_ + ms;
    while (now_ < until) step(send_inputs);
  }
  void step(bool send_inputs) {
    now_ += 1;
    // Messages due now, to live, running servers.
    while (!net_.queue.empty() && net_.queue.front().at <= now_) {
      Net::Msg m = std::move(net_.queue.front());
      net_.queue.erase(net_.queue.begin());
      for (Server& s : servers_) {
        if (s.id == m.to && s.replica && !s.paused) s.replica->deliver(m.bytes);
      }
    }
    for (auto it = restart_at_.begin(); it != restart_at_.end();) {
      if (it->second <= now_) {
        revive(it->first);
        it = restart_at_.erase(it);
      } else {
        ++it;
      }
    }
    for (std::size_t i = 0; i < servers_.size(); ++i) {
      Server& s = servers_[i];
      if (!s.replica || s.paused) continue;
      raft::AgentView view{&agents_, {}};
      for (const auto& [id, a] : agents_) view.alive.insert(id);
      raft::ReplicaOutput out = s.replica->step(view);
      check_leaders(i);
      for (const Ack& a : out.acks) on_ack(a, i);
      for (const auto& line : out.log) logs_.push_back(fmt::format("{} r{}: {}", now_, i + 1, line));
      if (out.fatal) {  // the process exits; systemd restarts it on its store (RestartSec)
        logs_.push_back(fmt::format("{} r{}: exits: {}", now_, i + 1, *out.fatal));
        kill(i);
        restart_at_[i] = now_ + 500;
      }
    }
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
        for (Server& s : servers_) {
          if (!s.replica || s.paused) continue;
          raft::ReplicaOutput out;
          s.replica->offer(Envelope{c.source, seq, AppEvent{EventClassId{"go"}, {{"n", n}}, GoalId{2}}, c.incarnation}, out);
          for (const Ack& a : out.acks) on_ack(a, static_cast<std::size_t>(&s - servers_.data()));
        }
      }
    }
  }

  // --- checks ----------------------------------------------------------------------------------
  // Every acknowledged input is applied exactly once in the final state of every replica (each
  // "go" n names one goal instance), no input more than once, and equal states at equal index.
  [[nodiscard]] std::vector<std::string> check_final() const {
    std::vector<std::string> problems = problems_;
    std::optional<std::pair<std::uint64_t, StateDigests>> first;
    for (const Server& s : servers_) {
      if (!s.replica) continue;
      check_replica(s.name, s.replica->state(), clients_, first, problems);
    }
    return problems;
  }
  [[nodiscard]] bool converged() const {
    std::optional<std::uint64_t> idx;
    for (const Server& s : servers_) {
      if (!s.replica) return false;
      const std::uint64_t i = s.replica->state().applied_index();
      if (idx && *idx != i) return false;
      idx = i;
    }
    for (const Client& c : clients_) {
      if (!c.unacked.empty()) return false;
    }
    return true;
  }
  [[nodiscard]] std::string schedule() const {
    std::string s = fmt::format("seed {}:", seed_);
    for (const auto& f : faults_) s += "\n  " + f;
    return s;
  }
  [[nodiscard]] std::string recent_logs(std::size_t n = 40) const {
    std::string s;
    for (const Server& sv : servers_) {
      if (!sv.replica) {
        s += fmt::format("{}: down\n", sv.name);
        continue;
      }
      const raft::Consensus& c = sv.replica->consensus();
      s += fmt::format("{}: term {} leader {} last {} commit {} applied {} state {}\n", sv.name, c.term(),
                       c.leader_name(), c.last_index(), c.commit_index(), c.last_applied(),
                       sv.replica->state().applied_index());
    }
    for (std::size_t i = logs_.size() > n ? logs_.size() - n : 0; i < logs_.size(); ++i) s += logs_[i] + "\n";
    return s;
  }
  [[nodiscard]] std::size_t acked() const {
    std::size_t k = 0;
    for (const Client& c : clients_) k += c.acked.size();
    return k;
  }
  [[nodiscard]] std::size_t terms_seen() const { return leader_of_term_.size(); }
  // Which server's ack first covered input n.
  [[nodiscard]] const std::map<std::int64_t, std::size_t>& acked_by() const { return acked_by_; }
  [[nodiscard]] std::int64_t next_n() const { return next_n_; }
  std::vector<Server>& servers() { return servers_; }
  [[nodiscard]] std::int64_t now() const { return now_; }

 private:
  template <typename... A>
  void note(fmt::format_string<A...> f, A&&... a) {
    faults_.push_back(fmt::format("t={} ", now_) + fmt::format(f, std::forward<A>(a)...));
  }
  static Agent robot(const std::string& id) { return {AgentId{id}, {AgentTypeId{"Robot"}}, {{CapabilityId{"move"}, 1.0}}, {}}; }
  static Agent laptop() { return {AgentId{"laptop"}, {AgentTypeId{"Laptop"}}, {{CapabilityId{"ui"}, 1.0}}, {}}; }

  void check_leaders(std::size_t i) {
    const raft::Replica& r = *servers_[i].replica;
    if (!r.consensus().is_leader()) return;
    auto [it, fresh] = leader_of_term_.try_emplace(r.term(), i);
    if (!fresh && it->second != i) {
      problems_.push_back(fmt::format("two leaders in term {}: r{} and r{}", r.term(), it->second + 1, i + 1));
    }
  }
  void on_ack(const Ack& a, std::size_t server) {
    for (Client& c : clients_) {
      if (c.source != a.source || c.incarnation != a.incarnation) continue;
      if (a.term < c.highest_term_seen) continue;  // an older leader's
      c.highest_term_seen = a.term;
      if (a.watermark < c.highest_watermark) {
        problems_.push_back(fmt::format("t={} {}: ack went back from {} to {} (term {}, r{})", now_, c.source,
                                        c.highest_watermark, a.watermark, a.term, server + 1));
      }
      c.highest_watermark = std::max(c.highest_watermark, a.watermark);
      for (auto it = c.unacked.begin(); it != c.unacked.end() && it->first <= a.watermark;) {
        c.acked.insert(it->second);
        acked_by_[it->second] = server;
        it = c.unacked.erase(it);
      }
    }
  }

  Options opt_;
  std::mt19937_64 rng_;
  std::uint64_t seed_;
  std::int64_t now_ = 0;
  Net net_;
  std::vector<Server> servers_;
  std::vector<Client> clients_;
  std::map<AgentId, Agent> agents_{{AgentId{"laptop"}, laptop()}, {AgentId{"robot"}, robot("robot")}};
  std::int64_t next_n_ = 1;
  std::map<std::int64_t, std::size_t> acked_by_;
  std::map<std::uint64_t, std::size_t> leader_of_term_;
  std::map<std::size_t, std::int64_t> restart_at_;  // servers that exited, restarted then
  std::vector<std::string> problems_;
  std::vector<std::string> faults_;
  std::vector<std::string> logs_;
};

}  // namespace cadre::reorg::sim
