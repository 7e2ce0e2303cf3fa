// GMoDS runtime model: the six sets, Figure 4's transitions, triggers, precedence, propagation.
#include "cadre/reorg/goal_tree.hpp"

#include <algorithm>
#include <initializer_list>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

using testing::ModelBuilder;

Polygon square(double s) { return {{0, 0}, {s, 0}, {s, s}, {0, s}}; }

// The IED tree of the paper's Figure 3, reduced to what these tests need.
GoalModel ied_model() {
  return ModelBuilder{"MonitorIEDs"}
      .goal("MonitorIEDs", Decomposition::kAnd, {"InteractWithUser", "MonitorArea", "IdentifyObject"})
      .leaf("InteractWithUser")
      .goal("MonitorArea", Decomposition::kAnd, {"DivideArea", "PatrolArea"}, {{"area", ParamType::kPolygon}})
      .leaf("DivideArea", {{"area", ParamType::kPolygon}})
      .leaf("PatrolArea", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}})
      .goal("IdentifyObject", Decomposition::kAnd, {"MachineIdentification", "HumanIdentification"},
            {{"object", ParamType::kString}})
      .leaf("MachineIdentification", {{"object", ParamType::kString}})
      .leaf("HumanIdentification", {{"object", ParamType::kString}})
      .event("monitor", {{"area", ParamType::kPolygon}})
      .event("patrol", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}})
      .event("identify", {{"object", ParamType::kString}})
      .event("uncertain", {{"object", ParamType::kString}})
      .trigger("InteractWithUser", "MonitorArea", "monitor")
      .trigger("DivideArea", "PatrolArea", "patrol")
      .trigger("PatrolArea", "IdentifyObject", "identify")
      .trigger("MachineIdentification", "HumanIdentification", "uncertain")
      .build();
}

// A model with OR, precedence and a negative trigger.
GoalModel survey_model() {
  return ModelBuilder{"Root"}
      .goal("Root", Decomposition::kAnd, {"Watch", "Respond"})
      .leaf("Watch")
      .goal("Respond", Decomposition::kAnd, {"Survey", "Suppress", "Report"}, {{"zone", ParamType::kString}})
      .leaf("Survey", {{"zone", ParamType::kString}})
      .goal("Suppress", Decomposition::kOr, {"Ground", "Air"}, {{"zone", ParamType::kString}})
      .leaf("Ground", {{"zone", ParamType::kString}})
      .leaf("Air", {{"zone", ParamType::kString}})
      .leaf("Report", {{"zone", ParamType::kString}})
      .event("fire", {{"zone", ParamType::kString}})
      .event("out", {{"zone", ParamType::kString}})
      .trigger("Watch", "Respond", "fire")
      .trigger("Watch", "Respond", "out", /*negative=*/true)
      .precedes("Survey", "Suppress")
      .build();
}

GoalId only(const GoalTree& t, const std::string& cls, GoalState s) {
  std::vector<GoalId> found;
  for (const auto& [id, g] : t.instances()) {
    if (g.cls.value() == cls && g.state == s) found.push_back(id);
  }
  EXPECT_EQ(found.size(), 1u) << cls << " in state " << to_string(s);
  return found.empty() ? GoalId{} : found.front();
}

std::size_t count(const GoalTree& t, const std::string& cls, GoalState s) {
  std::size_t n = 0;
  for (const auto& [id, g] : t.instances()) n += (g.cls.value() == cls && g.state == s) ? 1u : 0u;
  return n;
}

class IedTree : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_FALSE(has_errors(validate(model_)));
    ASSERT_TRUE(tree_.initial_trigger());
  }
  GoalId monitor() {
    auto r = tree_.occurred({EventClassId{"monitor"}, {{"area", square(10)}},
                             only(tree_, "InteractWithUser", GoalState::kActive)});
    EXPECT_TRUE(r) << (r ? "" : r.error().message);
    return only(tree_, "DivideArea", GoalState::kActive);
  }
  Result<ActiveChanges> patrol(GoalId divide, const std::string& id) {
    return tree_.occurred({EventClassId{"patrol"}, {{"area_id", std::string{id}}, {"area", square(5)}}, divide});
  }
  GoalModel model_ = ied_model();
  GoalTree tree_{model_};
};

TEST_F(IedTree, InitialTriggerCreatesRootAndUntriggeredChildrenOnly) {
  EXPECT_EQ(tree_.instances().size(), 2u);  // MonitorIEDs, InteractWithUser
  EXPECT_EQ(count(tree_, "MonitorIEDs", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "InteractWithUser", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "MonitorArea", GoalState::kActive), 0u);
}

TEST(GoalTree, InitialTriggerReturnsTheActiveSetAndCannotRunTwice) {
  GoalModel m = ied_model();
  GoalTree t{m};
  auto first = t.initial_trigger();
  ASSERT_TRUE(first);
  EXPECT_EQ(first->added, (std::vector<GoalId>{GoalId{1}, GoalId{2}}));
  EXPECT_TRUE(first->removed.empty());
  auto second = t.initial_trigger();
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().code, ErrorCode::kConflict);
}

TEST_F(IedTree, MonitorEventCreatesMonitorAreaWithItsDivideAreaChildInheritingTheArea) {
  GoalId divide = monitor();
  const GoalInstance* d = tree_.find(divide);
  ASSERT_NE(d, nullptr);
  EXPECT_EQ(std::get<Polygon>(d->params.at("area")), square(10));
  const GoalInstance* parent = tree_.find(*d->parent);
  EXPECT_EQ(parent->cls.value(), "MonitorArea");
  EXPECT_EQ(std::get<Polygon>(parent->params.at("area")), square(10));
}

TEST_F(IedTree, TriggeredInstanceIsAttachedUnderTheAncestorOfItsParentClass) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  GoalId p = only(tree_, "PatrolArea", GoalState::kActive);
  EXPECT_EQ(*tree_.find(p)->parent, *tree_.find(divide)->parent);  // both under MonitorArea
  auto r = tree_.occurred({EventClassId{"identify"}, {{"object", std::string{"obj-1"}}}, p});
  ASSERT_TRUE(r);
  GoalId identify = only(tree_, "IdentifyObject", GoalState::kActive);
  EXPECT_EQ(tree_.find(*tree_.find(identify)->parent)->cls.value(), "MonitorIEDs");
  EXPECT_EQ(count(tree_, "MachineIdentification", GoalState::kActive), 1u);
}

TEST_F(IedTree, OccurredReturnsTheChangesToTheActiveSet) {
  GoalId divide = monitor();
  auto r = patrol(divide, "A");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->added.size(), 1u);
  EXPECT_EQ(tree_.find(r->added[0])->cls.value(), "PatrolArea");
  EXPECT_TRUE(r->removed.empty());
  auto a = tree_.achieved(divide);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->removed, std::vector<GoalId>{divide});
  EXPECT_TRUE(a->added.empty());
}

