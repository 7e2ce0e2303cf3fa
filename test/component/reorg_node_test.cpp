// ReorgNode in this process, on real Cyclone DDS (loopback, a domain of its own), alone (a Raft
// cluster of one) or with two more replicas in threads: a laptop agent announced by the test gets
// the initial goal; bad samples (an unknown agent type,
// possesses outside [0, 1], an unknown event class or goal, an oversized string, a duplicated
// sequence number) are rejected with a logged reason or an ack that names it, and change nothing
// else; a replica whose loop hangs loses its liveliness (its liveliness thread stops asserting) and
// regains it when the loop goes on. The node runs in a thread; the test side asserts its own
// liveliness while it waits.
#include <atomic>
#include <mutex>
#include <thread>

#include "cadre/dds/liveliness.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/config/loader.hpp"
#include "cadre/reorg/dds/mapping.hpp"
#include "cadre/reorg/dds/reorg_node.hpp"
#include "cadre/testing/dds_domain.hpp"
#include "component_support.hpp"

namespace cadre::component {
namespace {

namespace wire = reorg::wire;
using reorg::AgentId;

class ReorgNodeTest : public ::testing::Test {
 protected:
  void SetUp() override {
    domain_ = testing::unique_domain_id();
    char tmpl[] = "/tmp/cadre-reorg-node-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    auto c = replica_config("r1", cluster_, "");
    ASSERT_TRUE(c) << c.error().message;
    ASSERT_TRUE(node_.configure(std::move(*c)));
    // hang_ holds the node's loop after an iteration, as a deadlocked or stuck loop would.
    runner_ = std::thread{[this] {
      run_result_ = node_.run(stop_, [this] {
        while (hang_.load() && !stop_.load()) std::this_thread::sleep_for(10ms);
      }).has_value();
    }};

    auto pp = dds::Participant::create(domain_, named("reorg-node-test"));
    ASSERT_TRUE(pp) << pp.error().message;
    pp_.emplace(std::move(*pp));
    auto at = dds::Topic<cadre_AgentState>::create(*pp_, dds::kAgentsTopic, cadre_AgentState_desc,
                                                   dds::profiles::state_topic());
    auto et = dds::Topic<cadre_Event>::create(*pp_, dds::kEventsTopic, cadre_Event_desc, dds::profiles::queue_topic());
    auto st = dds::Topic<cadre_Assignment>::create(*pp_, dds::kAssignmentsTopic, cadre_Assignment_desc,
                                                   dds::profiles::owned_topic());
    auto kt = dds::Topic<cadre_Ack>::create(*pp_, dds::kAcksTopic, cadre_Ack_desc, dds::profiles::owned_topic());
    ASSERT_TRUE(at && et && st && kt);
    agents_topic_.emplace(std::move(*at));
    events_topic_.emplace(std::move(*et));
    assignments_topic_.emplace(std::move(*st));
    acks_topic_.emplace(std::move(*kt));
    auto ew = dds::Writer<cadre_Event>::create(*pp_, *events_topic_, dds::profiles::sender_writer("bridge/test"));
    auto ar = dds::Reader<cadre_Assignment>::create(*pp_, *assignments_topic_);
    auto kr = dds::Reader<cadre_Ack>::create(*pp_, *acks_topic_);
    ASSERT_TRUE(ew && ar && kr);
    events_.emplace(std::move(*ew));
    assignments_.emplace(std::move(*ar));
    acks_.emplace(std::move(*kr));
    auto ws = dds::Waitset::create(*pp_);
    ASSERT_TRUE(ws);
    ws_.emplace(std::move(*ws));
  }
  void TearDown() override {
    hang_.store(false);
    stop_.store(true);
    if (runner_.joinable()) runner_.join();
    EXPECT_TRUE(run_result_) << "the node's loop failed";
    node_.shutdown();
    if (!HasFailure()) (void)std::system(("rm -rf '" + dir_ + "'").c_str());
  }

