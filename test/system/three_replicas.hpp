// The fixture of the Raft system tests: three cadre-reorgd replicas r1, r2, r3 (a Raft cluster
// of three, `--replicas r1,r2,r3`, each with its own journal in dir_), cadre-system-watch
// readers, cadre-test-agent agents, and the IED team's first steps (the laptop's `monitor`, then
// `patrol` events, each making a PatrolArea goal with area_id P01, P02, ...).
//
//   Child& watch = start_watch();
//   for (const auto& id : kReplicaIds) start_replica(id);
//   auto leader = wait_leader(watch);            // a leader every replica knows
//   const std::uint64_t divide = monitor(laptop);
//   patrol(laptop, divide, 1);
//   ...
//   stop_replicas_and_check_journals("bridge/laptop", 6, 5);   // SIGTERM, then replay each journal
//
// Each process runs where place_ puts it (by default here; the partition tests put member i in
// network namespace i). Replica ri is member i - 1. Waits are bounded and poll.
// Thread-safety: one thread (the test's).
#pragma once

#include <filesystem>
#include <functional>
#include <optional>

#include "cadre/reorg/config/loader.hpp"
#include "journal_replay.hpp"
#include "system_support.hpp"

namespace cadre::system_test {

inline const std::vector<std::string> kReplicaIds{"r1", "r2", "r3"};

class ThreeReplicaTest : public ReorgdSystemTest {
 protected:
  using Place = std::function<std::vector<std::string>(int member, std::vector<std::string> argv)>;

  static int member_of(const std::string& id) { return id.size() == 2 ? id[1] - '1' : 0; }
  [[nodiscard]] std::string journal_of(const std::string& id) const {
    auto it = journals_.find(id);
    return it != journals_.end() ? it->second : dir_ + "/" + id + ".db";
  }

  Child& start_replica(const std::string& id, const std::vector<std::string>& extra = {}) {
    Child& c = spawn(fmt::format("{}-{}", id, ++starts_[id]),
                     place_(member_of(id), reorgd_args(id, "r1,r2,r3", journal_of(id), extra)));
    replica_[id] = &c;
    return c;
  }
  // Stops the replica (SIGKILL, SIGTERM, ...); its exit status as Child::stop gives it.
  int stop_replica(const std::string& id, int sig) {
    Child* c = replica_[id];
    replica_[id] = nullptr;
    return c == nullptr ? -1 : c->stop(sig);
  }
  Child& replica(const std::string& id) { return *replica_.at(id); }
  Child& start_agent(int member, const std::string& id, const std::string& types, const std::string& caps) {
    return spawn(id, place_(member, agent_args(id, types, caps)));
  }
  Child& start_laptop(int member = 0) { return start_agent(member, "laptop", "Laptop", kLaptopCaps); }
  std::vector<Child*> start_patrollers(int n, bool spread_over_members = false) {
    std::vector<Child*> out;
    for (int i = 1; i <= n; ++i) {
      out.push_back(&start_agent(spread_over_members ? (i - 1) % 3 : 0, fmt::format("patroller-{}", i), "Patroller",
                                 kPatrollerCaps));
    }
    return out;
  }
  Child& start_watch(int member = 0) {
    return spawn(fmt::format("watch-{}", member), place_(member, {CADRE_SYSTEM_WATCH, "--domain", std::to_string(domain_)}));
  }

  // A leader that every replica of `ids` reports as theirs, in one term, at one index (agree()).
  std::optional<Status> wait_leader(Child& watch, const std::vector<std::string>& ids = kReplicaIds,
                                    std::chrono::milliseconds bound = 30s) {
    std::optional<Status> found;
    (void)wait_for(
        [&] {
          found = leader_of(watch, {ids.begin(), ids.end()});
          return found && agree(watch, ids, found->replica);
        },
        bound);
    if (found && !agree(watch, ids, found->replica)) found.reset();
    return found;
  }

