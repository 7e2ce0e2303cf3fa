// Helpers of the component tests: a child process that is always reaped, bounded waits on
// waitsets (never a sleep as an assertion), and taking one converted sample.
#pragma once

#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/liveliness.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"

namespace cadre::component {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
inline constexpr auto kTimeout = 5s;  // the bound of every wait; never an expected latency

// fork + exec of the peer helper; SIGKILL + waitpid on destruction.
class ChildProcess {
 public:
  explicit ChildProcess(std::vector<std::string> args) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      ::execv(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      reap();
    }
  }
  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] bool signal(int sig) const { return pid_ > 0 && ::kill(pid_, sig) == 0; }
  void reap() {
    if (pid_ <= 0) return;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

// Every event of one tracker, in order, and a cursor: wait_for() returns the first matching
// event after the cursor (waiting, bounded, for more) and moves the cursor past it, so no event
// that arrived in the same batch is lost.
class LivenessLog {
 public:
  LivenessLog(dds::LivelinessTracker& tracker, dds::Waitset& ws) : tracker_(&tracker), ws_(&ws) {}

  std::optional<dds::LivenessEvent> wait_for(dds::LivenessChange change, const std::string& id) {
    const auto deadline = Clock::now() + kTimeout;
    for (;;) {
      for (auto& e : tracker_->poll()) events_.push_back(std::move(e));
      for (; cursor_ < events_.size(); ++cursor_) {
        if (events_[cursor_].change == change && events_[cursor_].id == id) return events_[cursor_++];
      }
      const auto now = Clock::now();
      if (now >= deadline) return std::nullopt;
      auto fired = ws_->wait(std::chrono::duration_cast<dds::Duration>(deadline - now));
      if (!fired) {
        ADD_FAILURE() << fired.error().message;
        return std::nullopt;
      }
    }
  }
  // Skips what has been seen so far.
  void skip() {
    for (auto& e : tracker_->poll()) events_.push_back(std::move(e));
    cursor_ = events_.size();
  }
  [[nodiscard]] std::string history() const {
    std::string out;
    for (const auto& e : events_) {
      out += std::string{dds::to_string(e.change)} + " '" + e.id + "' " + std::to_string(e.publication) + "\n";
    }
    return out;
  }

 private:
  dds::LivelinessTracker* tracker_;
  dds::Waitset* ws_;
  std::vector<dds::LivenessEvent> events_;
  std::size_t cursor_ = 0;
};

// Waits (bounded) until pred() holds, re-checking whenever the waitset fires (or every 10 ms
// when nothing is attached that could fire).
inline bool wait_until(dds::Waitset& ws, const std::function<bool()>& pred) {
  const auto deadline = Clock::now() + kTimeout;
  while (!pred()) {
    if (Clock::now() >= deadline) return false;
    auto fired = ws.wait(10ms);
    if (!fired) {
      ADD_FAILURE() << fired.error().message;
      return false;
    }
  }
  return true;
}

// Takes samples until `accept` returns a value for a valid one (bounded); the loan is returned
// before this returns, so only converted values leave.
template <typename T, typename Fn>
auto take_first(dds::Reader<T>& reader, dds::Waitset& ws, dds::ReadCondition& rc, Fn accept)
    -> decltype(accept(std::declval<const dds::SampleRef<T>&>())) {
  const auto deadline = Clock::now() + kTimeout;
  for (;;) {
    auto loan = reader.take_from(rc.handle());
    if (!loan) {
      ADD_FAILURE() << loan.error().message;
      return std::nullopt;
    }
    for (const dds::SampleRef<T>& s : *loan) {
      if (auto v = accept(s)) return v;
    }
    const auto now = Clock::now();
    if (now >= deadline) return std::nullopt;
    auto fired = ws.wait(std::chrono::duration_cast<dds::Duration>(deadline - now));
    if (!fired) {
      ADD_FAILURE() << fired.error().message;
      return std::nullopt;
    }
  }
}

inline dds::ParticipantOptions named(std::string name) {
  dds::ParticipantOptions o;
  o.name = std::move(name);
  return o;
}

inline double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace cadre::component