  // A replica of the IED organization in this test's domain and folder; its log lines go to
  // log_, after `prefix`.
  Result<reorg::node::NodeConfig> replica_config(const std::string& id, const std::vector<std::string>& replicas,
                                                 const std::string& prefix) {
    auto org = reorg::config::load_organization(std::string{CADRE_SOURCE_DIR} + "/config/organizations/ied.yaml");
    if (!org) return std::unexpected(org.error());
    reorg::node::NodeConfig c{.org = *org};
    c.replica_id = id;
    c.replicas = replicas;
    c.lease_ms = 500;
    c.journal_path = dir_ + "/" + id + ".db";
    c.domain_id = domain_;
    c.kept_final_goals = kept_final_goals_;
    c.log = [this, prefix](const std::string& line) {
      std::lock_guard lock{mu_};
      log_.push_back(prefix + line);
    };
    return c;
  }

  // Another replica of this test's domain, running in a thread of its own until stop().
  struct Running {
    reorg::node::ReorgNode node;
    std::atomic<bool> stop_flag{false};
    bool ok = true;
    std::thread runner;
    // Whether run() returned without an error.
    bool stop() {
      stop_flag.store(true);
      if (runner.joinable()) runner.join();
      node.shutdown();
      return ok;
    }
    ~Running() { (void)stop(); }
  };
  std::unique_ptr<Running> start_replica(const std::string& id) {
    auto c = replica_config(id, cluster_, id + ": ");
    if (!c) {
      ADD_FAILURE() << c.error().message;
      return nullptr;
    }
    auto r = std::make_unique<Running>();
    if (auto ok = r->node.configure(std::move(*c)); !ok) {
      ADD_FAILURE() << ok.error().message;
      return nullptr;
    }
    r->runner = std::thread{[p = r.get()] { p->ok = p->node.run(p->stop_flag).has_value(); }};
    return r;
  }

  // An agent of this test: its own writer (MANUAL_BY_PARTICIPANT liveliness, asserted in pump()).
  void announce(const reorg::Agent& a) {
    auto w = dds::Writer<cadre_AgentState>::create(*pp_, *agents_topic_,
                                                   dds::profiles::liveliness_writer(a.id.value(), 500ms));
    ASSERT_TRUE(w) << w.error().message;
    ASSERT_TRUE(w->write(*wire::to_wire(wire::AgentStateMessage{a, {}, wire::agent_status::kReady, 1})));
    state_writers_.push_back(std::move(*w));
  }
  void send(std::uint64_t seq, reorg::AppEvent e) {
    ASSERT_TRUE(events_->write(*wire::to_wire(wire::EventMessage{wire::SenderId{"bridge/test"}, seq, std::move(e)})));
  }

  // Takes assignments and acks, keeps liveliness, until pred() holds (bounded).
  bool pump(const std::function<bool()>& pred) {
    const auto deadline = Clock::now() + kTimeout;
    for (;;) {
      (void)pp_->assert_liveliness();
      (void)assignments_->for_each_taken([&](auto s) {
        if (!s.valid()) return;
        if (auto m = wire::from_wire(s.data())) assigned_[m->assignment.goal.value] = *m;
      });
      (void)acks_->for_each_taken([&](auto s) {
        if (!s.valid()) return;
        if (auto m = wire::from_wire(s.data()); m && m->source.value() == "bridge/test") acks_seen_.push_back(*m);
      });
      if (pred()) return true;
      if (Clock::now() >= deadline) return false;
      std::this_thread::sleep_for(20ms);
    }
  }
  bool logged(const std::string& needle) {
    std::lock_guard lock{mu_};
    return std::any_of(log_.begin(), log_.end(), [&](const std::string& l) { return l.find(needle) != std::string::npos; });
  }
  std::string log_text() {
    std::lock_guard lock{mu_};
    std::string s;
    for (const auto& l : log_) s += l + "\n";
    return s;
  }
  std::uint64_t goal_of(const std::string& cls) const {
    for (const auto& [g, m] : assigned_) {
      if (m.goal_class.value() == cls) return g;
    }
    return 0;
  }