TEST_F(IedTree, MonitorAreaStaysActiveWhilePatrolsGoOnAfterDivideAreaIsAchieved) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  ASSERT_TRUE(patrol(divide, "B"));
  ASSERT_TRUE(tree_.achieved(divide));
  EXPECT_EQ(count(tree_, "MonitorArea", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "PatrolArea", GoalState::kActive), 2u);
}

TEST_F(IedTree, AndParentIsAchievedWhenEveryLiveChildIsAchieved) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  GoalId pa = only(tree_, "PatrolArea", GoalState::kActive);
  ASSERT_TRUE(tree_.achieved(divide));
  auto r = tree_.achieved(pa);
  ASSERT_TRUE(r);
  EXPECT_EQ(count(tree_, "MonitorArea", GoalState::kAchieved), 1u);
  EXPECT_EQ(count(tree_, "MonitorIEDs", GoalState::kActive), 1u);  // InteractWithUser goes on
}

TEST_F(IedTree, DuplicateTriggerWhileTheFirstIsLiveCreatesNothing) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  auto again = patrol(divide, "A");
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->empty());
  EXPECT_EQ(count(tree_, "PatrolArea", GoalState::kActive), 1u);
}

TEST_F(IedTree, EventWithMissingOrMistypedParameterIsRejectedAndChangesNothing) {
  GoalId divide = monitor();
  const std::size_t before = tree_.instances().size();
  auto missing = tree_.occurred({EventClassId{"patrol"}, {{"area_id", std::string{"A"}}}, divide});
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("missing parameter 'area'"), std::string::npos);
  auto mistyped = tree_.occurred(
      {EventClassId{"patrol"}, {{"area_id", std::int64_t{7}}, {"area", square(1)}}, divide});
  ASSERT_FALSE(mistyped);
  EXPECT_NE(mistyped.error().message.find("expected string"), std::string::npos);
  auto extra = tree_.occurred(
      {EventClassId{"patrol"}, {{"area_id", std::string{"A"}}, {"area", square(1)}, {"speed", 1.0}}, divide});
  ASSERT_FALSE(extra);
  EXPECT_EQ(tree_.instances().size(), before);
}

TEST_F(IedTree, EventWithoutATriggerFromThePursuedGoalIsRejected) {
  GoalId divide = monitor();
  auto r = tree_.occurred({EventClassId{"identify"}, {{"object", std::string{"x"}}}, divide});
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
  auto unknown = tree_.occurred({EventClassId{"explode"}, {}, divide});
  ASSERT_FALSE(unknown);
  EXPECT_EQ(unknown.error().code, ErrorCode::kNotFound);
}

TEST_F(IedTree, EventWhilePursuingAGoalThatIsNotActiveIsRejected) {
  GoalId divide = monitor();
  ASSERT_TRUE(tree_.achieved(divide));
  auto r = patrol(divide, "A");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kConflict);
  auto nowhere = tree_.occurred({EventClassId{"patrol"}, {}, GoalId{999}});
  EXPECT_FALSE(nowhere);
}

TEST_F(IedTree, AchievedAndFailedApplyOnlyToLeaves) {
  monitor();
  GoalId monitor_area = only(tree_, "MonitorArea", GoalState::kActive);
  EXPECT_FALSE(tree_.achieved(monitor_area));
  EXPECT_FALSE(tree_.failed(monitor_area));
  EXPECT_FALSE(tree_.achieved(GoalId{12345}));
}

TEST_F(IedTree, FailedChildFailsAnAndParentAndObviatesItsSiblings) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  auto r = tree_.failed(divide);
  ASSERT_TRUE(r);
  EXPECT_EQ(count(tree_, "MonitorArea", GoalState::kFailed), 1u);
  EXPECT_EQ(count(tree_, "PatrolArea", GoalState::kObviated), 1u);
  // The failure propagates to the root: MonitorIEDs is an AND of its children.
  EXPECT_EQ(count(tree_, "MonitorIEDs", GoalState::kFailed), 1u);
  EXPECT_EQ(count(tree_, "InteractWithUser", GoalState::kObviated), 1u);
  EXPECT_TRUE(tree_.active_leaves().empty());
}

TEST_F(IedTree, HumanIdentificationIsTriggeredBesideMachineIdentificationAndBothMustBeAchieved) {
  GoalId divide = monitor();
  ASSERT_TRUE(patrol(divide, "A"));
  GoalId pa = only(tree_, "PatrolArea", GoalState::kActive);
  ASSERT_TRUE(tree_.occurred({EventClassId{"identify"}, {{"object", std::string{"o"}}}, pa}));
  GoalId mi = only(tree_, "MachineIdentification", GoalState::kActive);
  ASSERT_TRUE(tree_.occurred({EventClassId{"uncertain"}, {{"object", std::string{"o"}}}, mi}));
  GoalId hi = only(tree_, "HumanIdentification", GoalState::kActive);
  EXPECT_EQ(tree_.find(hi)->parent, tree_.find(mi)->parent);
  ASSERT_TRUE(tree_.achieved(mi));
  EXPECT_EQ(count(tree_, "IdentifyObject", GoalState::kActive), 1u);
  ASSERT_TRUE(tree_.achieved(hi));
  EXPECT_EQ(count(tree_, "IdentifyObject", GoalState::kAchieved), 1u);
}

class SurveyTree : public ::testing::Test {
 protected:
  void SetUp() override {
    auto d = validate(model_);
    ASSERT_FALSE(has_errors(d)) << (d.empty() ? "" : to_string(d.front()));
    ASSERT_TRUE(tree_.initial_trigger());
  }
  Result<ActiveChanges> raise(const std::string& ev, const std::string& zone) {
    return tree_.occurred({EventClassId{ev}, {{"zone", std::string{zone}}}, only(tree_, "Watch", GoalState::kActive)});
  }
  GoalModel model_ = survey_model();
  GoalTree tree_{model_};
};

TEST_F(SurveyTree, PrecededGoalWaitsInTriggeredUntilItsPredecessorIsAchieved) {
  ASSERT_TRUE(raise("fire", "z1"));
  EXPECT_EQ(count(tree_, "Survey", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kTriggered), 1u);
  EXPECT_EQ(count(tree_, "Ground", GoalState::kTriggered), 1u);  // its parent is not active yet
  auto r = tree_.achieved(only(tree_, "Survey", GoalState::kActive));
  ASSERT_TRUE(r);
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "Ground", GoalState::kActive), 1u);
  EXPECT_EQ(count(tree_, "Air", GoalState::kActive), 1u);
  EXPECT_EQ(r->added.size(), 3u);  // Suppress, Ground, Air
}

