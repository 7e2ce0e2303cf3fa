// reorgd_bench: benchmarks of the replicated reorganization service (cadre-reorgd on Raft) as
// processes on one loopback domain (test/bench/README.md says how to run it; dated numbers in
// test/bench/results/). Not a ctest test, not Google Benchmark: it spawns cadre-reorgd,
// cadre-test-agent, reorgd_load, ddsperf and etcd_peer.sh, SIGKILLs some of them and times what the
// survivors print. Every line a child prints is timestamped when the harness reads it (poll() on
// every pipe; the children flush each line). Replicas r1..rN form one Raft cluster
// (--replicas r1,...,rN, own journals); the leader is found from their log lines ("replica rX is
// leader in term N", "leader of term N: publishing ...", "is no longer leader of term N").
//
//   floor  ddsperf ping/pong round trip on the same config.
//   (a)    agent loss: 3 replicas, laptop + 3 patrollers (IED), 5 PatrolArea goals; SIGKILL the
//          patroller with the most goals -> until the survivors hold all its goals again
//          (breakdown: kill -> the leader logs "agent 'X' liveliness lost" -> assigned). A
//          replacement patroller (new id) joins before the next trial.
//   (b)    leader loss: 3 replicas + the same team, fresh processes per trial; SIGKILL the leader
//          -> until every goal is held, by one agent each, under an assignment of a higher term
//          (breakdown: kill -> "is leader in term" -> "publishing" -> held). Target: p99 <= the
//          election timeout + 100 ms, i.e. 2T + 100 ms (libraft draws it from [T, 2T]).
//   (l)    commit latency: 3 replicas, reorgd_load --kind cycle --rate R for each --latency-rates:
//          per input, its first write -> the first ack that covers it (acks follow the commit).
//   (c)    throughput: reorgd_load --mode rate (full window) against 1 and 3 replicas: acked
//          events/s for cycle (patrol events and the achieved reports of the goals they make;
//          target >= 10,000/s with 3 replicas), applied patrol events (each makes a goal) and
//          rejected ones; also the latency under that load and CPU per event of each process.
//   etcd   test/bench/etcd_peer.sh --json: a three-member etcd cluster on loopback, puts/s and
//          commit latency, as the peer (and a run at --etcd-rate puts/s).
//   (d)    memory: VmRSS/VmHWM of 3 replicas with 100 agents announced (reorgd_load --mode spread).
//
// Usage: reorgd_bench [--only floor,a,b,l,c,etcd,d] [--trials N] ... (--help lists every flag)
// Exit code: 0 when every selected bench ran (targets are reported, not enforced), 1 otherwise.
#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cadre/testing/dds_domain.hpp"

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
const Clock::time_point kStart = Clock::now();

// SIGTERM/SIGINT: every wait ends, the benches return, and the Scenes kill their children.
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

// Microseconds since the harness started.
std::int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - kStart).count();
}
double ms(std::int64_t us) { return static_cast<double>(us) / 1000.0; }

struct Line {
  std::int64_t t_us = 0;
  std::string text;
};

// One child: stdin, stdout and stderr are pipes; each line read is timestamped; the lines are
// also written to DIR/NAME.stdout / .stderr (with the timestamps) when the child is destroyed.
class Child {
 public:
  Child(std::string name, std::vector<std::string> argv, std::string dir)
      : name_(std::move(name)), dir_(std::move(dir)) {
    int in[2];
    int out[2];
    int err[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&fa, err[1], STDERR_FILENO);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    ::close(in[0]);
    ::close(out[1]);
    ::close(err[1]);
    stdin_ = in[1];
    fds_[0] = out[0];
    fds_[1] = err[0];
    for (int fd : fds_) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    kill_now();
    save();
    if (stdin_ >= 0) ::close(stdin_);
    for (int fd : fds_) {
      if (fd >= 0) ::close(fd);
    }
  }

  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] bool alive() const { return pid_ > 0 && !reaped_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::vector<Line>& out() const { return lines_[0]; }
  [[nodiscard]] const std::vector<Line>& err() const { return lines_[1]; }
  [[nodiscard]] int fd(int i) const { return fds_[i]; }

  void send(const std::string& line) {
    const std::string l = line + "\n";
    if (::write(stdin_, l.data(), l.size()) != static_cast<ssize_t>(l.size())) {
      std::fprintf(stderr, "reorgd_bench: write to %s failed\n", name_.c_str());
    }
  }
  void close_stdin() {
    if (stdin_ >= 0) ::close(stdin_);
    stdin_ = -1;
  }
  void kill_now() {
    if (!alive()) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    reaped_ = true;
  }
  // SIGTERM, then SIGKILL after `bound`.
  void stop(std::chrono::milliseconds bound = std::chrono::milliseconds{3000}) {
    if (!alive()) return;
    ::kill(pid_, SIGTERM);
    const auto until = Clock::now() + bound;
    while (Clock::now() < until) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) {
        reaped_ = true;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds{10});
    }
    kill_now();
  }
  void reap_if_exited() {
    if (alive() && ::waitpid(pid_, nullptr, WNOHANG) == pid_) reaped_ = true;
  }

  // Reads what is there on pipe i (0 stdout, 1 stderr).
  void drain(int i) {
    if (fds_[i] < 0) return;
    char buf[65536];
    while (true) {
      const ssize_t n = ::read(fds_[i], buf, sizeof buf);
      if (n == 0) {
        ::close(fds_[i]);
        fds_[i] = -1;
        break;
      }
      if (n < 0) break;
      partial_[i].append(buf, static_cast<std::size_t>(n));
    }
    const std::int64_t t = now_us();
    for (auto nl = partial_[i].find('\n'); nl != std::string::npos; nl = partial_[i].find('\n')) {
      Line l{t, partial_[i].substr(0, nl)};
      partial_[i].erase(0, nl + 1);
      if (i == 0) on_stdout(l.text);
      lines_[i].push_back(std::move(l));
    }
  }

  // cadre-test-agent's view, replayed incrementally from its stdout.
  struct HeldGoal {
    std::string cls;
    std::uint64_t epoch = 0;  // of the assignment (the leader's term)
  };
  [[nodiscard]] const std::map<std::uint64_t, HeldGoal>& held() const { return held_; }
  [[nodiscard]] std::set<std::uint64_t> held_of(const std::string& cls) const {
    std::set<std::uint64_t> s;
    for (const auto& [g, h] : held_) {
      if (h.cls == cls) s.insert(g);
    }
    return s;
  }
  // The goals this agent holds under an assignment of a term above `term`.
  [[nodiscard]] std::set<std::uint64_t> held_above(std::uint64_t term) const {
    std::set<std::uint64_t> s;
    for (const auto& [g, h] : held_) {
      if (h.epoch > term) s.insert(g);
    }
    return s;
  }
  [[nodiscard]] std::uint64_t highest_epoch() const { return highest_epoch_; }
  [[nodiscard]] std::uint64_t acked() const { return acked_; }

  // The first line of stdout (0) or stderr (1) at or after t_us that contains `needle`.
  [[nodiscard]] std::optional<Line> find(int i, const std::string& needle, std::int64_t t_us = 0) const {
    for (const Line& l : lines_[i]) {
      if (l.t_us >= t_us && l.text.find(needle) != std::string::npos) return l;
    }
    return std::nullopt;
  }

 private:
  void on_stdout(const std::string& text) {
    std::istringstream in{text};
    std::string verb;
    in >> verb;
    if (verb == "assigned") {  // assigned GOAL ROLE CLASS EPOCH
      std::uint64_t goal = 0;
      std::uint64_t epoch = 0;
      std::string role, cls;
      in >> goal >> role >> cls >> epoch;
      held_[goal] = HeldGoal{cls, epoch};
    } else if (verb == "withdrawn") {
      std::uint64_t goal = 0;
      in >> goal;
      held_.erase(goal);
    } else if (verb == "epoch") {
      std::uint64_t e = 0;
      in >> e;
      highest_epoch_ = std::max(highest_epoch_, e);
    } else if (verb == "acked") {
      std::uint64_t a = 0;
      in >> a;
      acked_ = std::max(acked_, a);
    }
  }
  void save() const {
    if (dir_.empty()) return;
    for (int i = 0; i < 2; ++i) {
      std::ofstream f{dir_ + "/" + name_ + (i == 0 ? ".stdout" : ".stderr"), std::ios::app};
      for (const Line& l : lines_[i]) f << fmt::format("{:10.3f} ", ms(l.t_us)) << l.text << "\n";
    }
  }

  std::string name_;
  std::string dir_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int stdin_ = -1;
  int fds_[2] = {-1, -1};
  std::string partial_[2];
  std::vector<Line> lines_[2];
  std::map<std::uint64_t, HeldGoal> held_;
  std::uint64_t highest_epoch_ = 0;
  std::uint64_t acked_ = 0;
};

