// System tier: cadre-console against cadre-reorgd (IED organization) and cadre-test-agent
// robots on a private loopback domain. The interactive console runs in a pseudo-terminal
// (forkpty: readline, live view) as the team's Laptop agent; an operator types `monitor`, the
// console divides the area and the patrollers patrol; a patroller finds an object, the
// identifier is uncertain, the console shows the request and the operator's `identify o1 ied`
// makes a DefuseIED goal; a patroller killed with SIGKILL shows as agent lost + reorganized.
// Batch mode (--exec) is checked for its views and exit codes. Waits are bounded; nothing
// asserts on timing.
#include <pty.h>
#include <termios.h>

#include "system_support.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;

// The console in a pseudo-terminal: what it prints accumulates in screen().
class PtyConsole {
 public:
  explicit PtyConsole(std::vector<std::string> argv) {
    winsize ws{};
    ws.ws_row = 60;
    ws.ws_col = 120;
    pid_ = ::forkpty(&master_, nullptr, nullptr, &ws);
    if (pid_ == 0) {
      ::setenv("TERM", "xterm", 1);
      std::vector<char*> args;
      for (auto& a : argv) args.push_back(a.data());
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (master_ >= 0) ::fcntl(master_, F_SETFL, ::fcntl(master_, F_GETFL) | O_NONBLOCK);
  }
  PtyConsole(const PtyConsole&) = delete;
  PtyConsole& operator=(const PtyConsole&) = delete;
  ~PtyConsole() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (master_ >= 0) ::close(master_);
  }
  [[nodiscard]] bool started() const { return pid_ > 0 && master_ >= 0; }
  void pump() {
    char buf[8192];
    while (true) {
      const ssize_t n = ::read(master_, buf, sizeof buf);
      if (n <= 0) break;
      screen_.append(buf, static_cast<std::size_t>(n));
    }
  }
  // Types a line as a person would (readline sees the characters, then Enter).
  void type(const std::string& line) {
    const std::string keys = line + "\r";
    ASSERT_EQ(::write(master_, keys.data(), keys.size()), static_cast<ssize_t>(keys.size()));
  }
  [[nodiscard]] bool shows(const std::string& text) const { return screen_.find(text) != std::string::npos; }
  // Whether `text` was written at or after output offset `from` (screen().size() at some point).
  [[nodiscard]] bool shows_after(std::size_t from, const std::string& text) const {
    return screen_.find(text, from) != std::string::npos;
  }
  [[nodiscard]] const std::string& screen() const { return screen_; }
  int wait_exit(std::chrono::milliseconds bound) {
    const auto until = std::chrono::steady_clock::now() + bound;
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
      pump();
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        reaped_ = true;
        return status;
      }
      std::this_thread::sleep_for(20ms);
    }
    return -1;
  }

 private:
  pid_t pid_ = -1;
  int master_ = -1;
  bool reaped_ = false;
  std::string screen_;
};

class ConsoleSystemTest : public ReorgdSystemTest {
 protected:
  void TearDown() override {
    if ((HasFailure() || std::getenv("CADRE_TEST_DUMP") != nullptr) && pty_) {
      std::string s = pty_->screen();
      std::cerr << "---- console pty (last 6000 bytes):\n" << s.substr(s.size() > 6000 ? s.size() - 6000 : 0) << "\n";
    }
    pty_.reset();
    ReorgdSystemTest::TearDown();
  }

  PtyConsole& spawn_pty_console() {
    pty_ = std::make_unique<PtyConsole>(std::vector<std::string>{CADRE_CONSOLE, "--id", "laptop", "--domain",
                                                                 std::to_string(domain_), "--lease-ms", "500",
                                                                 "--resend-ms", "500"});
    return *pty_;
  }

  struct Run {
    int code = -1;
    std::string out;
    std::string err;
  };
  // One batch console: `--exec cmds` (plus extra flags), its exit code and output.
  Run exec_console(const std::string& cmds, std::vector<std::string> extra = {}) {
    std::vector<std::string> argv{CADRE_CONSOLE, "--domain", std::to_string(domain_), "--exec", cmds};
    if (std::find(extra.begin(), extra.end(), "--wait-ms") == extra.end()) extra.insert(extra.end(), {"--wait-ms", "10000"});
    argv.insert(argv.end(), extra.begin(), extra.end());
    Child& c = spawn("console-exec-" + std::to_string(++execs_), argv);
    Run r;
    int status = 0;
    const auto until = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < until) {
      c.pump();
      if (::waitpid(c.pid(), &status, WNOHANG) == c.pid()) {
        c.forget();
        c.pump();
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        break;
      }
      std::this_thread::sleep_for(20ms);
    }
    for (const auto& l : c.lines()) r.out += l + "\n";
    r.err = c.stderr_text();
    return r;
  }

  // Polls the children and the pty until `done` or kWait.
  bool wait_all(const std::function<bool()>& done) {
    return wait_for([&] {
      if (pty_) pty_->pump();
      return done();
    });
  }

  std::unique_ptr<PtyConsole> pty_;
  int execs_ = 0;
};

const std::string kIdentifierCaps = "Communication=1,Movement=1,ExplosiveDeviceDetection=1";