TEST_F(SurveyTree, PrecedenceIsScopedToTheCommonAncestorInstance) {
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(raise("fire", "z2"));
  GoalId survey_z1{};
  for (const auto& [id, g] : tree_.instances()) {
    if (g.cls.value() == "Survey" && std::get<std::string>(g.params.at("zone")) == "z1") survey_z1 = id;
  }
  ASSERT_TRUE(tree_.achieved(survey_z1));
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kActive), 1u);     // z1 only
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kTriggered), 1u);  // z2 still waits
}

TEST_F(SurveyTree, FailedPredecessorFailsTheWaitingGoal) {
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(tree_.failed(only(tree_, "Survey", GoalState::kActive)));
  EXPECT_EQ(count(tree_, "Respond", GoalState::kFailed), 1u);
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kObviated) + count(tree_, "Suppress", GoalState::kFailed), 1u);
}

TEST_F(SurveyTree, OrParentIsAchievedByOneChildAndObviatesTheOthers) {
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(tree_.achieved(only(tree_, "Survey", GoalState::kActive)));
  auto r = tree_.achieved(only(tree_, "Air", GoalState::kActive));
  ASSERT_TRUE(r);
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kAchieved), 1u);
  EXPECT_EQ(count(tree_, "Ground", GoalState::kObviated), 1u);
  EXPECT_EQ(count(tree_, "Respond", GoalState::kActive), 1u);  // Report is still to do
}

TEST_F(SurveyTree, OrParentFailsOnlyWhenEveryChildFailed) {
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(tree_.achieved(only(tree_, "Survey", GoalState::kActive)));
  ASSERT_TRUE(tree_.failed(only(tree_, "Ground", GoalState::kActive)));
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kActive), 1u);
  ASSERT_TRUE(tree_.failed(only(tree_, "Air", GoalState::kActive)));
  EXPECT_EQ(count(tree_, "Suppress", GoalState::kFailed), 1u);
  EXPECT_EQ(count(tree_, "Respond", GoalState::kFailed), 1u);
}

TEST_F(SurveyTree, NegativeTriggerRemovesMatchingInstancesAndTheirSubtreesOnly) {
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(raise("fire", "z2"));
  auto r = raise("out", "z1");
  ASSERT_TRUE(r);
  EXPECT_EQ(count(tree_, "Respond", GoalState::kRemoved), 1u);
  EXPECT_EQ(count(tree_, "Survey", GoalState::kRemoved), 1u);
  EXPECT_EQ(count(tree_, "Respond", GoalState::kActive), 1u);
  for (GoalId id : r->removed) {
    EXPECT_EQ(std::get<std::string>(tree_.find(id)->params.at("zone")), "z1");
  }
}

TEST_F(SurveyTree, RemovedGoalNoLongerCountsForItsParent) {
  // Root = AND(Watch, Respond...): removing a Respond does not fail or achieve the root.
  ASSERT_TRUE(raise("fire", "z1"));
  ASSERT_TRUE(raise("out", "z1"));
  EXPECT_EQ(count(tree_, "Root", GoalState::kActive), 1u);
  // After removal the same fire can be triggered again: a new instance is created.
  ASSERT_TRUE(raise("fire", "z1"));
  EXPECT_EQ(count(tree_, "Respond", GoalState::kActive), 1u);
}

TEST(GoalTreeRestore, RestoredTreeContinuesWithTheSameIds) {
  GoalModel m = survey_model();
  GoalTree t{m};
  ASSERT_TRUE(t.initial_trigger());
  std::vector<GoalInstance> snapshot;
  for (const auto& [id, g] : t.instances()) snapshot.push_back(g);
  auto restored = GoalTree::restore(m, snapshot, t.next_id());
  ASSERT_TRUE(restored);
  auto r1 = t.occurred({EventClassId{"fire"}, {{"zone", std::string{"z"}}}, GoalId{2}});
  auto r2 = restored->occurred({EventClassId{"fire"}, {{"zone", std::string{"z"}}}, GoalId{2}});
  ASSERT_TRUE(r1 && r2);
  EXPECT_EQ(r1->added, r2->added);
  EXPECT_EQ(r1->created, r2->created);
}

TEST(GoalTreeRestore, InconsistentSnapshotIsRejected) {
  GoalModel m = survey_model();
  std::vector<GoalInstance> bad{{GoalId{1}, GoalClassId{"Root"}, {}, std::nullopt, {}, GoalState::kActive},
                                {GoalId{2}, GoalClassId{"Watch"}, {}, GoalId{1}, {}, GoalState::kActive}};
  EXPECT_FALSE(GoalTree::restore(m, bad, GoalId{3}));  // 2 is not among 1's children
  bad[0].children.push_back(GoalId{2});
  EXPECT_TRUE(GoalTree::restore(m, bad, GoalId{3}));
  EXPECT_FALSE(GoalTree::restore(m, bad, GoalId{2}));  // id beyond next_id
}

TEST(GoalTreeRestore, ChildrenListsMustBeTheInverseOfTheParentLinks) {
  GoalModel m = survey_model();
  auto goal = [](std::uint64_t id, const char* cls, std::optional<std::uint64_t> parent,
                 std::vector<std::uint64_t> children) {
    GoalInstance g{GoalId{id}, GoalClassId{cls}, {}, std::nullopt, {}, GoalState::kActive};
    if (parent) g.parent = GoalId{*parent};
    for (auto c : children) g.children.push_back(GoalId{c});
    return g;
  };
  // Root 1 with Watch 2: consistent.
  EXPECT_TRUE(GoalTree::restore(m, {goal(1, "Root", {}, {2}), goal(2, "Watch", 1, {})}, GoalId{3}));
  // 2 listed twice.
  auto twice = GoalTree::restore(m, {goal(1, "Root", {}, {2, 2}), goal(2, "Watch", 1, {})}, GoalId{3});
  ASSERT_FALSE(twice);
  EXPECT_NE(twice.error().message.find("twice"), std::string::npos);
  // 1 lists 3, whose parent is 2; and an unknown child.
  EXPECT_FALSE(GoalTree::restore(
      m, {goal(1, "Root", {}, {2, 3}), goal(2, "Watch", 1, {3}), goal(3, "Watch", 2, {})}, GoalId{4}));
  EXPECT_FALSE(GoalTree::restore(m, {goal(1, "Root", {}, {2, 7}), goal(2, "Watch", 1, {})}, GoalId{8}));
  // 2 and 3 are each other's parent: a cycle no root reaches.
  auto cycle = GoalTree::restore(
      m, {goal(1, "Root", {}, {}), goal(2, "Watch", 3, {3}), goal(3, "Watch", 2, {2})}, GoalId{4});
  ASSERT_FALSE(cycle);
  EXPECT_NE(cycle.error().message.find("cycle"), std::string::npos);
}