struct Options {
  std::set<std::string> only{"floor", "a", "b", "l", "c", "etcd", "d"};
  int trials = 20;
  std::int64_t lease_ms = 500;
  unsigned election_timeout_ms = 300;  // Raft T (libraft randomizes in [T, 2T])
  unsigned heartbeat_ms = 50;
  double seconds = 8.0;
  std::int64_t window = 1000;         // (c) rejected and cycle events in flight
  std::int64_t window_applied = 1000;  // (c) applied events in flight
  std::vector<int> replicas_c{1, 3};
  std::vector<std::string> kinds_c{"cycle", "applied", "rejected"};
  std::vector<double> latency_rates{200, 2000, 5000};  // (l) inputs/s offered, cycle, 3 replicas
  double latency_seconds = 10.0;
  int agents_d = 100;
  std::string load_write_batch = "on";  // (c), (l) reorgd_load --write-batch: the sender packs its events
  double etcd_seconds = 10.0;
  std::string etcd_clients = "1,16,64";
  double etcd_rate = 200;  // a second etcd run at this many puts/s (4 clients); 0: none
  std::string perf;        // (l), (c) 3-replica cycle: perf record each process into this dir
  std::string dds_extra;   // appended to CYCLONEDDS_URI for every child (an experiment; default none)
  std::string keep;  // keep the children's logs here
  std::string reorgd = CADRE_REORGD;
  std::string agent = CADRE_TEST_AGENT;
  std::string load = CADRE_REORGD_LOAD;
  std::string ddsperf = "/usr/bin/ddsperf";
  std::string etcd_peer = std::string{CADRE_SOURCE_DIR} + "/test/bench/etcd_peer.sh";
  std::string org = std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml";
  bool agent_has_state_dir = false;  // cadre-test-agent --help lists --state-dir (its outbox folder)
};

const std::string kLaptopCaps = "Communication=1,UserInterface=1,AreaDivisionAlgorithm=1,HumanIdentificationDisplay=1";
const std::string kPatrollerCaps = "Communication=1,Movement=1,SuspiciousObjectDetection=1";
constexpr std::int64_t kWaitUs = 20'000'000;  // any single wait

// A group of children on one domain, in one scratch directory.
class Scene {
 public:
  Scene(const Options& o, const std::string& label) : o_(o) {
    domain_ = cadre::testing::unique_domain_id();  // sets CYCLONEDDS_URI to the loopback config
    if (!o.dds_extra.empty()) {
      // Experiments: the loopback config plus a fragment, for every child of this scene.
      const std::string uri = std::string{std::getenv("CYCLONEDDS_URI")} + "," + o.dds_extra;
      ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
    }
    std::string base = o.keep.empty() ? std::string{"/tmp"} : o.keep;
    std::string tmpl = base + "/reorgd-bench-" + label + "-XXXXXX";
    if (::mkdtemp(tmpl.data()) != nullptr) dir_ = tmpl;
  }
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  ~Scene() {
    children_.clear();  // kills and saves
    if (o_.keep.empty() && !dir_.empty()) (void)std::system(("rm -rf '" + dir_ + "'").c_str());
  }

  [[nodiscard]] std::uint32_t domain() const { return domain_; }
  [[nodiscard]] const std::string& dir() const { return dir_; }

  Child& spawn(const std::string& name, std::vector<std::string> argv) {
    children_.push_back(std::make_unique<Child>(name, std::move(argv), dir_));
    return *children_.back();
  }
  // Replicas r1..rN of one Raft cluster (--replicas r1,...,rN), each on its own journal.
  std::vector<Child*> spawn_replicas(int n) {
    std::string members;
    for (int i = 1; i <= n; ++i) members += fmt::format("{}r{}", i == 1 ? "" : ",", i);
    std::vector<Child*> rs;
    for (int i = 1; i <= n; ++i) {
      const std::string id = fmt::format("r{}", i);
      rs.push_back(&spawn("reorgd-" + id,
                          {o_.reorgd, "--org", o_.org, "--replica-id", id, "--replicas", members, "--journal",
                           dir_ + "/" + id + ".db", "--domain", std::to_string(domain_), "--lease-ms",
                           std::to_string(o_.lease_ms), "--election-timeout-ms", std::to_string(o_.election_timeout_ms),
                           "--heartbeat-ms", std::to_string(o_.heartbeat_ms)}));
    }
    return rs;
  }
  Child& spawn_agent(const std::string& id, const std::string& types, const std::string& caps) {
    std::vector<std::string> argv{o_.agent,   "--id",       id,   "--types",  types, "--possesses",
                                  caps,       "--domain",   std::to_string(domain_), "--lease-ms",
                                  std::to_string(o_.lease_ms), "--resend-ms", "500"};
    // Its outbox (incarnation, numbering, unacknowledged events) in this scene's folder: a fresh
    // cluster must not see a numbering that an agent of the same id left in an earlier scene.
    if (o_.agent_has_state_dir) {
      argv.emplace_back("--state-dir");
      argv.push_back(dir_ + "/agent-state");
    }
    return spawn(id, std::move(argv));
  }

