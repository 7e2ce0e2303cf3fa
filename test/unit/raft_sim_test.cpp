// Deterministic simulation of cadre-reorgd's replication (raft_sim.hpp): the real Replica
// (libraft over cadre's io, the service's state machine, the leader's intake) under seeded fault
// schedules: kills and restarts on the same store, partitions, SIGSTOP-like pauses, disk latency
// and write failures, network latency and loss. The checker: every acknowledged input applied
// exactly once in the final state of every replica, no input applied twice, no two leaders in one
// term, equal digests at equal index. A failing seed prints its schedule.
#include "raft_sim.hpp"

#include <cstdlib>

#include <gtest/gtest.h>

namespace cadre::reorg::sim {
namespace {

std::size_t schedules() {
  const char* n = std::getenv("CADRE_SIM_SCHEDULES");  // a longer campaign outside CI
  return n != nullptr ? static_cast<std::size_t>(std::strtoul(n, nullptr, 10)) : 200;
}

// One schedule: a calm start, `faults` random faults 200-800 ms apart while inputs flow, then
// calm until every replica has everything and every client its acks.
std::vector<std::string> run_schedule(std::uint64_t seed, Options o, int faults, bool* converged = nullptr,
                                      std::string* schedule = nullptr, std::string* logs = nullptr) {
  Cluster c{seed, o};
  std::mt19937_64 rng{seed};
  c.run_for(1000);
  for (int f = 0; f < faults; ++f) {
    c.random_fault();
    c.run_for(std::uniform_int_distribution<std::int64_t>{200, 800}(rng));
  }
  c.calm();
  for (int i = 0; i < 60 && !c.converged(); ++i) c.run_for(500, false);
  if (converged != nullptr) *converged = c.converged();
  if (schedule != nullptr) *schedule = c.schedule();
  if (logs != nullptr) *logs = c.recent_logs(std::getenv("CADRE_SIM_SEED") != nullptr ? 100000 : 40);
  return c.check_final();
}

TEST(RaftSim, ThreeReplicasElectOneLeaderAndCommitEveryInput) {
  Cluster c{1};
  c.run_for(3000);
  c.calm();
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  EXPECT_TRUE(c.converged()) << c.recent_logs();
  EXPECT_GT(c.acked(), 300u);
  EXPECT_EQ(c.terms_seen(), 1u);
  EXPECT_EQ(c.check_final(), std::vector<std::string>{}) << c.recent_logs();
}

TEST(RaftSim, SeededFaultSchedulesKeepEveryAcknowledgedInput) {
  std::size_t failed = 0;
  const char* one = std::getenv("CADRE_SIM_SEED");  // replay one schedule: CADRE_SIM_SEED=17
  const std::uint64_t from = one != nullptr ? std::strtoull(one, nullptr, 10) : 1;
  const std::uint64_t to = one != nullptr ? from : schedules();
  for (std::uint64_t seed = from; seed <= to; ++seed) {
    bool converged = false;
    std::string schedule, logs;
    auto problems = run_schedule(seed, Options{}, 12, &converged, &schedule, &logs);
    EXPECT_TRUE(converged) << schedule << "\n" << logs;
    EXPECT_EQ(problems, std::vector<std::string>{}) << schedule << "\n" << logs;
    if (!converged || !problems.empty()) {
      if (++failed >= 3) break;  // enough to read
    }
  }
}

// The same checker catches the old protocol's fault: acks before commit lose inputs.
TEST(RaftSim, AcksBeforeCommitAreCaughtByTheChecker) {
  Options o;
  o.unsafe_ack_before_commit = true;
  std::size_t caught = 0;
  for (std::uint64_t seed = 1; seed <= 40 && caught == 0; ++seed) {
    auto problems = run_schedule(seed, o, 12);
    for (const auto& p : problems) {
      if (p.find("is lost") != std::string::npos) ++caught;
    }
  }
  EXPECT_GT(caught, 0u) << "40 schedules with acks at intake lost no acknowledged input: the checker is blind";
}

// A leader cut off from the majority acknowledges nothing more and steps down within an election
// timeout or two; the majority elects a new one and goes on.
TEST(RaftSim, LeaderCutOffFromTheMajorityStepsDownAndAcksNothing) {
  Cluster c{7};
  c.run_for(2000);
  std::size_t leader = 99;
  for (std::size_t i = 0; i < c.servers().size(); ++i) {
    if (c.servers()[i].replica->leader()) leader = i;
  }
  ASSERT_NE(leader, 99u);
  const std::uint64_t old_term = c.servers()[leader].replica->term();
  const std::int64_t first_cut_off = c.next_n();  // inputs from here on are sent after the cut
  c.isolate(leader);
  std::int64_t stepped_down_after = -1;
  for (int ms = 0; ms < 2000; ++ms) {
    c.step(true);
    if (stepped_down_after < 0 && !c.servers()[leader].replica->consensus().is_leader()) stepped_down_after = ms;
  }
  EXPECT_GE(stepped_down_after, 0) << "the cut-off leader never stepped down";
  std::size_t acked_by_new = 0;
  for (const auto& [n, server] : c.acked_by()) {
    if (n < first_cut_off) continue;
    EXPECT_NE(server, leader) << "input " << n << " was acknowledged by the leader cut off from the majority";
    ++acked_by_new;
  }
  EXPECT_GT(acked_by_new, 0u);
  EXPECT_LE(stepped_down_after, 2 * 300 + 100);  // within 2 x election timeout (randomized [T, 2T])
  std::size_t new_leader = 99;
  for (std::size_t i = 0; i < c.servers().size(); ++i) {
    if (i != leader && c.servers()[i].replica->leader()) new_leader = i;
  }
  ASSERT_NE(new_leader, 99u);
  EXPECT_GT(c.servers()[new_leader].replica->term(), old_term);
  c.calm();
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  EXPECT_TRUE(c.converged());
  EXPECT_EQ(c.check_final(), std::vector<std::string>{}) << c.schedule();
}

// A replica restarted on an old copy of its journal, with its links down for a while, does not
// take over with what it has, and terms never go backwards.
TEST(RaftSim, ReplicaRestartedOnAnOldJournalDoesNotTakeOver) {
  Cluster c{11};
  c.run_for(1500);
  auto old_store = c.servers()[2].store->copy();
  c.run_for(2000);
  std::uint64_t highest = 0;
  for (auto& s : c.servers()) highest = std::max(highest, s.replica->term());
  c.kill(2);
  c.servers()[2].store = std::move(old_store);
  c.isolate(2);
  c.revive(2);
  c.run_for(1500);
  c.heal();
  c.run_for(3000);
  for (auto& s : c.servers()) EXPECT_GE(s.replica->term(), highest);
  c.calm();
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  EXPECT_TRUE(c.converged());
  EXPECT_EQ(c.check_final(), std::vector<std::string>{}) << c.schedule() << c.recent_logs();
}

}  // namespace
}  // namespace cadre::reorg::sim

