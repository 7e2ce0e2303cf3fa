// System tier: the three Raft replicas r1, r2, r3, each in a Linux network namespace of its own
// (NetLab, netns.hpp: one veth end and one private address per namespace, joined by a bridge in
// a hub namespace of the test's; each namespace's Cyclone config names only its own interface
// and the three addresses as peers, so nothing leaves them). Member i holds replica r(i+1), a
// patroller and a cadre-system-watch; the laptop runs beside the replica that leads.
//  - CutOffLeader...: the leader's link is cut while the laptop on its side keeps sending: the
//    leader acknowledges nothing more, steps down, the other two elect a new leader and their
//    patrollers follow its term; healed, the old leader follows the new term, every event the
//    laptop sent is applied once, nothing it was acknowledged is lost (acks never go back; the
//    three journals agree), and no agent held assignments of two terms.
//  - OldJournalAndDownLink...: a follower restarted on an old copy of its journal with its link
//    down (it hears nobody and times out again and again) keeps its old term meanwhile
//    (pre-vote) and never leads; once the link is back it does not lead before it has caught up,
//    it catches up, and terms never go backwards.
//  - OldJournalAndSlowLink...: the same follower on its old journal behind a slow link (16 kbit/s
//    each way, at most 300 ms of queue, the rest dropped) while events keep coming: it never
//    leads before it has caught up, terms never go backwards, nothing acked is lost, and once
//    the link is fast again every replica agrees.
// Needs root and `ip` (iproute2); skips itself with the reason where namespaces cannot be made.
#include "netns.hpp"
#include "three_replicas.hpp"

namespace {

using namespace std::chrono_literals;
using namespace cadre::system_test;

class PartitionTest : public ThreeReplicaTest {
 protected:
  // Empty on success, else why the test cannot run here.
  std::string make_network() {
    net_ = std::make_unique<NetLab>(3);
    if (std::string why = net_->create(dir_); !why.empty()) return why;
    place_ = [this](int member, std::vector<std::string> argv) { return net_->exec(member, std::move(argv)); };
    return {};
  }
  void TearDown() override {
    // The children first (they hold the namespaces), then the namespaces.
    ThreeReplicaTest::TearDown();
    net_.reset();
  }
  std::unique_ptr<NetLab> net_;

