// System-tier support: child processes with piped stdin/stdout (Child), and a fixture that
// gives each test a temporary directory and its own DDS domain on the loopback config
// (ReorgdSystemTest: spawn_reorgd for one replica, spawn_replica for one of three, spawn_agent,
// wait_for). Waits are bounded and poll the children's stdout; nothing asserts on timing.
// cadre-system-watch's lines (system_watch.cpp has the format; three_replicas.hpp starts it) are
// parsed by statuses() / acks_seen(); leader_of(), agree() and settled() read the Raft cluster
// from them, terms_go_forward() and acks_never_go_back() check it.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include <fmt/format.h>

#include "cadre/testing/dds_domain.hpp"

extern char** environ;

namespace cadre::system_test {

using namespace std::chrono_literals;

constexpr auto kWait = 15s;

// One child process: stdin and stdout are pipes, stderr goes to a file.
class Child {
 public:
  Child(std::string name, std::vector<std::string> argv, const std::string& dir) : name_(std::move(name)) {
    stderr_path_ = dir + "/" + name_ + ".stderr";
    int in[2];
    int out[2];
    if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in[0], STDIN_FILENO);
    posix_spawn_file_actions_adddup2(&fa, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, stderr_path_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
    ::close(in[0]);
    ::close(out[1]);
    stdin_ = in[1];
    stdout_ = out[0];
    ::fcntl(stdout_, F_SETFL, ::fcntl(stdout_, F_GETFL) | O_NONBLOCK);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGCONT);
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (stdin_ >= 0) ::close(stdin_);
    if (stdout_ >= 0) ::close(stdout_);
  }

  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] const std::vector<std::string>& lines() const { return lines_; }

  void send(const std::string& line) {
    const std::string l = line + "\n";
    ASSERT_EQ(::write(stdin_, l.data(), l.size()), static_cast<ssize_t>(l.size())) << name_;
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  void forget() { reaped_ = true; }  // the caller reaped it

  void pump() {
    char buf[4096];
    while (true) {
      const ssize_t n = ::read(stdout_, buf, sizeof buf);
      if (n <= 0) break;
      partial_.append(buf, static_cast<std::size_t>(n));
    }
    for (auto nl = partial_.find('\n'); nl != std::string::npos; nl = partial_.find('\n')) {
      lines_.push_back(partial_.substr(0, nl));
      partial_.erase(0, nl + 1);
    }
  }

  // Waits (bounded) for the child to exit; its exit status, or -1 when it had to be killed.
  int stop(int sig, std::chrono::milliseconds bound = 5s) {
    if (pid_ <= 0 || reaped_) return -1;
    ::kill(pid_, SIGCONT);
    ::kill(pid_, sig);
    const auto until = std::chrono::steady_clock::now() + bound;
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        pump();
        return status;
      }
      std::this_thread::sleep_for(20ms);
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    reaped_ = true;
    return -1;
  }

  // What this agent holds now: goal id -> goal class, replayed from its stdout.
  [[nodiscard]] std::map<std::uint64_t, std::string> held() const {
    std::map<std::uint64_t, std::string> h;
    for (const auto& l : lines_) {
      std::istringstream in{l};
      std::string verb;
      std::uint64_t goal = 0;
      in >> verb >> goal;
      if (verb == "assigned") {
        std::string role, cls;
        in >> role >> cls;
        h[goal] = cls;
      } else if (verb == "withdrawn") {
        h.erase(goal);
      }
    }
    return h;
  }
  [[nodiscard]] std::set<std::uint64_t> held_of(const std::string& cls) const {
    std::set<std::uint64_t> s;
    for (const auto& [g, c] : held()) {
      if (c == cls) s.insert(g);
    }
    return s;
  }
  [[nodiscard]] std::uint64_t highest_epoch() const {
    std::uint64_t e = 0;
    for (const auto& l : lines_) {
      if (l.rfind("epoch ", 0) == 0) e = std::max<std::uint64_t>(e, std::stoull(l.substr(6)));
    }
    return e;
  }
  // The highest `acked N` this agent printed (0: none).
  [[nodiscard]] std::uint64_t highest_acked() const {
    std::uint64_t a = 0;
    for (const auto& l : lines_) {
      if (l.rfind("acked ", 0) == 0) a = std::max<std::uint64_t>(a, std::stoull(l.substr(6)));
    }
    return a;
  }
  [[nodiscard]] bool printed(const std::string& line) const {
    for (const auto& l : lines_) {
      if (l == line) return true;
    }
    return false;
  }
  [[nodiscard]] std::string stderr_text() const {
    std::ifstream f{stderr_path_};
    return std::string{std::istreambuf_iterator<char>{f}, {}};
  }
  [[nodiscard]] std::string dump() const {
    std::string s = "---- " + name_ + " stdout:\n";
    for (const auto& l : lines_) s += l + "\n";
    s += "---- " + name_ + " stderr:\n";
    std::ifstream f{stderr_path_};
    s += std::string{std::istreambuf_iterator<char>{f}, {}};
    return s;
  }

 private:
  std::string name_;
  std::string stderr_path_;
  pid_t pid_ = -1;
  bool reaped_ = false;
  int stdin_ = -1;
  int stdout_ = -1;
  std::string partial_;
  std::vector<std::string> lines_;
};

class ReorgdSystemTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::signal(SIGPIPE, SIG_IGN);
    char tmpl[] = "/tmp/cadre-reorgd-system-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    domain_ = cadre::testing::unique_domain_id();  // also sets CYCLONEDDS_URI to the loopback config
    journal_ = dir_ + "/reorgd.db";
  }
  void TearDown() override {
    // CADRE_TEST_DUMP=1 shows every child's output also when the test passes.
    if (HasFailure() || std::getenv("CADRE_TEST_DUMP") != nullptr) {
      for (const auto& c : children_) {
        if (c) std::cerr << c->dump();
      }
    }
    children_.clear();
    std::string cmd = "rm -rf '" + dir_ + "'";
    if (!HasFailure()) (void)std::system(cmd.c_str());
  }

  Child& spawn(const std::string& name, std::vector<std::string> argv) {
    children_.push_back(std::make_unique<Child>(name, std::move(argv), dir_));
    return *children_.back();
  }
  // Where the test agents keep their outbox state (cadre-test-agent --state-dir).
  [[nodiscard]] std::string state_dir() const { return dir_ + "/state"; }
  // The organization every test uses.
  static std::string org_path() { return std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml"; }

  // cadre-reorgd's flags for one replica: `id` of the cluster `replicas`, journal `journal`.
  std::vector<std::string> reorgd_args(const std::string& id, const std::string& replicas, const std::string& journal,
                                       const std::vector<std::string>& extra = {}) const {
    std::vector<std::string> argv{CADRE_REORGD, "--org", org_path(), "--replica-id", id, "--replicas", replicas,
                                  "--journal", journal, "--domain", std::to_string(domain_)};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return argv;
  }
  // A single replica (a Raft cluster of one) on journal_.
  Child& spawn_reorgd(const std::string& name, const std::vector<std::string>& extra = {}) {
    return spawn(name, reorgd_args("r1", "r1", journal_, extra));
  }
  // One of three replicas r1, r2, r3: its own journal dir_/<id>.db.
  Child& spawn_replica(const std::string& name, const std::string& id, const std::vector<std::string>& extra = {}) {
    return spawn(name, reorgd_args(id, "r1,r2,r3", dir_ + "/" + id + ".db", extra));
  }
  Child& spawn_agent(const std::string& id, const std::string& types, const std::string& possesses) {
    return spawn(id, agent_args(id, types, possesses));
  }
  std::vector<std::string> agent_args(const std::string& id, const std::string& types,
                                      const std::string& possesses) const {
    // Its outbox (incarnation, numbering, unacknowledged events) in the test's own folder.
    return {CADRE_TEST_AGENT, "--id",       id,         "--types",     types, "--possesses", possesses,
            "--domain",       std::to_string(domain_), "--lease-ms", "500", "--resend-ms", "500",
            "--state-dir",    state_dir()};
  }

  // Polls every child's stdout until `done` holds or `bound` passes.
  bool wait_for(const std::function<bool()>& done, std::chrono::milliseconds bound = kWait) {
    const auto until = std::chrono::steady_clock::now() + bound;
    while (true) {
      pump_all();
      if (done()) return true;
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(50ms);
    }
  }
  void pump_all() {
    for (auto& c : children_) c->pump();
  }

  std::string dir_;
  std::string journal_;
  std::uint32_t domain_ = 0;
  std::vector<std::unique_ptr<Child>> children_;
};

inline const std::string kLaptopCaps =
    "Communication=1,UserInterface=1,AreaDivisionAlgorithm=1,HumanIdentificationDisplay=1";
inline const std::string kPatrollerCaps = "Communication=1,Movement=1,SuspiciousObjectDetection=1";

// Every goal of `goals` is held by exactly one of `agents`.
inline bool covered_once(const std::set<std::uint64_t>& goals, const std::vector<Child*>& agents) {
  std::map<std::uint64_t, int> holders;
  for (const Child* a : agents) {
    for (std::uint64_t g : a->held_of("PatrolArea")) ++holders[g];
  }
  for (std::uint64_t g : goals) {
    if (holders[g] != 1) return false;
  }
  return true;
}