TEST(GoalTreeRestore, AnUnsettledSnapshotIsSettledByTheNextOperation) {
  // After `fire`, Survey is Active and Suppress waits for it (Triggered). The snapshot says
  // Survey is Achieved, but nothing has been propagated from that.
  GoalModel m = survey_model();
  GoalTree t{m};
  ASSERT_TRUE(t.initial_trigger());
  ASSERT_TRUE(t.occurred({EventClassId{"fire"}, {{"zone", std::string{"z1"}}}, GoalId{2}}));
  std::vector<GoalInstance> snapshot;
  for (const auto& [id, g] : t.instances()) snapshot.push_back(g);
  for (auto& g : snapshot) {
    if (g.cls.value() == "Survey") g.state = GoalState::kAchieved;  // not propagated yet
  }
  auto restored = GoalTree::restore(m, snapshot, t.next_id());
  ASSERT_TRUE(restored);
  EXPECT_EQ(count(*restored, "Suppress", GoalState::kTriggered), 1u);
  // An unrelated event: settling it also releases Suppress, as the whole-tree passes did.
  auto r = restored->occurred({EventClassId{"fire"}, {{"zone", std::string{"z2"}}}, GoalId{2}});
  ASSERT_TRUE(r);
  EXPECT_EQ(count(*restored, "Suppress", GoalState::kActive), 1u);
  EXPECT_EQ(count(*restored, "Ground", GoalState::kActive), 1u);
}

TEST_F(IedTree, ChangedListsEveryInstanceCreatedOrChangedInIdOrder) {
  GoalId divide = monitor();
  auto a = patrol(divide, "A");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->changed, a->created);  // one PatrolArea, Triggered then Active: created
  ASSERT_TRUE(patrol(divide, "B"));
  auto f = tree_.failed(divide);  // MonitorArea fails, both patrols are obviated, then the root
  ASSERT_TRUE(f);
  std::vector<GoalId> expected;
  for (const auto& [id, g] : tree_.instances()) {
    if (g.state != GoalState::kActive) expected.push_back(id);
  }
  EXPECT_EQ(f->changed, expected);  // everything was Active before, nothing is now
  EXPECT_TRUE(f->created.empty());
  auto none = patrol(divide, "C");
  EXPECT_FALSE(none);
}

// Property: whatever happens, every state change is one that Figure 4 allows, and Active
// changes reported equal the difference of the Active sets.
TEST(GoalTreeProperty, RandomOperationsOnlyMakeFigure4Transitions) {
  const std::set<std::pair<GoalState, GoalState>> allowed{
      {GoalState::kTriggered, GoalState::kActive},   {GoalState::kTriggered, GoalState::kFailed},
      {GoalState::kTriggered, GoalState::kObviated}, {GoalState::kTriggered, GoalState::kRemoved},
      {GoalState::kActive, GoalState::kAchieved},    {GoalState::kActive, GoalState::kFailed},
      {GoalState::kActive, GoalState::kObviated},    {GoalState::kActive, GoalState::kRemoved}};
  GoalModel m = survey_model();
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    std::mt19937_64 rng{seed};
    GoalTree t{m};
    std::map<GoalId, GoalState> before;
    ASSERT_TRUE(t.initial_trigger());
    for (int step = 0; step < 40; ++step) {
      for (const auto& [id, g] : t.instances()) before[id] = g.state;
      const std::vector<GoalId> leaves = t.active_leaves();
      Result<ActiveChanges> r;
      const auto op = rng() % 4;
      const std::string zone = "z" + std::to_string(rng() % 3);
      if (op == 0 || leaves.empty()) {
        GoalId watch{};
        for (GoalId l : leaves) if (t.find(l)->cls.value() == "Watch") watch = l;
        if (watch.value == 0) break;
        r = t.occurred({EventClassId{(rng() % 3 == 0) ? "out" : "fire"}, {{"zone", zone}}, watch});
      } else {
        GoalId g = leaves[rng() % leaves.size()];
        if (t.find(g)->cls.value() == "Watch") continue;
        r = (op == 1) ? t.failed(g) : t.achieved(g);
      }
      ASSERT_TRUE(r) << r.error().message;
      std::set<GoalId> added(r->added.begin(), r->added.end()), removed(r->removed.begin(), r->removed.end());
      for (const auto& [id, g] : t.instances()) {
        auto it = before.find(id);
        const GoalState old = it == before.end() ? GoalState::kTriggered : it->second;
        if (old != g.state) {
          EXPECT_TRUE(allowed.contains({old, g.state}))
              << "seed " << seed << ": " << to_string(old) << " -> " << to_string(g.state);
        }
        const bool was_active = it != before.end() && old == GoalState::kActive;
        const bool now_active = g.state == GoalState::kActive;
        EXPECT_EQ(added.contains(id), !was_active && now_active);
        EXPECT_EQ(removed.contains(id), was_active && !now_active);
      }
    }
  }
}

// --- Equivalence with the original algorithm -------------------------------------------------
//
// ReferenceTree is GoalTree as it was before the worklist and the indexes (commit e28b5e4),
// kept here verbatim apart from names: settle() repeats whole-tree passes in id order until
// nothing changes, and the duplicate check, negative triggers, precedence, in_state() and
// active_leaves() scan every instance. The randomized test below applies the same operations to
// both and compares every instance, every ActiveChanges and every error after each one.
class ReferenceTree {
 public:
  explicit ReferenceTree(const GoalModel& model) : model_(model) {}

  const std::map<GoalId, GoalInstance>& instances() const { return instances_; }
  GoalId next_id() const { return GoalId{next_id_}; }

  // Like GoalTree::restore, without the checks (the test only restores consistent snapshots).
  void restore(std::vector<GoalInstance> snapshot, GoalId next_id) {
    instances_.clear();
    started_ = !snapshot.empty();
    next_id_ = next_id.value;
    for (auto& g : snapshot) {
      const GoalId id = g.id;
      instances_.emplace(id, std::move(g));
    }
  }

  std::vector<GoalId> in_state(GoalState s) const {
    std::vector<GoalId> out;
    for (const auto& [id, g] : instances_) {
      if (g.state == s) out.push_back(id);
    }
    return out;
  }

  std::vector<GoalId> active_leaves() const {
    std::vector<GoalId> out;
    for (const auto& [id, g] : instances_) {
      if (g.state != GoalState::kActive) continue;
      const GoalClass* cls = model_.find_goal(g.cls);
      if (cls != nullptr && cls->is_leaf()) out.push_back(id);
    }
    return out;
  }