  std::size_t kept_final_goals_ = 4096;  // set before SetUp (ReorgNodeFinalGoalsTest)
  std::vector<std::string> cluster_{"r1"};  // the Raft members; set before SetUp (ReorgNodeClusterTest)
  std::uint32_t domain_ = 0;
  std::string dir_;
  reorg::node::ReorgNode node_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> hang_{false};
  bool run_result_ = true;
  std::thread runner_;
  std::mutex mu_;
  std::vector<std::string> log_;
  std::optional<dds::Participant> pp_;
  std::optional<dds::Topic<cadre_AgentState>> agents_topic_;
  std::optional<dds::Topic<cadre_Event>> events_topic_;
  std::optional<dds::Topic<cadre_Assignment>> assignments_topic_;
  std::optional<dds::Topic<cadre_Ack>> acks_topic_;
  std::vector<dds::Writer<cadre_AgentState>> state_writers_;
  std::optional<dds::Writer<cadre_Event>> events_;
  std::optional<dds::Reader<cadre_Assignment>> assignments_;
  std::optional<dds::Reader<cadre_Ack>> acks_;
  std::optional<dds::Waitset> ws_;
  std::map<std::uint64_t, wire::AssignmentMessage> assigned_;
  std::vector<wire::AckMessage> acks_seen_;
};

reorg::Agent laptop() {
  return {AgentId{"laptop"},
          {reorg::AgentTypeId{"Laptop"}},
          {{reorg::CapabilityId{"Communication"}, 1.0},
           {reorg::CapabilityId{"UserInterface"}, 1.0},
           {reorg::CapabilityId{"AreaDivisionAlgorithm"}, 1.0},
           {reorg::CapabilityId{"HumanIdentificationDisplay"}, 1.0}},
          {}};
}

TEST_F(ReorgNodeTest, AnAnnouncedLaptopGetsTheInitialGoalFromTheNewPrimary) {
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  const auto& a = assigned_.at(goal_of("InteractWithUser"));
  EXPECT_EQ(a.assignment.agent.value(), "laptop");
  EXPECT_TRUE(node_.primary());
  EXPECT_GE(a.epoch, 1u);  // the Raft term (a cluster of one leads in the bootstrap's term)
  EXPECT_EQ(a.epoch, node_.epoch());
}

// The leader publishes the team's object table on cadre/objects: two reports of one thing are one
// object, named by the table (object-1); a report 6 m away is another (object-2).
TEST_F(ReorgNodeTest, TheLeaderPublishesOneObjectPerPhysicalThingOnTheObjectsTopic) {
  auto ot = dds::Topic<cadre_ObjectReport>::create(*pp_, dds::kObjectsTopic, cadre_ObjectReport_desc,
                                                   dds::profiles::state_topic());
  ASSERT_TRUE(ot) << ot.error().message;
  auto orr = dds::Reader<cadre_ObjectReport>::create(*pp_, *ot);
  ASSERT_TRUE(orr) << orr.error().message;
  std::map<std::string, wire::ObjectReportMessage> objects;
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  const reorg::GoalId interact{goal_of("InteractWithUser")};
  const reorg::Polygon square{{0, 0}, {20, 0}, {20, 20}, {0, 20}};
  send(1, reorg::AppEvent{reorg::EventClassId{"monitor"}, {{"area", square}}, interact});
  // Goals 3 MonitorArea, 4 DivideArea (replicated_test.cpp's numbering), then 5 PatrolArea.
  send(2, reorg::AppEvent{reorg::EventClassId{"patrol"}, {{"area_id", std::string{"P1"}}, {"area", square}},
                          reorg::GoalId{4}});
  auto identify = [](const std::string& name, double x, double y) {
    return reorg::AppEvent{reorg::EventClassId{"identify"},
                           {{"object", name}, {"position", reorg::Point{x, y}}},
                           reorg::GoalId{5}};
  };
  send(3, identify("test-1", 4.0, 6.0));
  send(4, identify("test-2", 5.0, 6.5));
  send(5, identify("test-1", 10.0, 6.0));
  ASSERT_TRUE(pump([&] {
    (void)orr->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      if (auto m = wire::from_wire(s.data())) objects.insert_or_assign(m->object.value(), *m);
    });
    return !acks_seen_.empty() && acks_seen_.back().applied >= 5 && objects.size() >= 2;
  })) << log_text();
  for (const auto& a : acks_seen_) EXPECT_EQ(a.rejected_seq, 0u) << a.rejected_reason;
  ASSERT_EQ(objects.size(), 2u);
  ASSERT_TRUE(objects.contains("object-1") && objects.contains("object-2"));
  EXPECT_NEAR(objects.at("object-1").position.x, 4.5, 1e-9);  // the mean of its two reports
  EXPECT_NEAR(objects.at("object-2").position.x, 10.0, 1e-9);
  EXPECT_EQ(objects.at("object-1").reported_by.value(), "test");
  EXPECT_EQ(objects.at("object-1").classification, wire::ObjectClass::kSuspicious);  // its IdentifyObject is live
  EXPECT_TRUE(logged("is object-1")) << log_text();
}