  // The laptop gets InteractWithUser; `monitor` makes it divide the area: the DivideArea goal's
  // id, or 0 when that did not happen in time.
  std::uint64_t monitor(Child& laptop) {
    if (!wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }, 30s)) return 0;
    laptop.send(fmt::format("event monitor {} area=0,0;100,0;100,100;0,100", the_one(laptop.held_of("InteractWithUser"))));
    if (!wait_for([&] { return the_one(laptop.held_of("DivideArea")) != 0; }, 30s)) return 0;
    return the_one(laptop.held_of("DivideArea"));
  }
  static std::string area(int n) { return fmt::format("P{:02}", n); }
  static void patrol(Child& laptop, std::uint64_t divide, int n) {
    laptop.send(fmt::format("event patrol {} area_id={} area=0,0;50,0;50,50;0,50", divide, area(n)));
  }
  // The PatrolArea goals the patrollers hold now.
  static std::set<std::uint64_t> areas_held(const std::vector<Child*>& patrollers) {
    std::set<std::uint64_t> out;
    for (const Child* p : patrollers) {
      for (std::uint64_t g : p->held_of("PatrolArea")) out.insert(g);
    }
    return out;
  }
  static bool all_in_term(const std::vector<Child*>& agents, std::uint64_t term) {
    return std::all_of(agents.begin(), agents.end(), [&](const Child* a) { return a->highest_epoch() == term; });
  }

  // For the old-journal tests: once the cluster has settled, follower f is stopped (SIGTERM, it
  // must exit 0), its journal copied to dir_/old-f.db and f started again; then `patrols(5)`,
  // the cluster moved to a term above `first`'s (its leader killed and restarted), `patrols(5)`
  // again, and settled. Returns the copy's path, the term stored in it and the leader of the
  // higher term; nothing (the failure reported) when a step did not happen in time.
  struct OldJournal {
    std::string path;
    std::uint64_t term = 0;  // the copy's current term, read from the file
    Status leader;
  };
  std::optional<OldJournal> old_journal_then_higher_term(const std::string& f, const Status& first, const Child& watch,
                                                         const std::function<bool(int)>& patrols) {
    auto fails = [](const char* what) {
      ADD_FAILURE() << what;
      return std::nullopt;
    };
    if (!wait_for([&] { return settled(watch, kReplicaIds); }, 30s)) return fails("the cluster did not settle");
    const int status = stop_replica(f, SIGTERM);
    if (!(WIFEXITED(status) && WEXITSTATUS(status) == 0)) {
      ADD_FAILURE() << f << " status " << status;
      return std::nullopt;
    }
    OldJournal out{dir_ + "/old-" + f + ".db", 0, first};
    copy_journal(journal_of(f), out.path);
    {
      auto copy = reorg::raft::SqliteRaftStore::open(out.path);
      if (!copy) return fails("the copy of the journal does not open");
      auto loaded = (*copy)->load();
      if (!loaded) return fails("the copy of the journal does not load");
      out.term = loaded->term;
    }
    start_replica(f);
    if (!patrols(5)) return fails("inputs after the copy were not acknowledged");
    stop_replica(first.replica, SIGKILL);
    std::optional<Status> second;
    if (!wait_for(
            [&] {
              second = leader_of(watch);
              return second && second->term > first.term;
            },
            30s)) {
      return fails("no leader of a higher term");
    }
    out.leader = *second;
    start_replica(first.replica);
    if (!patrols(5)) return fails("inputs in the higher term were not acknowledged");
    if (!wait_for([&] { return settled(watch, kReplicaIds); }, 30s)) return fails("the cluster did not settle again");
    return out;
  }

  // Copies a stopped replica's journal files (the database and SQLite's -wal / -shm beside it).
  static void copy_journal(const std::string& from, const std::string& to) {
    namespace fs = std::filesystem;
    for (const char* ext : {"", "-wal", "-shm"}) {
      fs::remove(to + ext);
      if (fs::exists(from + ext)) fs::copy_file(from + ext, to + ext);
    }
  }
  static void delete_journal(const std::string& path) {
    for (const char* ext : {"", "-wal", "-shm"}) std::filesystem::remove(path + ext);
  }

  // Every running replica stopped with SIGTERM (each must exit 0), then every journal of `ids`
  // replayed: the same state digests everywhere, `sender`'s watermark `watermark`, and, when
  // areas > 0, the PatrolArea goals P01..P<areas>, each exactly once. Call it once every
  // replica reports the same applied and commit index (agree()).
  void stop_replicas_and_check_journals(const std::string& sender, std::uint64_t watermark, int areas,
                                        const std::vector<std::string>& ids = kReplicaIds) {
    for (const auto& id : kReplicaIds) {
      if (replica_[id] == nullptr) continue;
      const int status = stop_replica(id, SIGTERM);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << id << " status " << status;
    }
    auto org = reorg::config::load_organization(org_path());
    ASSERT_TRUE(org) << org.error().message;
    std::optional<reorg::StateDigests> first;
    for (const auto& id : ids) {
      auto r = replay_journal(journal_of(id), *org);
      ASSERT_TRUE(r) << id << ": " << r.error().message;
      auto rec = r->state.sender(sender);
      ASSERT_TRUE(rec.has_value()) << id << ": no record of " << sender;
      EXPECT_EQ(rec->watermark, watermark) << id << ": " << sender << "'s watermark";
      if (areas > 0) {
        std::map<std::string, int> expected;
        for (int n = 1; n <= areas; ++n) expected[area(n)] = 1;
        EXPECT_EQ(patrol_areas(r->state), expected) << id << ": the PatrolArea goals (area id -> instances)";
      }
      const reorg::StateDigests d = reorg::digests(r->state);
      if (!first) {
        first = d;
      } else {
        EXPECT_TRUE(d == *first) << id << " replays to another state than " << ids.front() << " (applied index "
                                 << r->state.applied_index() << ")";
      }
    }
  }

  Place place_ = [](int, std::vector<std::string> argv) { return argv; };
  std::map<std::string, std::string> journals_;  // a replica's journal elsewhere than dir_/<id>.db
  std::map<std::string, Child*> replica_;        // the running process of each replica (nullptr: none)
  std::map<std::string, int> starts_;
};

}  // namespace cadre::system_test