TEST_F(ConsoleSystemTest, AnOperatorMonitorsIdentifiesAndWatchesAReorganizationFromTheConsole) {
  ASSERT_TRUE(spawn_reorgd("reorgd").started());
  std::vector<Child*> patrollers;
  for (const char* id : {"p1", "p2", "p3"}) patrollers.push_back(&spawn_agent(id, "Patroller", kPatrollerCaps));
  Child& identifier = spawn_agent("identifier", "Identifier", kIdentifierCaps);
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  PtyConsole& console = spawn_pty_console();
  ASSERT_TRUE(console.started());

  // The live view shows the primary, every agent (the console divides the area over the
  // patrollers it sees) and the console's agent holding InteractWithUser.
  ASSERT_TRUE(wait_all([&] {
    return console.shows("primary r1 epoch") && console.shows("agents 5 alive / 5") && console.shows("UserInteraction");
  })) << "the console never showed the primary, the five agents and its InteractWithUser assignment";

  // monitor: the console's agent divides the area into one strip per patroller; each patrols one.
  console.type("monitor rect 0 0 90 30");
  ASSERT_TRUE(wait_all([&] {
    for (const Child* p : patrollers) {
      if (p->held_of("PatrolArea").size() != 1) return false;
    }
    return true;
  })) << "the three areas were not assigned one per patroller";
  ASSERT_TRUE(wait_all([&] { return console.shows("applied #1 'monitor rect 0 0 90 30'"); }));

  // The assignments, as another (batch) console sees them.
  Run view = exec_console("wait PatrolArea 3; assignments");
  ASSERT_EQ(view.code, 0) << view.out << view.err;
  for (const char* p : {"p1", "p2", "p3"}) EXPECT_NE(view.out.find(p), std::string::npos) << view.out;
  EXPECT_NE(view.out.find("PatrolArea"), std::string::npos) << view.out;
  Run json = exec_console("assignments", {"--json"});
  ASSERT_EQ(json.code, 0) << json.err;
  EXPECT_EQ(json.out.rfind("{\"data\":[", 0), 0u) << json.out;

  // p1 finds an object; the identifier is uncertain; the operator is asked.
  const std::uint64_t area = the_one(patrollers[0]->held_of("PatrolArea"));
  patrollers[0]->send("event identify " + std::to_string(area) + " object=o1 position=15,10");
  ASSERT_TRUE(wait_all([&] { return the_one(identifier.held_of("MachineIdentification")) != 0; }));
  const std::uint64_t machine = the_one(identifier.held_of("MachineIdentification"));
  identifier.send("event uncertain " + std::to_string(machine) + " object=o1 position=15,10");
  ASSERT_TRUE(wait_all([&] { return console.shows("identification requested: o1"); }))
      << "the console did not show the identification request";

  // Answering what nobody asked is refused with one line; the real answer makes a DefuseIED goal.
  console.type("identify o7 ied");
  ASSERT_TRUE(wait_all([&] { return console.shows("identify: unknown object 'o7'; known objects: o1"); }));
  console.type("identify o1 ied");
  ASSERT_TRUE(wait_all([&] { return console.shows("DefuseIED(o1)"); })) << "no DefuseIED goal appeared";
  Run goals = exec_console("wait DefuseIED; goals; objects");
  ASSERT_EQ(goals.code, 0) << goals.out << goals.err;
  EXPECT_NE(goals.out.find("DefuseIED object=o1"), std::string::npos) << goals.out;
  EXPECT_NE(goals.out.find("o1"), std::string::npos) << goals.out;

  // kill -9 a patroller: the console's events say it was lost and the team reorganized: p2's
  // goals went to others. The service and the console each see p2's liveliness end; when the
  // service's new assignments reach the console first (a loaded machine: seen in CI, 0.1 s
  // apart), the reorganization is shown before the loss and without "(lost p2)".
  const std::size_t before_kill = console.screen().size();
  patrollers[1]->signal(SIGKILL);
  ASSERT_TRUE(wait_all([&] {
    return console.shows_after(before_kill, "agent lost: p2") &&
           (console.shows_after(before_kill, "reorganized (lost p2)") || console.shows_after(before_kill, " p2 -> p"));
  })) << "the console did not show the loss and the reorganization";
  console.type("live off");
  console.type("events");
  ASSERT_TRUE(wait_all([&] { return console.shows("] agent lost: p2"); }));

  console.type("quit");
  const int status = console.wait_exit(10s);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "status " << status;
}

TEST_F(ConsoleSystemTest, BatchExitCodesSayWhatHappened) {
  // No service: no primary reachable (3), and nothing is sent.
  Run none = exec_console("monitor rect 0 0 10 10", {"--wait-ms", "1500"});
  EXPECT_EQ(none.code, 3) << none.err;
  EXPECT_NE(none.err.find("no primary reachable"), std::string::npos) << none.err;
  // Bad input (2) before anything is started.
  Run bad = exec_console("monitor 0,0 1,1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("malformed polygon"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;

  ASSERT_TRUE(spawn_reorgd("reorgd").started());
  Child& p1 = spawn_agent("p1", "Patroller", kPatrollerCaps);
  ASSERT_TRUE(p1.started());
  Run agents = exec_console("agents");
  ASSERT_EQ(agents.code, 0) << agents.err;
  // An answer to no pending request (2): nothing sent.
  Run orphan = exec_console("identify o1 inert");
  EXPECT_EQ(orphan.code, 2);
  EXPECT_NE(orphan.err.find("unknown object 'o1'"), std::string::npos) << orphan.err;
  // Rejected by the service (1): a capability the organization does not know.
  Run rejected = exec_console("wait InteractWithUser 1; possesses p1 Teleportation 0.5");
  EXPECT_EQ(rejected.code, 1) << rejected.out << rejected.err;
  EXPECT_NE(rejected.err.find("rejected"), std::string::npos) << rejected.err;
  // Applied (0).
  Run applied = exec_console("possesses p1 Movement 0.5", {"--json"});
  EXPECT_EQ(applied.code, 0) << applied.out << applied.err;
  EXPECT_NE(applied.out.find("\"result\":\"applied\""), std::string::npos) << applied.out;
}

}  // namespace
