// TestAgent: a scriptable stand-in for a robot's Execution Component, for system tests and demos.
// It announces one agent on cadre/agents (MANUAL_BY_PARTICIPANT liveliness: the owner's loop
// calls poll() at least every lease/5, so a stopped process looks dead), follows the agent's
// assignments and raises events on request, resending each until an Ack covers it. Its events
// go through the bridge's Outbox (robot_bridge/core), so they are numbered and persisted like a
// real bridge's: STATE_DIR/<agent id>.outbox.json (locked while it runs), with an incarnation.
//
//   TestAgent::Config c{.agent_id = "p1", .types = {"Patroller"}, .possesses = {{"Movement", 1.0}},
//                       .state_dir = "/var/lib/cadre"};
//   auto agent = TestAgent::create(c, [](const std::string& line) { std::puts(line.c_str()); });
//   (*agent)->handle_line("event patrol 3 area_id=A area=0,0;10,0;10,10");
//   while (running) { wait(lease / 5); (*agent)->poll(now_ms()); }
//
// Output lines (one per change, through `out`):
//   assigned GOALID ROLE CLASS EPOCH   this agent now holds the goal (new, another role, or
//                                      kept across a change of primary: stated again)
//   withdrawn GOALID             it no longer does (disposed, or assigned to another agent)
//   epoch N                      a primary with a higher epoch than any before is publishing
//   acked N                      the organization has applied (or rejected) every event <= N
//   rejected SEQ REASON          the organization rejected event SEQ
//   incarnation N renumbered K   the service refused the old incarnation; the K events not yet
//                                acknowledged go again as 1..K of incarnation N
// Assignments and acks from a term (epoch) older than the highest seen are ignored; what it held
// from an older term is withdrawn when a newer one is seen (never two epochs at once). Acks
// count only for its source and its incarnation (cadre/bridge/sender.hpp).
// Input lines (handle_line): `event CLASS GOALID key=value ...`, `achieved GOALID`,
// `failed GOALID`, `pose X Y [THETA]` (the pose it announces from now on, metres and radians;
// Config::pose at the start), so that the operator's map shows it where it is. Values: `x,y;x,y;...` a polygon, `x,y` a point, true/false, an integer, a
// real, else a string (`s:...` forces a string). Events are sent by "bridge/<agent id>",
// numbered 1, 2, 3, ... within its incarnation; a restarted agent with the same state dir keeps
// its incarnation and numbering and resends what was not acknowledged.
// Thread-safety: one thread.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"

namespace cadre::test_agent {

struct Config {
  std::string agent_id;
  std::vector<std::string> types;
  std::map<std::string, double> possesses;
  std::int64_t lease_ms = 500;
  std::int64_t resend_ms = 1000;
  std::uint32_t domain_id = 0;
  std::string state_dir;  // required; prepared (created, checked writable) by create()
  double x = 0.0, y = 0.0, theta = 0.0;  // the announced pose
};

// "X,Y" or "X,Y,THETA" (finite numbers) -> {x, y, theta}.
[[nodiscard]] Result<std::array<double, 3>> parse_pose(const std::string& text);

// "cap=value,cap=value" -> map; values in [0, 1].
[[nodiscard]] Result<std::map<std::string, double>> parse_possesses(const std::string& text);

class TestAgent {
 public:
  using Output = std::function<void(const std::string&)>;
  // Fails with the state dir's error (kIo), kConflict when another process uses the state file,
  // kInvalidInput for a bad config or state file, else DDS's error.
  [[nodiscard]] static Result<std::unique_ptr<TestAgent>> create(const Config& config, Output out);
  ~TestAgent();
  TestAgent(const TestAgent&) = delete;
  TestAgent& operator=(const TestAgent&) = delete;

  // A bad line is an error (nothing sent); the caller reports it.
  [[nodiscard]] Result<void> handle_line(const std::string& line, std::int64_t now_ms);
  // Takes assignments and acks, resends what is unacknowledged, asserts liveliness.
  [[nodiscard]] Result<void> poll(std::int64_t now_ms);
  [[nodiscard]] std::uint64_t incarnation() const;

  struct Impl;

 private:
  explicit TestAgent(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::test_agent