namespace cadre::reorg::sim {
namespace {

// libraft asks CadreIo for a tick every heartbeat period and checks its election timer only on a
// tick; max_tick_ms (cadre-reorgd: --raft-tick-ms 10) makes the io tick more often, never less.
class NoTransport final : public raft::Transport {
 public:
  Result<void> send(std::uint64_t, std::string) override { return {}; }
};

int ticks_in(unsigned asked_ms, unsigned max_tick_ms, std::int64_t span_ms) {
  raft::MemoryRaftStore store;
  NoTransport transport;
  std::int64_t now = 0;
  raft::CadreIo io{store, transport, [&now] { return now; }, 1};
  io.max_tick_ms = max_tick_ms;
  static int ticks = 0;
  ticks = 0;
  raft_io* rio = io.io();
  EXPECT_EQ(rio->start(rio, asked_ms, [](raft_io*) { ++ticks; }, [](raft_io*, raft_message*) {}), 0);
  for (; now <= span_ms; ++now) static_cast<void>(io.run_pending());
  rio->close(rio, nullptr);
  return ticks;
}

TEST(CadreIoTick, TicksEveryHeartbeatUnlessAShorterTickIsAsked) {
  EXPECT_EQ(ticks_in(50, 0, 500), 10);   // libraft's own period
  EXPECT_EQ(ticks_in(50, 10, 500), 50);  // cadre-reorgd's
  EXPECT_EQ(ticks_in(50, 80, 500), 10);  // never less often than libraft asks
}

}  // namespace
}  // namespace cadre::reorg::sim
