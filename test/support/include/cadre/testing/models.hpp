// Small GMoDS / OMACS models built in code for unit tests (no files, no parser).
//
//   GoalModel m = testing::ModelBuilder{"Root"}
//                     .goal("Root", Decomposition::kAnd, {"A", "B"})
//                     .goal("A").goal("B", {{"x", ParamType::kInt}})
//                     .event("e", {{"x", ParamType::kInt}})
//                     .trigger("A", "B", "e")
//                     .build();
#pragma once

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "cadre/reorg/goal_model.hpp"
#include "cadre/reorg/organization.hpp"

namespace cadre::testing {

using reorg::Decomposition;
using reorg::ParamType;

class ModelBuilder {
 public:
  explicit ModelBuilder(std::string root) { model_.root = reorg::GoalClassId{std::move(root)}; }

  ModelBuilder& goal(const std::string& id, Decomposition d, std::initializer_list<std::string> children,
                     std::initializer_list<std::pair<std::string, ParamType>> params = {}) {
    reorg::GoalClass g;
    g.id = reorg::GoalClassId{id};
    g.decomposition = d;
    for (const auto& c : children) g.children.emplace_back(c);
    for (const auto& [name, type] : params) g.params.push_back({name, type, {}});
    g.where = {"test", line_++, 1};
    model_.goals.push_back(std::move(g));
    return *this;
  }
  ModelBuilder& leaf(const std::string& id, std::initializer_list<std::pair<std::string, ParamType>> params = {}) {
    return goal(id, Decomposition::kAnd, {}, params);
  }
  ModelBuilder& event(const std::string& id, std::initializer_list<std::pair<std::string, ParamType>> params = {}) {
    reorg::EventClass e;
    e.id = reorg::EventClassId{id};
    for (const auto& [name, type] : params) e.params.push_back({name, type, {}});
    e.where = {"test", line_++, 1};
    model_.events.push_back(std::move(e));
    return *this;
  }
  ModelBuilder& trigger(const std::string& from, const std::string& to, const std::string& on, bool negative = false) {
    model_.triggers.push_back({reorg::GoalClassId{from}, reorg::GoalClassId{to}, reorg::EventClassId{on}, negative,
                               {"test", line_++, 1}});
    return *this;
  }
  ModelBuilder& precedes(const std::string& before, const std::string& after) {
    model_.precedences.push_back({reorg::GoalClassId{before}, reorg::GoalClassId{after}, {"test", line_++, 1}});
    return *this;
  }
  [[nodiscard]] reorg::GoalModel build() {
    model_.link();
    return model_;
  }

 private:
  reorg::GoalModel model_;
  int line_ = 1;
};

// Root = AND(Watch, Go(n)); event go(n) from Watch creates a Go; one role Mover (needs `move`)
// achieves both; agent type Robot possesses move = 1. The smallest organization that
// exercises triggers, assignment and reorganization.
inline reorg::Organization watch_and_go_org() {
  using namespace reorg;
  Organization o;
  o.goals = ModelBuilder{"Root"}
                .goal("Root", Decomposition::kAnd, {"Watch", "Go"})
                .leaf("Watch")
                .leaf("Go", {{"n", ParamType::kInt}})
                .event("go", {{"n", ParamType::kInt}})
                .trigger("Watch", "Go", "go")
                .build();
  o.capabilities = {{CapabilityId{"move"}, "", {}}};
  o.roles = {{RoleId{"Mover"}, {CapabilityId{"move"}}, {}, {{GoalClassId{"Go"}, 1.0}, {GoalClassId{"Watch"}, 1.0}},
              RcfKind::kMean, "", {}}};
  o.agent_types = {{AgentTypeId{"Robot"}, {{CapabilityId{"move"}, 1.0}}, "", {}}};
  return o;
}

}  // namespace cadre::testing
