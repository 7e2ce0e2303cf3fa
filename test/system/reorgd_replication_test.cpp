// System tier: three cadre-reorgd replicas (a Raft cluster r1, r2, r3, each its own journal),
// cadre-test-agent agents and a cadre-system-watch reader on one loopback domain; real
// processes, SIGKILL, SIGSTOP, restarts. Each test checks, through what the service publishes
// (the agents' assignments and acks, the replicas' ReplicaStatus) and through the journals
// replayed after every replica stopped:
//  - LeaderKilled...: the leader is killed (SIGKILL) while the laptop has events in flight:
//    every event it was acknowledged is in the new leader's state (acks never go back; every
//    area held once, each journal holds each event once); the agents follow the new term; the
//    killed replica restarts and follows without taking over; then all three are killed and
//    restarted: same goals under a higher term, a new event applied once.
//  - OldJournal...: a follower restarted on an old copy of its journal (an older term) does not
//    lead before it has caught up, catches up, and terms never go backwards.
//  - DeletedJournal...: a follower's journal deleted while it is stopped: it restarts empty,
//    installs the leader's snapshot (while the laptop keeps sending), reports the leader's state
//    digests, and with the leader then killed the service still has every acknowledged input (a
//    next event is acked in sequence; the journals hold the laptop's watermark).
//  - FullDisk...: a follower whose journal is on a full disk (a 1 MiB tmpfs) says so and exits with
//    code 1; the other two go on acknowledging.
//  - StoppedLeader...: a SIGSTOPped leader is replaced; resumed, it steps down; no agent acts on
//    its old term or holds assignments of two terms.
// Waits are bounded and poll; nothing asserts on timing.
#include <sys/mount.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "three_replicas.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;

class ReplicationTest : public ThreeReplicaTest {};

TEST_F(ReplicationTest, LeaderKilledWithEventsInFlightLosesNoAcknowledgedEventAndAllThreeRestartTogether) {
  Child& watch = start_watch();
  for (const auto& id : kReplicaIds) start_replica(id);
  Child& laptop = start_laptop();
  const std::vector<Child*> patrollers = start_patrollers(3);
  std::vector<Child*> agents = patrollers;
  agents.push_back(&laptop);
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();

  const auto first = wait_leader(watch);
  ASSERT_TRUE(first) << "no leader that all three replicas know";
  const std::uint64_t divide = monitor(laptop);
  ASSERT_NE(divide, 0u) << "monitor did not make a DivideArea goal";
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() >= 1; }));

  // Five patrol events, one every 25 ms; once the leader has acknowledged two of them, a burst of
  // five more and the leader killed (SIGKILL) right after them, with them in flight; then the
  // rest of the 30, one every 25 ms, while the two others elect.
  int sent = 0;
  for (; sent < 5; std::this_thread::sleep_for(25ms)) patrol(laptop, divide, ++sent);
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() >= 3; }, 30s)) << "the leader acknowledged nothing";
  for (int i = 0; i < 5; ++i) patrol(laptop, divide, ++sent);
  stop_replica(first->replica, SIGKILL);
  const int killed_after = sent;
  while (sent < 30) {
    patrol(laptop, divide, ++sent);
    std::this_thread::sleep_for(25ms);
    pump_all();
  }

  std::vector<std::string> survivors;
  for (const auto& id : kReplicaIds) {
    if (id != first->replica) survivors.push_back(id);
  }
  std::optional<Status> second;
  std::set<std::uint64_t> areas;
  ASSERT_TRUE(wait_for(
      [&] {
        second = leader_of(watch, {survivors.begin(), survivors.end()});
        areas = areas_held(patrollers);
        return second && second->term > first->term && laptop.highest_acked() == 31 && areas.size() == 30 &&
               covered_once(areas, patrollers) && all_in_term(agents, second->term);
      },
      45s))
      << "after the leader (" << first->replica << ", term " << first->term
      << ") was killed: not every event was applied, or the agents do not follow one new term";
  // What the first leader acknowledged (the laptop's acks before it saw the new term) was not
  // everything: events were in flight when it died.
  std::uint64_t acked_by_first = 0;
  for (const auto& l : laptop.lines()) {
    if (l.rfind("epoch ", 0) == 0 && std::stoull(l.substr(6)) > first->term) break;
    if (l.rfind("acked ", 0) == 0) acked_by_first = std::max<std::uint64_t>(acked_by_first, std::stoull(l.substr(6)));
  }
  EXPECT_GE(acked_by_first, 3u);
  EXPECT_LT(acked_by_first, 1u + static_cast<std::uint64_t>(killed_after)) << "nothing was in flight at the kill";
  EXPECT_EQ(acks_never_go_back(watch), "");
  EXPECT_EQ(terms_go_forward(watch), "");

  // The killed replica restarts on its journal: it follows the leader (all three agree).
  start_replica(first->replica);
  std::optional<Status> now;
  ASSERT_TRUE(wait_for([&] {
    now = leader_of(watch);
    return now && now->term >= second->term && agree(watch, kReplicaIds, now->replica, second->applied);
  }, 30s)) << first->replica << " did not catch up with the leader";
  second = now;

  // All three killed and started again on their journals: the same goals, held once, under a
  // higher term, and a new event applied once.
  const std::set<std::uint64_t> before = areas;
  for (const auto& id : kReplicaIds) stop_replica(id, SIGKILL);
  for (const auto& id : kReplicaIds) start_replica(id);
  std::optional<Status> third;
  ASSERT_TRUE(wait_for(
      [&] {
        third = leader_of(watch);
        areas = areas_held(patrollers);
        return third && third->term > second->term && all_in_term(agents, third->term) && areas == before &&
               covered_once(areas, patrollers);
      },
      45s))
      << "the restarted cluster did not resume the same goals under a higher term";
  EXPECT_EQ(the_one(laptop.held_of("DivideArea")), divide);
  patrol(laptop, divide, 31);
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == 32 && areas_held(patrollers).size() == 31; }, 30s))
      << "the event raised after the restart was not applied";
  for (Child* a : agents) {
    std::string why;
    EXPECT_TRUE(one_epoch_at_a_time(*a, &why)) << a->name() << ": " << why;
  }
  EXPECT_EQ(acks_never_go_back(watch), "");
  EXPECT_EQ(terms_go_forward(watch), "");

  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 30s));
  stop_replicas_and_check_journals("bridge/laptop", 32, 31);
}

