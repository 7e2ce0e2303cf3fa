// cadre::dds against real Cyclone DDS on loopback: the error seam, domains and config,
// waitsets, loans, instance states, transient-local history.
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "cadre/agents.h"
#include "cadre/commands.h"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/error.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/testing/dds_domain.hpp"
#include "component_support.hpp"

namespace cadre::component {
namespace {

using namespace cadre::dds;

OwnedSample<cadre_AgentState> agent_sample(const char* id, std::uint64_t heartbeat) {
  OwnedSample<cadre_AgentState> s{cadre_AgentState_desc};
  s->agent_id = dds_string_dup(id);
  s->heartbeat = heartbeat;
  return s;
}

class DdsLayer : public ::testing::Test {
 protected:
  void SetUp() override {
    auto pp = Participant::create(domain_);
    ASSERT_TRUE(pp) << pp.error().message;
    pp_.emplace(std::move(*pp));
    auto topic = Topic<cadre_AgentState>::create(*pp_, topic_name_, cadre_AgentState_desc, profiles::state_topic());
    ASSERT_TRUE(topic) << topic.error().message;
    topic_.emplace(std::move(*topic));
    auto ws = Waitset::create(*pp_);
    ASSERT_TRUE(ws) << ws.error().message;
    ws_.emplace(std::move(*ws));
  }
  void TearDown() override {
    ws_.reset();
    topic_.reset();
    pp_.reset();
  }

  Reader<cadre_AgentState> make_reader() {
    auto rd = Reader<cadre_AgentState>::create(*pp_, *topic_);
    EXPECT_TRUE(rd) << rd.error().message;
    return std::move(*rd);
  }
  Writer<cadre_AgentState> make_writer(const Qos& qos = Qos{}.autodispose(false)) {
    auto wr = Writer<cadre_AgentState>::create(*pp_, *topic_, qos);
    EXPECT_TRUE(wr) << wr.error().message;
    return std::move(*wr);
  }
  ReadCondition attach_data(const Reader<cadre_AgentState>& rd) {
    auto rc = ReadCondition::create(rd.handle(), DDS_ANY_STATE);
    EXPECT_TRUE(rc) << rc.error().message;
    EXPECT_TRUE(ws_->attach(rc->handle(), 1));
    return std::move(*rc);
  }

