// raft_sim's safety checks on libraft's own io (raft/fixture.h, raft_fixture_sim.hpp): the same
// fault schedules, the same clients and checker, cadre's ServiceFsm under a leader driver with
// Replica's rule. And libraft 0.15's heartbeat match (a follower answers a heartbeat with its last
// *stored* index, stale entries included; a new leader that has appended at that index takes it
// as a match): reproduced on the fixture's io, and the same scenario on CadreIo (raft_sim.hpp's
// Cluster) with its clamp off and on.
#include "raft_fixture_sim.hpp"

#include "raft_sim.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <sstream>
#include <type_traits>

#include <gtest/gtest.h>

namespace cadre::reorg {
namespace {

using fixture_sim::FixtureCluster;
using fixture_sim::kServers;

std::size_t schedules() {
  const char* n = std::getenv("CADRE_SIM_SCHEDULES");  // a longer campaign outside CI
  return n != nullptr ? static_cast<std::size_t>(std::strtoul(n, nullptr, 10)) : 200;
}

struct Outcome {
  std::vector<std::string> problems;
  bool converged = false;
  std::int64_t sim_ms = 0;
  std::string schedule;
  std::string logs;
  bool false_match = false;      // fixture: a follower with a false match index on the leader
  bool exited = false;           // raft_sim: a replica exited (Consensus::failed) and was restarted
  bool barrier_failed = false;   // the leader's barrier never applied: it never proposes in its term
  int crashed = 0;               // isolated(): the signal that ended the schedule's process, 0 if none
};

// Runs `run` in a child process (a crash of one schedule must not end a campaign) and returns
// its outcome, or one with `crashed` set to the signal that killed the child.
template <typename F>
Outcome isolated(F run) {
  int fds[2];
  if (pipe(fds) != 0) throw std::runtime_error("pipe");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork");
  if (pid == 0) {
    close(fds[0]);
    const Outcome o = run();
    std::string out = fmt::format("{} {} {} {} {} {}\n", o.converged ? 1 : 0, o.sim_ms, o.false_match ? 1 : 0,
                                  o.exited ? 1 : 0, o.barrier_failed ? 1 : 0, o.problems.size());
    for (const auto& p : o.problems) out += fmt::format("{}\n{}", p.size(), p);
    out += fmt::format("{}\n{}", o.schedule.size(), o.schedule);
    for (std::size_t at = 0; at < out.size();) {
      const ssize_t n = write(fds[1], out.data() + at, out.size() - at);
      if (n <= 0) _exit(3);
      at += static_cast<std::size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string in;
  char buf[65536];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) in.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  Outcome o;
  if (WIFSIGNALED(status)) {
    o.crashed = WTERMSIG(status);
    return o;
  }
  std::istringstream is{in};
  int converged = 0, false_match = 0, exited = 0, barrier = 0;
  std::size_t n = 0;
  is >> converged >> o.sim_ms >> false_match >> exited >> barrier >> n;
  o.converged = converged != 0;
  o.false_match = false_match != 0;
  o.exited = exited != 0;
  o.barrier_failed = barrier != 0;
  auto text = [&is] {
    std::size_t len = 0;
    is >> len;
    is.get();
    std::string t(len, '\0');
    is.read(t.data(), static_cast<std::streamsize>(len));
    return t;
  };
  for (std::size_t i = 0; i < n; ++i) o.problems.push_back(text());
  o.schedule = text();
  return o;
}

// raft_sim_test's run_schedule, for either cluster: a calm start, `faults` random faults
// 200-800 ms apart while inputs flow, then calm until every replica has everything and every
// client its acks (at most 30 s).
template <typename C, typename O>
Outcome run_schedule(std::uint64_t seed, O o, int faults, std::size_t log_lines = 40) {
  C c{seed, o};
  std::mt19937_64 rng{seed};
  c.run_for(1000);
  for (int f = 0; f < faults; ++f) {
    c.random_fault();
    c.run_for(std::uniform_int_distribution<std::int64_t>{200, 800}(rng));
  }
  c.calm();
  for (int i = 0; i < 60 && !c.converged(); ++i) c.run_for(500, false);
  Outcome out;
  out.converged = c.converged();
  out.sim_ms = c.now();
  out.schedule = c.schedule();
  out.problems = c.check_final();
  out.logs = c.recent_logs(log_lines);
  if constexpr (std::is_same_v<C, FixtureCluster>) {
    out.false_match = !c.false_matches().empty();
    out.barrier_failed = c.leader_not_ready();
  } else {
    out.exited = c.recent_logs(1'000'000).find(": exits: ") != std::string::npos;
    for (auto& s : c.servers()) {
      if (s.replica && s.replica->consensus().is_leader() && !s.replica->leader()) out.barrier_failed = true;
    }
  }
  return out;
}

std::size_t log_lines() { return std::getenv("CADRE_SIM_SEED") != nullptr ? 100000 : 40; }

TEST(RaftFixtureSim, ThreeServersElectOneLeaderAndCommitEveryInput) {
  FixtureCluster c{1};
  c.run_for(3000);
  c.calm();
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  EXPECT_TRUE(c.converged()) << c.recent_logs();
  EXPECT_GT(c.acked(), 300u);
  EXPECT_EQ(c.terms_seen(), 1u);
  EXPECT_EQ(c.check_final(), std::vector<std::string>{}) << c.recent_logs();
}

// The checker must see what it checks: inputs reach every server's state through the fixture.
TEST(RaftFixtureSim, EveryServerAppliesTheCommittedInputs) {
  FixtureCluster c{2};
  c.run_for(2000);
  c.calm();
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  ASSERT_TRUE(c.converged()) << c.recent_logs();
  for (auto& s : c.servers()) {
    std::size_t go = 0;
    for (const auto& [id, g] : s.fsm->state().control().goals().instances()) go += g.cls.value() == "Go" ? 1u : 0u;
    EXPECT_EQ(go, c.acked()) << s.name;
  }
}

// 200 schedules (CADRE_SIM_SCHEDULES=n for more; CADRE_SIM_SEED=k replays one;
// CADRE_SIM_DISCONNECT=1 partitions with raft_fixture_disconnect): no acknowledged
// input lost, none applied twice, no two leaders in a term, equal digests at equal index. A
// schedule that does not converge must be explained by one of two known causes, which the
// message lists: libraft 0.15's heartbeat match (a false match index on the leader: the fixture
// io has no clamp), or a leader whose barrier failed (Replica's rule: that term never proposes).
TEST(RaftFixtureSim, SeededFaultSchedulesKeepEveryAcknowledgedInput) {
  std::size_t failed = 0, stuck_false_match = 0, stuck_barrier = 0;
  const char* one = std::getenv("CADRE_SIM_SEED");
  const std::uint64_t from = one != nullptr ? std::strtoull(one, nullptr, 10) : 1;
  const std::uint64_t to = one != nullptr ? from : schedules();
  std::string explained;
  fixture_sim::Options o;
  o.partition_by_disconnect = std::getenv("CADRE_SIM_DISCONNECT") != nullptr;  // the other partition mapping
  for (std::uint64_t seed = from; seed <= to; ++seed) {
    Outcome r = run_schedule<FixtureCluster>(seed, o, 12, log_lines());
    EXPECT_EQ(r.problems, std::vector<std::string>{}) << r.schedule << "\n" << r.logs;
    bool bad = !r.problems.empty();
    if (!r.converged) {
      if (r.false_match) {
        ++stuck_false_match;
        explained += fmt::format(" {}(false match)", seed);
      } else if (r.barrier_failed) {
        ++stuck_barrier;
        explained += fmt::format(" {}(barrier failed)", seed);
      } else {
        ADD_FAILURE() << "did not converge, for no known reason: " << r.schedule << "\n" << r.logs;
        bad = true;
      }
      if (one != nullptr) std::cout << r.schedule << "\n" << r.logs;
    }
    if (bad && ++failed >= 3) break;
  }
  std::cout << "fixture io, seeds " << from << ".." << to << ": not converged by libraft's heartbeat match "
            << stuck_false_match << ", by a failed barrier " << stuck_barrier << ";" << explained << "\n";
}

// Partitions as raft_fixture_disconnect (sends fail with RAFT_NOCONNECTION) rather than silent
// loss: the same safety, and the fixture's link asserts hold (saturate needs a connected link).
TEST(RaftFixtureSim, PartitionsThatRefuseSendsKeepEveryAcknowledgedInput) {
  fixture_sim::Options o;
  o.partition_by_disconnect = true;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    Outcome r = run_schedule<FixtureCluster>(seed, o, 12);
    EXPECT_EQ(r.problems, std::vector<std::string>{}) << r.schedule << "\n" << r.logs;
    EXPECT_TRUE(r.converged || r.false_match) << r.schedule << "\n" << r.logs;
  }
}

// The same checker catches the old protocol's fault on the fixture too.
TEST(RaftFixtureSim, AcksBeforeCommitAreCaughtByTheChecker) {
  fixture_sim::Options o;
  o.unsafe_ack_before_commit = true;
  std::size_t caught = 0;
  for (std::uint64_t seed = 1; seed <= 40 && caught == 0; ++seed) {
    for (const auto& p : run_schedule<FixtureCluster>(seed, o, 12).problems) {
      if (p.find("is lost") != std::string::npos) ++caught;
    }
  }
  EXPECT_GT(caught, 0u) << "40 schedules with acks at intake lost no acknowledged input: the checker is blind";
}

// "The same fault schedules": a seed gives the fixture the very schedule (fault, target, time)
// it gives raft_sim, unless a raft_sim replica exited and restarted (a draw the fixture, which has
// no exits, does not make).
TEST(RaftFixtureSim, ASeedGivesTheFaultScheduleItGivesRaftSim) {
  std::size_t compared = 0;
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Outcome ours = run_schedule<sim::Cluster>(seed, sim::Options{}, 12);
    Outcome fixture = run_schedule<FixtureCluster>(seed, fixture_sim::Options{}, 12);
    if (ours.exited) continue;
    ++compared;
    EXPECT_EQ(fixture.schedule, ours.schedule) << "seed " << seed;
  }
  EXPECT_GE(compared, 4u);
}

// --- libraft's heartbeat match ------------------------------------------------------------------

Command go_command(std::uint64_t term, std::int64_t n) {
  return Command{term, 1'700'000'000'000 + n,
                 {Envelope{"bridge/raw", static_cast<std::uint64_t>(n), AppEvent{EventClassId{"go"}, {{"n", n}}, GoalId{2}}, 1}}};
}

// raft_fixture_check.cpp's race, on the fixture with cadre's state machine: a leader cut off from
// the others writes an entry that never commits and steps down; the others elect a new leader; on
// the heal the old leader answers the new leader's first heartbeat with its last stored index
// (the stale entry's), and the new leader, which has just appended an entry at that index, takes
// it as a match. `race` = false waits 1 s after the heal before that append (the control).
struct RaceResult {
  std::size_t old_leader = 0, new_leader = 0;
  raft_index old_commit = 0, new_commit = 0, old_applied = 0, new_applied = 0;
  std::vector<std::size_t> false_matches;
  std::string logs;
};
RaceResult fixture_race(bool race) {
  fixture_sim::Options o;
  o.drive = false;
  o.randomize_election_timeouts = false;  // 300, 400, 500 ms: deterministic elections
  FixtureCluster c{1, o};
  RaceResult out;
  c.run_for(1000, false);
  const auto leader = c.leader();
  if (!leader) throw std::runtime_error("no leader after 1 s");
  const std::size_t l = *leader;
  out.old_leader = l;
  const std::uint64_t term = c.raft(l)->current_term;
  for (std::int64_t n = 1; n <= 10; ++n) {
    if (c.raw_apply(l, go_command(term, n)) != 0) throw std::runtime_error("raw_apply");
  }
  c.run_for(1000, false);
  c.isolate(l);
  if (c.raw_apply(l, go_command(term, 11)) != 0) throw std::runtime_error("raw_apply (stale)");
  for (int ms = 0; ms < 3000 && raft_state(c.raft(l)) == RAFT_LEADER; ++ms) c.step(false);
  std::optional<std::size_t> l2;
  for (int ms = 0; ms < 3000 && !(l2 = c.leader()); ++ms) c.step(false);
  if (!l2 || *l2 == l) throw std::runtime_error("no new leader");
  out.new_leader = *l2;
  c.heal();
  if (race) {  // the new leader appends as soon as the old one has heard from it (its answer is on the way)
    for (int ms = 0; ms < 2000 && c.raft(l)->follower_state.current_leader.id != c.raft(*l2)->id; ++ms) c.step(false);
  } else {
    c.run_for(1000, false);
  }
  if (c.raw_apply(*l2, go_command(c.raft(*l2)->current_term, 12)) != 0) throw std::runtime_error("raw_apply (new)");
  c.run_for(15000, false);
  out.old_commit = c.raft(l)->commit_index;
  out.new_commit = c.raft(*l2)->commit_index;
  out.old_applied = c.servers()[l].fsm->state().applied_index();
  out.new_applied = c.servers()[*l2].fsm->state().applied_index();
  out.false_matches = c.false_matches();
  out.logs = c.recent_logs();
  return out;
}

TEST(RaftFixtureSim, HeartbeatMatchStrandsTheOldLeaderOnTheFixtureIo) {
  const RaceResult r = fixture_race(true);
  std::cout << "15 s after the heal:\n" << r.logs;
  EXPECT_LT(r.old_commit, r.new_commit) << "the old leader caught up: " << r.logs;
  EXPECT_LT(r.old_applied, r.new_applied) << r.logs;
  EXPECT_EQ(r.false_matches, std::vector<std::size_t>{r.old_leader}) << r.logs;
}

TEST(RaftFixtureSim, HeartbeatMatchSettledHeartbeatsConverge) {
  const RaceResult r = fixture_race(false);
  EXPECT_EQ(r.old_commit, r.new_commit) << r.logs;
  EXPECT_EQ(r.old_applied, r.new_applied) << r.logs;
  EXPECT_EQ(r.false_matches, std::vector<std::size_t>{}) << r.logs;
}

// The same bug with Replica's rule, on both ios. The race above cannot happen to a cadre leader:
// Replica appends a barrier the moment it leads, so the new leader's first entry is in its log
// before any heartbeat goes out, and the probe that reaches the old leader after the heal carries
// it. What can happen: a new leader's barrier is stranded by a partition of all three, that leader
// steps down, and after the heal another server wins while the stranded one is reachable: its
// answer to the winner's first heartbeat (sent at the election, before the winner's barrier)
// names the stranded barrier's index, where the winner has just put its own barrier.
struct View {
  bool leader = false;
  std::uint64_t term = 0, last = 0, commit = 0;
};
View view(sim::Cluster& c, std::size_t i) {
  if (!c.servers()[i].replica) return {};  // down (killed, or exited after a failed write)
  const raft::Consensus& cs = c.servers()[i].replica->consensus();
  return {cs.is_leader(), cs.term(), cs.last_index(), cs.commit_index()};
}
View view(FixtureCluster& c, std::size_t i) {
  struct raft* r = c.raft(i);
  return {raft_state(r) == RAFT_LEADER, r->current_term, raft_last_index(r), r->commit_index};
}
template <typename C>
std::optional<std::size_t> leader_of(C& c, std::optional<std::size_t> except = std::nullopt) {
  std::optional<std::size_t> out;
  for (std::size_t i = 0; i < kServers; ++i) {
    if (i == except) continue;
    if (view(c, i).leader && (!out || view(c, i).term > view(c, *out).term)) out = i;
  }
  return out;
}

struct Stranded {
  bool ran = false;        // a second leader was elected and stranded
  std::size_t stranded = 0;
  std::optional<std::size_t> winner;  // after the heal
  View s, w;               // the stranded server and the winner, 15 s after the heal
  bool stuck = false;      // the winner is another server and the stranded one stays behind it
  bool freed = false;      // after that, new inputs for 300 ms: every server at the winner's commit
  std::uint64_t clamped = 0;
  std::string logs;
};
template <typename C>
Stranded strand_a_barrier(C& c) {
  Stranded out;
  c.run_for(2000);
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  if (!c.converged()) return out;
  const auto l0 = leader_of(c);
  if (!l0) return out;
  c.isolate(*l0);
  std::optional<std::size_t> l;
  for (int ms = 0; ms < 3000 && !(l = leader_of(c, l0)); ++ms) c.step(false);
  if (!l) return out;
  c.isolate(*l);  // with l0 already cut off: no link is left, and l's barrier is in its log only
  out.ran = true;
  out.stranded = *l;
  c.run_for(1500, false);  // l steps down; no one can be elected
  c.heal();
  c.run_for(15000, false);
  out.winner = leader_of(c);
  out.s = view(c, *l);
  if (out.winner) out.w = view(c, *out.winner);
  out.stuck = out.winner && *out.winner != *l && out.s.commit < out.w.commit;
  if constexpr (std::is_same_v<C, sim::Cluster>) out.clamped = c.servers()[*l].replica->consensus().io().clamped();
  out.logs = c.recent_logs();
  // New entries free a stranded follower in libraft 0.15: the leader's pipeline sends past the
  // follower's log, whose rejection is then above the false match index, and the probe walks back.
  c.run_for(300, true);
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  out.freed = c.converged();
  if (const auto w = leader_of(c)) {
    for (std::size_t i = 0; i < kServers; ++i) out.freed = out.freed && view(c, i).commit == view(c, *w).commit;
  }
  return out;
}

TEST(RaftFixtureSim, HeartbeatMatchSameScenarioStrandsAFollowerOnBothIosUnlessCadreClamps) {
  std::size_t fixture_stuck = 0, off_stuck = 0, on_stuck = 0, on_other_winner = 0;
  std::string report;
  for (std::uint64_t seed = 1; seed <= 12; ++seed) {
    FixtureCluster fc{seed};
    const Stranded fx = strand_a_barrier(fc);
    sim::Cluster off_c{seed, sim::Options{.clamp_heartbeat_match = false}};
    const Stranded off = strand_a_barrier(off_c);
    sim::Cluster on_c{seed, sim::Options{.clamp_heartbeat_match = true}};
    const Stranded on = strand_a_barrier(on_c);
    ASSERT_TRUE(fx.ran && off.ran && on.ran) << "seed " << seed;
    fixture_stuck += fx.stuck ? 1u : 0u;
    off_stuck += off.stuck ? 1u : 0u;
    on_stuck += on.stuck ? 1u : 0u;
    auto line = [](const Stranded& s) {
      return fmt::format("stranded r{} winner {} commit {} vs {}{}", s.stranded + 1,
                         s.winner ? fmt::format("r{}", *s.winner + 1) : std::string{"-"}, s.s.commit, s.w.commit,
                         s.stuck ? " STUCK" : "");
    };
    report += fmt::format("seed {}: fixture {} | cadre clamp off {} | clamp on {} (clamped {})\n", seed, line(fx),
                          line(off), line(on), on.clamped);
    if (on.winner && *on.winner != on.stranded) {
      ++on_other_winner;
      EXPECT_EQ(on.s.commit, on.w.commit) << "seed " << seed << ", clamp on: the stranded server stays behind\n" << on.logs;
      EXPECT_GT(on.clamped, 0u) << "seed " << seed << ": the clamp was not needed, the scenario missed the race";
    }
    if (off.stuck) {
      EXPECT_EQ(off.clamped, 0u);
    }
    EXPECT_TRUE(fx.freed && off.freed && on.freed) << "seed " << seed << ": new inputs did not free the stranded follower\n"
                                                    << fx.logs << off.logs << on.logs;
  }
  std::cout << report;
  EXPECT_GT(fixture_stuck, 0u) << "the fixture's io never showed the stuck follower\n" << report;
  EXPECT_GT(off_stuck, 0u) << "CadreIo with the clamp off never showed the stuck follower\n" << report;
  EXPECT_EQ(on_stuck, 0u) << report;
  EXPECT_GT(on_other_winner, 0u) << report;
}

// --- a leader whose barrier cannot be written -----------------------------------------------------

// A new leader whose barrier write fails must not stop the acknowledgements. At d3cc433 it did
// (Replica only logged the failed raft_barrier: `ready_` stayed false for the whole term, nothing
// was proposed, and the leader, heartbeating, stayed leader: raft_sim seed 587 never converged).
// Since fe179dd Replica tries the barrier again, and CadreIo makes a replica whose write failed
// exit (it restarts on its store). The fixture's driver tries again as Replica does.
// The fault is aimed at the candidate between its vote and its barrier: raft_sim's
// MemoryRaftStore::fail_next set once its term went up (set_term and set_vote are done), the
// fixture's with Options::disk_fault_waits_for_leadership.
template <typename C>
bool fail_the_barrier_of_the_next_leader(C& c, std::int64_t& first_after) {
  c.run_for(2000);
  for (int i = 0; i < 20 && !c.converged(); ++i) c.run_for(500, false);
  const auto l0 = leader_of(c);
  if (!l0) return false;
  const std::uint64_t old_term = view(c, *l0).term;
  c.isolate(*l0);
  std::optional<std::size_t> armed, l;
  for (int ms = 0; ms < 3000 && !l; ++ms) {
    c.step(true);
    for (std::size_t j = 0; j < kServers && !armed; ++j) {
      if (j == *l0 || view(c, j).term <= old_term) continue;
      armed = j;
      if constexpr (std::is_same_v<C, sim::Cluster>) {
        c.servers()[j].store->fail_next = true;
      } else {
        c.disk_fault(j);
      }
    }
    l = leader_of(c, l0);
  }
  if (!l || l != armed) return false;  // the armed candidate did not win
  first_after = c.next_n();
  c.run_for(5000);
  return true;
}

TEST(RaftFixtureSim, ALeaderWhoseBarrierWriteFailedDoesNotStopTheAcknowledgements) {
  std::size_t ran = 0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    sim::Cluster ours{seed};
    fixture_sim::Options o;
    o.disk_fault_waits_for_leadership = true;
    FixtureCluster fixture{seed, o};
    for (const bool is_ours : {true, false}) {
      std::int64_t first_after = 0;
      if (!(is_ours ? fail_the_barrier_of_the_next_leader(ours, first_after)
                    : fail_the_barrier_of_the_next_leader(fixture, first_after))) {
        continue;
      }
      ++ran;
      std::size_t acked_after = 0;
      for (const auto& [n, server] : is_ours ? ours.acked_by() : fixture.acked_by()) acked_after += n >= first_after ? 1u : 0u;
      const std::string logs = is_ours ? ours.recent_logs(1'000'000) : fixture.recent_logs(1'000'000);
      const char* name = is_ours ? "cadre io" : "fixture io";
      EXPECT_NE(logs.find("barrier of term"), std::string::npos) << name << " seed " << seed << ": the barrier did not fail";
      EXPECT_GT(acked_after, 100u) << name << " seed " << seed << ": 5 s after the election, "
                                   << acked_after << " of the inputs sent since were acknowledged\n"
                                   << (is_ours ? ours.recent_logs(30) : fixture.recent_logs(30));
    }
  }
  EXPECT_GE(ran, 2u) << "the fault was not aimed at a winner's barrier";
}

