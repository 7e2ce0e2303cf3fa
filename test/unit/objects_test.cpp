// The team's object table (objects.hpp), issue 13: a carried object is followed by the reports
// that name it, a report near where it is now is that object (never raised again), and the
// bridges' position uncertainty (position_sigma) widens the gate and weighs the estimate.
#include "cadre/reorg/objects.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace cadre::reorg {
namespace {

ObjectPolicy policy() {
  ObjectPolicy p;
  p.report = EventClassId{"identify"};
  p.id_param = "object";
  p.position_param = "position";
  p.gate_m = 3.0;
  return p;
}

AppEvent report(const std::string& id, double x, double y, std::optional<double> sigma = std::nullopt) {
  AppEvent e{EventClassId{"identify"}, {{"object", Value{id}}, {"position", Value{Point{x, y}}}}, GoalId{5}};
  if (sigma) e.params.emplace("position_sigma", Value{*sigma});
  return e;
}

TEST(ObjectTable, ACarriedObjectFollowsTheReportsThatNameItAndIsNeverRaisedAgain) {
  ObjectTable t{policy()};
  auto first = t.associate(report("patroller-1.1-1", 4.0, 6.0), "bridge/patroller-1");
  ASSERT_TRUE(first);
  ASSERT_TRUE(first->event);
  EXPECT_EQ(first->object, "object-1");
  // Its carrier says where it has it now, 8 m away: that object, moved; nothing raised.
  auto carried = t.associate(report("object-1", 12.0, 6.0), "bridge/defuser-1");
  ASSERT_TRUE(carried);
  EXPECT_TRUE(carried->merged);
  EXPECT_FALSE(carried->event);
  EXPECT_EQ(carried->object, "object-1");
  const TrackedObject& o = t.objects().begin()->second;
  EXPECT_EQ(o.position.x, 12.0);
  EXPECT_EQ(o.last_reporter, "bridge/defuser-1");
  EXPECT_NE(carried->log.find("names object-1"), std::string::npos) << carried->log;
  // A patroller sees it on the carrier, far from where it was found: the same object.
  auto seen = t.associate(report("patroller-2.1-4", 12.8, 6.5), "bridge/patroller-2");
  ASSERT_TRUE(seen);
  EXPECT_TRUE(seen->merged);
  EXPECT_EQ(seen->object, "object-1");
  // Dropped in the safe zone (the carrier's last report): a later sighting there is still it.
  ASSERT_TRUE(t.associate(report("object-1", 18.0, 1.0), "bridge/defuser-1"));
  auto again = t.associate(report("patroller-3.9-1", 17.0, 1.5), "bridge/patroller-3");
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->merged);
  EXPECT_EQ(t.objects().size(), 1U);
  EXPECT_EQ(t.merged(), 4U);
  // A name the table does not hold is a robot's own id: the gate decides.
  auto other = t.associate(report("object-7", 40.0, 40.0), "bridge/patroller-1");
  ASSERT_TRUE(other);
  ASSERT_TRUE(other->event);
  EXPECT_EQ(other->object, "object-2");
}

TEST(ObjectTable, PositionSigmaWidensTheGateWeighsTheEstimateAndIsConsumed) {
  ObjectTable t{policy()};
  auto first = t.associate(report("p1-1", 0.0, 0.0, 1.5), "bridge/patroller-1");
  ASSERT_TRUE(first && first->event);
  EXPECT_FALSE(first->event->params.contains("position_sigma")) << "the goal model never sees it";
  EXPECT_EQ(t.objects().begin()->second.sigma_m, 1.5);
  // 4 m off: beyond gate_m (3) but within 3 sigma of the combined uncertainty (3 x 2.1 = 6.4 m).
  auto near = t.associate(report("p2-1", 4.0, 0.0, 1.5), "bridge/patroller-2");
  ASSERT_TRUE(near);
  EXPECT_TRUE(near->merged);
  const TrackedObject& o = t.objects().begin()->second;
  EXPECT_NEAR(o.position.x, 2.0, 1e-9);  // equal variances: the midpoint
  EXPECT_NEAR(o.sigma_m, 1.5 / std::sqrt(2.0), 1e-9);
  // A precise report pulls the estimate further than an imprecise one would.
  ObjectTable u{policy()};
  ASSERT_TRUE(u.associate(report("a", 0.0, 0.0, 1.0), "r"));
  ASSERT_TRUE(u.associate(report("b", 2.0, 0.0, 0.25), "r"));
  EXPECT_GT(u.objects().begin()->second.position.x, 1.8);
  // Without a sigma (old senders), the gate is gate_m and reports count equally.
  ObjectTable v{policy()};
  ASSERT_TRUE(v.associate(report("a", 0.0, 0.0), "r"));
  auto far = v.associate(report("b", 4.0, 0.0, 1.5), "r");
  ASSERT_TRUE(far);
  EXPECT_FALSE(far->merged) << "the object has no sigma: gate_m alone";
  ASSERT_TRUE(v.associate(report("c", 1.0, 0.0), "r"));
  EXPECT_NEAR(v.objects().begin()->second.position.x, 0.5, 1e-9);
}

TEST(ObjectTable, ABadSigmaIsRejected) {
  ObjectTable t{policy()};
  for (double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    auto r = t.associate(report("a", 0.0, 0.0, bad), "r");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("position_sigma"), std::string::npos);
  }
  AppEvent text = report("a", 0.0, 0.0);
  text.params.emplace("position_sigma", Value{std::string{"small"}});
  EXPECT_FALSE(t.associate(text, "r"));
  AppEvent whole = report("a", 0.0, 0.0);
  whole.params.emplace("position_sigma", Value{std::int64_t{1}});
  ASSERT_TRUE(t.associate(whole, "r"));
  EXPECT_EQ(t.objects().begin()->second.sigma_m, 1.0);
}

TEST(ObjectTable, SigmaSurvivesASnapshotAndOldSnapshotsLoad) {
  ObjectTable t{policy()};
  ASSERT_TRUE(t.associate(report("a", 1.0, 2.0, 0.4), "r"));
  ASSERT_TRUE(t.associate(report("b", 30.0, 2.0), "r"));
  auto back = ObjectTable::decode(policy(), t.encode());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->objects().at(1).sigma_m, 0.4);
  EXPECT_EQ(back->objects().at(2).sigma_m, 0.0);
  EXPECT_EQ(back->digest_text(), t.digest_text());
  EXPECT_FALSE(t.encode()["objects"][1].contains("sigma")) << "unknown sigma: the entry is as before";
  auto old = nlohmann::json::parse(
      R"({"next":2,"merged":0,"objects":[{"n":1,"x":1,"y":2,"reports":1,"first_reporter":"r","last_reporter":"r"}]})");
  auto loaded = ObjectTable::decode(policy(), old);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->objects().at(1).sigma_m, 0.0);
  old["objects"][0]["sigma"] = -2;
  EXPECT_FALSE(ObjectTable::decode(policy(), old));
}

}  // namespace
}  // namespace cadre::reorg
