// cadre-test-agent's TestAgent on real DDS (loopback, a domain of this process's own): the pose it
// announces on cadre/agents (Config's at the start, then `pose X Y [THETA]` lines), so that an
// operator's map shows a stand-in robot where it is; and its pose parser's errors.
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/test_agent/test_agent.hpp"
#include "cadre/testing/dds_domain.hpp"

namespace cadre::test_agent {
namespace {

using namespace std::chrono_literals;
namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

TEST(TestAgentPose, ParsePoseTakesXYOrXYThetaAndRefusesTheRest) {
  auto p = parse_pose("1.5,-2");
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(*p, (std::array<double, 3>{1.5, -2.0, 0.0}));
  p = parse_pose("1,2,0.5");
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ((*p)[2], 0.5);
  for (const char* bad : {"", "1", "1,2,3,4", "1,x", "nan,1", "1,inf", "1,,2", "1e999,0"}) {
    auto r = parse_pose(bad);
    EXPECT_FALSE(r) << "'" << bad << "' parsed";
    if (!r) {
      EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
    }
  }
}

TEST(TestAgentPose, TheAnnouncedPoseIsTheConfiguredOneAndFollowsPoseLines) {
  const std::uint32_t domain = cadre::testing::unique_domain_id();
  const std::string dir = std::filesystem::temp_directory_path() / ("cadre-test-agent-pose-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Config c{.agent_id = "p7", .types = {"Patroller"}, .possesses = {{"Movement", 1.0}}, .lease_ms = 500,
           .resend_ms = 1000, .domain_id = domain, .state_dir = dir, .x = 4.0, .y = 6.5, .theta = 0.25};
  auto agent = TestAgent::create(c, [](const std::string&) {});
  ASSERT_TRUE(agent) << agent.error().message;

  auto pp = cd::Participant::create(domain);
  ASSERT_TRUE(pp) << pp.error().message;
  auto topic = cd::Topic<cadre_AgentState>::create(*pp, cd::kAgentsTopic, cadre_AgentState_desc,
                                                   cd::profiles::state_topic());
  ASSERT_TRUE(topic);
  auto reader = cd::Reader<cadre_AgentState>::create(*pp, *topic);
  ASSERT_TRUE(reader);
  std::optional<wire::Pose> seen;
  auto wait_pose = [&](double x, double y) {
    const auto until = std::chrono::steady_clock::now() + 10s;  // a bound, never an expected latency
    while (std::chrono::steady_clock::now() < until) {
      EXPECT_TRUE((*agent)->poll(now_ms()));
      (void)reader->for_each_taken([&](auto s) {
        if (!s.valid()) return;
        if (auto m = wire::from_wire(s.data()); m && m->agent.id.value() == "p7") seen = m->pose;
      });
      if (seen && seen->x == x && seen->y == y) return true;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  };
  ASSERT_TRUE(wait_pose(4.0, 6.5)) << "the configured pose was not announced";
  EXPECT_DOUBLE_EQ(seen->theta, 0.25);
  ASSERT_TRUE((*agent)->handle_line("pose 10 12.5", now_ms()));
  ASSERT_TRUE(wait_pose(10.0, 12.5)) << "a pose line did not move the announced pose";
  EXPECT_DOUBLE_EQ(seen->theta, 0.0);
  auto bad = (*agent)->handle_line("pose 1", now_ms());
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().code, ErrorCode::kInvalidInput);
  agent->reset();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cadre::test_agent