  const std::uint32_t domain_ = testing::unique_domain_id();
  const std::string topic_name_ = testing::unique_topic_name("cadre/agents");
  std::optional<Participant> pp_;
  std::optional<Topic<cadre_AgentState>> topic_;
  std::optional<Waitset> ws_;
};

TEST(DdsErrorSeam, TranslatesReturnCodesIntoErrorCodes) {
  EXPECT_TRUE(check(DDS_RETCODE_OK, "ok"));
  EXPECT_EQ(check_value(7, "count").value(), 7);
  EXPECT_EQ(error_code_of(DDS_RETCODE_BAD_PARAMETER), ErrorCode::kInvalidInput);
  EXPECT_EQ(error_code_of(DDS_RETCODE_ALREADY_DELETED), ErrorCode::kNotFound);
  EXPECT_EQ(error_code_of(DDS_RETCODE_PRECONDITION_NOT_MET), ErrorCode::kConflict);
  EXPECT_EQ(error_code_of(DDS_RETCODE_OUT_OF_RESOURCES), ErrorCode::kTooLarge);
  EXPECT_EQ(error_code_of(DDS_RETCODE_TIMEOUT), ErrorCode::kIo);
  EXPECT_EQ(error_code_of(DDS_RETCODE_ERROR), ErrorCode::kInternal);
  auto r = check(DDS_RETCODE_TIMEOUT, "dds_write(cadre/agents)");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "dds_write(cadre/agents): Timeout (rc -10)");
}

TEST(DdsDomain, TestsRunOnTheLoopbackConfigAndTheirOwnDomain) {
  const std::uint32_t a = testing::unique_domain_id();
  const std::uint32_t b = testing::unique_domain_id();
  EXPECT_NE(a, b);
  EXPECT_GE(a, 1u);
  EXPECT_LE(a, testing::kMaxTestDomainId);
  const char* uri = std::getenv("CYCLONEDDS_URI");
  ASSERT_NE(uri, nullptr);
  EXPECT_EQ(std::string{uri}, "file://" + testing::loopback_config_path());
  EXPECT_TRUE(std::ifstream{testing::loopback_config_path()}.good());
}

TEST(DdsDomain, AnExplicitConfigIsSharedByItsParticipantsAndRefusedWhenItDiffers) {
  const std::uint32_t domain = testing::unique_domain_id();
  std::stringstream xml;
  xml << std::ifstream{testing::loopback_config_path()}.rdbuf();
  ParticipantOptions with_config;
  with_config.config = xml.str();
  ParticipantOptions other_config;
  other_config.config = "file://" + testing::loopback_config_path();
  auto first = Participant::create(domain, with_config);
  ASSERT_TRUE(first) << first.error().message;
  auto second = Participant::create(domain, with_config);
  ASSERT_TRUE(second) << second.error().message;
  auto other = Participant::create(domain, other_config);
  ASSERT_FALSE(other);
  EXPECT_EQ(other.error().code, ErrorCode::kConflict);
  ASSERT_TRUE(first->reset());
  ASSERT_TRUE(second->reset());
  auto again = Participant::create(domain, other_config);
  EXPECT_TRUE(again) << again.error().message;  // the domain went with its last participant
}

TEST_F(DdsLayer, WritingWithADeletedWriterIsAnErrorNotACrash) {
  auto pp = Participant::create(domain_);
  ASSERT_TRUE(pp);
  auto topic = Topic<cadre_AgentState>::create(*pp, topic_name_, cadre_AgentState_desc, profiles::state_topic());
  ASSERT_TRUE(topic);
  auto writer = Writer<cadre_AgentState>::create(*pp, *topic);
  ASSERT_TRUE(writer);
  ASSERT_TRUE(pp->reset());  // deletes the writer with its participant

  auto r = writer->write(*agent_sample("r1", 1));
  ASSERT_FALSE(r);
  EXPECT_TRUE(r.error().code == ErrorCode::kNotFound || r.error().code == ErrorCode::kInvalidInput)
      << r.error().message;
  EXPECT_NE(r.error().message.find("dds_write(" + topic_name_ + ")"), std::string::npos) << r.error().message;
  EXPECT_FALSE(writer->dispose(*agent_sample("r1", 1)));
  EXPECT_FALSE(writer->set_strength(3));
  EXPECT_FALSE(writer->matched_readers());
}

TEST_F(DdsLayer, TakingFromADeletedReaderIsAnErrorNotACrash) {
  auto reader = make_reader();
  ASSERT_TRUE(reader.reset());
  auto loan = reader.take();
  ASSERT_FALSE(loan);
  EXPECT_NE(loan.error().message.find("dds_take"), std::string::npos) << loan.error().message;
}

TEST_F(DdsLayer, ATopicWithAnotherTypesDescriptorIsRejected) {
  auto topic = Topic<cadre_Ack>::create(*pp_, testing::unique_topic_name("acks"), cadre_AgentState_desc);
  ASSERT_FALSE(topic);
  EXPECT_EQ(topic.error().code, ErrorCode::kInvalidInput);
}

TEST_F(DdsLayer, AParticipantWithManualLivelinessIsRefusedWithAnError) {
  // Participant QoS liveliness must be AUTOMATIC: Cyclone refuses anything else.
  auto qos = Qos{}.liveliness(LivelinessKind::kManualByTopic, 100ms);
  const dds_entity_t h = dds_create_participant(domain_, qos.get(), nullptr);
  auto r = check_value(h, "dds_create_participant");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, ErrorCode::kInvalidInput);
}

TEST_F(DdsLayer, WaitsetReturnsTheWakeTokenWhenWokenFromAnotherThread) {
  std::thread waker{[this] { EXPECT_TRUE(ws_->wake()); }};
  auto fired = ws_->wait(kTimeout);
  waker.join();
  ASSERT_TRUE(fired) << fired.error().message;
  ASSERT_EQ(fired->size(), 1u);
  EXPECT_EQ(fired->front(), Waitset::kWakeToken);
  auto again = ws_->wait(1ms);  // the wake was consumed
  ASSERT_TRUE(again);
  EXPECT_TRUE(again->empty());
}

TEST_F(DdsLayer, WaitsetRefusesTheReservedToken) {
  auto reader = make_reader();
  auto rc = ReadCondition::create(reader.handle());
  ASSERT_TRUE(rc);
  EXPECT_FALSE(ws_->attach(rc->handle(), Waitset::kWakeToken));
}

TEST_F(DdsLayer, AReaderGetsWhatAWriterWroteThroughAReadCondition) {
  auto reader = make_reader();
  auto rc = attach_data(reader);
  auto writer = make_writer();
  ASSERT_TRUE(writer.write(*agent_sample("r1", 5)));
  auto got = take_first(reader, *ws_, rc, [](const SampleRef<cadre_AgentState>& s) -> std::optional<std::uint64_t> {
    if (s.valid() && std::string_view{s->agent_id} == "r1") return s->heartbeat;
    return std::nullopt;
  });
  ASSERT_TRUE(got);
  EXPECT_EQ(*got, 5u);
}

