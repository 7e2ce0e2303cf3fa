// The cadre-sim binary: stdin commands answered on stdout, exit codes, clean shutdown.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

extern char** environ;

namespace {

using namespace std::chrono_literals;

struct Proc {
  pid_t pid = -1;
  int in = -1, out = -1, err = -1;
};

Proc spawn(const std::vector<std::string>& args) {
  int in[2], out[2], err[2];
  EXPECT_EQ(::pipe(in), 0);
  EXPECT_EQ(::pipe(out), 0);
  EXPECT_EQ(::pipe(err), 0);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, in[0], 0);
  posix_spawn_file_actions_adddup2(&fa, out[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) posix_spawn_file_actions_addclose(&fa, fd);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  Proc p;
  EXPECT_EQ(posix_spawn(&p.pid, CADRE_SIM, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  ::close(in[0]);
  ::close(out[1]);
  ::close(err[1]);
  p.in = in[1];
  p.out = out[0];
  p.err = err[0];
  return p;
}

// Reads a line (without '\n') within `timeout`; "" on EOF or timeout.
std::string read_line(int fd, std::chrono::milliseconds timeout, std::string& buf) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    if (auto pos = buf.find('\n'); pos != std::string::npos) {
      std::string line = buf.substr(0, pos);
      buf.erase(0, pos + 1);
      return line;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - std::chrono::steady_clock::now());
    if (left.count() <= 0) return "";
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left.count())) <= 0) return "";
    char c[4096];
    const ssize_t n = ::read(fd, c, sizeof c);
    if (n <= 0) return "";
    buf.append(c, static_cast<std::size_t>(n));
  }
}

std::string read_all(int fd) {
  std::string s, buf;
  for (std::string l; !(l = read_line(fd, 5s, buf)).empty();) s += l + "\n";
  return s + buf;
}

int wait_exit(pid_t pid) {
  int status = 0;
  for (int i = 0; i < 500; ++i) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    ::usleep(10'000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  return -1;
}

std::string world_file() { return std::string(CADRE_SOURCE_DIR) + "/config/worlds/ied-lab.yaml"; }
int test_port() { return 20000 + static_cast<int>(::getpid() % 20000); }

class SimBinary : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/cadre-sim-bin-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(SimBinary, AnswersCommandsAndQuits) {
  Proc p = spawn({"cadre-sim", "--world", world_file(), "--run-dir", dir_, "--base-port", std::to_string(test_port())});
  std::string buf;
  const auto ready = read_line(p.out, 10s, buf);
  ASSERT_EQ(ready.rfind("ready {", 0), 0u) << ready << read_all(p.err);
  EXPECT_NE(ready.find("\"base\":\"127.0.0.1:" + std::to_string(test_port()) + "\""), std::string::npos) << ready;
  EXPECT_NE(ready.find("sim:" + dir_ + "/patroller-1.camera"), std::string::npos) << ready;
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/defuser-1.can"));
  const std::string cmds = "status\nkill patroller-1\nsilence defuser-1 gripper\nbogus\nkill nobody\nstatus\nquit\n";
  ASSERT_EQ(::write(p.in, cmds.data(), cmds.size()), static_cast<ssize_t>(cmds.size()));
  const auto s1 = read_line(p.out, 5s, buf);
  EXPECT_EQ(s1.rfind("ok status {", 0), 0u) << s1;
  EXPECT_NE(s1.find("\"id\":\"ied-1\""), std::string::npos);
  EXPECT_EQ(read_line(p.out, 5s, buf), "ok kill patroller-1");
  EXPECT_EQ(read_line(p.out, 5s, buf), "ok silence defuser-1 gripper");
  EXPECT_EQ(read_line(p.out, 5s, buf).rfind("error unknown command 'bogus'", 0), 0u);
  EXPECT_EQ(read_line(p.out, 5s, buf).rfind("error unknown robot 'nobody'", 0), 0u);
  const auto s2 = read_line(p.out, 5s, buf);
  EXPECT_NE(s2.find("\"id\":\"patroller-1\""), std::string::npos);
  EXPECT_NE(s2.find("\"killed\":true"), std::string::npos) << s2;
  EXPECT_EQ(read_line(p.out, 5s, buf), "ok quit");
  EXPECT_EQ(wait_exit(p.pid), 0);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/defuser-1.can"));
  for (int fd : {p.in, p.out, p.err}) ::close(fd);
}

TEST_F(SimBinary, SigtermExitsCleanlyAndRemovesTheSockets) {
  Proc p = spawn({"cadre-sim", "--world", world_file(), "--run-dir", dir_, "--base-port", std::to_string(test_port() + 50),
                  "--status-ms", "50"});
  std::string buf;
  ASSERT_EQ(read_line(p.out, 10s, buf).rfind("ready", 0), 0u);
  const auto periodic = read_line(p.out, 5s, buf);
  EXPECT_EQ(periodic.rfind("{\"objects\":", 0), 0u) << periodic;   // a bare JSON line
  EXPECT_TRUE(std::filesystem::exists(dir_ + "/patroller-1.camera"));
  ::kill(p.pid, SIGTERM);
  EXPECT_EQ(wait_exit(p.pid), 0);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/patroller-1.camera"));
  for (int fd : {p.in, p.out, p.err}) ::close(fd);
}

TEST_F(SimBinary, ABadWorldFileOrFlagExitsTwoWithOneLine) {
  const std::string bad = dir_ + "/bad.yaml";
  FILE* f = std::fopen(bad.c_str(), "w");
  std::fputs("world: w\narea: [[0,0],[1,0],[1,1]]\nsafe_zone: [[0,0],[1,0],[1,1]]\nrobots: 3\n", f);
  std::fclose(f);
  Proc p = spawn({"cadre-sim", "--world", bad, "--run-dir", dir_});
  const auto err = read_all(p.err);
  EXPECT_EQ(wait_exit(p.pid), 2);
  EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
  EXPECT_NE(err.find(bad + ":4:"), std::string::npos) << err;
  for (int fd : {p.in, p.out, p.err}) ::close(fd);

  Proc q = spawn({"cadre-sim", "--world", world_file(), "--tick-ms", "zero"});
  const auto qerr = read_all(q.err);
  EXPECT_EQ(wait_exit(q.pid), 2);
  EXPECT_EQ(std::count(qerr.begin(), qerr.end(), '\n'), 1) << qerr;
  for (int fd : {q.in, q.out, q.err}) ::close(fd);
}

}  // namespace
