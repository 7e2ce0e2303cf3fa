// EXCLUSIVE ownership on the owned topics (goals, assignments, acks): the strongest live writer
// wins; when it dies the weaker writer's next write is accepted; strength changes at runtime.
#include <csignal>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/goals.h"
#include "cadre/testing/dds_domain.hpp"
#include "component_support.hpp"

namespace cadre::component {
namespace {

using namespace cadre::dds;

OwnedSample<cadre_Assignment> goal_one(const char* writer_id, std::int64_t counter) {
  OwnedSample<cadre_Assignment> s{cadre_Assignment_desc};
  s->goal_id = 1;
  s->epoch = 1;
  s->agent_id = dds_string_dup(writer_id);
  s->role_id = dds_string_dup("R");
  s->goal_class = dds_string_dup("G");
  s->potential = counter;
  return s;
}

class Ownership : public ::testing::Test {
 protected:
  void SetUp() override {
    auto pp = Participant::create(domain_);
    ASSERT_TRUE(pp) << pp.error().message;
    pp_.emplace(std::move(*pp));
    auto topic = Topic<cadre_Assignment>::create(*pp_, topic_name_, cadre_Assignment_desc, profiles::owned_topic());
    ASSERT_TRUE(topic) << topic.error().message;
    topic_.emplace(std::move(*topic));
    auto rd = Reader<cadre_Assignment>::create(*pp_, *topic_);
    ASSERT_TRUE(rd) << rd.error().message;
    reader_.emplace(std::move(*rd));
    auto ws = Waitset::create(*pp_);
    ASSERT_TRUE(ws);
    ws_.emplace(std::move(*ws));
    auto rc = ReadCondition::create(reader_->handle());
    ASSERT_TRUE(rc);
    rc_.emplace(std::move(*rc));
    ASSERT_TRUE(ws_->attach(rc_->handle(), 1));
  }
  void TearDown() override {
    rc_.reset();
    ws_.reset();
    reader_.reset();
    topic_.reset();
    pp_.reset();
  }

  Writer<cadre_Assignment> make_writer(const char* id, std::int32_t strength) {
    auto w = Writer<cadre_Assignment>::create(*pp_, *topic_, profiles::replica_writer(id, strength));
    EXPECT_TRUE(w) << w.error().message;
    return std::move(*w);
  }

  // The writers (agent_id) of the valid samples the reader accepted so far.
  std::vector<std::string> take_writers() {
    std::vector<std::string> out;
    auto loan = reader_->take();
    EXPECT_TRUE(loan);
    if (!loan) return out;
    for (const auto& s : *loan) {
      if (s.valid()) out.emplace_back(s->agent_id);
    }
    return out;
  }

  static bool contains(const std::vector<std::string>& v, const std::string& x) {
    return std::find(v.begin(), v.end(), x) != v.end();
  }

  const std::uint32_t domain_ = testing::unique_domain_id();
  const std::string topic_name_ = testing::unique_topic_name("cadre/assignments");
  std::optional<Participant> pp_;
  std::optional<Topic<cadre_Assignment>> topic_;
  std::optional<Reader<cadre_Assignment>> reader_;
  std::optional<Waitset> ws_;
  std::optional<ReadCondition> rc_;
};

TEST_F(Ownership, TheStrongerWriterWinsAndTheWeakerIsAcceptedAfterItDies) {
  auto weak = make_writer("weak", 5);
  ChildProcess strong{{CADRE_LIVELINESS_PEER, "owner", std::to_string(domain_), topic_name_, "strong", "10", "20"}};

  ASSERT_TRUE(wait_until(*ws_, [&] { return contains(take_writers(), "strong"); }))
      << "the strong writer's samples never arrived";

  // While the strong writer lives, the weak writer's samples reach the reader and are dropped.
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(weak.write(*goal_one("weak", i)));
  auto acked = weak.wait_for_acks(kTimeout);
  ASSERT_TRUE(acked && *acked) << "the reader did not acknowledge the weak samples";
  EXPECT_FALSE(contains(take_writers(), "weak")) << "a weaker writer's sample was accepted";

  const auto t0 = Clock::now();
  ASSERT_TRUE(strong.signal(SIGKILL));
  std::int64_t n = 100;
  // A standby must write again after the owner dies: nothing is back-filled.
  const bool accepted = wait_until(*ws_, [&] {
    EXPECT_TRUE(weak.write(*goal_one("weak", ++n)));
    return contains(take_writers(), "weak");
  });
  const double ms = ms_since(t0);
  ASSERT_TRUE(accepted) << "the weaker writer never took over";
  std::printf("[ measured ] weak writer (writing every ~10 ms) accepted %.1f ms after SIGKILL of the owner "
              "(owner lease: AUTOMATIC 500 ms)\n",
              ms);
}

TEST_F(Ownership, RaisingAWritersStrengthAtRuntimeHandsItOwnership) {
  auto a = make_writer("a", 10);
  auto b = make_writer("b", 5);
  ASSERT_TRUE(a.write(*goal_one("a", 1)));
  ASSERT_TRUE(wait_until(*ws_, [&] { return contains(take_writers(), "a"); }));
  ASSERT_TRUE(b.write(*goal_one("b", 1)));
  EXPECT_FALSE(contains(take_writers(), "b"));  // local delivery is synchronous

  ASSERT_TRUE(b.set_strength(20));
  ASSERT_TRUE(wait_until(*ws_, [&] {
    EXPECT_TRUE(b.write(*goal_one("b", 2)));
    return contains(take_writers(), "b");
  }));
  ASSERT_TRUE(a.write(*goal_one("a", 2)));
  EXPECT_FALSE(contains(take_writers(), "a")) << "the now weaker writer still owns the instance";
}

}  // namespace
}  // namespace cadre::component
