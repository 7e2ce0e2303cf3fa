// GMoDS specification rules: each error is reported with where it was written.
#include "cadre/reorg/goal_model.hpp"

#include <gtest/gtest.h>

#include "cadre/testing/models.hpp"

namespace cadre::reorg {
namespace {

using testing::ModelBuilder;

ModelBuilder base() {
  return std::move(ModelBuilder{"Root"}
                       .goal("Root", Decomposition::kAnd, {"A", "B", "C"})
                       .leaf("A")
                       .leaf("B", {{"x", ParamType::kInt}})
                       .goal("C", Decomposition::kOr, {"C1", "C2"}, {{"x", ParamType::kInt}})
                       .leaf("C1", {{"x", ParamType::kInt}})
                       .leaf("C2")
                       .event("e", {{"x", ParamType::kInt}})
                       .trigger("A", "B", "e")
                       .trigger("A", "C", "e"));
}

// The first error's message, or "" when there is none.
std::string first_error(const GoalModel& m) {
  for (const auto& d : validate(m)) {
    if (d.severity == Diagnostic::Severity::kError) return to_string(d);
  }
  return "";
}

TEST(GoalModelValidate, WellFormedModelHasNoError) { EXPECT_EQ(first_error(base().build()), ""); }

TEST(GoalModelValidate, DiagnosticNamesFileLineAndColumn) {
  GoalModel m = base().build();
  m.triggers[0].event = EventClassId{"nope"};
  m.triggers[0].where = {"org.yaml", 12, 7};
  EXPECT_EQ(first_error(m), "org.yaml:12:7: error: trigger on unknown event class 'nope'");
}

TEST(GoalModelValidate, UnknownRootChildOrTriggerNameIsAnError) {
  GoalModel m = base().build();
  m.root = GoalClassId{"Nope"};
  EXPECT_NE(first_error(m).find("root goal class 'Nope' is not declared"), std::string::npos);
  GoalModel c = base().build();
  c.goals[0].children.emplace_back("Ghost");
  EXPECT_NE(first_error(c).find("unknown child 'Ghost'"), std::string::npos);
  GoalModel t = base().trigger("A", "Ghost", "e").build();
  EXPECT_NE(first_error(t).find("unknown goal class 'Ghost'"), std::string::npos);
}

TEST(GoalModelValidate, GoalWithTwoParentsOrUnreachableIsAnError) {
  GoalModel two = base().build();
  two.goals[3].children.emplace_back("A");  // C also claims A
  EXPECT_NE(first_error(two).find("child of both"), std::string::npos);
  GoalModel orphan = base().leaf("Lonely").build();
  EXPECT_NE(first_error(orphan).find("'Lonely' is not reachable"), std::string::npos);
}

TEST(GoalModelValidate, PrecedenceCycleIsAnError) {
  GoalModel m = base().precedes("B", "C").precedes("C", "B").build();
  EXPECT_NE(first_error(m).find("precedence cycle"), std::string::npos);
  GoalModel self = base().precedes("B", "B").build();
  EXPECT_NE(first_error(self).find("precedes itself"), std::string::npos);
}

TEST(GoalModelValidate, MixedTriggerPrecedenceCycleIsAnError) {
  // B triggers C (B -> C), and C must be achieved before B: C is only created while pursuing B.
  GoalModel m = base().trigger("B", "C", "e").precedes("C", "B").build();
  EXPECT_NE(first_error(m).find("mixed trigger/precedence cycle"), std::string::npos);
}

TEST(GoalModelValidate, GoalPrecedingItsAncestorOrDescendantIsAnError) {
  GoalModel up = base().precedes("C1", "C").build();
  EXPECT_NE(first_error(up).find("precedes its ancestor"), std::string::npos);
  GoalModel down = base().precedes("C", "C1").build();
  EXPECT_NE(first_error(down).find("precedes its descendant"), std::string::npos);
}

TEST(GoalModelValidate, EventThatDoesNotSupplyATriggeredGoalsParameterIsAnError) {
  GoalModel m = base().event("bare").trigger("A", "B", "bare").build();
  EXPECT_NE(first_error(m).find("event 'bare' does not supply parameter 'x' that goal class 'B' needs"),
            std::string::npos);
  GoalModel typed = base().event("wrong", {{"x", ParamType::kString}}).trigger("A", "B", "wrong").build();
  EXPECT_NE(first_error(typed).find("supplies 'x' as string"), std::string::npos);
}

TEST(GoalModelValidate, TriggerMustAttachUnderAnAncestorOfTheSource) {
  // C1 (under C) triggering B (under Root): fine, Root is C1's ancestor. B triggering C1: not.
  GoalModel m = base().trigger("B", "C1", "e").build();
  EXPECT_NE(first_error(m).find("goes under a 'C' instance"), std::string::npos);
}

TEST(GoalModelValidate, UntriggeredChildMustInheritItsParametersFromItsParent) {
  GoalModel m = ModelBuilder{"Root"}
                    .goal("Root", Decomposition::kAnd, {"P"})
                    .goal("P", Decomposition::kAnd, {"Q"}, {{"x", ParamType::kInt}})
                    .leaf("Q", {{"y", ParamType::kInt}})
                    .event("e", {{"x", ParamType::kInt}})
                    .trigger("P", "P", "e")
                    .build();
  // P is triggered, so it takes x from the event; Q is not, and P has no y to give it.
  EXPECT_NE(first_error(m).find("its parameter 'y' must be a parameter of 'P'"), std::string::npos);
}

TEST(GoalModelValidate, RootCannotBeTriggered) {
  GoalModel m = base().trigger("A", "Root", "e").build();
  EXPECT_NE(first_error(m).find("cannot be triggered"), std::string::npos);
}

TEST(GoalModelValidate, NegativeTriggerSharingNoParameterIsAnError) {
  GoalModel m = base().event("clear").trigger("A", "B", "clear", true).build();
  EXPECT_NE(first_error(m).find("shares no parameter with 'B'"), std::string::npos);
  EXPECT_NE(first_error(m).find("removes_all: true"), std::string::npos);
}

TEST(GoalModelValidate, NegativeTriggerThatSaysRemovesAllIsAccepted) {
  GoalModel m = base().event("clear").trigger("A", "B", "clear", true).build();
  m.triggers.back().removes_all = true;
  EXPECT_TRUE(validate(m).empty());
}

TEST(GoalModelValidate, RemovesAllOnATriggerThatMatchesOrCreatesIsAnError) {
  GoalModel shares = base().trigger("A", "B", "e", true).build();  // e carries B's parameter
  shares.triggers.back().removes_all = true;
  EXPECT_NE(first_error(shares).find("removes only the matching instances"), std::string::npos);
  GoalModel positive = base().trigger("A", "B", "e").build();
  positive.triggers.back().removes_all = true;
  EXPECT_NE(first_error(positive).find("negative triggers only"), std::string::npos);
}

TEST(GoalModel, LinkFillsParentsAndTriggeredClassesAreKnown) {
  GoalModel m = base().build();
  EXPECT_EQ(m.find_goal(GoalClassId{"C1"})->parent, GoalClassId{"C"});
  EXPECT_FALSE(m.find_goal(GoalClassId{"Root"})->parent.has_value());
  EXPECT_TRUE(m.is_event_triggered(GoalClassId{"B"}));
  EXPECT_FALSE(m.is_event_triggered(GoalClassId{"A"}));
  EXPECT_TRUE(m.is_ancestor_or_self(GoalClassId{"Root"}, GoalClassId{"C1"}));
  EXPECT_EQ(m.leaves().size(), 4u);
}

}  // namespace
}  // namespace cadre::reorg