TEST_F(ReplicationTest, OldJournalFollowerRestartedOnAnOldCopyOfItsJournalDoesNotTakeOver) {
  Child& watch = start_watch();
  for (const auto& id : kReplicaIds) start_replica(id);
  Child& laptop = start_laptop();
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  const auto first = wait_leader(watch);
  ASSERT_TRUE(first);
  const std::uint64_t divide = monitor(laptop);
  ASSERT_NE(divide, 0u);
  int sent = 0;
  auto patrols = [&](int k) {
    for (int i = 0; i < k; ++i) patrol(laptop, divide, ++sent);
    return wait_for([&] { return laptop.highest_acked() == 1u + static_cast<std::uint64_t>(sent); }, 30s);
  };
  ASSERT_TRUE(patrols(5));
  const std::string f = first->replica == "r1" ? "r2" : "r1";  // a follower

  // An old copy of f's journal (term first->term, 6 inputs); then the cluster moves on to a higher term.
  const auto old = old_journal_then_higher_term(f, *first, watch, patrols);
  ASSERT_TRUE(old);
  const std::string& old_copy = old->path;
  const std::optional<Status> second = old->leader;

  // f killed and started again on the old copy, while events keep coming.
  stop_replica(f, SIGKILL);
  copy_journal(old_copy, journal_of(f));
  const std::size_t mark = watch.lines().size();
  const std::uint64_t index_at_restart = latest(watch).at(leader_of(watch)->replica).applied;
  start_replica(f);
  const auto restarted = std::chrono::steady_clock::now();
  ASSERT_TRUE(patrols(5));
  // It catches up; it never leads before it has (its log is behind: Raft's election
  // restriction), and terms never go backwards.
  ASSERT_TRUE(wait_for(
      [&] { return std::chrono::steady_clock::now() - restarted > 3s && settled(watch, kReplicaIds); },
      30s))
      << f << " did not catch up from its old journal";
  // (Its first status may already carry the leader's term: a heartbeat can arrive before it
  // publishes one. The copy's own term is read from the file.)
  EXPECT_LT(old->term, second->term) << "the old copy of " << f << "'s journal was not older";
  bool seen = false;
  for (const Status& s : statuses(watch, mark)) {
    if (s.replica != f) continue;
    seen = true;
    if (s.applied >= index_at_restart) break;  // caught up with where the leader was at its restart
    EXPECT_FALSE(s.primary) << f << " leads term " << s.term << " on its old journal, at log index " << s.applied;
  }
  EXPECT_TRUE(seen) << f << " published no status after its restart";
  EXPECT_EQ(terms_go_forward(watch), "");
  EXPECT_EQ(acks_never_go_back(watch), "");
  stop_replicas_and_check_journals("bridge/laptop", 21, 20);
}