// Replays an agent's stdout: it never held assignments of two epochs at once. At every
// `epoch N` line and at the end, every goal it holds has one epoch; no goal is assigned under an
// epoch older than the newest `epoch` line before it.
inline bool one_epoch_at_a_time(const Child& agent, std::string* why) {
  std::map<std::uint64_t, std::uint64_t> held;  // goal -> epoch
  std::uint64_t newest = 0;
  auto consistent = [&](const std::string& where) {
    std::set<std::uint64_t> epochs;
    for (const auto& [g, e] : held) epochs.insert(e);
    if (epochs.size() <= 1) return true;
    *why = "holds goals of " + std::to_string(epochs.size()) + " epochs " + where;
    return false;
  };
  for (const auto& l : agent.lines()) {
    std::istringstream in{l};
    std::string verb;
    in >> verb;
    if (verb == "epoch") {
      if (!consistent("before '" + l + "'")) return false;
      in >> newest;
    } else if (verb == "assigned") {
      std::uint64_t goal = 0, epoch = 0;
      std::string role, cls;
      in >> goal >> role >> cls >> epoch;
      if (epoch < newest) {
        *why = "'" + l + "' after epoch " + std::to_string(newest);
        return false;
      }
      held[goal] = epoch;
    } else if (verb == "withdrawn") {
      std::uint64_t goal = 0;
      in >> goal;
      held.erase(goal);
    }
  }
  return consistent("at the end");
}

inline std::uint64_t the_one(const std::set<std::uint64_t>& s) { return s.size() == 1 ? *s.begin() : 0; }

// --- cadre-system-watch's lines (system_watch.cpp) ---------------------------------------------

// One line: `T kind key=value key=value ...`.
struct WatchLine {
  std::int64_t t = 0;
  std::string kind;
  std::map<std::string, std::string> kv;
  [[nodiscard]] std::string str(const std::string& k) const {
    auto it = kv.find(k);
    return it == kv.end() ? std::string{} : it->second;
  }
  [[nodiscard]] std::uint64_t num(const std::string& k) const {
    auto it = kv.find(k);
    return it == kv.end() ? 0 : std::strtoull(it->second.c_str(), nullptr, 10);
  }
};

inline std::optional<WatchLine> parse_watch_line(const std::string& line) {
  std::istringstream in{line};
  WatchLine l;
  if (!(in >> l.t >> l.kind)) return std::nullopt;
  for (std::string word; in >> word;) {
    const auto eq = word.find('=');
    if (eq != std::string::npos) l.kv[word.substr(0, eq)] = word.substr(eq + 1);
  }
  return l;
}

inline std::vector<WatchLine> watch_lines(const Child& w, const std::string& kind, std::size_t from = 0) {
  std::vector<WatchLine> out;
  const auto& ls = w.lines();
  for (std::size_t i = from; i < ls.size(); ++i) {
    if (auto l = parse_watch_line(ls[i]); l && l->kind == kind) out.push_back(std::move(*l));
  }
  return out;
}

// A replica's status as the watch took it.
struct Status {
  std::int64_t t = 0;
  std::string replica;
  std::uint64_t pub = 0;  // the status writer: a restarted replica has a new one
  std::uint64_t term = 0;
  bool primary = false;
  std::string leader;  // "-": none known
  std::uint64_t applied = 0;
  std::uint64_t commit = 0;
  std::string state;  // digests, "0000000000000000" until the index stood still 250 ms
  std::string senders;
};

inline Status to_status(const WatchLine& l) {
  return Status{l.t, l.str("replica"), l.num("pub"), l.num("term"), l.num("primary") == 1, l.str("leader"),
                l.num("applied"), l.num("commit"), l.str("state"), l.str("senders")};
}

inline std::vector<Status> statuses(const Child& w, std::size_t from = 0) {
  std::vector<Status> out;
  for (const auto& l : watch_lines(w, "status", from)) out.push_back(to_status(l));
  return out;
}

// The newest status of each replica whose writer is still there (a `status-gone` of the same
// writer removes it).
inline std::map<std::string, Status> latest(const Child& w) {
  std::map<std::string, Status> out;
  for (const auto& line : w.lines()) {
    auto l = parse_watch_line(line);
    if (!l) continue;
    if (l->kind == "status") {
      out[l->str("replica")] = to_status(*l);
    } else if (l->kind == "status-gone") {
      auto it = out.find(l->str("replica"));
      if (it != out.end() && it->second.pub == l->num("pub")) out.erase(it);
    }
  }
  return out;
}

// The leader now: among the replicas' newest statuses, one that says it is the leader and
// publishes, of the highest such term; none if there is none (or `among` does not name it).
inline std::optional<Status> leader_of(const Child& w, const std::set<std::string>& among = {}) {
  std::optional<Status> best;
  for (const auto& [id, s] : latest(w)) {
    if (!s.primary || (!among.empty() && !among.contains(id))) continue;
    if (!best || s.term > best->term) best = s;
  }
  return best;
}