  // The old-journal tests' start: a watch in each member, the three replicas and a leader; f, a
  // follower, and the laptop in the third member (neither f's nor the leader's); five patrols;
  // then a copy of f's journal and the cluster moved to a higher term
  // (old_journal_then_higher_term). Nothing (the failure reported) when a step did not happen.
  struct OldJournalScene {
    std::vector<Child*> watches;
    int fm = 0;  // f's member
    std::string f;
    Child* laptop = nullptr;
    Child* watch = nullptr;  // the laptop's member's
    std::uint64_t divide = 0;
    int sent = 0;
    OldJournal old;
  };
  std::optional<OldJournalScene> old_journal_scene() {
    OldJournalScene sc;
    for (int m = 0; m < 3; ++m) sc.watches.push_back(&start_watch(m));
    for (const auto& id : kReplicaIds) start_replica(id);
    for (const auto& c : children_) {
      if (!c->started()) {
        ADD_FAILURE() << c->name() << " did not start";
        return std::nullopt;
      }
    }
    const auto first = wait_leader(*sc.watches[0], kReplicaIds, 60s);
    if (!first) {
      ADD_FAILURE() << "no leader";
      return std::nullopt;
    }
    const int lead = member_of(first->replica);
    sc.fm = (lead + 1) % 3;
    const int other = (lead + 2) % 3;
    sc.f = kReplicaIds[static_cast<std::size_t>(sc.fm)];
    sc.laptop = &start_laptop(other);
    sc.watch = sc.watches[static_cast<std::size_t>(other)];
    sc.divide = monitor(*sc.laptop);
    if (sc.divide == 0) {
      ADD_FAILURE() << "monitor made no DivideArea goal";
      return std::nullopt;
    }
    if (!scene_patrols(sc, 5)) {
      ADD_FAILURE() << "the first patrols were not acknowledged";
      return std::nullopt;
    }
    auto old = old_journal_then_higher_term(sc.f, *first, *sc.watch, [&](int k) { return scene_patrols(sc, k); });
    if (!old) return std::nullopt;
    sc.old = std::move(*old);
    return sc;
  }
  // k more patrol events from the scene's laptop, and all of them acknowledged (bounded).
  bool scene_patrols(OldJournalScene& sc, int k) {
    for (int i = 0; i < k; ++i) patrol(*sc.laptop, sc.divide, ++sc.sent);
    return wait_for([&] { return sc.laptop->highest_acked() == 1u + static_cast<std::uint64_t>(sc.sent); }, 30s);
  }
};

TEST_F(PartitionTest, CutOffLeaderAcknowledgesNothingStepsDownAndFollowsTheNewTermWhenHealed) {
  if (std::string why = make_network(); !why.empty()) GTEST_SKIP() << why;
  std::vector<Child*> watches;
  for (int m = 0; m < 3; ++m) watches.push_back(&start_watch(m));
  for (const auto& id : kReplicaIds) start_replica(id);
  const std::vector<Child*> patrollers = start_patrollers(3, /*spread_over_members=*/true);
  for (const auto& c : children_) ASSERT_TRUE(c->started()) << c->name();
  const auto first = wait_leader(*watches[0], kReplicaIds, 60s);
  ASSERT_TRUE(first) << "no leader that all three namespaces' replicas know";
  const int side = member_of(first->replica);
  Child& watch_l = *watches[static_cast<std::size_t>(side)];
  Child& watch_m = *watches[static_cast<std::size_t>((side + 1) % 3)];
  Child& laptop = start_laptop(side);
  std::vector<Child*> agents = patrollers;
  agents.push_back(&laptop);
  std::vector<Child*> majority_patrollers;
  std::vector<std::string> majority;
  for (int m = 0; m < 3; ++m) {
    if (m == side) continue;
    majority.push_back(kReplicaIds[static_cast<std::size_t>(m)]);
    majority_patrollers.push_back(patrollers[static_cast<std::size_t>(m)]);
  }

  // Linked: four areas spread over the patrollers.
  const std::uint64_t divide = monitor(laptop);
  ASSERT_NE(divide, 0u);
  int sent = 0;
  for (; sent < 4; ++sent) patrol(laptop, divide, sent + 1);
  ASSERT_TRUE(wait_for([&] {
    const auto a = areas_held(patrollers);
    return laptop.highest_acked() == 5 && a.size() == 4 && covered_once(a, patrollers);
  }, 30s));

  // Cut: the laptop keeps sending, one event every 100 ms.
  ASSERT_TRUE(net_->cut(side));
  const auto cut_at = std::chrono::steady_clock::now();
  // The laptop's ack level once the cut-off leader has stepped down, and 1 s after the cut at
  // the earliest (what was committed before the cut may be acked just after it).
  std::optional<std::uint64_t> acked_after_grace;
  std::chrono::steady_clock::time_point grace_at;
  std::optional<Status> second;
  bool stepped_down = false;
  const auto until = cut_at + 60s;
  while (std::chrono::steady_clock::now() < until) {
    patrol(laptop, divide, ++sent);
    std::this_thread::sleep_for(100ms);
    pump_all();
    const auto mine = latest(watch_l);
    auto it = mine.find(first->replica);
    stepped_down = stepped_down || (it != mine.end() && !it->second.primary);
    const auto t = std::chrono::steady_clock::now();
    if (!acked_after_grace && stepped_down && t - cut_at > 1s) {
      acked_after_grace = laptop.highest_acked();
      grace_at = t;
    }
    second = leader_of(watch_m, {majority.begin(), majority.end()});
    if (acked_after_grace && t - grace_at > 2s && sent >= 4 + 30 && second && second->term > first->term &&
        all_in_term(majority_patrollers, second->term)) {
      break;
    }
  }
  ASSERT_TRUE(stepped_down) << first->replica << " did not step down while cut off";
  ASSERT_TRUE(second && second->term > first->term) << "the majority side elected no leader";
  ASSERT_TRUE(all_in_term(majority_patrollers, second->term)) << "the majority side's patrollers do not follow term "
                                                              << second->term;
  ASSERT_TRUE(acked_after_grace);
  // Nothing acknowledged since then, for 2 s and more, while the laptop sent 30 events or more.
  EXPECT_EQ(laptop.highest_acked(), *acked_after_grace) << "the cut-off side acknowledged events";
  EXPECT_GE(sent, 4 + 30);
  EXPECT_LT(laptop.highest_acked(), 1u + static_cast<std::uint64_t>(sent));
  EXPECT_EQ(laptop.highest_epoch(), first->term) << "the laptop saw a new term while cut off";

  // Healed: the old leader follows the new term; everything the laptop sent is applied once.
  ASSERT_TRUE(net_->heal(side));
  std::optional<Status> now;
  ASSERT_TRUE(wait_for(
      [&] {
        now = leader_of(watch_m);
        const auto a = areas_held(patrollers);
        return now && now->term >= second->term && agree(watch_l, kReplicaIds, now->replica) &&
               agree(watch_m, kReplicaIds, now->replica) && all_in_term(agents, now->term) &&
               laptop.highest_acked() == 1u + static_cast<std::uint64_t>(sent) &&
               a.size() == static_cast<std::size_t>(sent) && covered_once(a, patrollers);
      },
      60s))
      << "after healing: not one term, or not every event applied once";
  for (Child* w : watches) {
    EXPECT_EQ(acks_never_go_back(*w), "") << w->name();
    EXPECT_EQ(terms_go_forward(*w), "") << w->name();
  }
  for (Child* a : agents) {
    std::string why;
    EXPECT_TRUE(one_epoch_at_a_time(*a, &why)) << a->name() << ": " << why;
  }
  ASSERT_TRUE(wait_for([&] { return settled(watch_m, kReplicaIds); }, 30s));
  stop_replicas_and_check_journals("bridge/laptop", 1u + static_cast<std::uint64_t>(sent), sent);
}

TEST_F(PartitionTest, OldJournalAndDownLinkFollowerDoesNotTakeOverWhenItsLinkComesBack) {
  if (std::string why = make_network(); !why.empty()) GTEST_SKIP() << why;
  auto scene = old_journal_scene();
  ASSERT_TRUE(scene);
  OldJournalScene& sc = *scene;
  std::vector<Child*>& watches = sc.watches;
  const int fm = sc.fm;
  const std::string& f = sc.f;
  Child& watch = *sc.watch;
  auto patrols = [&](int k) { return scene_patrols(sc, k); };
  const OldJournal& old = sc.old;
  const std::string& old_copy = old.path;
  const Status& second = old.leader;

  // f on its old journal, its link down for 5 s (its election timer fires over and over).
  stop_replica(f, SIGKILL);
  copy_journal(old_copy, journal_of(f));
  ASSERT_TRUE(net_->cut(fm));
  Child& watch_f = *watches[static_cast<std::size_t>(fm)];
  const std::size_t mark_f = watch_f.lines().size();
  start_replica(f);
  ASSERT_TRUE(wait_for([&] { return latest(watch_f).contains(f); }, 30s)) << f << " did not start";
  // An observation window (5 s, some ten election timeouts), not an assertion on timing.
  const auto alone_since = std::chrono::steady_clock::now();
  (void)wait_for([&] { return std::chrono::steady_clock::now() - alone_since > 5s; }, 10s);
  ASSERT_TRUE(patrols(5));  // the majority goes on meanwhile
  const std::size_t heal_f = watch_f.lines().size();
  const std::uint64_t index_at_heal = latest(watch).at(leader_of(watch)->replica).applied;
  ASSERT_TRUE(net_->heal(fm));
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 45s))
      << f << " did not catch up once its link was back";
  ASSERT_TRUE(patrols(2));
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 30s));

  // Alone, it stayed in its old journal's term (pre-vote: a candidate that wins no pre-vote does
  // not raise its term), below the cluster's, and never led.
  std::optional<std::uint64_t> alone_term;
  for (std::size_t i = mark_f; i < heal_f; ++i) {
    auto l = parse_watch_line(watch_f.lines()[i]);
    if (!l || l->kind != "status" || l->str("replica") != f) continue;
    const Status s = to_status(*l);
    if (!alone_term) alone_term = s.term;
    EXPECT_EQ(s.term, *alone_term) << f << " raised its term while cut off";
    EXPECT_FALSE(s.primary) << f << " led term " << s.term << " while cut off";
  }
  ASSERT_TRUE(alone_term) << "no status of " << f << " while it was cut off";
  EXPECT_EQ(*alone_term, old.term) << f << " alone did not stay in its journal's term";
  EXPECT_LT(old.term, second.term) << "the old copy of " << f << "'s journal was not older";
  // Back, it does not lead before it has caught up.
  for (const Status& s : statuses(watch_f, heal_f)) {
    if (s.replica != f) continue;
    if (s.applied >= index_at_heal) break;
    EXPECT_FALSE(s.primary) << f << " leads term " << s.term << " on its old journal, at log index " << s.applied;
  }
  for (Child* w : watches) {
    EXPECT_EQ(terms_go_forward(*w), "") << w->name();
    EXPECT_EQ(acks_never_go_back(*w), "") << w->name();
  }
  stop_replicas_and_check_journals("bridge/laptop", 23, 22);
}

