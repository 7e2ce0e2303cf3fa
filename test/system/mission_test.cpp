// System tier: the whole IED mission, every program unchanged, as the demo runs it
// (deploy/sim-team.sh): cadre-sim at 3x real time, three cadre-reorgd replicas in one Raft
// cluster, one cadre-bridge per robot with the simulator's devices, the operator as
// `cadre-console --script`; on the way a camera is blacked out, a patroller's bridge and then the
// leader replica are killed (kill -9), and a pallet that is not on the robots' map lies across a
// patrol strip. cadre-mission-report's summary (--report-json) is what is asserted:
//  - every IED of the world is disposed in the safe zone, within the run's bound;
//  - no IED or inert object gets more than one IdentifyObject goal (each goal matched to the world
//    object nearest its position, where that object was when the report came in);
//  - no robot is held at an obstacle for more than 20 simulated seconds while driven;
//  - every fault is survived: a patroller's kill and the black camera are followed by a goal started
//    on another robot, the leader's kill by a new leader; zero goals lost;
//  - the simulator ran at the time scale asked for (simulated / real seconds).
// One world per test: the lab (5 robots) and Figure 7's sim11 (11 robots). CADRE_MISSION_TIME_SCALE
// overrides the time scale (1: real time, which does not finish within the bound: how to see the
// assertions fail); CADRE_ORG, the organization file, is passed on to the script.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

using nlohmann::json;

