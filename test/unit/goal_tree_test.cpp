// GMoDS runtime model: the six sets, Figure 4's transitions, triggers, precedence, propagation.
#include "cadre/reorg/goal_tree.hpp"

#include <random>
#include <set>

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

}  // namespace
}  // namespace cadre::reorg