TEST_F(ReplicationTest, DeletedJournalFollowerStartsEmptyInstallsTheLeadersSnapshotAndNoAckedInputIsLost) {
  Child& watch = start_watch();
  for (const auto& id : kReplicaIds) start_replica(id);
  Child& laptop = start_laptop();
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  ASSERT_TRUE(wait_leader(watch));
  // Enough commands for the leaders to take a snapshot (at 2,048 entries) and drop the entries
  // before it but 512: events the organization rejects (an unknown goal), cheap to apply, one
  // every 3 ms, so most commands carry one. (On a loaded machine the leader may change meanwhile.)
  std::uint64_t sent = 0;
  auto leader_index = [&] {
    const auto l = leader_of(watch);
    return l ? l->applied : 0;
  };
  const auto until = std::chrono::steady_clock::now() + 150s;
  while (std::chrono::steady_clock::now() < until && leader_index() < 2300) {
    for (int i = 0; i < 10; ++i) {
      laptop.send("achieved 999999");
      ++sent;
      std::this_thread::sleep_for(3ms);
    }
    pump_all();
  }
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == sent; }, 30s));
  std::optional<Status> leader;
  ASSERT_TRUE(wait_for([&] {
    leader = leader_of(watch);
    return leader && leader->applied >= 2300 && agree(watch, kReplicaIds, leader->replica, leader->applied);
  }, 30s))
      << "the leader did not reach log index 2,300 (" << sent << " events sent)";

  const std::string f = leader->replica == "r1" ? "r2" : "r1";
  {
    const int status = stop_replica(f, SIGTERM);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << f << " status " << status;
  }
  delete_journal(journal_of(f));
  const std::uint64_t index_at_restart = latest(watch).at(leader->replica).applied;
  Child& fresh = start_replica(f);
  // The laptop goes on sending (one event every 100 ms) until f has caught up beyond where the
  // leader was at its restart. (With no new entry at all, libraft 0.15's leader ignores the empty
  // follower's rejections as stale: they are at or below the match index it had for f.)
  ASSERT_TRUE(wait_for(
      [&] {
        laptop.send("achieved 999999");
        ++sent;
        std::this_thread::sleep_for(100ms);
        const auto st = latest(watch);
        auto me = st.find(f);
        return me != st.end() && me->second.applied > index_at_restart;
      },
      45s))
      << f << " did not catch up after its journal was deleted";
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == sent; }, 30s));
  // Then, quiet, its state digests equal the leader's at the same index.
  ASSERT_TRUE(wait_for(
      [&] {
        const auto st = latest(watch);
        auto l = st.find(leader->replica);
        auto me = st.find(f);
        return l != st.end() && me != st.end() && me->second.applied == l->second.applied &&
               me->second.state == l->second.state && me->second.senders == l->second.senders &&
               me->second.state != "0000000000000000" && agree(watch, kReplicaIds, leader->replica);
      },
      30s))
      << f << " does not report the leader's state digests at the leader's index";
  EXPECT_NE(fresh.stderr_text().find("installed a snapshot at log index"), std::string::npos)
      << f << " caught up without the leader's snapshot";

  // The leader killed: the two others (one of them the fresh one) still hold every acked input,
  // so the next event is the next in sequence and is acked.
  const std::uint64_t acked = laptop.highest_acked();
  stop_replica(leader->replica, SIGKILL);
  std::vector<std::string> rest;
  for (const auto& id : kReplicaIds) {
    if (id != leader->replica) rest.push_back(id);
  }
  const auto next = wait_leader(watch, rest);
  ASSERT_TRUE(next) << "no new leader after " << leader->replica << " was killed";
  laptop.send("achieved 999999");
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == acked + 1; }, 30s))
      << "the event after the leader's death was not acknowledged in sequence";
  EXPECT_EQ(acks_never_go_back(watch), "");
  EXPECT_EQ(terms_go_forward(watch), "");
  ASSERT_TRUE(wait_for([&] { return settled(watch, rest); }, 30s));
  stop_replicas_and_check_journals("bridge/laptop", acked + 1, 0, rest);
}