TEST_F(ReorgNodeTest, AReplicaWhoseLoopHangsLosesItsLivelinessAndRegainsItWhenItGoesOn) {
  auto rt = dds::Topic<cadre_ReplicaStatus>::create(*pp_, dds::kReplicasTopic, cadre_ReplicaStatus_desc,
                                                    dds::profiles::state_topic());
  ASSERT_TRUE(rt) << rt.error().message;
  auto rr = dds::Reader<cadre_ReplicaStatus>::create(*pp_, *rt);
  ASSERT_TRUE(rr) << rr.error().message;
  auto tracker = dds::LivelinessTracker::attach(*pp_, rr->handle());
  ASSERT_TRUE(tracker) << tracker.error().message;
  auto watch = [&](const std::function<bool()>& pred) {
    return pump([&] {
      (void)(*tracker)->poll();
      (void)rr->for_each_taken([&](auto s) {
        if (s.valid() && s->replica_id != nullptr) (*tracker)->note_sample(s.publication_handle(), s->replica_id);
      });
      return pred();
    });
  };
  ASSERT_TRUE(watch([&] { return (*tracker)->is_alive("r1"); })) << log_text();
  hang_.store(true);
  // Its liveliness thread asserts only while the loop has progressed within 2 x lease (1 s): the
  // hung replica is lost within about 3 x lease, well inside the wait's bound.
  EXPECT_TRUE(watch([&] { return !(*tracker)->is_alive("r1"); })) << "a hung loop must be found";
  hang_.store(false);
  EXPECT_TRUE(watch([&] { return (*tracker)->is_alive("r1"); })) << "and found alive again when it goes on";
}

TEST_F(ReorgNodeTest, BadSamplesAreRejectedWithAReasonAndChangeNothingElse) {
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  const std::uint64_t interact = goal_of("InteractWithUser");

  // An unknown agent type and a possesses value outside [0, 1]: logged, not joined.
  announce({AgentId{"toaster"}, {reorg::AgentTypeId{"Toaster"}}, {{reorg::CapabilityId{"Communication"}, 1.0}}, {}});
  announce({AgentId{"overeager"},
            {reorg::AgentTypeId{"Patroller"}},
            {{reorg::CapabilityId{"Movement"}, 1.5}},
            {}});
  ASSERT_TRUE(pump([&] {
    return logged("ignored agent state from 'toaster': unknown agent type 'Toaster'") &&
           logged("ignored agent state from 'overeager'");
  })) << log_text();

  // An unknown event class: applied as a rejection, the ack names it.
  send(1, reorg::AppEvent{reorg::EventClassId{"teleport"}, {}, reorg::GoalId{interact}});
  ASSERT_TRUE(pump([&] { return !acks_seen_.empty() && acks_seen_.back().applied >= 1; })) << log_text();
  EXPECT_EQ(acks_seen_.back().rejected_seq, 1u);
  EXPECT_NE(acks_seen_.back().rejected_reason.find("teleport"), std::string::npos) << acks_seen_.back().rejected_reason;

  // An unknown goal: rejected too.
  send(2, reorg::AppEvent{reorg::EventClassId{"monitor"},
                          {{"area", reorg::Polygon{{{0, 0}, {10, 0}, {10, 10}}}}},
                          reorg::GoalId{9999}});
  ASSERT_TRUE(pump([&] { return acks_seen_.back().applied >= 2; })) << log_text();
  EXPECT_EQ(acks_seen_.back().rejected_seq, 2u);

  // An oversized string never reaches the organization: logged by the mapping, not acknowledged.
  send(3, reorg::AppEvent{reorg::EventClassId{"monitor"}, {{"note", std::string(5000, 'x')}}, reorg::GoalId{interact}});
  ASSERT_TRUE(pump([&] { return logged("ignored event 3 from 'bridge/test'"); })) << log_text();

  // A valid monitor event under the duplicated number 2 is acknowledged again, not applied: the
  // ack of the next input (3, rejected) comes after it, and no DivideArea goal has appeared.
  const reorg::Params square{{"area", reorg::Polygon{{{0, 0}, {100, 0}, {100, 100}, {0, 100}}}}};
  send(2, reorg::AppEvent{reorg::EventClassId{"monitor"}, square, reorg::GoalId{interact}});
  send(3, reorg::AppEvent{reorg::EventClassId{"teleport"}, {}, reorg::GoalId{interact}});
  ASSERT_TRUE(pump([&] { return acks_seen_.back().applied >= 3; })) << log_text();
  EXPECT_EQ(acks_seen_.back().rejected_seq, 3u);
  std::this_thread::sleep_for(200ms);
  (void)pump([] { return true; });  // whatever else arrived meanwhile
  EXPECT_EQ(goal_of("DivideArea"), 0u) << "the duplicated input was applied";
  // Number 4, valid: applied (DivideArea appears), so the numbering went on.
  send(4, reorg::AppEvent{reorg::EventClassId{"monitor"}, square, reorg::GoalId{interact}});
  ASSERT_TRUE(pump([&] { return acks_seen_.back().applied >= 4 && goal_of("DivideArea") != 0; })) << log_text();
  EXPECT_EQ(acks_seen_.back().applied, 4u);
  // Only the laptop holds anything; the refused agents got nothing.
  for (const auto& [g, m] : assigned_) EXPECT_EQ(m.assignment.agent.value(), "laptop") << "goal " << g;
}