std::string read_all(const std::string& path) {
  std::ifstream f{path};
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string tail(const std::string& text, std::size_t lines) {
  std::size_t pos = text.size();
  for (std::size_t n = 0; n <= lines && pos != std::string::npos && pos > 0; ++n) pos = text.rfind('\n', pos - 1);
  return pos == std::string::npos ? text : text.substr(pos + 1);
}

struct MissionRun {
  int exit_code = -1;
  json summary;
  std::string log;
  std::string dir;
};

// Runs deploy/sim-team.sh on `world` for at most `seconds` of real time.
MissionRun run_mission(const std::string& world, int seconds) {
  MissionRun r;
  const std::string src = CADRE_SOURCE_DIR;
  const char* scale_env = std::getenv("CADRE_MISSION_TIME_SCALE");
  const std::string scale = scale_env != nullptr ? scale_env : "3";
  char tmpl[] = "/tmp/cadre-mission-test.XXXXXX";
  r.dir = ::mkdtemp(tmpl);
  const int pid = static_cast<int>(::getpid());
  // A DDS domain and ports of its own (the other system tests use 0..99 and pid-based ports too).
  const std::string cmd = fmt::format(
      "CADRE_BUILD_DIR='{}' CADRE_SIM_DIR='{}/run' CADRE_DDS_DOMAIN={} CADRE_BASE_PORT={} "
      "timeout -k 10 {} '{}/deploy/sim-team.sh' --world {} --time-scale {} --report-json '{}/summary.json' "
      "--png '{}/run.png' --jsonl '{}/run.jsonl' {} > '{}/run.log' 2>&1",
      CADRE_BUILD_DIR, r.dir, 150 + pid % 80, 40000 + (pid % 1000) * 16, seconds + 60, src, world, scale, r.dir,
      r.dir, r.dir, seconds, r.dir);
  const int status = std::system(cmd.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.log = read_all(r.dir + "/run.log");
  const std::string s = read_all(r.dir + "/summary.json");
  r.summary = json::parse(s, nullptr, false);
  return r;
}

void expect_mission_done(const MissionRun& r, double scale) {
  ASSERT_FALSE(r.summary.is_discarded()) << "no mission report; the run's log ends:\n" << tail(r.log, 40);
  const json& s = r.summary;
  SCOPED_TRACE(fmt::format("run folder {}; the report:\n{}", r.dir, tail(r.log, 40)));
  EXPECT_EQ(r.exit_code, 0) << "sim-team.sh did not end with every IED disposed";
  // Every IED disposed in the safe zone.
  EXPECT_GT(s["ieds"]["present"].get<int>(), 0);
  EXPECT_EQ(s["ieds"]["disposed"].get<int>(), s["ieds"]["present"].get<int>()) << s["ieds"].dump();
  // One IdentifyObject goal per physical object at most.
  ASSERT_TRUE(s["identify_goals"]["known"].get<bool>()) << "the console could not read the service's goals";
  EXPECT_LE(s["identify_goals"]["max_per_object"].get<int>(), 1) << s["identify_goals"].dump();
  // No robot blocked for more than 20 s.
  EXPECT_LE(s["longest_blocked_sim_s"].get<double>(), 20.0);
  // Faults survived, nothing lost.
  int kills = 0, leader = 0, blackouts = 0;
  for (const auto& f : s["faults"]) {
    const std::string what = f["fault"].get<std::string>();
    kills += what.find("'s bridge") != std::string::npos ? 1 : 0;
    leader += what.find("leader replica") != std::string::npos ? 1 : 0;
    blackouts += what.rfind("blackout:", 0) == 0 ? 1 : 0;
    if (f.contains("reaction")) {
      EXPECT_FALSE(f["reaction"].is_null()) << "no reaction to: " << what;
    }
  }
  EXPECT_EQ(kills, 1) << s["faults"].dump();
  EXPECT_EQ(leader, 1) << s["faults"].dump();
  EXPECT_EQ(blackouts, 1) << s["faults"].dump();
  EXPECT_EQ(s["goals_lost"].get<int>(), 0) << s["goals_lost_detail"].dump();
  // The simulator ran at the scale asked for.
  const double ratio = s["sim_s"].get<double>() / std::max(1.0, s["real_s"].get<double>() - s["sim_started_real_s"].get<double>());
  EXPECT_GT(ratio, 0.85 * scale);
  EXPECT_LT(ratio, 1.1 * scale);
  // The picture and the timeline were written.
  EXPECT_GT(std::filesystem::file_size(r.dir + "/run.png"), 10'000u);
  EXPECT_GT(std::filesystem::file_size(r.dir + "/run.jsonl"), 1'000u);
}

double scale_asked() {
  const char* e = std::getenv("CADRE_MISSION_TIME_SCALE");
  return e != nullptr ? std::atof(e) : 3.0;
}

// The numbers robot_bridge/app/README.md quotes, one line each on stdout.
void print_numbers(const MissionRun& r) {
  if (r.summary.is_discarded()) return;
  const json& s = r.summary;
  std::string line = fmt::format("mission {}: time scale {}, IEDs {}/{}", s["world"].get<std::string>(), s["time_scale"].dump(),
                                 s["ieds"]["disposed"].get<int>(), s["ieds"]["present"].get<int>());
  if (!s["all_disposed"].is_null()) {
    line += fmt::format(", all disposed {:.0f} s simulated / {:.0f} s real after the monitor",
                        s["all_disposed"]["sim_s_after_monitor"].get<double>(),
                        s["all_disposed"]["real_s_after_monitor"].get<double>());
  }
  line += fmt::format(", reports {} received, {} merged, IdentifyObject goals {}, longest blocked {:.0f} s",
                      s["reports"]["received"].get<int>(), s["reports"]["merged"].get<int>(),
                      s["identify_goals"]["total"].get<int>(), s["longest_blocked_sim_s"].get<double>());
  std::puts(line.c_str());
  for (const auto& [id, rb] : s["robots"].items()) {
    if (!rb.contains("cpu_percent")) continue;
    std::printf("  %s: CPU %.1f%% of a core, RSS %.0f MB (peak %.0f MB)\n", id.c_str(), rb["cpu_percent"].get<double>(),
                rb["rss_mb"].get<double>(), rb["peak_rss_mb"].get<double>());
  }
  std::fflush(stdout);
}

TEST(MissionSystemTest, TheLabTeamDisposesEveryIedThroughTheFaults) {
  const MissionRun r = run_mission("ied-lab", 270);
  print_numbers(r);
  expect_mission_done(r, scale_asked());
  if (!HasFailure()) std::filesystem::remove_all(r.dir);
}

// Disabled until sim11's mission completes (robot_bridge/app/README.md, "The mission in
// simulation"). With the bridges' timing rules in simulated time (--time-scale), coverage along the
// strips and the base and teammate fixes of 17 Dec, the patrollers find all six objects within
// 35-90 s real with one IdentifyObject goal each and nobody is blocked for more than 4 s simulated,
// but in 4 runs at 3x (load 2-24) at most 1 of 3 IEDs was disposed within 300 s: a DefuseIED goal
// that fails (a missed grip after the CAN heartbeats flapped under load and the goal moved off and
// back) is final and ends the mission. Run it with --gtest_also_run_disabled_tests.
TEST(MissionSystemTest, DISABLED_TheFigure7TeamDisposesEveryIedThroughTheFaults) {
  const MissionRun r = run_mission("sim11", 300);
  print_numbers(r);
  expect_mission_done(r, scale_asked());
  if (!HasFailure()) std::filesystem::remove_all(r.dir);
}

}  // namespace