  // Waits (at most timeout_us) for data on any pipe and reads it.
  void pump(int timeout_ms) {
    std::vector<pollfd> fds;
    std::vector<std::pair<Child*, int>> who;
    for (auto& c : children_) {
      for (int i = 0; i < 2; ++i) {
        if (c->fd(i) >= 0) {
          fds.push_back(pollfd{c->fd(i), POLLIN, 0});
          who.emplace_back(c.get(), i);
        }
      }
    }
    if (fds.empty()) {
      std::this_thread::sleep_for(std::chrono::milliseconds{timeout_ms});
      return;
    }
    if (::poll(fds.data(), fds.size(), timeout_ms) <= 0) return;
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if ((fds[k].revents & (POLLIN | POLLHUP | POLLERR)) != 0) who[k].first->drain(who[k].second);
    }
  }
  // Pumps until done() (true, and the time it first held) or the timeout (false).
  std::optional<std::int64_t> wait_for(const std::function<bool()>& done, std::int64_t timeout_us = kWaitUs) {
    const std::int64_t until = now_us() + timeout_us;
    while (true) {
      if (done()) return now_us();
      if (now_us() > until || g_stop.load()) return std::nullopt;
      pump(20);
    }
  }
  void idle(std::int64_t us) {
    const std::int64_t until = now_us() + us;
    while (now_us() < until && !g_stop.load()) pump(static_cast<int>(std::max<std::int64_t>(1, (until - now_us()) / 1000)));
  }

 private:
  const Options& o_;
  std::uint32_t domain_ = 0;
  std::string dir_;
  std::vector<std::unique_ptr<Child>> children_;
};

// --- statistics ----------------------------------------------------------------------------------

struct Summary {
  std::size_t n = 0;
  double p50 = 0, p90 = 0, p99 = 0, max = 0, min = 0, mean = 0;
};

// Nearest-rank percentiles (with 20 samples p99 is the maximum).
Summary summarize(std::vector<double> v) {
  Summary s;
  s.n = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto rank = [&](double q) {
    const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    return v[std::clamp<std::size_t>(k, 1, v.size()) - 1];
  };
  s.p50 = rank(0.50);
  s.p90 = rank(0.90);
  s.p99 = rank(0.99);
  s.max = v.back();
  s.min = v.front();
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / static_cast<double>(v.size());
  return s;
}

std::string row(const std::string& what, const Summary& s, const std::string& unit = "ms") {
  return fmt::format("| {:<48} | {:>3} | {:>8.1f} | {:>8.1f} | {:>8.1f} | {:>8.1f} | {:>8.1f} | {} |", what, s.n, s.min,
                     s.p50, s.p90, s.p99, s.max, unit);
}
void header() {
  std::puts("| measure                                          |   n |      min |      p50 |      p90 |      p99 |      max | unit |");
  std::puts("|---|---|---|---|---|---|---|---|");
}

// VmRSS / VmHWM of a process, in MB (0 if unreadable).
std::pair<double, double> rss_mb(pid_t pid) {
  std::ifstream f{"/proc/" + std::to_string(pid) + "/status"};
  std::string line;
  long rss = 0, hwm = 0;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) rss = std::strtol(line.c_str() + 6, nullptr, 10);
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::strtol(line.c_str() + 6, nullptr, 10);
  }
  return {static_cast<double>(rss) / 1024.0, static_cast<double>(hwm) / 1024.0};
}

std::string uptime_line() {
  std::ifstream f{"/proc/loadavg"};
  std::string s;
  std::getline(f, s);
  return s;
}

// reorgd_load --mode observe: `T assigned GOAL AGENT EPOCH`, T in steady_clock microseconds.
struct Observed {
  std::int64_t t_us = 0;  // harness time (now_us())
  std::uint64_t goal = 0;
  std::string agent;
  std::uint64_t epoch = 0;
};
std::vector<Observed> observed(const Child& obs) {
  const std::int64_t start_abs =
      std::chrono::duration_cast<std::chrono::microseconds>(kStart.time_since_epoch()).count();
  std::vector<Observed> v;
  for (const Line& l : obs.out()) {
    std::istringstream in{l.text};
    std::int64_t t = 0;
    std::string verb;
    Observed o;
    if (in >> t >> verb >> o.goal >> o.agent >> o.epoch && verb == "assigned") {
      o.t_us = t - start_abs;
      v.push_back(std::move(o));
    }
  }
  return v;
}
// The time by which the observer had seen every goal of `goals` assigned (after t0) in a way
// `ok` accepts; nullopt if some goal was not.
std::optional<std::int64_t> observed_all(const Child& obs, const std::set<std::uint64_t>& goals, std::int64_t t0,
                                         const std::function<bool(const Observed&)>& ok) {
  const auto v = observed(obs);
  std::int64_t last = 0;
  for (std::uint64_t g : goals) {
    auto it = std::find_if(v.begin(), v.end(), [&](const Observed& o) { return o.goal == g && o.t_us >= t0 && ok(o); });
    if (it == v.end()) return std::nullopt;
    last = std::max(last, it->t_us);
  }
  return last;
}
Child& spawn_observer(Scene& sc, const Options& o) {
  return sc.spawn("observer", {o.load, "--domain", std::to_string(sc.domain()), "--mode", "observe", "--lease-ms",
                               std::to_string(o.lease_ms)});
}

// Every goal of `goals` held by exactly one of `agents`.
bool covered_once(const std::set<std::uint64_t>& goals, const std::vector<Child*>& agents) {
  std::map<std::uint64_t, int> holders;
  for (const Child* a : agents) {
    for (std::uint64_t g : a->held_of("PatrolArea")) ++holders[g];
  }
  for (std::uint64_t g : goals) {
    if (holders[g] != 1) return false;
  }
  return true;
}
std::uint64_t the_one(const std::set<std::uint64_t>& s) { return s.size() == 1 ? *s.begin() : 0; }

struct Team {
  Child* laptop = nullptr;
  std::vector<Child*> patrollers;
  std::uint64_t interact = 0;
  std::uint64_t divide = 0;
  std::set<std::uint64_t> areas;
};

// reorgd_system_test's opening: monitor on InteractWithUser, then five patrol events on DivideArea.
bool make_goals(Scene& sc, Team& t) {
  if (!sc.wait_for([&] { return the_one(t.laptop->held_of("InteractWithUser")) != 0; })) return false;
  t.interact = the_one(t.laptop->held_of("InteractWithUser"));
  t.laptop->send("event monitor " + std::to_string(t.interact) + " area=0,0;100,0;100,100;0,100");
  if (!sc.wait_for([&] { return the_one(t.laptop->held_of("DivideArea")) != 0; })) return false;
  t.divide = the_one(t.laptop->held_of("DivideArea"));
  for (const char* area : {"A", "B", "C", "D", "E"}) {
    t.laptop->send("event patrol " + std::to_string(t.divide) + " area_id=" + area + " area=0,0;50,0;50,50;0,50");
  }
  auto five = [&] {
    t.areas.clear();
    for (const Child* p : t.patrollers) {
      for (std::uint64_t g : p->held_of("PatrolArea")) t.areas.insert(g);
    }
    return t.areas.size() == 5 && covered_once(t.areas, t.patrollers) && t.laptop->acked() >= 6;
  };
  return sc.wait_for(five).has_value();
}

