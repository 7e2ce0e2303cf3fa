// System tier: one cadre-reorgd (a Raft cluster of one, `--replicas r1`) with the IED
// organization and four cadre-test-agent processes (a laptop and three patrollers) on one
// loopback domain. The laptop raises `monitor` and five
// `patrol` events; the five PatrolArea goals are spread over the patrollers; a patroller killed
// with SIGKILL and then one stopped with SIGSTOP lose their goals to the survivors; a reorgd
// killed with SIGKILL and restarted on the same journal leads again (its Raft term does not go
// back), the agents keep their goals and a new event is applied exactly once.
// Waits are bounded and poll the agents' stdout; nothing asserts on timing.
#include "system_support.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;

TEST_F(ReorgdSystemTest, GoalsMoveToSurvivorsAndSurviveARestartOfTheService) {
  Child* reorgd = &spawn_reorgd("reorgd-1");
  Child& laptop = spawn_agent("laptop", "Laptop", kLaptopCaps);
  std::vector<Child*> patrollers;
  for (const char* id : {"patroller-1", "patroller-2", "patroller-3"}) {
    patrollers.push_back(&spawn_agent(id, "Patroller", kPatrollerCaps));
  }
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();

  // The initial trigger: InteractWithUser to the laptop; `monitor` makes it divide the area.
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }));
  const std::uint64_t interact = the_one(laptop.held_of("InteractWithUser"));
  laptop.send("event monitor " + std::to_string(interact) + " area=0,0;100,0;100,100;0,100");
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("DivideArea")) != 0; }));
  const std::uint64_t divide = the_one(laptop.held_of("DivideArea"));
  for (const char* area : {"A", "B", "C", "D", "E"}) {
    laptop.send("event patrol " + std::to_string(divide) + " area_id=" + area + " area=" + "0,0;50,0;50,50;0,50");
  }

  // Five PatrolArea goals, each held by exactly one patroller.
  std::set<std::uint64_t> areas;
  ASSERT_TRUE(wait_for([&] {
    areas.clear();
    for (const Child* p : patrollers) {
      for (std::uint64_t g : p->held_of("PatrolArea")) areas.insert(g);
    }
    return areas.size() == 5 && covered_once(areas, patrollers);
  })) << "the five areas were not assigned across the patrollers";
  ASSERT_TRUE(wait_for([&] { return laptop.printed("acked 6"); }));

  // kill -9 the patroller with the most areas: they move to the two others.
  auto most = [](std::vector<Child*> v) {
    return *std::max_element(v.begin(), v.end(), [](const Child* a, const Child* b) {
      return a->held_of("PatrolArea").size() < b->held_of("PatrolArea").size();
    });
  };
  Child* killed = most(patrollers);
  ASSERT_FALSE(killed->held_of("PatrolArea").empty());
  killed->signal(SIGKILL);
  std::vector<Child*> survivors;
  for (Child* p : patrollers) {
    if (p != killed) survivors.push_back(p);
  }
  ASSERT_TRUE(wait_for([&] { return covered_once(areas, survivors); }))
      << killed->name() << "'s areas did not move to the survivors";

  // SIGSTOP one of the survivors (it stops asserting liveliness): its areas move too.
  Child* stopped = most(survivors);
  ASSERT_FALSE(stopped->held_of("PatrolArea").empty());
  stopped->signal(SIGSTOP);
  Child* last = survivors[0] == stopped ? survivors[1] : survivors[0];
  ASSERT_TRUE(wait_for([&] { return last->held_of("PatrolArea") == areas; }))
      << stopped->name() << "'s areas did not move to " << last->name();

  // kill -9 the service and restart it on the same journal: it leads again, in a term no lower
  // than before (a sole voter elects itself without a new term: libraft's pre-vote round does not
  // raise it), and publishes everything again.
  const std::uint64_t epoch_before = std::max(laptop.highest_epoch(), last->highest_epoch());
  ASSERT_GE(epoch_before, 1u);
  reorgd->stop(SIGKILL);
  reorgd = &spawn_reorgd("reorgd-2");
  ASSERT_TRUE(reorgd->started());
  ASSERT_TRUE(wait_for([&] { return reorgd->stderr_text().find("publishing") != std::string::npos; }))
      << "the restarted service did not publish its state";
  EXPECT_GE(laptop.highest_epoch(), epoch_before);
  // The agents still follow: nothing was lost or moved by the restart.
  EXPECT_EQ(last->held_of("PatrolArea"), areas);
  EXPECT_EQ(the_one(laptop.held_of("InteractWithUser")), interact);
  EXPECT_EQ(the_one(laptop.held_of("DivideArea")), divide);

  // A new event after the restart is applied once (sequence 7) and assigned to the live patroller.
  laptop.send("event patrol " + std::to_string(divide) + " area_id=F area=0,0;50,0;50,50;0,50");
  ASSERT_TRUE(wait_for([&] { return last->held_of("PatrolArea").size() == 6 && laptop.printed("acked 7"); }))
      << "the event raised after the restart was not applied";

  // Everything still running stops cleanly on SIGTERM.
  stopped->stop(SIGKILL);
  for (Child* c : {reorgd, &laptop, last}) {
    const int status = c->stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << c->name() << " status " << status;
  }
}

TEST_F(ReorgdSystemTest, AMissingOrganizationFileIsOneLineOnStderrAndExitCodeTwo) {
  Child& reorgd = spawn("reorgd", {CADRE_REORGD, "--org", dir_ + "/no-such-org.yaml", "--replica-id", "r1",
                                   "--replicas", "r1", "--journal", journal_, "--domain", std::to_string(domain_)});
  ASSERT_TRUE(reorgd.started());
  int status = 0;
  ASSERT_EQ(::waitpid(reorgd.pid(), &status, 0), reorgd.pid());
  reorgd.forget();
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string err = reorgd.stderr_text();
  EXPECT_NE(err.find("no-such-org.yaml"), std::string::npos) << err;
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
}

TEST_F(ReorgdSystemTest, AnAgentOfAnUnknownTypeIsLoggedAndIgnored) {
  Child& reorgd = spawn_reorgd("reorgd");
  Child& toaster = spawn_agent("toaster", "Toaster", "Communication=1");
  Child& laptop = spawn_agent("laptop", "Laptop", kLaptopCaps);
  ASSERT_TRUE(reorgd.started() && toaster.started() && laptop.started());
  ASSERT_TRUE(wait_for([&] {
    return reorgd.stderr_text().find("ignored agent state from 'toaster': unknown agent type 'Toaster'") !=
           std::string::npos;
  }));
  // The service goes on without it: the laptop gets the initial goal.
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }));
  EXPECT_TRUE(toaster.held().empty());
  for (Child* c : {&reorgd, &toaster, &laptop}) {
    const int status = c->stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << c->name() << " status " << status;
  }
}

}  // namespace
