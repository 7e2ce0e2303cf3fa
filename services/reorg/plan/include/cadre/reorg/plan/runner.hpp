// cadre-plan's engine: runs a scenario through a ControlComponent, step by step, and renders
// each step as a table (like the paper's Figure 7) or as one JSON object (JSON Lines).
//
//   ScenarioRunner run{org, team};
//   auto first = run.start();                         // step 0: initial trigger + assignment
//   for (const auto& s : scenario.steps) { auto r = run.step(s); ... }
//   std::string text = render_text(*first); nlohmann::json j = render_json(*first);
//
// A step that the organization rejects (an event nobody pursues, an unknown goal) is returned
// as an error naming the step's file:line:col; the state is unchanged. Deterministic.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/control.hpp"

namespace cadre::reorg::plan {

struct StepRecord {
  int step = 0;
  std::string label;
  std::string event;  // what happened, in words
  StepReport report;
  std::vector<GoalInstance> goals;       // the whole goal tree after the step, in id order
  std::vector<Assignment> assignments;   // in goal order
  std::map<AgentId, AgentRecord> agents;
};

// Finds the one live (Triggered or Active) instance a reference names.
[[nodiscard]] Result<GoalId> resolve(const config::GoalRef& ref, const GoalTree& tree);
// Translates a scenario step into the Control Component's input.
[[nodiscard]] Result<Input> to_input(const config::ScenarioStep& step, const GoalTree& tree);

class ScenarioRunner {
 public:
  ScenarioRunner(Organization org, const config::Team& team);
  [[nodiscard]] Result<StepRecord> start();
  [[nodiscard]] Result<StepRecord> step(const config::ScenarioStep& s);
  [[nodiscard]] const ControlComponent& control() const { return cc_; }

 private:
  StepRecord record(std::string label, std::string event, StepReport report) const;
  ControlComponent cc_;
  Result<void> team_ok_;
  int next_step_ = 0;
};

[[nodiscard]] std::string render_text(const StepRecord& r);
[[nodiscard]] nlohmann::json render_json(const StepRecord& r);
[[nodiscard]] nlohmann::json to_json(const Value& v);

}  // namespace cadre::reorg::plan