// A tmpfs mounted for one test, unmounted (lazily: a process may still hold it) by the destructor.
class Tmpfs {
 public:
  Tmpfs(std::string path, const std::string& size) : path_(std::move(path)) {
    std::filesystem::create_directories(path_);
    const std::string opts = "size=" + size + ",mode=0755";
    if (::mount("cadre-test", path_.c_str(), "tmpfs", 0, opts.c_str()) == 0) {
      mounted_ = true;
    } else {
      why_ = fmt::format("cannot mount a tmpfs on {}: {}", path_, std::strerror(errno));
    }
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;
  ~Tmpfs() {
    if (mounted_) (void)::umount2(path_.c_str(), MNT_DETACH);
  }
  [[nodiscard]] const std::string& why() const { return why_; }
  // Writes a file until the file system is full; the bytes written.
  std::size_t fill() const {
    std::ofstream f{path_ + "/filler", std::ios::binary};
    const std::string chunk(4096, 'x');
    std::size_t n = 0;
    while (f.write(chunk.data(), static_cast<std::streamsize>(chunk.size())) && f.flush()) n += chunk.size();
    return n;
  }

 private:
  std::string path_;
  bool mounted_ = false;
  std::string why_;
};

TEST_F(ReplicationTest, FullDiskFollowerExitsWithCodeOneAndTheOthersGoOn) {
  Tmpfs disk{dir_ + "/small", "1m"};
  if (!disk.why().empty()) GTEST_SKIP() << disk.why();
  Child& watch = start_watch();
  for (const auto& id : kReplicaIds) start_replica(id);
  Child& laptop = start_laptop();
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  const auto leader = wait_leader(watch);
  ASSERT_TRUE(leader);
  laptop.send("achieved 999999");
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == 1; }));

  // A follower f moves its journal to the small disk (stopped, copied, restarted there), which
  // then fills up; events keep coming (each one grows f's write-ahead log).
  const std::string f = leader->replica == "r1" ? "r2" : "r1";
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 30s));
  {
    const int status = stop_replica(f, SIGTERM);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << f << " status " << status;
  }
  copy_journal(journal_of(f), dir_ + "/small/" + f + ".db");
  journals_[f] = dir_ + "/small/" + f + ".db";
  Child& full = start_replica(f);
  laptop.send("achieved 999999");
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == 2 && agree(watch, kReplicaIds, leader->replica); }, 30s));
  ASSERT_GT(disk.fill(), 0u);
  std::uint64_t sent = 2;
  int status = 0;
  bool exited = false;
  const auto until = std::chrono::steady_clock::now() + 20s;
  while (!exited && std::chrono::steady_clock::now() < until) {
    laptop.send("achieved 999999");
    ++sent;
    std::this_thread::sleep_for(20ms);
    pump_all();
    if (::waitpid(full.pid(), &status, WNOHANG) == full.pid()) {
      full.forget();
      replica_[f] = nullptr;
      exited = true;
    }
  }
  // The two others go on: everything is acknowledged.
  EXPECT_TRUE(wait_for([&] { return laptop.highest_acked() == sent; }, 30s))
      << "the two others did not go on (" << laptop.highest_acked() << " of " << sent << " acked)";
  EXPECT_NE(full.stderr_text().find("disk is full"), std::string::npos) << f << " did not say that its disk is full";
  ASSERT_TRUE(exited) << f << " still runs with its disk full, 20 s and " << sent - 2 << " events after it filled";
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 1) << f << "'s exit status " << status;
  std::vector<std::string> rest;
  for (const auto& id : kReplicaIds) {
    if (id != f) rest.push_back(id);
  }
  EXPECT_EQ(acks_never_go_back(watch), "");
  const auto l = wait_leader(watch, rest);
  ASSERT_TRUE(l);
  stop_replicas_and_check_journals("bridge/laptop", sent, 0, rest);
}