  Result<ActiveChanges> initial_trigger() {
    if (started_) return fail(ErrorCode::kConflict, "the initial trigger has already occurred");
    if (model_.find_goal(model_.root) == nullptr) {
      return fail(ErrorCode::kInvalidInput, "the root goal class '{}' is not declared", model_.root);
    }
    started_ = true;
    Pending p;
    create(model_.root, {}, std::nullopt, p);
    settle(p);
    return finish(p);
  }

  Result<ActiveChanges> occurred(const AppEvent& event) {
    if (!started_) return fail(ErrorCode::kConflict, "event '{}' before the initial trigger", event.cls);
    const EventClass* ev = model_.find_event(event.cls);
    if (ev == nullptr) return fail(ErrorCode::kNotFound, "unknown event class '{}'", event.cls);
    const GoalInstance* pursued = find(event.pursued);
    if (pursued == nullptr) {
      return fail(ErrorCode::kNotFound, "event '{}' names unknown goal {}", event.cls, event.pursued);
    }
    if (pursued->state != GoalState::kActive) {
      return fail(ErrorCode::kConflict, "event '{}' while pursuing goal {} ({}), which is {}, not active", event.cls,
                  event.pursued, pursued->cls, to_string(pursued->state));
    }
    std::vector<const Trigger*> fired;
    for (const auto& t : model_.triggers) {
      if (t.event == event.cls && t.from == pursued->cls) fired.push_back(&t);
    }
    if (fired.empty()) {
      return fail(ErrorCode::kInvalidInput, "no trigger for event '{}' while pursuing a '{}' goal", event.cls,
                  pursued->cls);
    }
    if (auto ok = check_params(ev->params, event.params, fmt::format("event '{}'", event.cls)); !ok) {
      return std::unexpected(ok.error());
    }
    Pending p;
    const GoalInstance source = *pursued;
    for (const Trigger* t : fired) {
      const GoalClass* to = model_.find_goal(t->to);
      if (t->negative) {
        for (auto& [id, g] : instances_) {
          if (g.cls == t->to && !is_final(g.state) && matches_common(event.params, g.params)) {
            set_state(id, GoalState::kRemoved, p);
            finish_subtree(id, GoalState::kRemoved, p);
          }
        }
        continue;
      }
      std::optional<GoalId> parent;
      for (const GoalInstance* cur = &instances_.at(source.id); cur != nullptr;
           cur = cur->parent ? &instances_.at(*cur->parent) : nullptr) {
        if (to->parent && cur->cls == *to->parent) {
          parent = cur->id;
          break;
        }
      }
      Params params;
      for (const auto& spec : to->params) params.emplace(spec.name, event.params.at(spec.name));
      const auto& siblings = instances_.at(*parent).children;
      const bool duplicate = std::any_of(siblings.begin(), siblings.end(), [&](GoalId s) {
        const GoalInstance& g = instances_.at(s);
        return g.cls == t->to && !is_final(g.state) && g.params == params;
      });
      if (!duplicate) create(t->to, std::move(params), parent, p);
    }
    settle(p);
    return finish(p);
  }

  Result<ActiveChanges> achieved(GoalId goal) {
    const GoalInstance* g = find(goal);
    if (g == nullptr) return fail(ErrorCode::kNotFound, "achieved: unknown goal {}", goal);
    const GoalClass* cls = model_.find_goal(g->cls);
    if (cls == nullptr || !cls->is_leaf()) {
      return fail(ErrorCode::kInvalidInput, "achieved: goal {} ({}) is not a leaf; parents follow their children",
                  goal, g->cls);
    }
    if (g->state != GoalState::kActive) {
      return fail(ErrorCode::kConflict, "achieved: goal {} ({}) is {}, not active", goal, g->cls,
                  to_string(g->state));
    }
    Pending p;
    set_state(goal, GoalState::kAchieved, p);
    settle(p);
    return finish(p);
  }

  Result<ActiveChanges> failed(GoalId goal) {
    const GoalInstance* g = find(goal);
    if (g == nullptr) return fail(ErrorCode::kNotFound, "failed: unknown goal {}", goal);
    const GoalClass* cls = model_.find_goal(g->cls);
    if (cls == nullptr || !cls->is_leaf()) {
      return fail(ErrorCode::kInvalidInput, "failed: goal {} ({}) is not a leaf; parents follow their children",
                  goal, g->cls);
    }
    if (is_final(g->state)) {
      return fail(ErrorCode::kConflict, "failed: goal {} ({}) is already {}", goal, g->cls, to_string(g->state));
    }
    Pending p;
    set_state(goal, GoalState::kFailed, p);
    settle(p);
    return finish(p);
  }

 private:
  struct Pending {
    std::map<GoalId, GoalState> before;
    std::vector<GoalId> created;
  };

  static Result<void> check_params(const std::vector<ParamSpec>& specs, const Params& given, std::string_view what) {
    for (const auto& spec : specs) {
      auto it = given.find(spec.name);
      if (it == given.end()) return fail(ErrorCode::kInvalidInput, "{} is missing parameter '{}'", what, spec.name);
      if (type_of(it->second) != spec.type) {
        return fail(ErrorCode::kInvalidInput, "{} parameter '{}' is {}, expected {}", what, spec.name,
                    to_string(type_of(it->second)), to_string(spec.type));
      }
    }
    for (const auto& entry : given) {
      const std::string& name = entry.first;
      const bool declared =
          std::any_of(specs.begin(), specs.end(), [&](const ParamSpec& s) { return s.name == name; });
      if (!declared) return fail(ErrorCode::kInvalidInput, "{} has no parameter '{}'", what, name);
    }
    return {};
  }

  const GoalInstance* find(GoalId id) const {
    auto it = instances_.find(id);
    return it == instances_.end() ? nullptr : &it->second;
  }

  GoalId create(const GoalClassId& cls, Params params, std::optional<GoalId> parent, Pending& p) {
    const GoalId id{next_id_++};
    instances_.emplace(id, GoalInstance{id, cls, std::move(params), parent, {}, GoalState::kTriggered});
    if (parent) instances_.at(*parent).children.push_back(id);
    p.created.push_back(id);
    const GoalClass* gc = model_.find_goal(cls);
    for (const auto& child_id : gc->children) {
      if (model_.is_event_triggered(child_id)) continue;
      const GoalClass* child = model_.find_goal(child_id);
      Params inherited;
      const Params& from = instances_.at(id).params;
      for (const auto& spec : child->params) {
        auto it = from.find(spec.name);
        if (it != from.end()) inherited.emplace(spec.name, it->second);
      }
      create(child_id, std::move(inherited), id, p);
    }
    return id;
  }