// Three replicas: r1 (the fixture's node) and r2, r3 in threads of their own.
class ReorgNodeClusterTest : public ReorgNodeTest {
 protected:
  void SetUp() override {
    cluster_ = {"r1", "r2", "r3"};
    ReorgNodeTest::SetUp();
    r2_ = start_replica("r2");
    r3_ = start_replica("r3");
    ASSERT_TRUE(r2_ && r3_);
  }
  void TearDown() override {
    if (r2_) {
      EXPECT_TRUE(r2_->stop());
    }
    if (r3_) {
      EXPECT_TRUE(r3_->stop());
    }
    ReorgNodeTest::TearDown();
  }
  // The replica that leads and publishes, if any: "r1", "r2" or "r3".
  std::string leader() const {
    if (!r1_stopped_ && node_.primary()) return "r1";
    if (r2_ && r2_->node.primary()) return "r2";
    if (r3_ && r3_->node.primary()) return "r3";
    return "";
  }
  std::uint64_t term_of(const std::string& id) const {
    if (id == "r1") return node_.epoch();
    return id == "r2" ? r2_->node.epoch() : r3_->node.epoch();
  }
  void kill(const std::string& id) {
    if (id == "r1") {
      stop_.store(true);
      runner_.join();
      node_.shutdown();
      r1_stopped_ = true;
    } else {
      EXPECT_TRUE((id == "r2" ? r2_ : r3_)->stop());
      (id == "r2" ? r2_ : r3_).reset();
    }
  }
  std::unique_ptr<Running> r2_, r3_;
  bool r1_stopped_ = false;
};