// Every replica of `ids` has a newest status of the same term, the same leader (`leader`, when
// not empty), the same commit index and the same applied index (at least `min_index`). (applied
// can stay below commit: a barrier or configuration entry does not reach the state.)
inline bool agree(const Child& w, const std::vector<std::string>& ids, const std::string& leader = {},
                  std::uint64_t min_index = 0) {
  const auto now = latest(w);
  std::optional<Status> first;
  for (const auto& id : ids) {
    auto it = now.find(id);
    if (it == now.end()) return false;
    const Status& s = it->second;
    if (!leader.empty() && s.leader != leader) return false;
    if (s.applied < min_index || s.leader == "-") return false;
    if (!first) {
      first = s;
    } else if (s.term != first->term || s.leader != first->leader || s.applied != first->applied ||
               s.commit != first->commit) {
      return false;
    }
  }
  return first.has_value();
}

// agree() and quiet: every replica of `ids` reports the same nonzero state and sender digests,
// which a replica computes only once its applied index has stood still 250 ms. So each one has
// applied everything the leader has, and nothing is in flight: the moment to stop them all and
// compare their journals.
inline bool settled(const Child& w, const std::vector<std::string>& ids) {
  if (!agree(w, ids)) return false;
  const auto now = latest(w);
  const Status& first = now.at(ids.front());
  if (first.state.empty() || first.state == "0000000000000000") return false;
  for (const auto& id : ids) {
    const Status& s = now.at(id);
    if (s.state != first.state || s.senders != first.senders) return false;
  }
  return true;
}

// An ack as the watch took it (only the owning, i.e. newest-term, writer's reach a reader).
struct AckSeen {
  std::int64_t t = 0;
  std::string source;
  std::uint64_t incarnation = 0;
  std::uint64_t applied = 0;
  std::uint64_t term = 0;
  std::string replica;
};

inline std::vector<AckSeen> acks_seen(const Child& w, std::size_t from = 0) {
  std::vector<AckSeen> out;
  for (const auto& l : watch_lines(w, "ack", from)) {
    out.push_back(AckSeen{l.t, l.str("source"), l.num("inc"), l.num("applied"), l.num("term"), l.str("replica")});
  }
  return out;
}

// Terms never go backwards: each replica process (status writer) reports non-decreasing terms,
// and each leadership that begins (a replica first says it leads a term) is of a higher term
// than every one before it (a stale leader repeating its old term is not a new one). Empty when
// that holds, else why.
inline std::string terms_go_forward(const Child& w) {
  std::map<std::uint64_t, std::uint64_t> by_writer;  // pub -> last term
  std::set<std::pair<std::string, std::uint64_t>> leaderships;
  std::uint64_t led = 0;
  std::string led_by;
  for (const Status& s : statuses(w)) {
    auto [it, fresh] = by_writer.emplace(s.pub, s.term);
    if (!fresh) {
      if (s.term < it->second) {
        return fmt::format("replica {} (writer {}) went from term {} back to {}", s.replica, s.pub, it->second, s.term);
      }
      it->second = s.term;
    }
    if (s.primary && leaderships.emplace(s.replica, s.term).second) {
      if (s.term <= led) {
        return fmt::format("replica {} began to lead term {} after {} led term {}", s.replica, s.term, led_by, led);
      }
      led = s.term;
      led_by = s.replica;
    }
  }
  return {};
}

// An acknowledged watermark is never lost: for each sender incarnation, the highest watermark
// acked in a term is at least the highest acked in every lower term. (Per term, not per sample:
// a leader that applies entries of earlier terms at the start of its own writes an ack for each,
// so within one step its acks can rise from below what an earlier leader acked; the test agents
// ignore such lower acks. A lost input would keep the new term's watermark below for good, since
// a sender resends only what was not acked.) Empty when that holds, else why.
inline std::string acks_never_go_back(const Child& w) {
  std::map<std::pair<std::string, std::uint64_t>, std::map<std::uint64_t, std::uint64_t>> best;  // -> term -> max
  for (const AckSeen& a : acks_seen(w)) {
    auto& m = best[{a.source, a.incarnation}][a.term];
    m = std::max(m, a.applied);
  }
  for (const auto& [sender, terms] : best) {
    std::uint64_t before = 0, before_term = 0;
    for (const auto& [term, applied] : terms) {
      if (applied < before) {
        return fmt::format("{} (incarnation {}): acked {} in term {}, but at most {} in term {}", sender.first,
                           sender.second, before, before_term, applied, term);
      }
      before = applied;
      before_term = term;
    }
  }
  return {};
}

}  // namespace cadre::system_test
