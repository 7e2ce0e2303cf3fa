// System tier: three cadre-reorgd replicas (strengths 30, 20, 10; each its own journal), a laptop
// and three patrollers on one loopback domain.
//  1. The laptop raises `monitor`, then ten `patrol` events; the primary is killed with SIGKILL
//     while they are in flight, and ten more follow. A backup takes over; every event is applied
//     (twenty distinct PatrolArea goals, each held by exactly one patroller, the laptop's
//     watermark at 21), none twice (no (sender, seq) twice in any journal); the agents follow
//     the new primary's epoch.
//  2. Every replica is killed and all three start again on their journals: the goals and
//     assignments are as before, under a higher epoch, and a new event is applied once.
//  3. After SIGTERM, the three journals recover to the same state and watermarks.
// The epoch names its primary: epoch % kEpochSlots is the primary's strength (replica.hpp).
#include <set>
#include <utility>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/journal.hpp"
#include "cadre/reorg/journal/sqlite_journal.hpp"
#include "system_support.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;
namespace reorg = cadre::reorg;

struct Replica {
  std::string id;
  int strength;
  Child* process = nullptr;
};

std::string area(int n) { return fmt::format("P{:02}", n); }

TEST_F(ReorgdSystemTest, ThreeReplicasLoseNoEventWhenThePrimaryDiesAndResumeWhenAllRestart) {
  std::vector<Replica> replicas{{"r1", 30}, {"r2", 20}, {"r3", 10}};
  for (auto& r : replicas) r.process = &spawn_replica(r.id + "-a", r.id, r.strength);
  Child& laptop = spawn_agent("laptop", "Laptop", kLaptopCaps);
  std::vector<Child*> patrollers;
  for (const char* id : {"patroller-1", "patroller-2", "patroller-3"}) {
    patrollers.push_back(&spawn_agent(id, "Patroller", kPatrollerCaps));
  }
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  std::vector<Child*> agents = patrollers;
  agents.push_back(&laptop);

  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }));
  const std::uint64_t interact = the_one(laptop.held_of("InteractWithUser"));
  laptop.send("event monitor " + std::to_string(interact) + " area=0,0;100,0;100,100;0,100");
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("DivideArea")) != 0; }));
  const std::uint64_t divide = the_one(laptop.held_of("DivideArea"));
  ASSERT_TRUE(wait_for([&] { return laptop.printed("acked 1"); }));

  // The primary is the replica whose strength is the epoch's slot.
  const std::uint64_t first_epoch = laptop.highest_epoch();
  auto by_slot = [&](std::uint64_t epoch) -> Replica* {
    for (auto& r : replicas) {
      if (static_cast<std::uint64_t>(r.strength) == epoch % reorg::kEpochSlots) return &r;
    }
    return nullptr;
  };
  Replica* primary = by_slot(first_epoch);
  ASSERT_NE(primary, nullptr) << "epoch " << first_epoch;

  // Ten events, the primary killed with them in flight, ten more.
  auto patrol = [&](int n) {
    laptop.send(fmt::format("event patrol {} area_id={} area=0,0;50,0;50,50;0,50", divide, area(n)));
  };
  for (int n = 1; n <= 10; ++n) patrol(n);
  primary->process->stop(SIGKILL);
  for (int n = 11; n <= 20; ++n) patrol(n);

  std::set<std::uint64_t> areas;
  auto all_areas = [&] {
    areas.clear();
    for (const Child* p : patrollers) {
      for (std::uint64_t g : p->held_of("PatrolArea")) areas.insert(g);
    }
    return areas;
  };
  ASSERT_TRUE(wait_for([&] {
    return laptop.printed("acked 21") && all_areas().size() == 20 && covered_once(areas, patrollers);
  })) << "not every event was applied after the primary died";
  const std::uint64_t second_epoch = laptop.highest_epoch();
  EXPECT_GT(second_epoch, first_epoch);
  Replica* successor = by_slot(second_epoch);
  ASSERT_NE(successor, nullptr);
  EXPECT_NE(successor, primary);
  ASSERT_TRUE(wait_for([&] {
    return std::all_of(agents.begin(), agents.end(), [&](const Child* a) { return a->highest_epoch() == second_epoch; });
  })) << "the agents do not all follow the new primary";
  const std::set<std::uint64_t> areas_before = areas;

  // Kill every replica; start all three again on their journals.
  for (auto& r : replicas) {
    if (&r != primary) r.process->stop(SIGKILL);
  }
  for (auto& r : replicas) r.process = &spawn_replica(r.id + "-b", r.id, r.strength);
  ASSERT_TRUE(wait_for([&] {
    return std::all_of(agents.begin(), agents.end(), [&](const Child* a) { return a->highest_epoch() > second_epoch; });
  })) << "the agents did not see the restarted replicas' epoch";
  ASSERT_TRUE(wait_for([&] { return all_areas() == areas_before && covered_once(areas, patrollers); }))
      << "the goals or assignments changed across the restart";
  EXPECT_EQ(the_one(laptop.held_of("InteractWithUser")), interact);
  EXPECT_EQ(the_one(laptop.held_of("DivideArea")), divide);

  // A new event after the restart is applied once.
  patrol(21);
  ASSERT_TRUE(wait_for([&] { return laptop.printed("acked 22") && all_areas().size() == 21; }))
      << "the event raised after the restart was not applied";
  // Let the backups catch up (their status reports the primary's index) before stopping.
  std::this_thread::sleep_for(1500ms);

  for (auto& r : replicas) {
    const int status = r.process->stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << r.id << " status " << status;
  }

  // Every journal recovers to the same state: the laptop's 22 inputs applied, none twice.
  auto org = reorg::config::load_organization(std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml");
  ASSERT_TRUE(org) << org.error().message;
  std::optional<std::string> state;
  for (const auto& r : replicas) {
    auto j = reorg::SqliteJournal::open(dir_ + "/" + r.id + ".db");
    ASSERT_TRUE(j) << j.error().message;
    auto loaded = (*j)->load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    std::set<std::pair<std::string, std::uint64_t>> seen;
    for (const reorg::LogEntry& e : loaded->entries) {
      EXPECT_TRUE(seen.emplace(e.envelope.source, e.envelope.seq).second)
          << r.id << ": input " << e.envelope.seq << " of " << e.envelope.source << " is in the log twice";
    }
    auto log = reorg::recover(*org, std::move(*loaded));
    ASSERT_TRUE(log) << r.id << ": " << log.error().message;
    EXPECT_EQ(log->watermark("bridge/laptop"), 22u) << r.id;
    const std::string s = reorg::encode(log->control().state()).dump();
    if (!state) {
      state = s;
    } else {
      EXPECT_EQ(s, *state) << r.id << " recovered another state";
    }
  }
  for (Child* a : agents) a->stop(SIGTERM);
}

}  // namespace
