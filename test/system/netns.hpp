// A private network for the partition tests: N Linux network namespaces ("members"), each with
// one veth end and one address in 10.231.X.0/24, their other ends on a bridge in a hub namespace
// of their own. Nothing is attached to the test's own (root) namespace, so nothing leaves them.
// Each member gets a Cyclone DDS config naming its own interface only (no multicast; the
// members' addresses as unicast peers). cut(i) takes member i's link down at the hub (its own
// end and address stay up, so processes inside it still reach each other), heal(i) brings it back.
// slow(i, kbit, queue_ms) makes member i's link slow both ways (a token bucket: `kbit` kbit/s,
// a queue of at most `queue_ms`, more is dropped; this kernel has no netem, but has tbf),
// unslow(i) takes that off.
//
//   NetLab net{3};
//   if (auto why = net.create(dir); !why.empty()) GTEST_SKIP() << why;
//   spawn("r1", net.exec(0, {CADRE_REORGD, ...}));   // runs inside member 0 with its config
//   ASSERT_TRUE(net.cut(0));  ...  ASSERT_TRUE(net.heal(0));
//
// Needs root and /usr/sbin/ip (iproute2); create() says why not otherwise. The destructor deletes
// the namespaces (processes still inside keep theirs until they exit).
// Thread-safety: one thread.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>

namespace cadre::system_test {

class NetLab {
 public:
  static constexpr const char* kIp = "/usr/sbin/ip";

  explicit NetLab(int members) : members_(members) {
    tag_ = static_cast<int>(::getpid() % 10000);
    subnet_ = 1 + tag_ % 250;
    hub_ = fmt::format("cadre-{}-hub", tag_);
  }
  NetLab(const NetLab&) = delete;
  NetLab& operator=(const NetLab&) = delete;
  ~NetLab() {
    for (int i = 0; i < members_; ++i) (void)run(fmt::format("{} netns del {}", kIp, ns(i)));
    (void)run(fmt::format("{} netns del {}", kIp, hub_));
  }

  // Empty on success, else why the network could not be made. Writes the configs into `dir`.
  std::string create(const std::string& dir) {
    if (::geteuid() != 0) return "network namespaces need root";
    if (::access(kIp, X_OK) != 0) return std::string{kIp} + " (iproute2) is missing";
    std::vector<std::string> steps{
        fmt::format("{} netns add {}", kIp, hub_),
        fmt::format("{} -n {} link add {} type bridge", kIp, hub_, bridge()),
        fmt::format("{} -n {} link set {} up", kIp, hub_, bridge()),
    };
    for (int i = 0; i < members_; ++i) {
      steps.push_back(fmt::format("{} netns add {}", kIp, ns(i)));
      // Made inside the namespaces: the pair never exists in the test's own namespace.
      steps.push_back(fmt::format("{} -n {} link add {} type veth peer name {} netns {}", kIp, ns(i), inner(i),
                                  outer(i), hub_));
      steps.push_back(fmt::format("{} -n {} link set {} master {}", kIp, hub_, outer(i), bridge()));
      steps.push_back(fmt::format("{} -n {} addr add {}/24 dev {}", kIp, ns(i), address(i), inner(i)));
      // A namespace's own address is delivered through its `lo`: up, but not named in the config.
      steps.push_back(fmt::format("{} -n {} link set lo up", kIp, ns(i)));
      steps.push_back(fmt::format("{} -n {} link set {} up", kIp, ns(i), inner(i)));
      steps.push_back(fmt::format("{} -n {} link set {} up", kIp, hub_, outer(i)));
    }
    for (const auto& s : steps) {
      if (run(s) != 0) return "could not make the network namespaces: `" + s + "` failed";
    }
    for (int i = 0; i < members_; ++i) {
      const std::string path = fmt::format("{}/cyclone-{}.xml", dir, i);
      std::ofstream f{path};
      f << "<CycloneDDS xmlns=\"https://cdds.io/config\"><Domain id=\"any\"><General><Interfaces>"
        << "<NetworkInterface name=\"" << inner(i) << "\"/></Interfaces>"
        << "<AllowMulticast>false</AllowMulticast></General><Discovery>"
        << "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>20</MaxAutoParticipantIndex><Peers>";
      for (int j = 0; j < members_; ++j) f << "<Peer address=\"" << address(j) << "\"/>";
      f << "</Peers><LeaseDuration>1s</LeaseDuration></Discovery></Domain></CycloneDDS>\n";
      if (!f) return "could not write " + path;
      configs_.push_back(path);
    }
    return {};
  }

  // argv run inside member i (`ip netns exec`, which execs it: the pid is the program's) with
  // that member's Cyclone config.
  [[nodiscard]] std::vector<std::string> exec(int i, std::vector<std::string> argv) const {
    std::vector<std::string> full{kIp, "netns", "exec", ns(i), "/usr/bin/env",
                                  "CYCLONEDDS_URI=file://" + configs_.at(static_cast<std::size_t>(i))};
    full.insert(full.end(), argv.begin(), argv.end());
    return full;
  }
  bool cut(int i) { return run(fmt::format("{} -n {} link set {} down", kIp, hub_, outer(i))) == 0; }
  bool heal(int i) { return run(fmt::format("{} -n {} link set {} up", kIp, hub_, outer(i))) == 0; }
  bool slow(int i, int kbit, int queue_ms) {
    const std::string tbf = fmt::format("root tbf rate {}kbit burst 4kb latency {}ms", kbit, queue_ms);
    return run(fmt::format("{} netns exec {} tc qdisc replace dev {} {}", kIp, ns(i), inner(i), tbf)) == 0 &&
           run(fmt::format("{} netns exec {} tc qdisc replace dev {} {}", kIp, hub_, outer(i), tbf)) == 0;
  }
  bool unslow(int i) {
    return run(fmt::format("{} netns exec {} tc qdisc del dev {} root", kIp, ns(i), inner(i))) == 0 &&
           run(fmt::format("{} netns exec {} tc qdisc del dev {} root", kIp, hub_, outer(i))) == 0;
  }

  [[nodiscard]] std::string ns(int i) const { return fmt::format("cadre-{}-m{}", tag_, i); }
  [[nodiscard]] std::string address(int i) const { return fmt::format("10.231.{}.{}", subnet_, 1 + i); }

 private:
  static int run(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }
  [[nodiscard]] std::string inner(int i) const { return fmt::format("cv{}m{}", tag_, i); }
  [[nodiscard]] std::string outer(int i) const { return fmt::format("cv{}h{}", tag_, i); }
  [[nodiscard]] std::string bridge() const { return fmt::format("cb{}", tag_); }

  int members_;
  int tag_ = 0;
  int subnet_ = 1;
  std::string hub_;
  std::vector<std::string> configs_;
};

}  // namespace cadre::system_test