  void set_state(GoalId id, GoalState s, Pending& p) {
    GoalInstance& g = instances_.at(id);
    if (g.state == s) return;
    EXPECT_FALSE(is_final(g.state));
    EXPECT_FALSE(g.state == GoalState::kTriggered && s == GoalState::kAchieved);
    p.before.try_emplace(id, g.state);
    g.state = s;
  }

  void finish_subtree(GoalId id, GoalState s, Pending& p) {
    for (GoalId child : instances_.at(id).children) {
      if (!is_final(instances_.at(child).state)) set_state(child, s, p);
      finish_subtree(child, s, p);
    }
  }

  GoalClassId lowest_common_ancestor(const GoalClassId& a, const GoalClassId& b) const {
    for (const GoalClass* g = model_.find_goal(a); g != nullptr;
         g = g->parent ? model_.find_goal(*g->parent) : nullptr) {
      if (model_.is_ancestor_or_self(g->id, b)) return g->id;
    }
    return model_.root;
  }

  std::optional<GoalId> scope_instance(const GoalInstance& g, const GoalClassId& lca) const {
    const GoalInstance* cur = &g;
    while (cur != nullptr) {
      if (cur->cls == lca) return cur->id;
      cur = cur->parent ? find(*cur->parent) : nullptr;
    }
    return std::nullopt;
  }

  bool is_descendant(GoalId maybe_descendant, GoalId ancestor) const {
    const GoalInstance* cur = find(maybe_descendant);
    while (cur != nullptr && cur->parent) {
      if (*cur->parent == ancestor) return true;
      cur = find(*cur->parent);
    }
    return false;
  }

  bool blocked_by_precedence(const GoalInstance& g, bool* failed_dependency) const {
    bool blocked = false;
    for (const auto& prec : model_.precedences) {
      if (prec.after != g.cls) continue;
      const GoalClassId lca = lowest_common_ancestor(prec.before, prec.after);
      const std::optional<GoalId> scope = scope_instance(g, lca);
      if (!scope) continue;
      for (const auto& [id, other] : instances_) {
        if (other.cls != prec.before || !is_descendant(id, *scope)) continue;
        if (other.state == GoalState::kTriggered || other.state == GoalState::kActive) blocked = true;
        if (other.state == GoalState::kFailed) *failed_dependency = true;
      }
    }
    return blocked;
  }

  void settle(Pending& p) {
    bool changed = true;
    while (changed) {
      changed = false;
      for (auto& [id, g] : instances_) {
        if (is_final(g.state)) continue;
        const GoalClass* cls = model_.find_goal(g.cls);
        if (g.state == GoalState::kActive && cls != nullptr && !cls->is_leaf()) {
          std::size_t live = 0, achieved = 0, failed = 0, obviated = 0;
          for (GoalId c : g.children) {
            switch (instances_.at(c).state) {
              case GoalState::kRemoved: continue;
              case GoalState::kAchieved: ++achieved; break;
              case GoalState::kFailed: ++failed; break;
              case GoalState::kObviated: ++obviated; break;
              default: break;
            }
            ++live;
          }
          std::optional<GoalState> outcome;
          if (cls->decomposition == Decomposition::kAnd) {
            if (failed > 0) outcome = GoalState::kFailed;
            else if (live > 0 && achieved > 0 && achieved + obviated == live) outcome = GoalState::kAchieved;
          } else {
            if (achieved > 0) outcome = GoalState::kAchieved;
            else if (live > 0 && failed == live) outcome = GoalState::kFailed;
          }
          if (outcome) {
            set_state(id, *outcome, p);
            finish_subtree(id, GoalState::kObviated, p);
            changed = true;
            continue;
          }
        }
        if (g.state == GoalState::kTriggered) {
          const bool parent_active = !g.parent || instances_.at(*g.parent).state == GoalState::kActive;
          if (g.parent && is_final(instances_.at(*g.parent).state)) {
            set_state(id, GoalState::kObviated, p);
            finish_subtree(id, GoalState::kObviated, p);
            changed = true;
            continue;
          }
          bool failed_dependency = false;
          const bool blocked = blocked_by_precedence(g, &failed_dependency);
          if (failed_dependency) {
            set_state(id, GoalState::kFailed, p);
            finish_subtree(id, GoalState::kObviated, p);
            changed = true;
          } else if (parent_active && !blocked) {
            set_state(id, GoalState::kActive, p);
            changed = true;
          }
        }
      }
    }
  }

  ActiveChanges finish(Pending& p) {
    ActiveChanges out;
    out.created = p.created;
    std::set<GoalId> touched;
    for (const auto& [id, st] : p.before) touched.insert(id);
    touched.insert(p.created.begin(), p.created.end());
    out.changed.assign(touched.begin(), touched.end());
    for (GoalId id : touched) {
      auto it = p.before.find(id);
      const bool was_active = it != p.before.end() ? it->second == GoalState::kActive : false;
      const bool is_active = instances_.at(id).state == GoalState::kActive;
      if (!was_active && is_active) out.added.push_back(id);
      if (was_active && !is_active) out.removed.push_back(id);
    }
    return out;
  }

  const GoalModel& model_;
  std::map<GoalId, GoalInstance> instances_;
  std::uint64_t next_id_ = 1;
  bool started_ = false;
};

// config/organizations/ied.yaml's goal model (this test binary does not link the YAML loader;
// config_test loads the file itself).
GoalModel ied_yaml_model() {
  const std::initializer_list<std::pair<std::string, ParamType>> object{{"object", ParamType::kString},
                                                                       {"position", ParamType::kPoint}};
  return ModelBuilder{"MonitorIEDs"}
      .goal("MonitorIEDs", Decomposition::kAnd,
            {"InteractWithUser", "MonitorArea", "IdentifyObject", "DefuseIED"})
      .leaf("InteractWithUser")
      .goal("MonitorArea", Decomposition::kAnd, {"DivideArea", "PatrolArea"}, {{"area", ParamType::kPolygon}})
      .leaf("DivideArea", {{"area", ParamType::kPolygon}})
      .leaf("PatrolArea", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}})
      .goal("IdentifyObject", Decomposition::kAnd, {"MachineIdentification", "HumanIdentification"}, object)
      .leaf("MachineIdentification", object)
      .leaf("HumanIdentification", object)
      .leaf("DefuseIED", object)
      .event("monitor", {{"area", ParamType::kPolygon}})
      .event("patrol", {{"area_id", ParamType::kString}, {"area", ParamType::kPolygon}})
      .event("identify", object)
      .event("uncertain", object)
      .event("defuse", object)
      .trigger("InteractWithUser", "MonitorArea", "monitor")
      .trigger("DivideArea", "PatrolArea", "patrol")
      .trigger("PatrolArea", "IdentifyObject", "identify")
      .trigger("MachineIdentification", "HumanIdentification", "uncertain")
      .trigger("MachineIdentification", "DefuseIED", "defuse")
      .trigger("HumanIdentification", "DefuseIED", "defuse")
      .build();
}

