// System tier: two cadre-reorgd replicas in two Linux network namespaces joined by a veth pair.
// Namespace A holds r1 (strength 20), the laptop and patroller-a; namespace B holds r2 (strength
// 10) and patroller-b. Cyclone DDS runs on the veth ends only (a config written per namespace:
// no multicast, the two addresses as peers), so nothing leaves the pair.
//  1. Linked: one primary; four PatrolArea goals spread over the two patrollers.
//  2. Cut (`ip link set ... down` on A's end): each side has a primary of its own (B's replica
//     takes over); each side's patroller ends up holding all four areas.
//  3. Healed: one primary remains (the higher epoch; the other steps down and installs its
//     snapshot), the agents follow it, every area is held exactly once, and after SIGTERM both
//     journals recover to the same state.
// Throughout, no agent holds assignments of two epochs at once (one_epoch_at_a_time).
// Needs root and `ip` (iproute2); skips itself with the reason where namespaces cannot be made.
#include <fmt/format.h>

#include <fstream>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/journal.hpp"
#include "cadre/reorg/journal/sqlite_journal.hpp"
#include "system_support.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;
namespace reorg = cadre::reorg;

constexpr const char* kIp = "/usr/sbin/ip";

int run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

// Two namespaces and a veth pair, removed again by the destructor.
class NamespacePair {
 public:
  NamespacePair() {
    const int tag = static_cast<int>(::getpid() % 10000);
    a_ = fmt::format("cadre-a-{}", tag);
    b_ = fmt::format("cadre-b-{}", tag);
    va_ = fmt::format("cva{}", tag);
    vb_ = fmt::format("cvb{}", tag);
    const int net = 1 + tag % 250;
    addr_a_ = fmt::format("10.231.{}.1", net);
    addr_b_ = fmt::format("10.231.{}.2", net);
  }
  NamespacePair(const NamespacePair&) = delete;
  NamespacePair& operator=(const NamespacePair&) = delete;
  ~NamespacePair() {
    (void)run(fmt::format("{} netns del {}", kIp, a_));
    (void)run(fmt::format("{} netns del {}", kIp, b_));
  }

  // Empty on success, else why the namespaces could not be made.
  std::string create() {
    if (::geteuid() != 0) return "network namespaces need root";
    if (::access(kIp, X_OK) != 0) return std::string{kIp} + " (iproute2) is missing";
    const std::vector<std::string> steps{
        fmt::format("{} netns add {}", kIp, a_),
        fmt::format("{} netns add {}", kIp, b_),
        fmt::format("{} link add {} type veth peer name {}", kIp, va_, vb_),
        fmt::format("{} link set {} netns {}", kIp, va_, a_),
        fmt::format("{} link set {} netns {}", kIp, vb_, b_),
        fmt::format("{} -n {} addr add {}/24 dev {}", kIp, a_, addr_a_, va_),
        fmt::format("{} -n {} addr add {}/24 dev {}", kIp, b_, addr_b_, vb_),
        // Packets to a namespace's own address are delivered through its `lo`: up, but unused by
        // Cyclone (the config names the veth end only).
        fmt::format("{} -n {} link set lo up", kIp, a_),
        fmt::format("{} -n {} link set lo up", kIp, b_),
        fmt::format("{} -n {} link set {} up", kIp, a_, va_),
        fmt::format("{} -n {} link set {} up", kIp, b_, vb_),
    };
    for (const auto& s : steps) {
      if (run(s) != 0) return "could not make the namespaces: `" + s + "` failed";
    }
    return {};
  }
  bool cut() { return run(fmt::format("{} -n {} link set {} down", kIp, a_, va_)) == 0; }
  bool heal() { return run(fmt::format("{} -n {} link set {} up", kIp, a_, va_)) == 0; }

  // A Cyclone config for one side: its veth end only, unicast to both addresses.
  std::string write_config(const std::string& dir, bool side_a) const {
    const std::string path = dir + (side_a ? "/cyclone-a.xml" : "/cyclone-b.xml");
    std::ofstream f{path};
    f << "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\"><General><Interfaces>"
      << "<NetworkInterface name=\"" << (side_a ? va_ : vb_) << "\"/></Interfaces>"
      << "<AllowMulticast>false</AllowMulticast></General><Discovery>"
      << "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>"
      << "<Peers><Peer address=\"" << addr_a_ << "\"/><Peer address=\"" << addr_b_ << "\"/></Peers>"
      << "<LeaseDuration>1s</LeaseDuration></Discovery></Domain></CycloneDDS>\n";
    return path;
  }
  [[nodiscard]] const std::string& a() const { return a_; }
  [[nodiscard]] const std::string& b() const { return b_; }

 private:
  std::string a_, b_, va_, vb_, addr_a_, addr_b_;
};

