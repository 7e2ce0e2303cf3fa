// System-tier support: child processes with piped stdin/stdout (Child), and a fixture that
// gives each test a temporary directory and its own DDS domain on the loopback config
// (ReorgdSystemTest: spawn_reorgd, spawn_agent, wait_for). Waits are bounded and poll the
// children's stdout; nothing asserts on timing.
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
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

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
  Child& spawn_reorgd(const std::string& name) {
    return spawn(name, {CADRE_REORGD, "--org", std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml",
                        "--replica-id", "r1", "--strength", "10", "--journal", journal_, "--domain",
                        std::to_string(domain_), "--grace-ms", "500"});
  }
  // One of several replicas: its own id, strength (its epoch slot) and journal in dir_.
  Child& spawn_replica(const std::string& name, const std::string& id, int strength) {
    return spawn(name, {CADRE_REORGD, "--org", std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml",
                        "--replica-id", id, "--strength", std::to_string(strength), "--journal",
                        dir_ + "/" + id + ".db", "--domain", std::to_string(domain_), "--grace-ms", "500"});
  }
  Child& spawn_agent(const std::string& id, const std::string& types, const std::string& possesses) {
    return spawn(id, {CADRE_TEST_AGENT, "--id", id, "--types", types, "--possesses", possesses, "--domain",
                      std::to_string(domain_), "--lease-ms", "500", "--resend-ms", "500"});
  }

  // Polls every child's stdout until `done` holds or kWait passes.
  bool wait_for(const std::function<bool()>& done) {
    const auto until = std::chrono::steady_clock::now() + kWait;
    while (true) {
      for (auto& c : children_) c->pump();
      if (done()) return true;
      if (std::chrono::steady_clock::now() > until) return false;
      std::this_thread::sleep_for(50ms);
    }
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

}  // namespace cadre::system_test