TEST_F(ReplicationTest, StoppedLeaderResumedAfterANewOneWasElectedStepsDownAndNoAgentActsOnItsTerm) {
  Child& watch = start_watch();
  for (const auto& id : kReplicaIds) start_replica(id);
  Child& laptop = start_laptop();
  const std::vector<Child*> patrollers = start_patrollers(3);
  std::vector<Child*> agents = patrollers;
  agents.push_back(&laptop);
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  const auto first = wait_leader(watch);
  ASSERT_TRUE(first);
  const std::uint64_t divide = monitor(laptop);
  ASSERT_NE(divide, 0u);
  for (int n = 1; n <= 5; ++n) patrol(laptop, divide, n);
  ASSERT_TRUE(wait_for([&] {
    const auto a = areas_held(patrollers);
    return laptop.highest_acked() == 6 && a.size() == 5 && covered_once(a, patrollers);
  }, 30s));

  // SIGSTOP the leader; events keep coming while the two others elect.
  replica(first->replica).signal(SIGSTOP);
  for (int n = 6; n <= 15; ++n) {
    patrol(laptop, divide, n);
    std::this_thread::sleep_for(50ms);
    pump_all();
  }
  std::optional<Status> second;
  ASSERT_TRUE(wait_for(
      [&] {
        second = leader_of(watch);
        const auto a = areas_held(patrollers);
        return second && second->replica != first->replica && second->term > first->term &&
               laptop.highest_acked() == 16 && a.size() == 15 && covered_once(a, patrollers) &&
               all_in_term(agents, second->term);
      },
      45s))
      << "no new leader took over from the stopped " << first->replica;

  // Resumed: it steps down and follows; nothing it publishes of its old term is acted on.
  std::map<const Child*, std::size_t> marks;
  for (const Child* a : agents) marks[a] = a->lines().size();
  const std::size_t watch_mark = watch.lines().size();
  replica(first->replica).signal(SIGCONT);
  const auto resumed = std::chrono::steady_clock::now();
  patrol(laptop, divide, 16);
  std::optional<Status> now;
  ASSERT_TRUE(wait_for(
      [&] {
        now = leader_of(watch);
        const auto st = latest(watch);
        auto it = st.find(first->replica);
        const auto a = areas_held(patrollers);
        return std::chrono::steady_clock::now() - resumed > 3s && now && now->replica != first->replica &&
               it != st.end() && !it->second.primary && it->second.term == now->term &&
               it->second.leader == now->replica && laptop.highest_acked() == 17 && a.size() == 16 &&
               covered_once(a, patrollers) && all_in_term(agents, now->term);
      },
      30s))
      << first->replica << " did not step down and follow once resumed";
  for (const Child* a : agents) {
    for (std::size_t i = marks[a]; i < a->lines().size(); ++i) {
      std::istringstream in{a->lines()[i]};
      std::string verb, role, cls;
      std::uint64_t goal = 0, epoch = 0;
      in >> verb;
      if (verb != "assigned") continue;
      in >> goal >> role >> cls >> epoch;
      EXPECT_GE(epoch, second->term) << a->name() << " acted on '" << a->lines()[i] << "' after the old leader resumed";
    }
    std::string why;
    EXPECT_TRUE(one_epoch_at_a_time(*a, &why)) << a->name() << ": " << why;
  }
  // The resumed replica may repeat its old term's status once, but it begins no leadership.
  for (const Status& s : statuses(watch, watch_mark)) {
    if (s.replica == first->replica && s.primary) {
      EXPECT_EQ(s.term, first->term) << first->replica << " led term " << s.term << " after it was resumed";
    }
  }
  EXPECT_EQ(terms_go_forward(watch), "");
  EXPECT_EQ(acks_never_go_back(watch), "");
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 30s));
  stop_replicas_and_check_journals("bridge/laptop", 17, 16);
}

}  // namespace