TEST_F(DdsLayer, AnExplicitDisposeIsSeenAsNotAliveDisposed) {
  auto reader = make_reader();
  auto rc = attach_data(reader);
  auto writer = make_writer();
  auto publication = writer.publication_handle();
  ASSERT_TRUE(publication);
  ASSERT_TRUE(writer.write(*agent_sample("r1", 1)));
  ASSERT_TRUE(take_first(reader, *ws_, rc, [](const SampleRef<cadre_AgentState>& s) -> std::optional<bool> {
    if (s.valid()) return true;
    return std::nullopt;
  }));

  ASSERT_TRUE(writer.dispose(*agent_sample("r1", 0)));
  auto state = take_first(reader, *ws_, rc, [](const SampleRef<cadre_AgentState>& s) -> std::optional<InstanceState> {
    if (!s.valid() && std::string_view{s->agent_id} == "r1") return s.instance_state();  // the key is there
    return std::nullopt;
  });
  ASSERT_TRUE(state);
  EXPECT_EQ(*state, InstanceState::kDisposed);
}

TEST_F(DdsLayer, UnregisteringWithAutodisposeOffIsSeenAsNoWriters) {
  auto reader = make_reader();
  auto rc = attach_data(reader);
  auto writer = make_writer(Qos{}.autodispose(false));
  ASSERT_TRUE(writer.write(*agent_sample("r2", 1)));
  // Taken first: an instance-state change to a sample still unread changes that sample's
  // state instead of producing an invalid sample.
  ASSERT_TRUE(take_first(reader, *ws_, rc, [](const SampleRef<cadre_AgentState>& s) -> std::optional<bool> {
    if (s.valid()) return true;
    return std::nullopt;
  }));
  ASSERT_TRUE(writer.unregister(*agent_sample("r2", 0)));
  auto state = take_first(reader, *ws_, rc, [](const SampleRef<cadre_AgentState>& s) -> std::optional<InstanceState> {
    if (!s.valid()) return s.instance_state();
    return std::nullopt;
  });
  ASSERT_TRUE(state);
  EXPECT_EQ(*state, InstanceState::kNoWriters);
}

TEST_F(DdsLayer, ATransientLocalLateJoinerGetsTheLastSampleOfEachInstance) {
  auto writer = make_writer();
  ASSERT_TRUE(writer.write(*agent_sample("r1", 1)));
  ASSERT_TRUE(writer.write(*agent_sample("r1", 2)));
  ASSERT_TRUE(writer.write(*agent_sample("r2", 7)));

  auto late = make_reader();  // created after every write
  auto rc = attach_data(late);
  std::map<std::string, std::vector<std::uint64_t>> got;
  ASSERT_TRUE(wait_until(*ws_, [&] {
    auto loan = late.take_from(rc.handle());
    if (!loan) return false;
    for (const auto& s : *loan) {
      if (s.valid()) got[s->agent_id].push_back(s->heartbeat);
    }
    return got.size() == 2;
  }));
  EXPECT_EQ(got["r1"], (std::vector<std::uint64_t>{2}));  // keep-last 1: only the latest
  EXPECT_EQ(got["r2"], (std::vector<std::uint64_t>{7}));
}

TEST_F(DdsLayer, LoansOfDifferentBatchSizesFromOneReaderAreSafe) {
  auto reader = make_reader();
  auto rc = attach_data(reader);
  auto writer = make_writer();
  for (int i = 0; i < 10; ++i) {
    const std::string id = "r" + std::to_string(i);
    ASSERT_TRUE(writer.write(*agent_sample(id.c_str(), 1)));
  }
  ASSERT_TRUE(wait_until(*ws_, [&] {
    auto loan = reader.read(kMaxBatch);  // the reader's cached loan buffer grows to kMaxBatch
    return loan && loan->size() == 10;
  }));
  {
    auto one = reader.read(1);  // a smaller batch after a larger one must not overflow
    ASSERT_TRUE(one);
    EXPECT_EQ(one->size(), 1u);
    auto outstanding = reader.read(3);  // a second loan while the first is out
    ASSERT_TRUE(outstanding);
    EXPECT_EQ(outstanding->size(), 3u);
  }
  auto all = reader.take(64);
  ASSERT_TRUE(all);
  EXPECT_EQ(all->size(), 10u);
  Loan<cadre_AgentState> moved = std::move(*all);
  EXPECT_EQ(moved.size(), 10u);
  EXPECT_EQ(all->size(), 0u);  // NOLINT: the moved-from loan is empty and returns nothing
}

TEST_F(DdsLayer, MatchedCountsSeeTheOtherSide) {
  auto reader = make_reader();
  auto writer = make_writer();
  ASSERT_TRUE(wait_until(*ws_, [&] {
    auto w = writer.matched_readers();
    auto r = reader.matched_writers();
    return w && r && *w == 1 && *r == 1;
  }));
  auto pubs = reader.matched_publications();
  ASSERT_TRUE(pubs);
  ASSERT_EQ(pubs->size(), 1u);
  EXPECT_EQ(pubs->front(), writer.publication_handle().value());
  auto acked = writer.wait_for_acks(kTimeout);
  ASSERT_TRUE(acked);
  EXPECT_TRUE(*acked);
}

}  // namespace
}  // namespace cadre::component