// A follower reads no events (it would drop them: the senders resend to the leader), so a
// sender's events reach one replica, not all. When the leader is lost, the new one opens its
// readers and acknowledges, under its own (higher) term, what it is sent.
TEST_F(ReorgNodeClusterTest, OnlyTheLeaderReadsEventsAndTheNextLeaderAcksUnderItsTerm) {
  auto matched = [&] {
    auto n = events_->matched_readers();
    return n ? *n : 0u;
  };
  ASSERT_TRUE(pump([&] { return !leader().empty() && matched() == 1; }))
      << "matched readers " << matched() << "\n" << log_text();
  const std::string first = leader();
  const std::uint64_t first_term = term_of(first);
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  send(1, reorg::AppEvent{reorg::EventClassId{"teleport"}, {}, reorg::GoalId{1}});
  ASSERT_TRUE(pump([&] { return !acks_seen_.empty() && acks_seen_.back().applied >= 1; })) << log_text();
  EXPECT_EQ(acks_seen_.back().replica.value(), first);
  EXPECT_EQ(acks_seen_.back().epoch, first_term);

  kill(first);
  ASSERT_TRUE(pump([&] { return !leader().empty() && leader() != first && matched() == 1; })) << log_text();
  const std::string second = leader();
  EXPECT_GT(term_of(second), first_term);
  send(2, reorg::AppEvent{reorg::EventClassId{"teleport"}, {}, reorg::GoalId{1}});
  EXPECT_TRUE(pump([&] { return acks_seen_.back().applied >= 2; })) << log_text();
  EXPECT_EQ(acks_seen_.back().epoch, term_of(second));
  EXPECT_EQ(acks_seen_.back().replica.value(), second);
  EXPECT_EQ(acks_seen_.back().rejected_seq, 2u);  // teleport is no event class: rejected, once
  // The laptop's goal was taken over under the new term.
  EXPECT_TRUE(pump([&] { return assigned_.at(goal_of("InteractWithUser")).epoch == term_of(second); })) << log_text();
  // Elected in the term after the one it followed, the new leader published through the
  // writers it had opened in advance (standby writers); after a split vote it opens new ones.
  if (term_of(second) == first_term + 1) {
    const std::string text = log_text();
    const std::string key = "leader of term " + std::to_string(term_of(second)) + ": publishing";
    const auto at = text.find(key);
    ASSERT_NE(at, std::string::npos) << text;
    const std::string line = text.substr(at, text.find('\n', at) - at);
    EXPECT_NE(line.find("(writers opened in the previous term)"), std::string::npos) << line;
  }
}

// An operator's Raft membership changes, as cadre-console sends them: r4 starts with --join
// (no configuration of its own), is added as a spare, promoted to voter, and r3 is removed;
// each command is acknowledged once its change is made and its note committed, and the replicas'
// status names the members. A change of an unknown replica is rejected with libraft's reason.
TEST_F(ReorgNodeClusterTest, AnOperatorAddsPromotesAndRemovesReplicas) {
  auto ct = dds::Topic<cadre_OperatorCommand>::create(*pp_, dds::kCommandsTopic, cadre_OperatorCommand_desc,
                                                      dds::profiles::queue_topic());
  ASSERT_TRUE(ct) << ct.error().message;
  auto cw = dds::Writer<cadre_OperatorCommand>::create(*pp_, *ct, dds::profiles::sender_writer("console/op"));
  ASSERT_TRUE(cw) << cw.error().message;
  auto rt = dds::Topic<cadre_ReplicaStatus>::create(*pp_, dds::kReplicasTopic, cadre_ReplicaStatus_desc,
                                                    dds::profiles::state_topic());
  ASSERT_TRUE(rt) << rt.error().message;
  auto rr = dds::Reader<cadre_ReplicaStatus>::create(*pp_, *rt);
  ASSERT_TRUE(rr) << rr.error().message;
  std::map<std::string, wire::ReplicaStatusMessage> status;
  std::vector<wire::AckMessage> console_acks;
  auto acks_r = dds::Reader<cadre_Ack>::create(*pp_, *acks_topic_);
  ASSERT_TRUE(acks_r);
  auto watch = [&](const std::function<bool()>& pred) {
    return pump([&] {
      (void)rr->for_each_taken([&](auto smp) {
        if (!smp.valid()) return;
        if (auto m = wire::from_wire(smp.data())) status[m->replica.value()] = *m;
      });
      (void)acks_r->for_each_taken([&](auto smp) {
        if (!smp.valid()) return;
        if (auto m = wire::from_wire(smp.data()); m && m->source.value() == "console/op") console_acks.push_back(*m);
      });
      return pred();
    });
  };
  ASSERT_TRUE(watch([&] { return !leader().empty(); })) << log_text();

  auto c4 = replica_config("r4", {"r4"}, "r4: ");
  ASSERT_TRUE(c4) << c4.error().message;
  c4->join = true;
  Running r4;
  ASSERT_TRUE(r4.node.configure(std::move(*c4)));
  r4.runner = std::thread{[p = &r4] { p->ok = p->node.run(p->stop_flag).has_value(); }};

  const std::uint64_t incarnation = 1734400000000;
  auto command = [&](std::uint64_t seq, wire::CommandKind kind, const std::string& replica) {
    wire::CommandMessage m;
    m.console = wire::SenderId{"console/op"};
    m.seq = seq;
    m.incarnation = incarnation;
    m.kind = kind;
    m.input = reorg::Reorganize{};
    m.replica = replica;
    ASSERT_TRUE(cw->write(*wire::to_wire(m)));
  };
  auto acked = [&](std::uint64_t seq) {
    return std::any_of(console_acks.begin(), console_acks.end(), [&](const auto& a) { return a.applied >= seq; });
  };
  auto members_of = [&](const std::string& id) {
    return status.contains(id) ? status.at(id).members : std::vector<std::string>{};
  };
  auto has = [](const std::vector<std::string>& ms, const std::string& m) {
    return std::find(ms.begin(), ms.end(), m) != ms.end();
  };

  command(1, wire::CommandKind::kAddReplica, "r4");
  ASSERT_TRUE(watch([&] { return acked(1) && has(members_of("r1"), "r4:spare"); })) << log_text();
  command(2, wire::CommandKind::kPromoteReplica, "r4");
  ASSERT_TRUE(watch([&] { return acked(2) && has(members_of("r4"), "r4:voter"); })) << log_text();
  // r4 now has the log: its applied index reaches the leader's.
  EXPECT_TRUE(watch([&] {
    return status.contains("r4") && status.contains("r1") && status.at("r4").last_index > 0 &&
           status.at("r4").last_index == status.at("r1").last_index;
  })) << log_text();
  const std::string removed = leader() == "r3" ? "r2" : "r3";
  command(3, wire::CommandKind::kRemoveReplica, removed);
  ASSERT_TRUE(watch([&] { return acked(3) && !has(members_of("r1"), removed + ":voter") &&
                                 has(members_of("r1"), "r4:voter"); })) << log_text();
  EXPECT_EQ(members_of("r1").size(), 3u);
  // An unknown replica: the change is refused, and the ack says why.
  command(4, wire::CommandKind::kPromoteReplica, "r9");
  ASSERT_TRUE(watch([&] { return acked(4); })) << log_text();
  EXPECT_EQ(console_acks.back().rejected_seq, 4u);
  EXPECT_NE(console_acks.back().rejected_reason.find("r9"), std::string::npos) << console_acks.back().rejected_reason;
  EXPECT_TRUE(r4.stop());
}