TEST_F(PartitionTest, OldJournalAndSlowLinkFollowerDoesNotTakeOverAndTermsGoForward) {
  if (std::string why = make_network(); !why.empty()) GTEST_SKIP() << why;
  if (!net_->slow(0, 1000, 100) || !net_->unslow(0)) GTEST_SKIP() << "tc (iproute2) or the tbf qdisc is missing";
  auto scene = old_journal_scene();
  ASSERT_TRUE(scene);
  OldJournalScene& sc = *scene;
  std::vector<Child*>& watches = sc.watches;
  const int fm = sc.fm;
  const std::string& f = sc.f;
  Child& laptop = *sc.laptop;
  Child& watch = *sc.watch;
  const std::uint64_t divide = sc.divide;
  int& sent = sc.sent;
  auto patrols = [&](int k) { return scene_patrols(sc, k); };
  const OldJournal& old = sc.old;

  // f on its old journal behind a slow link, for 8 s of events (one every 200 ms).
  stop_replica(f, SIGKILL);
  copy_journal(old.path, journal_of(f));
  ASSERT_TRUE(net_->slow(fm, 16, 300));
  Child& watch_f = *watches[static_cast<std::size_t>(fm)];
  const std::size_t mark_f = watch_f.lines().size();
  const std::uint64_t index_at_restart = latest(watch).at(leader_of(watch)->replica).applied;
  start_replica(f);
  const auto slow_since = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - slow_since < 8s) {
    patrol(laptop, divide, ++sent);
    std::this_thread::sleep_for(200ms);
    pump_all();
  }
  ASSERT_TRUE(wait_for([&] { return laptop.highest_acked() == 1u + static_cast<std::uint64_t>(sent); }, 30s))
      << "the majority did not acknowledge the events sent while " << f << "'s link was slow";
  {
    // What the slow link did (for the log): f's view against the leader's at the end of it.
    const auto seen_f = latest(watch_f);
    const auto seen_l = latest(watch);
    const auto l = leader_of(watch);
    std::printf("slow link: %s applied %llu, leader %s applied %llu\n", f.c_str(),
                static_cast<unsigned long long>(seen_f.contains(f) ? seen_f.at(f).applied : 0),
                l ? l->replica.c_str() : "-",
                static_cast<unsigned long long>(l && seen_l.contains(l->replica) ? seen_l.at(l->replica).applied : 0));
  }
  ASSERT_TRUE(net_->unslow(fm));
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 45s)) << f << " did not catch up";
  ASSERT_TRUE(patrols(2));
  ASSERT_TRUE(wait_for([&] { return settled(watch, kReplicaIds); }, 30s));

  // f never led before it had caught up with where the leader was at its restart.
  bool seen = false;
  for (const Status& s : statuses(watch_f, mark_f)) {
    if (s.replica != f) continue;
    seen = true;
    if (s.applied >= index_at_restart) break;
    EXPECT_FALSE(s.primary) << f << " leads term " << s.term << " on its old journal, at log index " << s.applied;
  }
  EXPECT_TRUE(seen) << "no status of " << f << " after its restart";
  EXPECT_LT(old.term, old.leader.term) << "the old copy of " << f << "'s journal was not older";
  for (Child* w : watches) {
    EXPECT_EQ(terms_go_forward(*w), "") << w->name();
    EXPECT_EQ(acks_never_go_back(*w), "") << w->name();
  }
  stop_replicas_and_check_journals("bridge/laptop", 1u + static_cast<std::uint64_t>(sent), sent);
}

}  // namespace