// config/organizations/wildfire.yaml's goal model: OR, a negative trigger, precedence.
GoalModel wildfire_yaml_model() {
  const std::initializer_list<std::pair<std::string, ParamType>> spot{{"sector", ParamType::kString},
                                                                     {"position", ParamType::kPoint}};
  return ModelBuilder{"WatchForest"}
      .goal("WatchForest", Decomposition::kAnd,
            {"PlanSurvey", "SurveySector", "ConfirmFire", "RespondToFire"})
      .leaf("PlanSurvey")
      .leaf("SurveySector", {{"sector", ParamType::kString}, {"area", ParamType::kPolygon}})
      .goal("ConfirmFire", Decomposition::kOr, {"ThermalCheck", "VisualCheck"}, spot)
      .leaf("ThermalCheck", spot)
      .leaf("VisualCheck", spot)
      .goal("RespondToFire", Decomposition::kAnd, {"MarkPerimeter", "DropRetardant"}, spot)
      .leaf("MarkPerimeter", {{"position", ParamType::kPoint}})
      .leaf("DropRetardant", {{"position", ParamType::kPoint}})
      .event("sector", {{"sector", ParamType::kString}, {"area", ParamType::kPolygon}})
      .event("withdraw", {{"sector", ParamType::kString}})
      .event("smoke", spot)
      .event("fire_confirmed", spot)
      .trigger("PlanSurvey", "SurveySector", "sector")
      .trigger("PlanSurvey", "SurveySector", "withdraw", /*negative=*/true)
      .trigger("SurveySector", "ConfirmFire", "smoke")
      .trigger("ThermalCheck", "RespondToFire", "fire_confirmed")
      .trigger("VisualCheck", "RespondToFire", "fire_confirmed")
      .precedes("MarkPerimeter", "DropRetardant")
      .build();
}

// Precedence whose scope is the root (every Strike waits for every Scout in the tree), a chain
// of two precedences inside a triggered parent, an OR parent, and a negative trigger on a parent
// with triggered children.
GoalModel crossing_model() {
  return ModelBuilder{"Root"}
      .goal("Root", Decomposition::kAnd, {"Watch", "Scout", "Strike", "Zone"})
      .leaf("Watch")
      .leaf("Scout", {{"n", ParamType::kInt}})
      .leaf("Strike", {{"n", ParamType::kInt}})
      .goal("Zone", Decomposition::kOr, {"Enter", "Hold", "Leave", "Extra"}, {{"n", ParamType::kInt}})
      .leaf("Enter", {{"n", ParamType::kInt}})
      .leaf("Hold", {{"n", ParamType::kInt}})
      .leaf("Leave", {{"n", ParamType::kInt}})
      .leaf("Extra", {{"n", ParamType::kInt}})
      .event("scout", {{"n", ParamType::kInt}})
      .event("strike", {{"n", ParamType::kInt}})
      .event("zone", {{"n", ParamType::kInt}})
      .event("unzone", {{"n", ParamType::kInt}})
      .event("extra", {{"n", ParamType::kInt}})
      .trigger("Watch", "Scout", "scout")
      .trigger("Watch", "Strike", "strike")
      .trigger("Watch", "Zone", "zone")
      .trigger("Watch", "Zone", "unzone", /*negative=*/true)
      .trigger("Hold", "Extra", "extra")
      .trigger("Enter", "Extra", "extra")
      .precedes("Scout", "Strike")
      .precedes("Enter", "Hold")
      .precedes("Hold", "Leave")
      .build();
}

::testing::AssertionResult same_instances(const GoalTree& t, const ReferenceTree& ref) {
  if (t.next_id() != ref.next_id()) {
    return ::testing::AssertionFailure() << "next_id " << t.next_id().value << " vs " << ref.next_id().value;
  }
  if (t.instances().size() != ref.instances().size()) {
    return ::testing::AssertionFailure() << t.instances().size() << " instances vs "
                                         << ref.instances().size();
  }
  for (auto a = t.instances().begin(), b = ref.instances().begin(); a != t.instances().end(); ++a, ++b) {
    const GoalInstance& x = a->second;
    const GoalInstance& y = b->second;
    if (a->first != b->first || x.id != y.id || x.cls != y.cls || x.params != y.params ||
        x.parent != y.parent || x.children != y.children || x.state != y.state) {
      return ::testing::AssertionFailure() << "goal " << a->first.value << " (" << x.cls.value() << ", "
                                           << to_string(x.state) << ") vs goal " << b->first.value << " ("
                                           << y.cls.value() << ", " << to_string(y.state) << ")";
    }
  }
  return ::testing::AssertionSuccess();
}

std::string ids(const std::vector<GoalId>& v) {
  std::string out;
  for (GoalId id : v) out += fmt::format("{} ", id);
  return out;
}

::testing::AssertionResult same_result(const Result<ActiveChanges>& a, const Result<ActiveChanges>& b) {
  if (a.has_value() != b.has_value()) {
    return ::testing::AssertionFailure() << "one failed: " << (a ? b.error().message : a.error().message);
  }
  if (!a) {
    if (a.error().code != b.error().code || a.error().message != b.error().message) {
      return ::testing::AssertionFailure() << a.error().message << " vs " << b.error().message;
    }
    return ::testing::AssertionSuccess();
  }
  if (a->added != b->added || a->removed != b->removed || a->created != b->created ||
      a->changed != b->changed || a->empty() != b->empty()) {
    return ::testing::AssertionFailure()
           << "added " << ids(a->added) << "vs " << ids(b->added) << "; removed " << ids(a->removed) << "vs "
           << ids(b->removed) << "; created " << ids(a->created) << "vs " << ids(b->created) << "; changed "
           << ids(a->changed) << "vs " << ids(b->changed);
  }
  return ::testing::AssertionSuccess();
}

// A random value of `type` from a small pool, so that events repeat (duplicates, negative
// matches) and differ.
Value random_value(ParamType type, std::mt19937_64& rng) {
  const auto k = static_cast<std::int64_t>(rng() % 4);
  switch (type) {
    case ParamType::kBool: return k % 2 == 0;
    case ParamType::kInt: return k;
    case ParamType::kReal: return k == 3 ? -0.0 : static_cast<double>(k) / 2.0;
    case ParamType::kString: return "s" + std::to_string(k);
    case ParamType::kPoint: return Point{static_cast<double>(k % 2), 1.0};
    case ParamType::kPolygon: return square(static_cast<double>(k % 3) + 1.0);
  }
  return false;
}