// Replicas at the same applied index report the same digests of their state (computed once the
// index has stood still for 250 ms), and no follower finds that it differs from the leader.
TEST_F(ReorgNodeClusterTest, ReplicasAtOneIndexReportEqualDigestsOfTheirState) {
  auto rt = dds::Topic<cadre_ReplicaStatus>::create(*pp_, dds::kReplicasTopic, cadre_ReplicaStatus_desc,
                                                    dds::profiles::state_topic());
  ASSERT_TRUE(rt) << rt.error().message;
  auto rr = dds::Reader<cadre_ReplicaStatus>::create(*pp_, *rt);
  ASSERT_TRUE(rr) << rr.error().message;
  std::map<std::string, wire::ReplicaStatusMessage> status;
  auto take = [&] {
    (void)rr->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      if (auto m = wire::from_wire(s.data())) status[m->replica.value()] = *m;
    });
  };
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  const reorg::Params square{{"area", reorg::Polygon{{{0, 0}, {100, 0}, {100, 100}, {0, 100}}}}};
  send(1, reorg::AppEvent{reorg::EventClassId{"monitor"}, square, reorg::GoalId{goal_of("InteractWithUser")}});
  ASSERT_TRUE(pump([&] { return goal_of("DivideArea") != 0; })) << log_text();
  const bool all = pump([&] {
    take();
    if (status.size() < 3) return false;
    const auto& a = status.at("r1");
    for (const auto& [id, m] : status) {
      if (m.last_index == 0 || m.last_index != a.last_index || m.state_digest == 0) return false;
    }
    return std::count_if(status.begin(), status.end(), [](const auto& kv) { return kv.second.primary; }) == 1;
  });
  ASSERT_TRUE(all) << log_text();
  for (const auto& [id, m] : status) {
    EXPECT_EQ(m.state_digest, status.at("r1").state_digest) << id;
    EXPECT_EQ(m.applied_digest, status.at("r1").applied_digest) << id;
    EXPECT_NE(m.applied_digest, 0u) << id;
    EXPECT_EQ(m.members.size(), 3u) << id;
    EXPECT_FALSE(m.leader.value().empty()) << id;
  }
  EXPECT_FALSE(logged("differs from leader")) << log_text();
}

