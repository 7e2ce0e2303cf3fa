// cadre-bridge and cadre-test-agent with a state folder they cannot use (a path under a regular
// file: not creatable, also for root) or a state file another process holds: exit code 2 and a
// message that names the problem, before either joins DDS.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/bridge/outbox.hpp"

namespace cadre::bridge {
namespace {

namespace fs = std::filesystem;

struct Outcome {
  int code = -1;
  std::string output;
};

// The program under `timeout` (a bug that let it start would otherwise run until CTest's limit).
Outcome run(const std::string& command) {
  Outcome r;
  FILE* p = ::popen(fmt::format("timeout 20 {} 2>&1", command).c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.output += buf;
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class StateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           fmt::format("cadre-state-cli-{}-{}", ::getpid(),
                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    std::ofstream{(dir_ / "a-file").string()} << "x";
  }
  void TearDown() override { fs::remove_all(dir_); }
  [[nodiscard]] std::string unusable() const { return (dir_ / "a-file" / "state").string(); }
  [[nodiscard]] std::string bridge(const std::string& state_dir) const {
    return fmt::format(
        "{} --robot {}/config/robots/patroller.yaml --org {}/config/organizations/ied.yaml --id p1 "
        "--base 127.0.0.1:1 --camera none --state-dir {}",
        CADRE_BRIDGE, CADRE_SOURCE_DIR, CADRE_SOURCE_DIR, state_dir);
  }
  [[nodiscard]] std::string agent(const std::string& state_dir) const {
    return fmt::format("{} --id p1 --types Patroller --state-dir {} </dev/null", CADRE_TEST_AGENT, state_dir);
  }
  fs::path dir_;
};

TEST_F(StateCli, TheBridgeRefusesAStateDirItCannotCreate) {
  const Outcome r = run(bridge(unusable()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("state dir '" + unusable() + "'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--state-dir"), std::string::npos) << r.output;
}

TEST_F(StateCli, TheTestAgentRefusesAStateDirItCannotCreate) {
  const Outcome r = run(agent(unusable()));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("state dir '" + unusable() + "'"), std::string::npos) << r.output;
}

TEST_F(StateCli, AStateFileHeldByAnotherProcessIsRefused) {
  FileStateStore held{(dir_ / "p1.outbox.json").string()};  // the running bridge p1's
  ASSERT_TRUE(held.lock().has_value());
  for (const std::string& command : {bridge(dir_.string()), agent(dir_.string())}) {
    const Outcome r = run(command);
    EXPECT_EQ(r.code, 2) << command << "\n" << r.output;
    EXPECT_NE(r.output.find("in use by another process"), std::string::npos) << r.output;
  }
}

// --time-scale: a scale that is not > 0 is refused (exit 2) before DDS; --help says what runs in
// simulated time and what stays real.
TEST_F(StateCli, TheBridgeRefusesATimeScaleThatIsNotPositiveAndItsHelpSaysWhatIsScaled) {
  for (const char* bad : {"0", "-3", "abc"}) {
    const Outcome r = run(bridge((dir_ / "s").string()) + " --time-scale " + bad);
    EXPECT_EQ(r.code, 2) << bad << ": " << r.output;
    EXPECT_NE(r.output.find("--time-scale"), std::string::npos) << r.output;
  }
  const Outcome help = run(fmt::format("{} --help", CADRE_BRIDGE));
  EXPECT_EQ(help.code, 0) << help.output;
  EXPECT_NE(help.output.find("--time-scale"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("hold in simulated time"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("liveliness lease"), std::string::npos) << help.output;
}

}  // namespace
}  // namespace cadre::bridge
