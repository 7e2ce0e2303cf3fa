// System tier: the IED team in simulation, every program unchanged. cadre-sim runs the lab world
// (config/worlds/ied-lab.yaml: five P3-ATs, two IEDs, two inert look-alikes); one cadre-bridge per
// robot drives its emulated base over TCP, its CAN nodes and camera over cadre-sim's sockets;
// cadre-reorgd (one replica, `--replicas r1`) organizes them; a test agent stands in for the
// operator's laptop.
//  1. `monitor` the 20 x 20 m area: the defuser (a Laptop type too: it divides areas) splits it
//     into one area per patroller, each patroller starts patrolling its own.
//  2. A patroller's camera finds an object and it raises `identify`; the identification goal is
//     started on a robot with a trace detector.
//  3. kill -9 a patroller's bridge: its area is started on another patroller.
//  4. A fault knob of the simulator, a black camera: the health model lowers the patroller's
//     SuspiciousObjectDetection to 0 and the organization moves its areas.
// Waits are bounded and read the bridges' logs; nothing asserts on timing. The lease is 1 s here
// (not 500 ms) because this test runs eight processes on two cores next to other tests.

#include <fmt/format.h>

#include "system_support.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;

// Goal ids a bridge has started for `role`, from its log ("started goal 7 (Patroller)").
std::set<std::uint64_t> started(const Child& bridge, const std::string& role) {
  std::set<std::uint64_t> out;
  const std::string text = bridge.stderr_text();
  const std::string head = "started goal ";
  const std::string tail = " (" + role + ")";
  for (auto at = text.find(head); at != std::string::npos; at = text.find(head, at + 1)) {
    const auto digits = at + head.size();
    const auto end = text.find_first_not_of("0123456789", digits);
    if (end == std::string::npos || end == digits || text.compare(end, tail.size(), tail) != 0) continue;
    out.insert(std::stoull(text.substr(digits, end - digits)));
  }
  return out;
}

bool logged(const Child& c, const std::string& needle) { return c.stderr_text().find(needle) != std::string::npos; }