// The primary keeps only the newest kept_final_goals final goals registered: a goals reader that
// joins late gets every live goal and the newest final one, not the older final one.
class ReorgNodeFinalGoalsTest : public ReorgNodeTest {
 protected:
  void SetUp() override {
    kept_final_goals_ = 1;
    ReorgNodeTest::SetUp();
  }
  // Goals as a goals reader has them: id -> state.
  struct GoalsSeen {
    std::optional<dds::Reader<cadre_GoalInstance>> reader;
    std::map<std::uint64_t, reorg::GoalState> state;
    std::map<std::uint64_t, std::string> cls;
    void take() {
      (void)reader->for_each_taken([&](auto s) {
        if (!s.valid()) return;
        if (auto m = wire::from_wire(s.data())) {
          state[m->goal.id.value] = m->goal.state;
          cls[m->goal.id.value] = m->goal.cls.value();
        }
      });
    }
    [[nodiscard]] std::vector<std::uint64_t> of(const std::string& c) const {
      std::vector<std::uint64_t> out;
      for (const auto& [g, k] : cls) {
        if (k == c) out.push_back(g);
      }
      return out;
    }
  };
  GoalsSeen goals_reader() {
    auto t = dds::Topic<cadre_GoalInstance>::create(*pp_, dds::kGoalsTopic, cadre_GoalInstance_desc,
                                                    dds::profiles::owned_topic());
    EXPECT_TRUE(t);
    auto r = dds::Reader<cadre_GoalInstance>::create(*pp_, *t);
    EXPECT_TRUE(r);
    GoalsSeen g;
    if (r) g.reader.emplace(std::move(*r));
    return g;
  }
  void achieve(std::uint64_t seq, std::uint64_t goal) {
    ASSERT_TRUE(events_->write(
        *wire::to_wire(wire::EventMessage{wire::SenderId{"bridge/test"}, seq, reorg::GoalAchieved{reorg::GoalId{goal}}})));
  }
};

TEST_F(ReorgNodeFinalGoalsTest, OnlyTheNewestFinalGoalsStayInTheGoalsWritersHistory) {
  GoalsSeen live = goals_reader();
  ASSERT_TRUE(live.reader);
  announce(laptop());
  ASSERT_TRUE(pump([&] { return goal_of("InteractWithUser") != 0; })) << log_text();
  const reorg::Params square{{"area", reorg::Polygon{{{0, 0}, {100, 0}, {100, 100}, {0, 100}}}}};
  send(1, reorg::AppEvent{reorg::EventClassId{"monitor"}, square, reorg::GoalId{goal_of("InteractWithUser")}});
  ASSERT_TRUE(pump([&] { return goal_of("DivideArea") != 0; })) << log_text();
  const std::uint64_t divide = goal_of("DivideArea");
  for (std::uint64_t seq : {2u, 3u}) {
    reorg::Params p = square;
    p["area_id"] = fmt::format("L{}", seq);
    send(seq, reorg::AppEvent{reorg::EventClassId{"patrol"}, p, reorg::GoalId{divide}});
  }
  ASSERT_TRUE(pump([&] {
    live.take();
    return live.of("PatrolArea").size() == 2;
  })) << log_text();
  const std::vector<std::uint64_t> areas = live.of("PatrolArea");
  achieve(4, areas[0]);
  achieve(5, areas[1]);
  ASSERT_TRUE(pump([&] {
    live.take();
    return live.state[areas[0]] == reorg::GoalState::kAchieved && live.state[areas[1]] == reorg::GoalState::kAchieved;
  })) << log_text();

  GoalsSeen late = goals_reader();
  ASSERT_TRUE(late.reader);
  ASSERT_TRUE(pump([&] {
    late.take();
    return late.state.contains(divide) && late.state.contains(areas[1]);
  })) << log_text();
  std::this_thread::sleep_for(200ms);
  late.take();
  EXPECT_EQ(late.state[areas[1]], reorg::GoalState::kAchieved);
  EXPECT_FALSE(late.state.contains(areas[0])) << "the older final goal is still in the writer's history";
  EXPECT_TRUE(late.state.contains(goal_of("InteractWithUser"))) << "a live goal is missing";
}

}  // namespace
}  // namespace cadre::component
