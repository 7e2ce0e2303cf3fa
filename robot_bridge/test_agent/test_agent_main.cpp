// cadre-test-agent: a scriptable stand-in robot (cadre/test_agent/test_agent.hpp): announces an
// agent, prints its assignment changes on stdout, raises the events it reads on stdin.
// Exit codes: 0 stopped by SIGTERM/SIGINT, 1 DDS failure, 2 bad flags, a state dir that cannot be
// created or written, or an outbox state that is malformed or in use by another process.
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cadre/bridge/outbox.hpp"
#include "cadre/test_agent/test_agent.hpp"

namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::int64_t now_ms() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(steady_clock::now().time_since_epoch()).count();
}

void print_line(const std::string& line) {
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}
}  // namespace

int main(int argc, char** argv) {
  cadre::test_agent::Config config;
  config.state_dir = cadre::bridge::kDefaultStateDir;
  std::string possesses, pose = "0,0";
  CLI::App app{"cadre-test-agent: a stand-in robot for system tests. Announces an agent on cadre/agents,\n"
               "prints 'assigned GOALID ROLE CLASS' / 'withdrawn GOALID' (and 'epoch N', 'acked N',\n"
               "'rejected SEQ REASON') on stdout, and reads 'event CLASS GOALID key=value ...',\n"
               "'achieved GOALID', 'failed GOALID', 'pose X Y [THETA]' lines from stdin."};
  app.add_option("--id", config.agent_id, "agent id")->required();
  app.add_option("--types", config.types, "agent types (comma-separated)")->required()->delimiter(',');
  app.add_option("--possesses", possesses, "capabilities: cap=value,... with values in [0, 1]");
  app.add_option("--pose", pose, "the pose it announces, X,Y[,THETA] (metres, radians; stdin 'pose X Y' moves it)")
      ->capture_default_str();
  app.add_option("--lease-ms", config.lease_ms, "liveliness lease (asserted every lease/5 from the main loop)")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--resend-ms", config.resend_ms, "resend an unacknowledged event after this long")
      ->capture_default_str()->check(CLI::Range(std::int64_t{10}, std::int64_t{3600000}));
  app.add_option("--domain", config.domain_id, "DDS domain id (the Cyclone config comes from CYCLONEDDS_URI)")
      ->capture_default_str()->check(CLI::Range(0u, 232u));
  app.add_option("--state-dir", config.state_dir,
                 "folder of its outbox state (<id>.outbox.json: incarnation, sequence numbers, unacknowledged\n"
                 "events); created if missing. Tests: pass a folder of their own")
      ->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    fmt::print(stderr, "cadre-test-agent: {} (see --help)\n", e.what());
    return 2;
  }
  auto caps = cadre::test_agent::parse_possesses(possesses);
  if (!caps) {
    fmt::print(stderr, "cadre-test-agent: {}\n", caps.error().message);
    return 2;
  }
  config.possesses = std::move(*caps);
  auto at = cadre::test_agent::parse_pose(pose);
  if (!at) {
    fmt::print(stderr, "cadre-test-agent: {} (--pose)\n", at.error().message);
    return 2;
  }
  config.x = (*at)[0];
  config.y = (*at)[1];
  config.theta = (*at)[2];
  if (auto ok = cadre::bridge::prepare_state_dir(config.state_dir); !ok) {
    fmt::print(stderr, "cadre-test-agent: {} (--state-dir)\n", ok.error().message);
    return 2;
  }

  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  auto agent = cadre::test_agent::TestAgent::create(config, print_line);
  if (!agent) {
    fmt::print(stderr, "cadre-test-agent: {}\n", agent.error().message);
    const auto code = agent.error().code;  // kConflict: the state file is another process's
    return code == cadre::ErrorCode::kInvalidInput || code == cadre::ErrorCode::kConflict ? 2 : 1;
  }
  // The loop looks at the readers every 20 ms (cadre-bridge's default tick), or every lease/5 if
  // that is shorter: an assignment is followed within 20 ms, and liveliness is asserted in time.
  const int period = static_cast<int>(std::clamp<std::int64_t>(config.lease_ms / 5, 1, 20));
  bool stdin_open = true;
  std::string buffer;
  while (!g_stop.load()) {
    pollfd fd{STDIN_FILENO, POLLIN, 0};
    const int n = ::poll(&fd, stdin_open ? 1 : 0, period);
    if (n > 0 && (fd.revents & (POLLIN | POLLHUP)) != 0) {
      char chunk[4096];
      const ssize_t got = ::read(STDIN_FILENO, chunk, sizeof chunk);
      if (got <= 0) {
        if (got == 0 || errno != EINTR) stdin_open = false;  // EOF: keep running, just stop reading
      } else {
        buffer.append(chunk, static_cast<std::size_t>(got));
        for (auto nl = buffer.find('\n'); nl != std::string::npos; nl = buffer.find('\n')) {
          const std::string line = buffer.substr(0, nl);
          buffer.erase(0, nl + 1);
          if (auto ok = (*agent)->handle_line(line, now_ms()); !ok) {
            fmt::print(stderr, "cadre-test-agent: '{}': {}\n", line, ok.error().message);
          }
        }
      }
    }
    if (auto ok = (*agent)->poll(now_ms()); !ok) {
      fmt::print(stderr, "cadre-test-agent: {}\n", ok.error().message);
      return 1;
    }
  }
  return 0;
}
