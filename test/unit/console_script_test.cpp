// cadre-console's script support (issue 13): the wait/answer/autoanswer commands as parsed, the
// wait conditions on a Model, which requests the autoanswer rules answer, and where a line is.
#include "cadre/console/script.hpp"

#include <gtest/gtest.h>

#include "console_test_vocabulary.hpp"

namespace cadre::console {
namespace {

using cadre::console::test_support::console_vocabulary;
using reorg::GoalState;
using reorg::Params;

reorg::GoalInstance goal(std::uint64_t id, const char* cls, std::optional<std::uint64_t> parent, Params params = {},
                         GoalState st = GoalState::kActive) {
  reorg::GoalInstance g;
  g.id = reorg::GoalId{id};
  g.cls = reorg::GoalClassId{cls};
  g.params = std::move(params);
  if (parent) g.parent = reorg::GoalId{*parent};
  g.state = st;
  return g;
}

Params object(const char* id, double x, double y) {
  return {{"object", reorg::Value{std::string{id}}}, {"position", reorg::Value{reorg::Point{x, y}}}};
}

Model ied_model() {
  Model m{"laptop", 0, console_vocabulary("ied"), "config/organizations/ied.yaml"};
  m.on_replica({"r1", 7, true, true}, 0);
  m.on_goal({7, goal(1, "MonitorIEDs", std::nullopt)}, 0);
  m.on_goal({7, goal(2, "InteractWithUser", 1)}, 0);
  m.settle(0);
  return m;
}

// Two requests: object-1 at (4, 6), object-2 at (20, 3).
void two_requests(Model& m) {
  m.on_goal({7, goal(10, "IdentifyObject", 1, object("object-1", 4, 6))}, 100);
  m.on_goal({7, goal(11, "HumanIdentification", 10, object("object-1", 4, 6))}, 100);
  m.on_goal({7, goal(12, "IdentifyObject", 1, object("object-2", 20, 3))}, 100);
  m.on_goal({7, goal(13, "HumanIdentification", 12, object("object-2", 20, 3))}, 100);
  m.settle(100);
}

template <typename T>
T parsed(std::string_view line) {
  auto c = parse_command(line);
  EXPECT_TRUE(c.has_value()) << line << ": " << (c ? "" : c.error().message);
  if (!c || !std::holds_alternative<T>(*c)) {
    ADD_FAILURE() << line << " parsed as another command";
    return T{};
  }
  return std::get<T>(*c);
}

std::string error_of(std::string_view line) {
  auto c = parse_command(line);
  EXPECT_FALSE(c.has_value()) << line << " parsed";
  return c ? std::string{} : c.error().message;
}

TEST(ConsoleScriptParser, WaitForms) {
  auto w = parsed<WaitCmd>("wait PatrolArea 3");
  EXPECT_EQ(w.what, WaitCmd::What::kActive);
  EXPECT_EQ(w.goal_class, "PatrolArea");
  EXPECT_EQ(w.count, 3U);
  EXPECT_FALSE(w.within_ms);
  w = parsed<WaitCmd>("wait achieved DefuseIED 2 within 90000");
  EXPECT_EQ(w.what, WaitCmd::What::kAchieved);
  EXPECT_EQ(w.goal_class, "DefuseIED");
  EXPECT_EQ(w.count, 2U);
  EXPECT_EQ(w.within_ms, 90000);
  w = parsed<WaitCmd>("wait request object-3 within 5");
  EXPECT_EQ(w.what, WaitCmd::What::kRequest);
  EXPECT_EQ(w.text, "object-3");
  EXPECT_EQ(parsed<WaitCmd>("wait request").text, "");
  w = parsed<WaitCmd>("wait objects 4");
  EXPECT_EQ(w.what, WaitCmd::What::kObjects);
  EXPECT_EQ(w.count, 4U);
  w = parsed<WaitCmd>("wait event agent patroller-2 lost within 3000");
  EXPECT_EQ(w.what, WaitCmd::What::kEvent);
  EXPECT_EQ(w.text, "agent patroller-2 lost");
  EXPECT_EQ(w.within_ms, 3000);
}

TEST(ConsoleScriptParser, BadWaitsSayWhatWasExpected) {
  EXPECT_NE(error_of("wait").find("too few arguments"), std::string::npos);
  EXPECT_NE(error_of("wait PatrolArea 0").find("count '0'"), std::string::npos);
  EXPECT_NE(error_of("wait PatrolArea 2 within").find("'within' needs a number"), std::string::npos);
  EXPECT_NE(error_of("wait PatrolArea within soon").find("'within soon'"), std::string::npos);
  EXPECT_NE(error_of("wait event").find("needs the text"), std::string::npos);
  EXPECT_NE(error_of("wait objects").find("needs a count"), std::string::npos);
  EXPECT_NE(error_of("wait achieved").find("needs a goal class"), std::string::npos);
  EXPECT_NE(error_of("wait PatrolArea 2 3").find("too many arguments"), std::string::npos);
}

TEST(ConsoleScriptParser, AnswerAndAutoanswer) {
  auto a = parsed<AnswerCmd>("answer object-2 ied within 20000");
  EXPECT_EQ(a.object, "object-2");
  EXPECT_TRUE(a.ied);
  EXPECT_EQ(a.within_ms, 20000);
  EXPECT_FALSE(parsed<AnswerCmd>("answer next inert").ied);
  EXPECT_NE(error_of("answer object-2 maybe").find("neither ied nor inert"), std::string::npos);
  EXPECT_NE(error_of("answer object-2").find("too few"), std::string::npos);
  auto r = parsed<AutoAnswerCmd>("autoanswer ied near 4,6 1.5");
  EXPECT_FALSE(r.off);
  EXPECT_TRUE(r.ied);
  ASSERT_TRUE(r.near);
  EXPECT_EQ(r.near->x, 4.0);
  EXPECT_EQ(r.radius_m, 1.5);
  EXPECT_EQ(parsed<AutoAnswerCmd>("autoanswer inert near 1,2").radius_m, 1.0);
  EXPECT_FALSE(parsed<AutoAnswerCmd>("autoanswer inert").near);
  EXPECT_TRUE(parsed<AutoAnswerCmd>("autoanswer off").off);
  EXPECT_NE(error_of("autoanswer ied at 4,6").find("'at' is not 'near'"), std::string::npos);
  EXPECT_NE(error_of("autoanswer ied near 4;6").find("is not x,y"), std::string::npos);
  EXPECT_NE(error_of("autoanswer ied near 4,6 -1").find("radius"), std::string::npos);
  EXPECT_NE(error_of("autoanswer").find("too few"), std::string::npos);
  // Listed in help, with their usage.
  EXPECT_NE(help_text("answer")->find("answer OBJECT|next ied|inert"), std::string::npos);
  EXPECT_NE(help_text("autoanswer")->find("near X,Y"), std::string::npos);
  EXPECT_NE(help_text("")->find("wait achieved CLASS"), std::string::npos);
  EXPECT_FALSE(is_sent(Command{AnswerCmd{}}));
}

TEST(ConsoleScriptWait, ConditionsOnTheModel) {
  Model m = ied_model();
  auto progress = [&](std::string_view line) { return WaitProgress::start(m, parsed<WaitCmd>(line)); };
  const auto active = progress("wait HumanIdentification 2");
  const auto achieved = progress("wait achieved HumanIdentification");
  const auto request = progress("wait request object-2");
  const auto any = progress("wait request");
  const auto objects = progress("wait objects 2");
  const auto event = progress("wait event identification requested: object-2");
  for (const auto* w : {&active, &achieved, &request, &any, &objects, &event}) EXPECT_FALSE(w->met(m));
  EXPECT_EQ(active.describe(m), "2 Active HumanIdentification goal(s) (there are 0)");
  two_requests(m);
  EXPECT_TRUE(active.met(m));
  EXPECT_TRUE(request.met(m));
  EXPECT_TRUE(any.met(m));
  EXPECT_TRUE(objects.met(m));
  EXPECT_TRUE(event.met(m));
  EXPECT_FALSE(achieved.met(m));
  // An event before the wait started does not count.
  EXPECT_FALSE(progress("wait event identification requested: object-2").met(m));
  m.on_goal({7, goal(11, "HumanIdentification", 10, object("object-1", 4, 6), GoalState::kAchieved)}, 200);
  m.settle(200);
  EXPECT_TRUE(achieved.met(m));
  EXPECT_EQ(achieved.describe(m), "1 achieved HumanIdentification goal(s) (there are 1)");
  EXPECT_FALSE(progress("wait request object-1").met(m));  // answered: no longer pending
}

TEST(ConsoleScriptAnswers, RulesAnswerEachRequestOnceInOrder) {
  Model m = ied_model();
  AutoAnswers rules;
  EXPECT_TRUE(rules.due(m).empty());
  two_requests(m);
  rules.add(parsed<AutoAnswerCmd>("autoanswer ied near 20,3 1"));
  auto due = rules.due(m);
  ASSERT_EQ(due.size(), 1U);  // object-1 at (4, 6) is outside the rule
  EXPECT_EQ(due[0].first.object, "object-2");
  EXPECT_EQ(due[0].first.goal, 13U);
  EXPECT_TRUE(due[0].second);
  EXPECT_TRUE(rules.due(m).empty());  // once
  rules.add(parsed<AutoAnswerCmd>("autoanswer inert"));
  due = rules.due(m);
  ASSERT_EQ(due.size(), 1U);
  EXPECT_EQ(due[0].first.object, "object-1");
  EXPECT_FALSE(due[0].second);
  // A new request after `off` waits; the first matching rule answers.
  rules.add(parsed<AutoAnswerCmd>("autoanswer off"));
  m.on_goal({7, goal(20, "IdentifyObject", 1, object("object-3", 9, 9))}, 300);
  m.on_goal({7, goal(21, "HumanIdentification", 20, object("object-3", 9, 9))}, 300);
  EXPECT_TRUE(rules.due(m).empty());
  rules.add(parsed<AutoAnswerCmd>("autoanswer ied near 9,9 0.5"));
  rules.add(parsed<AutoAnswerCmd>("autoanswer inert"));
  due = rules.due(m);
  ASSERT_EQ(due.size(), 1U);
  EXPECT_TRUE(due[0].second);
}

TEST(ConsoleScriptAnswers, PendingRequestSkipsAnsweredOnes) {
  Model m = ied_model();
  two_requests(m);
  EXPECT_EQ(pending_request(m, "next")->object, "object-1");
  EXPECT_EQ(pending_request(m, "next", {11})->object, "object-2");
  EXPECT_EQ(pending_request(m, "object-2")->goal, 13U);
  EXPECT_FALSE(pending_request(m, "object-9"));
}

TEST(ConsoleScript, LocationsNameTheFileAndLine) {
  EXPECT_EQ(script_location("demo.script", 7), "demo.script:7");
  EXPECT_EQ(script_location("", 2), "--exec command 2");
}

}  // namespace
}  // namespace cadre::console
