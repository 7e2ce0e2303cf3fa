// reorgd_bench: benchmarks of the replicated reorganization service as processes on one
// loopback domain (test/bench/README.md says how to run it; the numbers are in
// services/reorg/README.md, "Service benchmarks (issue 3)"). Not a ctest test, not Google
// Benchmark: it spawns cadre-reorgd, cadre-test-agent, reorgd_load and ddsperf, SIGKILLs some of
// them and times what the survivors print. Every line a child prints is timestamped when the
// harness reads it (poll() on every pipe; the children flush each line).
//
//   (a) agent-loss    IED org, laptop + 3 patrollers, 5 PatrolArea goals; SIGKILL the patroller
//                     with the most goals -> until the survivors hold all its goals again
//                     (breakdown: kill -> reorgd logs "agent 'X' liveliness lost" -> assigned).
//                     A replacement patroller (new id) joins before the next trial.
//   (b) primary-loss  3 replicas r1/r2/r3 (strength 30/20/10, own journals) + the same team,
//                     fresh processes per trial; SIGKILL the primary -> until every agent has
//                     printed the new epoch and the goals are held again (breakdown: kill ->
//                     "replica 'r1' liveliness lost" -> "primary now" -> epochs -> held).
//   (c) throughput    reorgd_load --mode rate against 1 and against 3 replicas: acked events/s,
//                     for cycle (patrol events and the achieved reports of the goals they make),
//                     applied patrol events (each makes a goal) and rejected ones. The load
//                     generator packs its writes (Cyclone WriteBatch, flushed every loop
//                     iteration) unless --load-write-batch off; the replicas' config is unchanged.
//   (d) memory        VmRSS/VmHWM of cadre-reorgd with 100 agents announced (reorgd_load --mode spread).
//   floor             ddsperf ping/pong round trip on the same config.
//
// Usage: reorgd_bench [--only a,b,c,d,floor] [--trials N] [--lease-ms L] [--grace-ms G]
//                     [--seconds S] [--window W] [--window-applied W] [--agents-d N]
//                     [--load-write-batch on|off] [--keep DIR]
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
  [[nodiscard]] const std::map<std::uint64_t, std::string>& held() const { return held_; }
  [[nodiscard]] std::set<std::uint64_t> held_of(const std::string& cls) const {
    std::set<std::uint64_t> s;
    for (const auto& [g, c] : held_) {
      if (c == cls) s.insert(g);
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
    if (verb == "assigned") {
      std::uint64_t goal = 0;
      std::string role, cls;
      in >> goal >> role >> cls;
      held_[goal] = cls;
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
  std::map<std::uint64_t, std::string> held_;
  std::uint64_t highest_epoch_ = 0;
  std::uint64_t acked_ = 0;
};

struct Options {
  std::set<std::string> only{"floor", "a", "b", "c", "d"};
  int trials = 20;
  std::int64_t lease_ms = 500;
  std::int64_t grace_ms = 500;
  double seconds = 8.0;
  std::int64_t window = 1000;         // (c) rejected events in flight
  std::int64_t window_applied = 1000;  // (c) applied events in flight
  int agents_d = 100;
  std::string load_write_batch = "on";  // (c) reorgd_load --write-batch: the sender packs its events
  std::string keep;  // keep the children's logs here
  std::string reorgd = CADRE_REORGD;
  std::string agent = CADRE_TEST_AGENT;
  std::string load = CADRE_REORGD_LOAD;
  std::string ddsperf = "/usr/bin/ddsperf";
  std::string org = std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml";
};

const std::string kLaptopCaps = "Communication=1,UserInterface=1,AreaDivisionAlgorithm=1,HumanIdentificationDisplay=1";
const std::string kPatrollerCaps = "Communication=1,Movement=1,SuspiciousObjectDetection=1";
constexpr std::int64_t kWaitUs = 20'000'000;  // any single wait

// A group of children on one domain, in one scratch directory.
class Scene {
 public:
  Scene(const Options& o, const std::string& label) : o_(o) {
    domain_ = cadre::testing::unique_domain_id();  // sets CYCLONEDDS_URI to the loopback config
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
  Child& spawn_reorgd(const std::string& id, int strength) {
    return spawn("reorgd-" + id,
                 {o_.reorgd, "--org", o_.org, "--replica-id", id, "--strength", std::to_string(strength), "--journal",
                  dir_ + "/" + id + ".db", "--domain", std::to_string(domain_), "--lease-ms",
                  std::to_string(o_.lease_ms), "--grace-ms", std::to_string(o_.grace_ms)});
  }
  Child& spawn_agent(const std::string& id, const std::string& types, const std::string& caps) {
    return spawn(id, {o_.agent, "--id", id, "--types", types, "--possesses", caps, "--domain", std::to_string(domain_),
                      "--lease-ms", std::to_string(o_.lease_ms), "--resend-ms", "500"});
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

// --- (a) agent loss ----------------------------------------------------------------------------------

bool bench_a(const Options& o, std::vector<std::string>& report) {
  Scene sc{o, "a"};
  Child& reorgd = sc.spawn_reorgd("r1", 10);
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
    auto lost = reorgd.find(1, "agent '" + killed->name() + "' liveliness lost", t0);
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
    std::printf("(a) trial %2d: killed %s (%zu goals): detected %.1f ms, all held %.1f ms after the kill\n", trial,
                killed->name().c_str(), orphans.size(), lost ? ms(lost->t_us - t0) : -1.0, ms(*done - t0));
    std::fflush(stdout);
    // A replacement joins (a new id: sequence numbers restart with the process).
    t.patrollers = survivors;
    t.patrollers.push_back(&sc.spawn_agent(fmt::format("patroller-{}", next_id++), "Patroller", kPatrollerCaps));
    sc.idle(1'500'000);
  }
  report.push_back(row("(a) kill -> survivors hold all its goals", summarize(total)));
  report.push_back(row("(a) kill -> first orphan assigned", summarize(first)));
  report.push_back(row("(a)   kill -> reorgd logs liveliness lost", summarize(detect)));
  report.push_back(row("(a)   lost logged -> all held (reassignment)", summarize(reassign)));
  report.push_back(row("(a) kill -> observer has all orphans reassigned", summarize(seen)));
  report.push_back(row("(a)   lost logged -> observer has them", summarize(detect_to_seen)));
  return true;
}

// --- (b) primary loss ----------------------------------------------------------------------------------

bool bench_b(const Options& o, std::vector<std::string>& report) {
  std::vector<double> total, epochs, detect, takeover, after_takeover, seen, takeover_to_seen;
  int moved_total = 0;
  for (int trial = 1; trial <= o.trials && !g_stop.load(); ++trial) {
    Scene sc{o, fmt::format("b{}", trial)};
    std::map<std::string, Child*> replicas;
    replicas["r1"] = &sc.spawn_reorgd("r1", 30);
    replicas["r2"] = &sc.spawn_reorgd("r2", 20);
    replicas["r3"] = &sc.spawn_reorgd("r3", 10);
    Child& observer = spawn_observer(sc, o);
    Team t;
    t.laptop = &sc.spawn_agent("laptop", "Laptop", kLaptopCaps);
    for (int i = 1; i <= 3; ++i) t.patrollers.push_back(&sc.spawn_agent(fmt::format("patroller-{}", i), "Patroller", kPatrollerCaps));
    if (!make_goals(sc, t)) {
      report.push_back(fmt::format("(b) trial {}: the five areas were not assigned (logs: {})", trial, sc.dir()));
      return false;
    }
    std::vector<Child*> agents = t.patrollers;
    agents.push_back(t.laptop);
    // Let the backups report their log index (acks already waited for them).
    sc.idle(300'000);
    // The primary: the replica whose last election line is "primary now".
    Child* primary = nullptr;
    for (auto& [id, r] : replicas) {
      std::int64_t up = -1, down = -1;
      for (const Line& l : r->err()) {
        if (l.text.find("primary now, epoch") != std::string::npos) up = l.t_us;
        if (l.text.find("steps down") != std::string::npos) down = l.t_us;
      }
      if (up >= 0 && up > down) primary = r;
    }
    if (primary == nullptr) {
      report.push_back(fmt::format("(b) trial {}: no primary found (logs: {})", trial, sc.dir()));
      return false;
    }
    const std::string primary_id = primary->name().substr(std::string{"reorgd-"}.size());
    std::uint64_t e0 = 0;
    for (Child* a : agents) e0 = std::max(e0, a->highest_epoch());
    std::map<std::string, std::map<std::uint64_t, std::string>> before;
    for (Child* a : agents) before[a->name()] = a->held();

    const std::int64_t t0 = now_us();
    primary->kill_now();
    auto done = sc.wait_for([&] {
      for (Child* a : agents) {
        if (a->highest_epoch() <= e0) return false;
      }
      return the_one(t.laptop->held_of("InteractWithUser")) == t.interact &&
             the_one(t.laptop->held_of("DivideArea")) == t.divide && covered_once(t.areas, t.patrollers);
    });
    if (!done) {
      report.push_back(fmt::format("(b) trial {}: the agents did not follow a new primary (logs: {})", trial, sc.dir()));
      return false;
    }
    sc.idle(500'000);  // the observer's lines (it may be later than the agents)
    std::set<std::uint64_t> all_goals = t.areas;
    all_goals.insert(t.interact);
    all_goals.insert(t.divide);
    auto obs = observed_all(observer, all_goals, t0, [&](const Observed& x) { return x.epoch > e0; });
    std::int64_t t_epochs = 0;
    for (Child* a : agents) {
      if (auto l = a->find(0, "epoch ", t0)) t_epochs = std::max(t_epochs, l->t_us);
    }
    std::optional<std::int64_t> t_lost, t_took;
    std::string new_primary;
    for (auto& [id, r] : replicas) {
      if (r == primary) continue;
      if (auto l = r->find(1, "replica '" + primary_id + "' liveliness lost", t0)) {
        t_lost = t_lost ? std::min(*t_lost, l->t_us) : l->t_us;
      }
      if (auto l = r->find(1, "primary now, epoch", t0)) {
        if (!t_took || l->t_us < *t_took) {
          t_took = l->t_us;
          new_primary = id;
        }
      }
    }
    int moved = 0;
    for (Child* a : agents) {
      for (const auto& [g, c] : before[a->name()]) moved += a->held().contains(g) ? 0 : 1;
    }
    moved_total += moved;
    total.push_back(ms(*done - t0));
    if (t_epochs > 0) epochs.push_back(ms(t_epochs - t0));
    if (t_lost) detect.push_back(ms(*t_lost - t0));
    if (t_took) takeover.push_back(ms(*t_took - t0));
    if (t_took) after_takeover.push_back(ms(*done - *t_took));
    if (obs) seen.push_back(ms(*obs - t0));
    if (obs && t_took) takeover_to_seen.push_back(ms(*obs - *t_took));
    std::printf("(b) trial %2d: killed %s (epoch %llu): lost seen %.1f, %s primary %.1f, all held %.1f ms; %d goals moved\n",
                trial, primary_id.c_str(), static_cast<unsigned long long>(e0), t_lost ? ms(*t_lost - t0) : -1.0,
                new_primary.c_str(), t_took ? ms(*t_took - t0) : -1.0, ms(*done - t0), moved);
    std::fflush(stdout);
  }
  report.push_back(row("(b) kill primary -> all agents new epoch + held", summarize(total)));
  report.push_back(row("(b) kill primary -> last agent prints new epoch", summarize(epochs)));
  report.push_back(row("(b)   kill -> a backup logs liveliness lost", summarize(detect)));
  report.push_back(row("(b)   kill -> a backup logs 'primary now'", summarize(takeover)));
  report.push_back(row("(b)   'primary now' -> all held", summarize(after_takeover)));
  report.push_back(row("(b) kill -> observer has every goal in the new epoch", summarize(seen)));
  report.push_back(row("(b)   'primary now' -> observer has them", summarize(takeover_to_seen)));
  report.push_back(fmt::format("(b) goals held by another agent after the take-over, all trials: {}", moved_total));
  return true;
}

// --- (c) throughput ------------------------------------------------------------------------------------

bool bench_c(const Options& o, int replicas, const std::string& kind, std::vector<std::string>& report) {
  Scene sc{o, fmt::format("c{}-{}", replicas, kind)};
  const std::int64_t window = kind == "applied" ? o.window_applied : o.window;
  std::vector<Child*> rs;
  const char* ids[] = {"r1", "r2", "r3"};
  const int strengths[] = {30, 20, 10};
  for (int i = 0; i < replicas; ++i) rs.push_back(&sc.spawn_reorgd(ids[i], strengths[i]));
  if (!sc.wait_for([&] { return rs[0]->find(1, "primary now").has_value(); })) {
    report.push_back(fmt::format("(c) {} replicas: no primary (logs: {})", replicas, sc.dir()));
    return false;
  }
  Child& load = sc.spawn("reorgd_load", {o.load, "--domain", std::to_string(sc.domain()), "--patrollers", "3", "--mode",
                                         "rate", "--kind", kind, "--window", std::to_string(window), "--seconds",
                                         fmt::format("{}", o.seconds), "--warmup-s", "1", "--lease-ms",
                                         std::to_string(o.lease_ms), "--write-batch", o.load_write_batch});
  auto done = sc.wait_for([&] {
    load.reap_if_exited();
    return load.find(0, "result ").has_value() || !load.alive();
  }, static_cast<std::int64_t>((o.seconds + 60) * 1e6));
  auto result = load.find(0, "result ");
  if (!done || !result) {
    report.push_back(fmt::format("(c) {} replicas: no result (logs: {})", replicas, sc.dir()));
    return false;
  }
  std::vector<double> per_second;
  for (const Line& l : load.out()) {
    if (l.text.rfind("second ", 0) == 0) {
      const auto k = l.text.find(" acked ");
      if (k != std::string::npos) per_second.push_back(std::strtod(l.text.c_str() + k + 7, nullptr));
    }
  }
  const Summary s = summarize(per_second);
  std::vector<std::string> rss;
  for (Child* r : rs) {
    const auto [now, hwm] = rss_mb(r->pid());
    rss.push_back(fmt::format("{} VmRSS {:.1f} MB VmHWM {:.1f} MB", r->name(), now, hwm));
  }
  std::string rss_text;
  for (const auto& x : rss) rss_text += (rss_text.empty() ? "" : "; ") + x;
  report.push_back(fmt::format("(c) {} replica(s), {} events, window {}, sender write-batch {}: {}; per-second acked min {:.0f} p50 {:.0f} max {:.0f}; after it: {}",
                               replicas, kind, window, o.load_write_batch, result->text, s.min, s.p50, s.max, rss_text));
  return true;
}

// --- (d) memory ----------------------------------------------------------------------------------------

bool bench_d(const Options& o, std::vector<std::string>& report) {
  Scene sc{o, "d"};
  Child& reorgd = sc.spawn_reorgd("r1", 10);
  if (!sc.wait_for([&] { return reorgd.find(1, "primary now").has_value(); })) {
    report.push_back("(d): no primary (logs: " + sc.dir() + ")");
    return false;
  }
  sc.idle(1'000'000);
  const auto [idle_rss, idle_hwm] = rss_mb(reorgd.pid());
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
  const auto [rss, hwm] = rss_mb(reorgd.pid());
  const auto [lrss, lhwm] = rss_mb(load.pid());
  report.push_back(fmt::format(
      "(d) cadre-reorgd, 1 replica, {} agents announced ({}) + 3 s of heartbeats: VmRSS {:.1f} MB, VmHWM {:.1f} MB "
      "(idle before the agents: VmRSS {:.1f} MB, VmHWM {:.1f} MB); reorgd_load itself VmRSS {:.1f} MB",
      o.agents_d, line->text, rss, hwm, idle_rss, idle_hwm, lrss));
  load.close_stdin();
  load.stop();
  reorgd.stop();
  return true;
}

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::puts("reorgd_bench [--only a,b,c,d,floor] [--trials N] [--lease-ms L] [--grace-ms G] [--seconds S]\n"
                "             [--window W] [--window-applied W] [--agents-d N] [--load-write-batch on|off] [--keep DIR] [--reorgd P] [--agent P] [--load P] [--ddsperf P]");
      std::exit(0);
    }
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    if (a == "--only") {
      o.only.clear();
      std::istringstream in{v};
      for (std::string part; std::getline(in, part, ',');) o.only.insert(part);
    } else if (a == "--trials") {
      o.trials = std::stoi(v);
    } else if (a == "--lease-ms") {
      o.lease_ms = std::stoll(v);
    } else if (a == "--grace-ms") {
      o.grace_ms = std::stoll(v);
    } else if (a == "--seconds") {
      o.seconds = std::stod(v);
    } else if (a == "--window") {
      o.window = std::stoll(v);
    } else if (a == "--window-applied") {
      o.window_applied = std::stoll(v);
    } else if (a == "--agents-d") {
      o.agents_d = std::stoi(v);
    } else if (a == "--load-write-batch") {
      if (v != "on" && v != "off") return false;
      o.load_write_batch = v;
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
    } else {
      return false;
    }
  }
  return o.trials >= 1;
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
  std::printf("reorgd_bench: lease %lld ms, grace %lld ms, %d trials; CYCLONEDDS_URI=%s; loadavg at start: %s\n",
              static_cast<long long>(o.lease_ms), static_cast<long long>(o.grace_ms), o.trials,
              std::getenv("CYCLONEDDS_URI"), uptime_line().c_str());
  std::fflush(stdout);
  std::vector<std::string> report;
  bool ok = true;
  if (o.only.contains("floor")) ok = bench_floor(o, report) && ok;
  if (o.only.contains("a")) ok = bench_a(o, report) && ok;
  if (o.only.contains("b")) ok = bench_b(o, report) && ok;
  if (o.only.contains("c")) {
    for (const char* kind : {"cycle", "applied", "rejected"}) {
      ok = bench_c(o, 1, kind, report) && ok;
      ok = bench_c(o, 3, kind, report) && ok;
    }
  }
  if (o.only.contains("d")) ok = bench_d(o, report) && ok;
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