TEST_F(ReorgdSystemTest, APartitionedPairOfReplicasConvergesOnOnePrimaryWhenTheLinkHeals) {
  NamespacePair net;
  if (const std::string why = net.create(); !why.empty()) GTEST_SKIP() << why;
  const std::string conf_a = net.write_config(dir_, true);
  const std::string conf_b = net.write_config(dir_, false);
  const std::string org = std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml";
  auto in_ns = [&](const std::string& ns, const std::string& conf, std::vector<std::string> argv) {
    std::vector<std::string> full{kIp, "netns", "exec", ns, "/usr/bin/env", "CYCLONEDDS_URI=file://" + conf};
    full.insert(full.end(), argv.begin(), argv.end());
    return full;
  };
  auto replica = [&](const std::string& ns, const std::string& conf, const std::string& id, int strength) {
    return &spawn(id, in_ns(ns, conf,
                            {CADRE_REORGD, "--org", org, "--replica-id", id, "--strength", std::to_string(strength),
                             "--journal", dir_ + "/" + id + ".db", "--domain", std::to_string(domain_),
                             "--grace-ms", "500"}));
  };
  auto agent = [&](const std::string& ns, const std::string& conf, const std::string& id, const std::string& type,
                   const std::string& caps) {
    return &spawn(id, in_ns(ns, conf,
                            {CADRE_TEST_AGENT, "--id", id, "--types", type, "--possesses", caps, "--domain",
                             std::to_string(domain_), "--lease-ms", "500", "--resend-ms", "500"}));
  };
  Child* r1 = replica(net.a(), conf_a, "r1", 20);
  Child* r2 = replica(net.b(), conf_b, "r2", 10);
  Child* laptop = agent(net.a(), conf_a, "laptop", "Laptop", kLaptopCaps);
  Child* pa = agent(net.a(), conf_a, "patroller-a", "Patroller", kPatrollerCaps);
  Child* pb = agent(net.b(), conf_b, "patroller-b", "Patroller", kPatrollerCaps);
  const std::vector<Child*> patrollers{pa, pb};
  const std::vector<Child*> agents{laptop, pa, pb};
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();

  // 1. Linked.
  ASSERT_TRUE(wait_for([&] { return the_one(laptop->held_of("InteractWithUser")) != 0; }));
  laptop->send(fmt::format("event monitor {} area=0,0;100,0;100,100;0,100", the_one(laptop->held_of("InteractWithUser"))));
  ASSERT_TRUE(wait_for([&] { return the_one(laptop->held_of("DivideArea")) != 0; }));
  const std::uint64_t divide = the_one(laptop->held_of("DivideArea"));
  for (const char* a : {"A", "B", "C", "D"}) {
    laptop->send(fmt::format("event patrol {} area_id={} area=0,0;50,0;50,50;0,50", divide, a));
  }
  std::set<std::uint64_t> areas;
  auto all_areas = [&] {
    areas.clear();
    for (const Child* p : patrollers) {
      for (std::uint64_t g : p->held_of("PatrolArea")) areas.insert(g);
    }
    return areas;
  };
  ASSERT_TRUE(wait_for([&] {
    return laptop->printed("acked 5") && all_areas().size() == 4 && covered_once(areas, patrollers) &&
           !pa->held_of("PatrolArea").empty() && !pb->held_of("PatrolArea").empty();
  })) << "the four areas were not spread over both patrollers";
  const std::set<std::uint64_t> four = areas;
  const std::uint64_t linked_epoch = laptop->highest_epoch();

  // 2. Cut: each side reorganizes around what it can see.
  ASSERT_TRUE(net.cut());
  ASSERT_TRUE(wait_for([&] {
    return pa->held_of("PatrolArea") == four && pb->held_of("PatrolArea") == four;
  })) << "each side's patroller should hold every area while the link is down";
  EXPECT_GT(pb->highest_epoch(), linked_epoch) << "B's replica did not take over";

  // 3. Healed: one primary, the highest epoch; the areas are held once again.
  ASSERT_TRUE(net.heal());
  ASSERT_TRUE(wait_for([&] {
    const std::uint64_t e = pb->highest_epoch();
    return laptop->highest_epoch() == e && pa->highest_epoch() == e && all_areas() == four &&
           covered_once(four, patrollers);
  })) << "the agents did not converge on one primary after the link healed";
  EXPECT_GT(pb->highest_epoch(), linked_epoch);
  // The lower epoch's primary steps down and installs the other's snapshot.
  ASSERT_TRUE(wait_for([&] {
    const std::string logs = r1->stderr_text() + r2->stderr_text();
    const auto down = logs.find("steps down");
    return down != std::string::npos && logs.find("installed the primary's snapshot", down) != std::string::npos;
  })) << "no replica stepped down and resynchronized";
  std::this_thread::sleep_for(1000ms);  // a last status round, so both journals hold the final entries

  for (Child* a : agents) {
    std::string why;
    EXPECT_TRUE(one_epoch_at_a_time(*a, &why)) << a->name() << ": " << why;
  }
  for (Child* r : {r1, r2}) {
    const int status = r->stop(SIGTERM);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << r->name() << " status " << status;
  }
  auto organization = reorg::config::load_organization(org);
  ASSERT_TRUE(organization) << organization.error().message;
  std::vector<std::string> states;
  for (const char* id : {"r1", "r2"}) {
    auto j = reorg::SqliteJournal::open(dir_ + "/" + id + ".db");
    ASSERT_TRUE(j) << j.error().message;
    auto loaded = (*j)->load();
    ASSERT_TRUE(loaded) << loaded.error().message;
    auto log = reorg::recover(*organization, std::move(*loaded));
    ASSERT_TRUE(log) << id << ": " << log.error().message;
    states.push_back(reorg::encode(log->control().state()).dump());
  }
  EXPECT_EQ(states[0], states[1]) << "the replicas did not converge";
  for (Child* a : agents) a->stop(SIGTERM);
}

}  // namespace