Child* most_loaded(const std::vector<Child*>& v) {
  return *std::max_element(v.begin(), v.end(), [](const Child* a, const Child* b) {
    return a->held_of("PatrolArea").size() < b->held_of("PatrolArea").size();
  });
}

// --- floor: ddsperf ping/pong ---------------------------------------------------------------------

bool bench_floor(const Options& o, std::vector<std::string>& report) {
  Scene sc{o, "floor"};
  const std::string d = std::to_string(sc.domain());
  Child& pong = sc.spawn("ddsperf-pong", {o.ddsperf, "-i", d, "-D", "8", "pong"});
  sc.idle(300'000);
  Child& ping = sc.spawn("ddsperf-ping", {o.ddsperf, "-i", d, "-D", "5", "ping"});
  if (!pong.started() || !ping.started()) return false;
  sc.wait_for([&] { ping.reap_if_exited(); return !ping.alive(); }, 15'000'000);
  sc.idle(100'000);
  // "[pid] 2.007  vm:385 size 12 mean 24.285us min 10.635us 50% 12.498us 90% 13.254us 99% 55.871us max 4564.730us cnt 20606"
  std::vector<double> p50, p90, p99, mx, mean;
  long cnt = 0;
  for (const Line& l : ping.out()) {
    const auto at = l.text.find(" mean ");
    if (at == std::string::npos || l.text.find(" cnt ") == std::string::npos) continue;
    auto field = [&](const std::string& key) {
      const auto k = l.text.find(key, at);
      return k == std::string::npos ? -1.0 : std::strtod(l.text.c_str() + k + key.size(), nullptr);
    };
    mean.push_back(field(" mean "));
    p50.push_back(field(" 50% "));
    p90.push_back(field(" 90% "));
    p99.push_back(field(" 99% "));
    mx.push_back(field(" max "));
    cnt += static_cast<long>(field(" cnt "));
  }
  if (p50.empty()) {
    report.push_back("floor: ddsperf printed no latency lines");
    return false;
  }
  std::sort(p50.begin(), p50.end());
  std::sort(p90.begin(), p90.end());
  const double med50 = p50[p50.size() / 2];
  const double med90 = p90[p90.size() / 2];
  const double worst99 = *std::max_element(p99.begin(), p99.end());
  const double worst = *std::max_element(mx.begin(), mx.end());
  report.push_back(fmt::format(
      "floor: ddsperf ping/pong round trip (size 12, loopback.xml), {} one-second intervals, {} round trips: "
      "p50 {:.1f} us, p90 {:.1f} us (medians over the intervals), p99 {:.1f} us, max {:.1f} us (worst interval)",
      p50.size(), cnt, med50, med90, worst99, worst));
  return true;
}

// --- Raft leadership, from the replicas' own log lines ------------------------------------------------

// "replica r2 is leader in term 4 (log index 9, applied 8)" / "replica r2 is no longer leader of term 4 ..."
// / "leader of term 4: publishing 7 goals and 7 assignments" (after its barrier committed).
struct Leadership {
  Child* who = nullptr;
  std::uint64_t term = 0;
  std::int64_t elected_us = 0;    // "is leader in term"
  std::int64_t published_us = 0;  // "leader of term N: publishing" (0: not yet)
};
std::uint64_t number_after(const std::string& text, const std::string& key) {
  const auto k = text.find(key);
  return k == std::string::npos ? 0 : std::strtoull(text.c_str() + k + key.size(), nullptr, 10);
}
// The replica that leads now by its log (it was elected after it last stepped down, and no other
// replica was elected in a higher term), with the times it logged its election and its publishing.
std::optional<Leadership> current_leader(const std::vector<Child*>& rs, std::int64_t after_us = 0) {
  std::optional<Leadership> best;
  for (Child* r : rs) {
    if (!r->alive()) continue;
    Leadership l{r};
    bool leading = false;
    for (const Line& line : r->err()) {
      if (line.t_us < after_us) continue;
      if (line.text.find(" is leader in term ") != std::string::npos) {
        leading = true;
        l.term = number_after(line.text, " is leader in term ");
        l.elected_us = line.t_us;
        l.published_us = 0;
      } else if (line.text.find(" is no longer leader of term ") != std::string::npos) {
        leading = false;
      } else if (leading && line.text.rfind(fmt::format("leader of term {}: publishing", l.term), 0) == 0) {
        l.published_us = line.t_us;
      }
    }
    if (leading && (!best || l.term > best->term)) best = l;
  }
  return best;
}
// Waits until one replica of `rs` leads and has published (its state is current).
std::optional<Leadership> wait_leader(Scene& sc, const std::vector<Child*>& rs, std::int64_t after_us = 0) {
  std::optional<Leadership> l;
  if (!sc.wait_for([&] {
        l = current_leader(rs, after_us);
        return l && l->published_us > 0;
      })) {
    return std::nullopt;
  }
  return l;
}

// utime + stime of a process in ms (0 if unreadable).
double cpu_ms(pid_t pid) {
  std::ifstream f{"/proc/" + std::to_string(pid) + "/stat"};
  std::string all((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const auto close = all.rfind(')');
  if (close == std::string::npos) return 0.0;
  std::istringstream in{all.substr(close + 2)};
  std::string field;
  // After "pid (comm) ": field 3 is the state; utime and stime are fields 14 and 15.
  double ut = 0, st = 0;
  for (int i = 3; i <= 15 && in >> field; ++i) {
    if (i == 14) ut = std::strtod(field.c_str(), nullptr);
    if (i == 15) st = std::strtod(field.c_str(), nullptr);
  }
  return (ut + st) * 1000.0 / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// "key=value" from a reorgd_load line (0 when absent).
double field_of(const std::string& text, const std::string& key) {
  const std::string k = " " + key + "=";
  const auto at = text.find(k);
  return at == std::string::npos ? 0.0 : std::strtod(text.c_str() + at + k.size(), nullptr);
}

// --- (a) agent loss ----------------------------------------------------------------------------------

bool bench_a(const Options& o, std::vector<std::string>& report) {
  Scene sc{o, "a"};
  const std::vector<Child*> rs = sc.spawn_replicas(3);
  Child& observer = spawn_observer(sc, o);
  Team t;
  t.laptop = &sc.spawn_agent("laptop", "Laptop", kLaptopCaps);
  for (int i = 1; i <= 3; ++i) t.patrollers.push_back(&sc.spawn_agent(fmt::format("patroller-{}", i), "Patroller", kPatrollerCaps));
  if (!make_goals(sc, t)) {
    report.push_back("(a): the five areas were not assigned (logs: " + sc.dir() + ")");
    return false;
  }
  std::vector<double> total, first, detect, reassign, seen, detect_to_seen;
  int next_id = 4;
  for (int trial = 1; trial <= o.trials && !g_stop.load(); ++trial) {
    const auto leader = current_leader(rs);
    if (!leader) {
      report.push_back(fmt::format("(a) trial {}: no leader (logs: {})", trial, sc.dir()));
      return false;
    }
    Child* killed = most_loaded(t.patrollers);
    const std::set<std::uint64_t> orphans = killed->held_of("PatrolArea");
    std::vector<Child*> survivors;
    for (Child* p : t.patrollers) {
      if (p != killed) survivors.push_back(p);
    }
    const std::int64_t t0 = now_us();
    killed->kill_now();
    auto done = sc.wait_for([&] { return covered_once(t.areas, survivors); });
    if (!done) {
      report.push_back(fmt::format("(a) trial {}: {}'s areas did not move (logs: {})", trial, killed->name(), sc.dir()));
      return false;
    }
    std::int64_t t_first = *done;
    for (Child* s : survivors) {
      for (std::uint64_t g : orphans) {
        if (auto l = s->find(0, fmt::format("assigned {} ", g), t0)) t_first = std::min(t_first, l->t_us);
      }
    }
    auto lost = leader->who->find(1, "agent '" + killed->name() + "' liveliness lost", t0);
    sc.idle(500'000);  // the observer's lines (it may be later than the agents)
    auto obs = observed_all(observer, orphans, t0, [&](const Observed& x) { return x.agent != killed->name(); });
    if (obs) seen.push_back(ms(*obs - t0));
    if (obs && lost) detect_to_seen.push_back(ms(*obs - lost->t_us));
    total.push_back(ms(*done - t0));
    first.push_back(ms(t_first - t0));
    if (lost) {
      detect.push_back(ms(lost->t_us - t0));
      reassign.push_back(ms(*done - lost->t_us));
    }
    std::printf("(a) trial %2d: killed %s (%zu goals): the leader %s logged it lost %.1f ms, all held %.1f ms after the kill\n",
                trial, killed->name().c_str(), orphans.size(), leader->who->name().c_str(),
                lost ? ms(lost->t_us - t0) : -1.0, ms(*done - t0));
    std::fflush(stdout);
    // A replacement joins (a new id: sequence numbers restart with the process).
    t.patrollers = survivors;
    t.patrollers.push_back(&sc.spawn_agent(fmt::format("patroller-{}", next_id++), "Patroller", kPatrollerCaps));
    sc.idle(1'500'000);
  }
  report.push_back(row("(a) kill -> survivors hold all its goals", summarize(total)));
  report.push_back(row("(a) kill -> first orphan assigned", summarize(first)));
  report.push_back(row("(a)   kill -> the leader logs liveliness lost", summarize(detect)));
  report.push_back(row("(a)   lost logged -> all held (commit + publish)", summarize(reassign)));
  report.push_back(row("(a) kill -> observer has all orphans reassigned", summarize(seen)));
  report.push_back(row("(a)   lost logged -> observer has them", summarize(detect_to_seen)));
  return true;
}

// --- (b) leader loss -------------------------------------------------------------------------------------

bool bench_b(const Options& o, std::vector<std::string>& report) {
  std::vector<double> total, elected, published, published_to_held, seen, published_to_seen, terms_moved;
  int moved_total = 0;
  int failures = 0;
  for (int trial = 1; trial <= o.trials && !g_stop.load(); ++trial) {
    Scene sc{o, fmt::format("b{}", trial)};
    const std::vector<Child*> rs = sc.spawn_replicas(3);
    Child& observer = spawn_observer(sc, o);
    Team t;
    t.laptop = &sc.spawn_agent("laptop", "Laptop", kLaptopCaps);
    for (int i = 1; i <= 3; ++i) t.patrollers.push_back(&sc.spawn_agent(fmt::format("patroller-{}", i), "Patroller", kPatrollerCaps));
    if (!make_goals(sc, t)) {
      report.push_back(fmt::format("(b) trial {}: the five areas were not assigned (logs: {})", trial, sc.dir()));
      if (++failures >= 3) return false;
      continue;
    }
    std::vector<Child*> agents = t.patrollers;
    agents.push_back(t.laptop);
    std::set<std::uint64_t> all_goals = t.areas;
    all_goals.insert(t.interact);
    all_goals.insert(t.divide);
    // Let the followers apply what was committed (acks already waited for the commit).
    sc.idle(300'000);
    const auto leader = current_leader(rs);
    if (!leader || leader->published_us == 0) {
      report.push_back(fmt::format("(b) trial {}: no leader found (logs: {})", trial, sc.dir()));
      if (++failures >= 3) return false;
      continue;
    }
    const std::uint64_t e0 = leader->term;
    std::map<std::string, std::map<std::uint64_t, Child::HeldGoal>> before;
    for (Child* a : agents) before[a->name()] = a->held();

    const std::int64_t t0 = now_us();
    leader->who->kill_now();
    // Every goal held again, each by one agent, under an assignment of a term above e0.
    auto done = sc.wait_for([&] {
      std::map<std::uint64_t, int> holders;
      for (Child* a : agents) {
        for (std::uint64_t g : a->held_above(e0)) ++holders[g];
      }
      for (std::uint64_t g : all_goals) {
        if (holders[g] != 1) return false;
      }
      return true;
    });
    if (!done) {
      report.push_back(fmt::format("(b) trial {}: the agents did not follow a new leader (logs: {})", trial, sc.dir()));
      if (++failures >= 3) return false;
      continue;
    }
    sc.idle(500'000);  // the observer's lines (it may be later than the agents)
    auto obs = observed_all(observer, all_goals, t0, [&](const Observed& x) { return x.epoch > e0; });
    const auto next = current_leader(rs, t0);
    int moved = 0;
    for (Child* a : agents) {
      for (const auto& [g, h] : before[a->name()]) moved += a->held().contains(g) ? 0 : 1;
    }
    moved_total += moved;
    total.push_back(ms(*done - t0));
    if (next) {
      elected.push_back(ms(next->elected_us - t0));
      terms_moved.push_back(static_cast<double>(next->term - e0));
      if (next->published_us > 0) {
        published.push_back(ms(next->published_us - t0));
        published_to_held.push_back(ms(*done - next->published_us));
        if (obs) published_to_seen.push_back(ms(*obs - next->published_us));
      }
    }
    if (obs) seen.push_back(ms(*obs - t0));
    std::printf("(b) trial %2d: killed %s (term %llu): %s elected in term %llu at %.1f ms, published %.1f, all agents "
                "hold new-term assignments %.1f ms; %d goals moved\n",
                trial, leader->who->name().c_str(), static_cast<unsigned long long>(e0),
                next ? next->who->name().c_str() : "?", static_cast<unsigned long long>(next ? next->term : 0),
                next ? ms(next->elected_us - t0) : -1.0, next && next->published_us > 0 ? ms(next->published_us - t0) : -1.0,
                ms(*done - t0), moved);
    std::fflush(stdout);
  }
  const Summary s = summarize(total);
  const double target = 2.0 * o.election_timeout_ms + 100.0;
  report.push_back(row("(b) kill leader -> all agents hold new-term goals", s));
  report.push_back(row("(b)   kill -> a follower logs 'is leader in term'", summarize(elected)));
  report.push_back(row("(b)   kill -> new leader publishes (barrier done)", summarize(published)));
  report.push_back(row("(b)   published -> all agents hold them", summarize(published_to_held)));
  report.push_back(row("(b) kill -> observer has every goal in new term", summarize(seen)));
  report.push_back(row("(b)   published -> observer has them", summarize(published_to_seen)));
  report.push_back(row("(b) terms advanced per election (1 = no split)", summarize(terms_moved), "terms"));
  report.push_back(fmt::format(
      "(b) target: p99 <= election timeout + 100 ms; libraft draws the timeout from [T, 2T], T = {} ms, so against "
      "2T + 100 = {:.0f} ms: p99 {:.1f} ms over {} trials ({}); {} trial(s) failed; goals held by another agent after "
      "the take-over, all trials: {}",
      o.election_timeout_ms, target, s.p99, s.n, s.n > 0 && s.p99 <= target ? "met" : "MISSED", failures, moved_total));
  return s.n > 0;
}

// --- (c) throughput and (l) commit latency ---------------------------------------------------------------

struct RateRun {
  std::string result;   // reorgd_load's `result` line
  std::string latency;  // its `latency` line
  std::vector<double> per_second;
  std::string processes;  // RSS and CPU per process
  bool ok = false;
};

// One reorgd_load --mode rate run against `replicas` fresh replicas. rate 0: full window.
RateRun rate_run(const Options& o, int replicas, const std::string& kind, std::int64_t window, double rate,
                 double seconds, bool perf, std::vector<std::string>& report) {
  RateRun run;
  const std::string label = fmt::format("{}{}-{}-{}", rate > 0 ? "l" : "c", replicas, kind, static_cast<long>(rate));
  Scene sc{o, label};
  const std::vector<Child*> rs = sc.spawn_replicas(replicas);
  if (!wait_leader(sc, rs)) {
    report.push_back(fmt::format("({}) {} replicas: no leader (logs: {})", rate > 0 ? "l" : "c", replicas, sc.dir()));
    return run;
  }
  Child& load = sc.spawn("reorgd_load", {o.load, "--domain", std::to_string(sc.domain()), "--patrollers", "3", "--mode",
                                         "rate", "--kind", kind, "--window", std::to_string(window), "--seconds",
                                         fmt::format("{}", seconds), "--warmup-s", "1", "--lease-ms",
                                         std::to_string(o.lease_ms), "--write-batch", o.load_write_batch, "--rate",
                                         fmt::format("{}", rate)});
  // CPU per process over the rate loop (warm-up included), from the load's `setup divide=` line.
  std::vector<Child*> procs = rs;
  procs.push_back(&load);
  std::vector<double> cpu0(procs.size(), 0.0);
  if (!sc.wait_for([&] {
        load.reap_if_exited();
        return load.find(0, "setup divide=").has_value() || !load.alive();
      }, 60'000'000) || !load.find(0, "setup divide=")) {
    report.push_back(fmt::format("({}) {} replicas: the load did not set up (logs: {})", rate > 0 ? "l" : "c", replicas, sc.dir()));
    return run;
  }
  for (std::size_t i = 0; i < procs.size(); ++i) cpu0[i] = cpu_ms(procs[i]->pid());
  if (perf && !o.perf.empty()) {
    ::mkdir(o.perf.c_str(), 0755);
    for (Child* p : procs) {
      sc.spawn("perf-" + p->name(), {"/usr/bin/perf", "record", "--call-graph", "dwarf,16384", "-F", "250", "-o",
                                     o.perf + "/" + label + "-" + p->name() + ".data", "-p", std::to_string(p->pid()), "--", "sleep",
                                     fmt::format("{}", seconds)});
    }
  }
  const auto leader = current_leader(rs);
  auto done = sc.wait_for([&] {
    load.reap_if_exited();
    return load.find(0, "latency ").has_value() || !load.alive();
  }, static_cast<std::int64_t>((seconds + 60) * 1e6));
  auto result = load.find(0, "result ");
  auto latency = load.find(0, "latency ");
  if (!done || !result || !latency) {
    report.push_back(fmt::format("({}) {} replicas: no result (logs: {})", rate > 0 ? "l" : "c", replicas, sc.dir()));
    return run;
  }
  const double acked_total = field_of(result->text, "total_acked");
  for (std::size_t i = 0; i < procs.size(); ++i) {
    const double cpu = cpu_ms(procs[i]->pid()) - cpu0[i];
    const auto [now, hwm] = rss_mb(procs[i]->pid());
    run.processes += fmt::format("{}{}{}: CPU {:.0f} ms ({:.1f} us/event), VmRSS {:.1f} MB, VmHWM {:.1f} MB",
                                 run.processes.empty() ? "" : "; ", procs[i]->name(),
                                 leader && leader->who == procs[i] ? " (leader)" : "", cpu,
                                 acked_total > 0 ? cpu * 1000.0 / acked_total : 0.0, now, hwm);
  }
  for (const Line& l : load.out()) {
    if (l.text.rfind("second ", 0) == 0) {
      const auto k = l.text.find(" acked ");
      if (k != std::string::npos) run.per_second.push_back(std::strtod(l.text.c_str() + k + 7, nullptr));
    }
  }
  if (perf && !o.perf.empty()) sc.idle(2'000'000);  // perf writes its files
  run.result = result->text;
  run.latency = latency->text;
  run.ok = true;
  return run;
}

bool bench_c(const Options& o, int replicas, const std::string& kind, std::vector<std::string>& report) {
  const std::int64_t window = kind == "applied" ? o.window_applied : o.window;
  RateRun r = rate_run(o, replicas, kind, window, 0, o.seconds, replicas == 3 && kind == "cycle", report);
  if (!r.ok) return false;
  const Summary s = summarize(r.per_second);
  const double rate = field_of(r.result, "rate");
  const bool targeted = replicas == 3 && kind == "cycle";
  report.push_back(fmt::format(
      "(c) {} replica(s), {} events, window {}, sender write-batch {}: {}; per-second acked min {:.0f} p50 {:.0f} max "
      "{:.0f}{}; commit latency under this load (written -> ack): {}; processes: {}",
      replicas, kind, window, o.load_write_batch, r.result, s.min, s.p50, s.max,
      targeted ? fmt::format(" (target >= 10,000/s: {})", rate >= 10000 ? "met" : "MISSED") : "", r.latency, r.processes));
  return true;
}

bool bench_l(const Options& o, std::vector<std::string>& report) {
  bool ok = true;
  for (double rate : o.latency_rates) {
    if (g_stop.load()) break;
    RateRun r = rate_run(o, 3, "cycle", o.window, rate, o.latency_seconds, true, report);
    if (!r.ok) {
      ok = false;
      continue;
    }
    report.push_back(fmt::format(
        "(l) 3 replicas, cycle offered at {:.0f} inputs/s (window {} caps it): acked {:.0f}/s; written -> ack: n {:.0f}, "
        "p50 {:.2f} ms, p90 {:.2f} ms, p99 {:.2f} ms, p99.9 {:.2f} ms, max {:.2f} ms ({:.0f} still open at the end); {}; "
        "processes: {}",
        rate, o.window, field_of(r.result, "rate"), field_of(r.latency, "n"), field_of(r.latency, "p50_ms"),
        field_of(r.latency, "p90_ms"), field_of(r.latency, "p99_ms"), field_of(r.latency, "p999_ms"),
        field_of(r.latency, "max_ms"), field_of(r.latency, "open"), r.result, r.processes));
  }
  return ok;
}

// --- etcd peer ---------------------------------------------------------------------------------------

// A number after "key": in one of etcd_peer.sh's JSON lines (json.dumps: `"key": value`).
double json_number(const std::string& line, const std::string& key) {
  const std::string k = "\"" + key + "\": ";
  const auto at = line.find(k);
  return at == std::string::npos ? -1.0 : std::strtod(line.c_str() + at + k.size(), nullptr);
}

bool etcd_run(const Options& o, const std::vector<std::string>& extra, std::vector<std::string>& report) {
  Scene sc{o, "etcd"};
  std::vector<std::string> argv{"/bin/bash", o.etcd_peer, "--json", "--check-perf", "off", "--seconds",
                                fmt::format("{}", o.etcd_seconds)};
  argv.insert(argv.end(), extra.begin(), extra.end());
  std::string cmd;
  for (std::size_t i = 1; i < argv.size(); ++i) cmd += (i == 1 ? "" : " ") + argv[i];
  Child& peer = sc.spawn("etcd_peer", argv);
  int rows = 1;
  for (char c : o.etcd_clients) rows += c == ',' ? 1 : 0;
  const auto bound = static_cast<std::int64_t>((60.0 + rows * (o.etcd_seconds + 40.0)) * 1e6);
  sc.wait_for([&] {
    peer.reap_if_exited();
    return !peer.alive();
  }, bound);
  sc.idle(200'000);
  peer.stop();
  bool any = false;
  std::string table;
  for (const Line& l : peer.out()) {
    if (l.text.rfind("{", 0) == 0) {
      any = true;
      report.push_back(fmt::format("etcd peer ({}), {:.0f} client(s){}: {:.0f} puts/s (= entries/s), p50 {:.2f} ms, "
                                   "p90 {:.2f} ms, p99 {:.2f} ms, max {:.2f} ms, etcd CPU {:.1f} s",
                                   cmd, json_number(l.text, "clients"),
                                   json_number(l.text, "rate") > 0 ? fmt::format(" at {:.0f} puts/s", json_number(l.text, "rate")) : "",
                                   json_number(l.text, "puts_per_s"), json_number(l.text, "p50_ms"),
                                   json_number(l.text, "p90_ms"), json_number(l.text, "p99_ms"),
                                   json_number(l.text, "max_ms"), json_number(l.text, "etcd_cpu_s")));
    } else {
      table += "    " + l.text + "\n";
    }
  }
  if (!table.empty()) report.push_back("etcd_peer.sh table:\n" + table.substr(0, table.size() - 1));
  if (!any) {
    std::string err;
    for (const Line& l : peer.err()) err += l.text + " / ";
    report.push_back("etcd peer: no result (" + cmd + "): " + err.substr(0, 600));
  }
  return any;
}

bool bench_etcd(const Options& o, std::vector<std::string>& report) {
  bool ok = etcd_run(o, {"--clients", o.etcd_clients}, report);
  if (o.etcd_rate > 0 && !g_stop.load()) {
    ok = etcd_run(o, {"--clients", "4", "--rate", fmt::format("{}", o.etcd_rate)}, report) && ok;
  }
  return ok;
}

// --- (d) memory ----------------------------------------------------------------------------------------

bool bench_d(const Options& o, std::vector<std::string>& report) {
  Scene sc{o, "d"};
  const std::vector<Child*> rs = sc.spawn_replicas(3);
  if (!wait_leader(sc, rs)) {
    report.push_back("(d): no leader (logs: " + sc.dir() + ")");
    return false;
  }
  sc.idle(1'000'000);
  std::vector<std::pair<double, double>> idle;
  for (Child* r : rs) idle.push_back(rss_mb(r->pid()));
  Child& load = sc.spawn("reorgd_load", {o.load, "--domain", std::to_string(sc.domain()), "--patrollers",
                                         std::to_string(o.agents_d - 1), "--mode", "spread", "--spread-events", "200",
                                         "--lease-ms", std::to_string(o.lease_ms)});
  auto ready = sc.wait_for([&] {
    load.reap_if_exited();
    return load.find(0, "ready ").has_value() || !load.alive();
  }, 60'000'000);
  auto line = load.find(0, "ready ");
  if (!ready || !line) {
    report.push_back("(d): the load generator did not get ready (logs: " + sc.dir() + ")");
    return false;
  }
  sc.idle(3'000'000);  // a few heartbeats of 100 agents
  const auto leader = current_leader(rs);
  std::string per;
  for (std::size_t i = 0; i < rs.size(); ++i) {
    const auto [rss, hwm] = rss_mb(rs[i]->pid());
    per += fmt::format("{}{}{}: VmRSS {:.1f} MB, VmHWM {:.1f} MB (idle before the agents: VmRSS {:.1f} MB)",
                       per.empty() ? "" : "; ", rs[i]->name(), leader && leader->who == rs[i] ? " (leader)" : "", rss,
                       hwm, idle[i].first);
  }
  const auto [lrss, lhwm] = rss_mb(load.pid());
  report.push_back(fmt::format("(d) cadre-reorgd, 3 replicas, {} agents announced ({}) + 3 s of heartbeats: {}; "
                               "reorgd_load itself VmRSS {:.1f} MB",
                               o.agents_d, line->text, per, lrss));
  load.close_stdin();
  load.stop();
  for (Child* r : rs) r->stop();
  return true;
}

template <typename T>
std::vector<T> list_of(const std::string& v, T (*conv)(const std::string&)) {
  std::vector<T> out;
  std::istringstream in{v};
  for (std::string part; std::getline(in, part, ',');) {
    if (!part.empty()) out.push_back(conv(part));
  }
  return out;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::puts(
          "reorgd_bench [--only floor,a,b,l,c,etcd,d] [--trials N] [--lease-ms L] [--election-timeout-ms T]\n"
          "             [--heartbeat-ms H] [--seconds S] [--window W] [--window-applied W] [--replicas-c 1,3]\n"
          "             [--kinds-c cycle,applied,rejected] [--latency-rates 200,2000,5000] [--latency-seconds S]\n"
          "             [--agents-d N] [--load-write-batch on|off] [--etcd-seconds S] [--etcd-clients 1,16,64]\n"
          "             [--etcd-rate R] [--perf DIR] [--keep DIR] [--reorgd P] [--agent P] [--load P] [--ddsperf P]\n"
          "             [--etcd-peer P] [--dds-extra XML]\n"
          "  floor  ddsperf ping/pong round trip\n"
          "  a      3 replicas; kill -9 the patroller with the most goals -> the survivors hold them (N trials)\n"
          "  b      3 replicas, fresh per trial; kill -9 the Raft leader -> every agent holds new-term assignments\n"
          "  l      3 replicas; cycle inputs paced at each --latency-rates: written -> ack latency\n"
          "  c      --replicas-c x --kinds-c, full window: acked events/s, latency under that load, CPU per event\n"
          "  etcd   test/bench/etcd_peer.sh --json (three etcd members): puts/s and latency, the peer\n"
          "  d      3 replicas, --agents-d agents: VmRSS/VmHWM\n"
          "--dds-extra XML: a Cyclone config fragment appended to CYCLONEDDS_URI for every child, e.g.\n"
          "  '<Internal><WriteBatch>true</WriteBatch></Internal>' (an experiment: the numbers are no longer the defaults')\n"
          "--perf DIR: perf record --call-graph dwarf (250 Hz) each process of the (l) runs and the (c) 3-replica cycle run\n"
          "  (DIR/<run>-<process>.data; perf costs CPU: the numbers of such a run are not the ones to report)");
      std::exit(0);
    }
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (a == "--only") {
      o.only.clear();
      std::istringstream in{v};
      for (std::string part; std::getline(in, part, ',');) o.only.insert(part);
      for (const auto& p : o.only) {
        if (p != "floor" && p != "a" && p != "b" && p != "l" && p != "c" && p != "etcd" && p != "d") return false;
      }
    } else if (a == "--trials") {
      o.trials = std::stoi(v);
    } else if (a == "--lease-ms") {
      o.lease_ms = std::stoll(v);
    } else if (a == "--election-timeout-ms") {
      o.election_timeout_ms = static_cast<unsigned>(std::stoul(v));
    } else if (a == "--heartbeat-ms") {
      o.heartbeat_ms = static_cast<unsigned>(std::stoul(v));
    } else if (a == "--seconds") {
      o.seconds = std::stod(v);
    } else if (a == "--window") {
      o.window = std::stoll(v);
    } else if (a == "--window-applied") {
      o.window_applied = std::stoll(v);
    } else if (a == "--replicas-c") {
      o.replicas_c = list_of<int>(v, [](const std::string& x) { return std::stoi(x); });
    } else if (a == "--kinds-c") {
      o.kinds_c = list_of<std::string>(v, [](const std::string& x) { return x; });
    } else if (a == "--latency-rates") {
      o.latency_rates = list_of<double>(v, [](const std::string& x) { return std::stod(x); });
    } else if (a == "--latency-seconds") {
      o.latency_seconds = std::stod(v);
    } else if (a == "--agents-d") {
      o.agents_d = std::stoi(v);
    } else if (a == "--load-write-batch") {
      if (v != "on" && v != "off") return false;
      o.load_write_batch = v;
    } else if (a == "--etcd-seconds") {
      o.etcd_seconds = std::stod(v);
    } else if (a == "--etcd-clients") {
      o.etcd_clients = v;
    } else if (a == "--etcd-rate") {
      o.etcd_rate = std::stod(v);
    } else if (a == "--dds-extra") {
      o.dds_extra = v;
    } else if (a == "--perf") {
      o.perf = v;
    } else if (a == "--keep") {
      o.keep = v;
    } else if (a == "--reorgd") {
      o.reorgd = v;
    } else if (a == "--agent") {
      o.agent = v;
    } else if (a == "--load") {
      o.load = v;
    } else if (a == "--ddsperf") {
      o.ddsperf = v;
    } else if (a == "--etcd-peer") {
      o.etcd_peer = v;
    } else {
      return false;
    }
  }
  return o.trials >= 1 && o.election_timeout_ms >= 2 * o.heartbeat_ms && o.heartbeat_ms > 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  try {
    if (!parse(argc, argv, o)) {
      std::fputs("reorgd_bench: bad flags (see --help)\n", stderr);
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "reorgd_bench: bad flag value: %s\n", e.what());
    return 2;
  }
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  cadre::testing::use_loopback_config();
  if (!o.keep.empty()) ::mkdir(o.keep.c_str(), 0755);
  if (FILE* h = ::popen(("'" + o.agent + "' --help 2>&1").c_str(), "r")) {
    char buf[512];
    while (std::fgets(buf, sizeof buf, h) != nullptr) o.agent_has_state_dir |= std::strstr(buf, "--state-dir") != nullptr;
    ::pclose(h);
  }
  std::string parts;
  for (const char* p : {"floor", "a", "b", "l", "c", "etcd", "d"}) {
    if (o.only.contains(p)) parts += std::string{parts.empty() ? "" : ","} + p;
  }
  std::printf("reorgd_bench: parts %s; lease %lld ms, election timeout %u ms, heartbeat %u ms, %d trials; "
              "CYCLONEDDS_URI=%s%s%s; loadavg at start: %s\n",
              parts.c_str(), static_cast<long long>(o.lease_ms), o.election_timeout_ms, o.heartbeat_ms, o.trials,
              std::getenv("CYCLONEDDS_URI"), o.dds_extra.empty() ? "" : ",", o.dds_extra.c_str(), uptime_line().c_str());
  std::fflush(stdout);
  std::vector<std::string> report;
  bool ok = true;
  // Each part's load average at its start goes into the report, before its lines.
  auto part = [&](const std::string& name, const std::function<bool()>& run) {
    if (!o.only.contains(name) || g_stop.load()) return;
    const std::int64_t t0 = now_us();
    report.push_back(fmt::format("[{}] loadavg at its start: {}", name, uptime_line()));
    std::printf("reorgd_bench: part %s (loadavg %s)\n", name.c_str(), uptime_line().c_str());
    std::fflush(stdout);
    ok = run() && ok;
    report.push_back(fmt::format("[{}] took {:.0f} s", name, static_cast<double>(now_us() - t0) / 1e6));
  };
  part("floor", [&] { return bench_floor(o, report); });
  part("a", [&] { return bench_a(o, report); });
  part("b", [&] { return bench_b(o, report); });
  part("l", [&] { return bench_l(o, report); });
  part("c", [&] {
    bool all = true;
    for (const std::string& kind : o.kinds_c) {
      for (int n : o.replicas_c) {
        if (!g_stop.load()) all = bench_c(o, n, kind, report) && all;
      }
    }
    return all;
  });
  part("etcd", [&] { return bench_etcd(o, report); });
  part("d", [&] { return bench_d(o, report); });
  std::printf("\nloadavg at the end: %s\n\n", uptime_line().c_str());
  bool table = false;
  for (const auto& l : report) {
    if (l.rfind("| ", 0) == 0 && !table) {
      header();
      table = true;
    }
    if (l.rfind("| ", 0) != 0) table = false;
    std::puts(l.c_str());
  }
  return ok && !g_stop.load() ? 0 : 1;
}