// --- the side-by-side campaign ------------------------------------------------------------------

// CADRE_SIM_REPORT=1 (with CADRE_SIM_SCHEDULES=n): the same n schedules on both ios, one table.
TEST(RaftFixtureSim, SideBySideReport) {
  if (std::getenv("CADRE_SIM_REPORT") == nullptr) GTEST_SKIP() << "set CADRE_SIM_REPORT=1 to run the campaign";
  const std::size_t n = schedules();
  struct Row {
    std::size_t run = 0, crashed = 0, with_problems = 0, problems = 0, not_converged = 0, false_match = 0, barrier = 0,
                exited = 0;
    std::int64_t sim_ms = 0;
    double wall_s = 0;
    std::string seeds;
  };
  Row ours, fixture;
  std::size_t same_schedule = 0;
  for (std::uint64_t seed = 1; seed <= n; ++seed) {
    auto t0 = std::chrono::steady_clock::now();
    Outcome a = isolated([seed] { return run_schedule<sim::Cluster>(seed, sim::Options{}, 12); });
    auto t1 = std::chrono::steady_clock::now();
    Outcome b = isolated([seed] { return run_schedule<FixtureCluster>(seed, fixture_sim::Options{}, 12); });
    auto t2 = std::chrono::steady_clock::now();
    ours.wall_s += std::chrono::duration<double>(t1 - t0).count();
    fixture.wall_s += std::chrono::duration<double>(t2 - t1).count();
    same_schedule += a.schedule == b.schedule ? 1u : 0u;
    for (auto [row, o] : {std::pair{&ours, &a}, std::pair{&fixture, &b}}) {
      ++row->run;
      if (o->crashed != 0) {
        ++row->crashed;
        row->seeds += fmt::format(" {}(crash: signal {})", seed, o->crashed);
        continue;
      }
      row->sim_ms += o->sim_ms;
      row->problems += o->problems.size();
      if (!o->problems.empty()) {
        ++row->with_problems;
        row->seeds += fmt::format(" {}:problem", seed);
        std::cout << (row == &ours ? "cadre io" : "fixture io") << " seed " << seed << ": " << o->problems.front() << "\n";
      }
      if (!o->converged) {
        ++row->not_converged;
        row->false_match += o->false_match ? 1u : 0u;
        row->barrier += o->barrier_failed ? 1u : 0u;
        row->seeds += fmt::format(" {}{}", seed, o->false_match ? "(fm)" : o->barrier_failed ? "(barrier)" : "");
      }
      row->exited += o->exited ? 1u : 0u;
    }
  }
  auto print = [](const char* name, const Row& r) {
    return fmt::format("| {} | {} | {} | {} ({} problems) | {} (false match {}, failed barrier {}) | {:.1f} s | {:.1f} s |\n",
                       name, r.run, r.crashed, r.with_problems, r.problems, r.not_converged, r.false_match, r.barrier,
                       static_cast<double>(r.sim_ms) / 1000.0, r.wall_s);
  };
  std::cout << "| io | schedules | crashed | with problems | not converged | sim time | wall time |\n"
               "|---|---|---|---|---|---|---|\n"
            << print("CadreIo (raft_sim Cluster)", ours) << print("raft/fixture.h", fixture)
            << "same fault schedule text: " << same_schedule << " of " << n << "; cadre schedules with a replica exit: "
            << ours.exited << "\ncadre seeds:" << ours.seeds << "\nfixture seeds:" << fixture.seeds << "\n";
  EXPECT_EQ(ours.with_problems, 0u);
  EXPECT_EQ(fixture.with_problems, 0u);
  EXPECT_EQ(fixture.crashed, 0u);  // CadreIo's crashes are services/reorg/raft's to fix (see the report)
}

}  // namespace
}  // namespace cadre::reorg