std::vector<GoalId> of_class(const GoalTree& t, const GoalClassId& cls, bool active_only) {
  std::vector<GoalId> out;
  for (const auto& [id, g] : t.instances()) {
    if (g.cls == cls && (!active_only || g.state == GoalState::kActive)) out.push_back(id);
  }
  return out;
}

template <typename T>
const T& pick(const std::vector<T>& v, std::mt19937_64& rng) {
  return v[rng() % v.size()];
}

void run_random_sequence(const GoalModel& m, std::uint64_t seed, int steps) {
  std::mt19937_64 rng{seed};
  std::optional<GoalTree> tree;  // an optional: restore() replaces it, and GoalTree is not assignable
  tree.emplace(m);
  ReferenceTree ref{m};
  ASSERT_TRUE(same_result(tree->initial_trigger(), ref.initial_trigger()));
  ASSERT_TRUE(same_instances(*tree, ref));
  for (int step = 0; step < steps; ++step) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed << " step " << step);
    if (const GoalInstance* root = tree->find(GoalId{1}); root == nullptr || is_final(root->state)) {
      // The organization ended: go on with a new one.
      tree.reset();
      tree.emplace(m);
      ref.restore({}, GoalId{1});
      ASSERT_TRUE(same_result(tree->initial_trigger(), ref.initial_trigger()));
    }
    std::map<GoalId, GoalState> before;
    for (const auto& [id, g] : tree->instances()) before[id] = g.state;
    Result<ActiveChanges> result = ActiveChanges{};
    const auto dice = rng() % 100;
    const auto some_goal = [&] { return GoalId{1 + rng() % (tree->next_id().value + 1)}; };
    if (dice < 55) {
      // An event: mostly one a trigger reacts to, raised while pursuing an Active goal of its
      // `from` class; sometimes any event on any goal, or with a wrong parameter.
      std::vector<const Trigger*> ready;  // triggers with an Active instance of their `from`
      for (const auto& trig : m.triggers) {
        if (!of_class(*tree, trig.from, true).empty()) ready.push_back(&trig);
      }
      const Trigger& t = (ready.empty() || rng() % 10 == 0) ? pick(m.triggers, rng) : *pick(ready, rng);
      AppEvent e;
      e.cls = t.event;
      const std::vector<GoalId> from = of_class(*tree, t.from, true);
      e.pursued = (from.empty() || rng() % 10 == 0) ? some_goal() : pick(from, rng);
      if (rng() % 20 == 0) e.cls = pick(m.events, rng).id;
      if (const EventClass* ev = m.find_event(e.cls)) {
        for (const auto& spec : ev->params) e.params.emplace(spec.name, random_value(spec.type, rng));
      }
      if (rng() % 30 == 0 && !e.params.empty()) e.params.begin()->second = std::string{"mistyped"};
      result = tree->occurred(e);
      ASSERT_TRUE(same_result(result, ref.occurred(e)));
    } else if (dice < 90) {
      // Done or failed: mostly an Active leaf, sometimes any goal. The leaves under the root that
      // no event creates (InteractWithUser, PlanSurvey, Watch) raise the events; they end
      // rarely, or every organization would be over in a few steps.
      std::vector<GoalId> leaves;
      for (GoalId id : tree->active_leaves()) {
        const GoalInstance& g = *tree->find(id);
        const bool watcher = g.parent == GoalId{1} && !m.is_event_triggered(g.cls);
        if (!watcher || rng() % 50 == 0) leaves.push_back(id);
      }
      const GoalId g = (leaves.empty() || rng() % 10 == 0) ? some_goal() : pick(leaves, rng);
      if (rng() % 3 == 0) {
        result = tree->failed(g);
        ASSERT_TRUE(same_result(result, ref.failed(g)));
      } else {
        result = tree->achieved(g);
        ASSERT_TRUE(same_result(result, ref.achieved(g)));
      }
    } else {
      // Snapshot and restore both; a third of the time with some states changed at random first, so
      // that the restored tree is not settled and the next operation settles all of it.
      std::vector<GoalInstance> snapshot;
      for (const auto& [id, g] : tree->instances()) snapshot.push_back(g);
      if (rng() % 3 == 0 && !snapshot.empty()) {
        snapshot[rng() % snapshot.size()].state = static_cast<GoalState>(rng() % 6);
        for (auto& g : snapshot) {
          if (rng() % 20 == 0) g.state = GoalState::kTriggered;
        }
      }
      const GoalId next = tree->next_id();
      auto restored = GoalTree::restore(m, snapshot, next);
      ASSERT_TRUE(restored) << restored.error().message;
      tree.reset();
      tree.emplace(std::move(*restored));
      ref.restore(snapshot, next);
      before.clear();
      for (const auto& [id, g] : tree->instances()) before[id] = g.state;
    }
    ASSERT_TRUE(same_instances(*tree, ref));
    // `changed` is exactly the instances that are new or in another state.
    std::vector<GoalId> differ;
    for (const auto& [id, g] : tree->instances()) {
      auto it = before.find(id);
      if (it == before.end() || it->second != g.state) differ.push_back(id);
    }
    ASSERT_EQ(result ? result->changed : std::vector<GoalId>{}, differ);
    if (result) {
      ASSERT_EQ(result->empty(), differ.empty());
    }
    for (auto s : {GoalState::kTriggered, GoalState::kActive, GoalState::kAchieved, GoalState::kFailed,
                   GoalState::kObviated, GoalState::kRemoved}) {
      ASSERT_EQ(tree->in_state(s), ref.in_state(s)) << to_string(s);
    }
    ASSERT_EQ(tree->active_leaves(), ref.active_leaves());
  }
}

TEST(GoalTreeEquivalence, RandomOperationsGiveTheSameTreeAndChangesAsTheWholeTreeAlgorithm) {
  const std::vector<std::pair<std::string, GoalModel>> models{{"ied.yaml", ied_yaml_model()},
                                                              {"wildfire.yaml", wildfire_yaml_model()},
                                                              {"survey", survey_model()},
                                                              {"crossing", crossing_model()}};
  for (const auto& [name, m] : models) {
    const auto d = validate(m);
    ASSERT_FALSE(has_errors(d)) << name << ": " << (d.empty() ? "" : to_string(d.front()));
    for (std::uint64_t seed = 1; seed <= 100; ++seed) {
      SCOPED_TRACE(name);
      run_random_sequence(m, seed, 120);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
}

}  // namespace
}  // namespace cadre::reorg