TEST_F(ReorgdSystemTest, TheIedTeamInSimulationDividesPatrolsIdentifiesAndReorganizes) {
  const std::string src = CADRE_SOURCE_DIR;
  const std::string org = src + "/config/organizations/ied.yaml";
  const std::string run_dir = dir_ + "/sim";
  const int base_port = 20000 + static_cast<int>(domain_) * 16;
  Child& sim = spawn("cadre-sim", {CADRE_SIM, "--world", src + "/config/worlds/ied-lab.yaml", "--run-dir", run_dir,
                                   "--base-port", std::to_string(base_port)});
  ASSERT_TRUE(wait_for([&] {
    return std::any_of(sim.lines().begin(), sim.lines().end(), [](const std::string& l) { return l.rfind("ready", 0) == 0; });
  })) << "cadre-sim did not get ready";
  Child& reorgd = spawn("reorgd", reorgd_args("r1", "r1", dir_ + "/r1.db", {"--lease-ms", "1000"}));
  struct Robot {
    std::string id, config, start;
    std::vector<std::string> devices;
  };
  const std::vector<Robot> robots{
      {"patroller-1", "patroller", "1,1,1.5708", {"--camera", "sim:" + run_dir + "/patroller-1.camera"}},
      {"patroller-2", "patroller", "2,1,1.5708", {"--camera", "sim:" + run_dir + "/patroller-2.camera"}},
      {"patroller-3", "patroller", "3,1,1.5708", {"--camera", "sim:" + run_dir + "/patroller-3.camera"}},
      {"identifier-1", "identifier", "4,1,1.5708", {"--camera", "none", "--can", "sim:" + run_dir + "/identifier-1.can"}},
      {"defuser-1", "defuser", "5,1,1.5708", {"--can", "sim:" + run_dir + "/defuser-1.can"}},
  };
  std::map<std::string, Child*> bridges;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Robot& r = robots[i];
    std::vector<std::string> argv{CADRE_BRIDGE, "--robot", src + "/config/robots/" + r.config + ".yaml", "--org", org,
                                  "--id", r.id, "--base", "127.0.0.1:" + std::to_string(base_port + static_cast<int>(i)),
                                  "--start-pose", r.start, "--state-file", dir_ + "/" + r.id + ".outbox.json",
                                  "--domain", std::to_string(domain_), "--lease-ms", "1000"};
    argv.insert(argv.end(), r.devices.begin(), r.devices.end());
    bridges[r.id] = &spawn(r.id, argv);
  }
  Child& laptop = spawn("laptop", {CADRE_TEST_AGENT, "--id", "laptop", "--types", "Laptop", "--possesses",
                                   "Communication=1,UserInterface=1,HumanIdentificationDisplay=1", "--domain",
                                   std::to_string(domain_), "--lease-ms", "1000", "--resend-ms", "500",
                                   "--state-dir", state_dir()});
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  (void)reorgd;

  // 1. Monitor: divided into one area per patroller, each patrols its own. The divider counts the
  //    patrollers whose cameras work, so first every patroller's camera must be seen healthy.
  const std::vector<std::string> patrollers{"patroller-1", "patroller-2", "patroller-3"};
  ASSERT_TRUE(wait_for([&] {
    return std::all_of(patrollers.begin(), patrollers.end(),
                       [&](const std::string& p) { return logged(*bridges[p], "SuspiciousObjectDetection=1.00"); });
  })) << "the patrollers' cameras did not come up";
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }));
  laptop.send(fmt::format("event monitor {} area=0,0;20,0;20,20;0,20", the_one(laptop.held_of("InteractWithUser"))));
  ASSERT_TRUE(wait_for([&] {
    return logged(*bridges["defuser-1"], "achieved goal") &&
           std::all_of(patrollers.begin(), patrollers.end(),
                       [&](const std::string& p) { return !started(*bridges[p], "Patroller").empty(); });
  })) << "the area was not divided and patrolled by every patroller";

  // 2. A camera finds an object: identify, then machine identification on a trace-detector robot.
  const auto patrol_wait = 90s;
  const auto until = std::chrono::steady_clock::now() + patrol_wait;
  bool identified = false;
  while (!identified && std::chrono::steady_clock::now() < until) {
    identified = std::any_of(patrollers.begin(), patrollers.end(),
                             [&](const std::string& p) { return logged(*bridges[p], " identify on goal "); }) &&
                 (!started(*bridges["identifier-1"], "MachineIdentifier").empty() ||
                  !started(*bridges["defuser-1"], "MachineIdentifier").empty());
    std::this_thread::sleep_for(200ms);
  }
  EXPECT_TRUE(identified) << "no object was found and handed to machine identification within the bound";

  // 3. kill -9 a patroller's bridge: its area is started on another patroller.
  const std::set<std::uint64_t> lost = started(*bridges["patroller-2"], "Patroller");
  ASSERT_FALSE(lost.empty());
  bridges["patroller-2"]->signal(SIGKILL);
  ASSERT_TRUE(wait_for([&] {
    std::set<std::uint64_t> moved;
    for (const char* p : {"patroller-1", "patroller-3"}) {
      for (std::uint64_t g : started(*bridges[p], "Patroller")) moved.insert(g);
    }
    return std::includes(moved.begin(), moved.end(), lost.begin(), lost.end());
  })) << "patroller-2's area was not taken over";

  // 4. Black out patroller-3's camera in the simulator: its SuspiciousObjectDetection falls to 0,
  //    the organization moves its areas to the last patroller with a working camera.
  const std::set<std::uint64_t> dark = started(*bridges["patroller-3"], "Patroller");
  auto stops = [&] {
    const std::string t = bridges["patroller-3"]->stderr_text();
    std::size_t n = 0;
    for (auto at = t.find("stopped goal"); at != std::string::npos; at = t.find("stopped goal", at + 1)) ++n;
    return n;
  };
  const std::size_t stops_before = stops();
  sim.send("blackout patroller-3");
  ASSERT_TRUE(wait_for([&] {
    std::set<std::uint64_t> now = started(*bridges["patroller-1"], "Patroller");
    return std::includes(now.begin(), now.end(), dark.begin(), dark.end()) &&
           stops() > stops_before;
  })) << "a blacked-out camera did not move patroller-3's areas";

  for (auto& [id, b] : bridges) {
    if (id == "patroller-2") continue;
    const int status = b->stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << id << " status " << status;
  }
  EXPECT_EQ(sim.stop(SIGTERM), 0) << "cadre-sim did not exit cleanly";
}

// The whole chain of goals on a small world (test/system/data/dispose-world.yaml): monitor,
// divide, patrol, identify, machine identification, defuse, and the IED carried into the safe
// zone (cadre-sim reports it disposed), with three replicas (a Raft cluster of three).
TEST_F(ReorgdSystemTest, AnIedIsFoundIdentifiedAndCarriedIntoTheSafeZoneThroughTheWholeChainOfGoals) {
  const std::string src = CADRE_SOURCE_DIR;
  const std::string org = src + "/config/organizations/ied.yaml";
  const std::string run_dir = dir_ + "/sim";
  const int base_port = 20000 + static_cast<int>(domain_) * 16 + 8;
  Child& sim = spawn("cadre-sim", {CADRE_SIM, "--world", src + "/test/system/data/dispose-world.yaml", "--run-dir",
                                   run_dir, "--base-port", std::to_string(base_port), "--status-ms", "500"});
  ASSERT_TRUE(wait_for([&] {
    return std::any_of(sim.lines().begin(), sim.lines().end(), [](const std::string& l) { return l.rfind("ready", 0) == 0; });
  })) << "cadre-sim did not get ready";
  for (const char* id : {"r1", "r2", "r3"}) spawn_replica(id, id, {"--lease-ms", "1000"});
  struct Robot {
    std::string id, config, start;
    std::vector<std::string> devices;
  };
  const std::vector<Robot> robots{
      {"patroller-1", src + "/config/robots/patroller.yaml", "1,1,1.5708", {"--camera", "sim:" + run_dir + "/patroller-1.camera"}},
      {"identifier-1", src + "/config/robots/identifier.yaml", "3,1,1.5708",
       {"--camera", "none", "--can", "sim:" + run_dir + "/identifier-1.can"}},
      {"defuser-1", src + "/test/system/data/defuser-dispose.yaml", "4,1,1.5708", {"--can", "sim:" + run_dir + "/defuser-1.can"}},
  };
  std::map<std::string, Child*> bridges;
  for (std::size_t i = 0; i < robots.size(); ++i) {
    const Robot& r = robots[i];
    std::vector<std::string> argv{CADRE_BRIDGE, "--robot", r.config, "--org", org, "--id", r.id, "--base",
                                  "127.0.0.1:" + std::to_string(base_port + static_cast<int>(i)), "--start-pose", r.start,
                                  "--state-file", dir_ + "/" + r.id + ".outbox.json", "--domain", std::to_string(domain_),
                                  "--lease-ms", "1000"};
    argv.insert(argv.end(), r.devices.begin(), r.devices.end());
    bridges[r.id] = &spawn(r.id, argv);
  }
  Child& laptop = spawn("laptop", {CADRE_TEST_AGENT, "--id", "laptop", "--types", "Laptop", "--possesses",
                                   "Communication=1,UserInterface=1,HumanIdentificationDisplay=1", "--domain",
                                   std::to_string(domain_), "--lease-ms", "1000", "--resend-ms", "500",
                                   "--state-dir", state_dir()});
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  ASSERT_TRUE(wait_for([&] { return logged(*bridges["patroller-1"], "SuspiciousObjectDetection=1.00"); }));
  ASSERT_TRUE(wait_for([&] { return the_one(laptop.held_of("InteractWithUser")) != 0; }));
  laptop.send(fmt::format("event monitor {} area=0,0;8,0;8,8;0,8", the_one(laptop.held_of("InteractWithUser"))));

  // Each link of the chain, in order, each within a generous bound (robots drive at 0.25-0.4 m/s).
  auto within = [&](std::chrono::seconds bound, const std::function<bool()>& done) {
    const auto until = std::chrono::steady_clock::now() + bound;
    while (std::chrono::steady_clock::now() < until) {
      for (auto& c : children_) c->pump();
      if (done()) return true;
      std::this_thread::sleep_for(200ms);
    }
    return false;
  };
  auto anyone = [&](const std::string& needle) {
    return std::any_of(bridges.begin(), bridges.end(), [&](const auto& b) { return logged(*b.second, needle); });
  };
  ASSERT_TRUE(within(30s, [&] { return !started(*bridges["patroller-1"], "Patroller").empty(); })) << "divide, patrol";
  ASSERT_TRUE(within(90s, [&] { return logged(*bridges["patroller-1"], " identify on goal "); })) << "identify";
  ASSERT_TRUE(within(30s, [&] { return anyone("(MachineIdentifier)"); })) << "machine identification";
  ASSERT_TRUE(within(90s, [&] { return anyone(" defuse on goal "); })) << "defuse";
  ASSERT_TRUE(within(30s, [&] { return !started(*bridges["defuser-1"], "Defuser").empty(); })) << "the Defuser role";
  const bool disposed = within(150s, [&] {
    return std::any_of(sim.lines().begin(), sim.lines().end(),
                       [](const std::string& l) { return l.find("\"state\":\"disposed\"") != std::string::npos; });
  });
  EXPECT_TRUE(disposed) << "the IED did not reach the safe zone";
  EXPECT_TRUE(within(30s, [&] { return logged(*bridges["defuser-1"], "achieved goal"); }));
}

}  // namespace
