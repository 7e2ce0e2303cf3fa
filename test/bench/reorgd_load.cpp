// reorgd_load: a load generator for cadre-reorgd benchmarks (test/bench/README.md).
// One process, one participant, announcing a laptop ("load-laptop", type Laptop) and N
// patrollers ("load-p-001"...), each on its own cadre/agents writer (MANUAL_BY_PARTICIPANT
// liveliness, user_data = agent id: the service tracks each one separately), asserted every
// lease/5 and re-written (heartbeat + 1) every lease/2. It follows cadre/assignments and
// cadre/acks like cadre-test-agent does, sends `monitor` on the laptop's InteractWithUser goal,
// then `patrol` events on its DivideArea goal as sender "bridge/load-laptop":
//   --mode rate    keeps --window events unacknowledged in flight (--kind applied: patrol on
//                  DivideArea, each makes a PatrolArea goal; --kind rejected: patrol on a goal id
//                  that does not exist, rejected by the organization; --kind cycle: applied
//                  patrol events, and every PatrolArea a patroller is assigned is reported
//                  `achieved` by sender "bridge/load-patrollers", also with --window in flight:
//                  goals come and go, as in a mission, so the Active set stays bounded; both
//                  senders' events count); after --warmup-s it counts
//                  acknowledged events for --seconds and prints
//                  `result kind=K acked=N seconds=S rate=R rejected=K goals=G epoch=E`
//                  and `latency n=N p50_ms=.. p90_ms=.. p99_ms=.. p999_ms=.. max_ms=..`: per input
//                  written in the measured seconds, from its first write to the first ack that
//                  covers it (acks come only after the Raft commit). --rate R paces the inputs at
//                  about R/s in all (cycle: R/2 patrol events a second and the achieved reports
//                  they cause; applied, rejected: R patrol events) instead of keeping the window full
//                  (the window still caps what is in flight).
//   --mode spread  sends --spread-events events, waits until every one is acknowledged and
//                  every patroller holds at least one goal (a patroller that joined after they
//                  were placed gets one more patrol event of its own after 2 s), prints
//                  `ready agents=N goals=G`, and keeps the agents alive until stdin closes or SIGTERM.
//   --mode observe announces nothing, sends nothing: prints `T assigned GOAL AGENT EPOCH` and
//                  `T withdrawn GOAL` (T: steady_clock microseconds, taken as soon as the waitset fires),
//                  so the harness can time the service without cadre-test-agent's 20 ms poll.
// --write-batch on (the default) sets Cyclone's Internal/WriteBatch for this process in --mode
// rate (its CYCLONEDDS_URI config plus that one setting) and flushes every writer on each pump,
// so the thousands of events a second travel several to a packet; `off` sends each one alone.
// The other modes send little and never batch.
// Incarnation: both senders number their inputs from 1 in --incarnation (default the UTC ms at
// start, as a bridge does); an ack of another incarnation is ignored, a refusal (min_incarnation)
// is printed (`refused ...`) and ends the run with exit code 1.
// Nothing acknowledged lost: within this incarnation a sender's acknowledged watermark never goes
// back, whichever term (leader) acks it; an ack below the highest one seen counts as acknowledged
// inputs lost. Each such regression (once per sender and lower watermark, however often it
// is repeated) prints `lost sender=S had=N now=M epoch=E had_epoch=F replica=R`, and the result
// line ends with `lost_total=K lost_overtaken=O`; K > 0 ends the run with exit code 1 (also in
// --mode spread). O counts the regressions that a later ack above N overtook: the service can
// only get past N if it holds every input up to N (it applies seq watermark + 1 only, and
// acknowledged inputs are never resent), so such a lower ack was stale, not a loss of state;
// K - O regressions were never overtaken.
// Progress lines go to stdout, one per line, flushed: `setup ...`, `second I acked N`, `result ...`.
// Exit codes: 0 done, 1 DDS failure, timeout or acknowledged inputs lost, 2 bad flags.
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/waitset.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;
namespace reorg = ::cadre::reorg;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

std::int64_t now_ms() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now().time_since_epoch()).count();
}

std::int64_t now_us() {
  return std::chrono::duration_cast<std::chrono::microseconds>(Clock::now().time_since_epoch()).count();
}

void say(const std::string& line) {
  std::fputs(line.c_str(), stdout);
  std::fputc('\n', stdout);
  std::fflush(stdout);
}

struct Options {
  std::uint32_t domain = 0;
  int patrollers = 3;
  std::string mode = "rate";
  std::string kind = "applied";  // rate: `applied` patrol events on DivideArea, `rejected` (unknown goal), `cycle`
  std::int64_t window = 1000;
  double seconds = 8.0;
  double warmup_s = 1.0;
  int spread_events = 200;
  std::int64_t lease_ms = 500;
  std::int64_t setup_timeout_ms = 30000;
  bool write_batch = true;  // Cyclone Internal/WriteBatch for this process's writers
  double rate = 0;          // rate mode: inputs/s offered in all; 0 = keep the window full
  std::uint64_t incarnation = 0;  // 0: the UTC ms at start
};

bool parse(int argc, char** argv, Options& o) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help" || a == "-h") {
      say("reorgd_load --domain D [--patrollers N] [--mode rate|spread|observe] [--window W] [--seconds S]\n"
          "            [--kind applied|rejected|cycle] [--warmup-s S] [--spread-events K] [--lease-ms L]\n"
          "            [--write-batch on|off]   (default on: in --mode rate, Cyclone packs this process's writes)\n"
          "            [--rate R]               (rate mode: about R inputs/s in all instead of a full window)\n"
          "            [--incarnation N]        (default: the UTC ms at start)");
      std::exit(0);
    }
    if (i + 1 >= argc) return false;
    const char* v = argv[++i];
    char* end = nullptr;
    if (a == "--domain") o.domain = static_cast<std::uint32_t>(std::strtoul(v, &end, 10));
    else if (a == "--patrollers") o.patrollers = static_cast<int>(std::strtol(v, &end, 10));
    else if (a == "--mode") { o.mode = v; continue; }
    else if (a == "--kind") { o.kind = v; continue; }
    else if (a == "--write-batch") {
      const std::string_view b = v;
      if (b != "on" && b != "off") return false;
      o.write_batch = b == "on";
      continue;
    }
    else if (a == "--window") o.window = std::strtoll(v, &end, 10);
    else if (a == "--seconds") o.seconds = std::strtod(v, &end);
    else if (a == "--warmup-s") o.warmup_s = std::strtod(v, &end);
    else if (a == "--spread-events") o.spread_events = static_cast<int>(std::strtol(v, &end, 10));
    else if (a == "--lease-ms") o.lease_ms = std::strtoll(v, &end, 10);
    else if (a == "--setup-timeout-ms") o.setup_timeout_ms = std::strtoll(v, &end, 10);
    else if (a == "--rate") o.rate = std::strtod(v, &end);
    else if (a == "--incarnation") o.incarnation = std::strtoull(v, &end, 10);
    else return false;
    if (end == nullptr || *end != '\0') return false;
  }
  return (o.mode == "rate" || o.mode == "spread" || o.mode == "observe") && (o.kind == "applied" || o.kind == "rejected" || o.kind == "cycle") && o.patrollers >= 0 && o.window >= 1 && o.lease_ms >= 10 && o.rate >= 0;
}

// Nearest-rank percentile of sorted values (0 when empty).
double rank(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(k, 1, sorted.size()) - 1];
}

class Load {
 public:
  explicit Load(Options o) : o_(std::move(o)) {
    if (o_.incarnation == 0) {
      o_.incarnation = static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                      std::chrono::system_clock::now().time_since_epoch())
                                                      .count());
    }
  }

  cadre::Result<void> create() {
    cd::ParticipantOptions po;
    po.name = "cadre-reorgd-load";
    po.user_data = "load";
    if (o_.write_batch && o_.mode == "rate") {
      // CYCLONEDDS_URI's config plus one setting: a sender of thousands of events a second
      // packs them (the service's own config is unchanged).
      const char* uri = std::getenv("CYCLONEDDS_URI");
      po.config = fmt::format("{}{}<Internal><WriteBatch>true</WriteBatch></Internal>", uri ? uri : "",
                              uri && *uri ? "," : "");
    }
    auto pp = cd::Participant::create(o_.domain, po);
    if (!pp) return std::unexpected(pp.error());
    pp_.emplace(std::move(*pp));
#define LOAD_TRY(slot, expr)                         \
  do {                                               \
    auto r_ = (expr);                                \
    if (!r_) return std::unexpected(r_.error());     \
    (slot).emplace(std::move(*r_));                  \
  } while (false)
    LOAD_TRY(agents_topic_, cd::Topic<cadre_AgentState>::create(*pp_, cd::kAgentsTopic, cadre_AgentState_desc,
                                                                cd::profiles::state_topic()));
    LOAD_TRY(events_topic_,
             cd::Topic<cadre_Event>::create(*pp_, cd::kEventsTopic, cadre_Event_desc, cd::profiles::queue_topic()));
    LOAD_TRY(assignments_topic_, cd::Topic<cadre_Assignment>::create(*pp_, cd::kAssignmentsTopic,
                                                                     cadre_Assignment_desc, cd::profiles::owned_topic()));
    LOAD_TRY(acks_topic_, cd::Topic<cadre_Ack>::create(*pp_, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic()));
    LOAD_TRY(assignments_reader_, cd::Reader<cadre_Assignment>::create(*pp_, *assignments_topic_));
    LOAD_TRY(acks_reader_, cd::Reader<cadre_Ack>::create(*pp_, *acks_topic_));
    LOAD_TRY(lap_.writer, cd::Writer<cadre_Event>::create(*pp_, *events_topic_, cd::profiles::sender_writer(lap_.source)));
    LOAD_TRY(ach_.writer, cd::Writer<cadre_Event>::create(*pp_, *events_topic_, cd::profiles::sender_writer(ach_.source)));
    LOAD_TRY(waitset_, cd::Waitset::create(*pp_));
    LOAD_TRY(assignments_cond_, cd::ReadCondition::create(assignments_reader_->handle()));
    LOAD_TRY(acks_cond_, cd::ReadCondition::create(acks_reader_->handle()));
#undef LOAD_TRY
    if (auto ok = waitset_->attach(assignments_cond_->handle(), 1); !ok) return ok;
    if (auto ok = waitset_->attach(acks_cond_->handle(), 2); !ok) return ok;

    if (o_.mode == "observe") return {};  // a pure reader: no agents, no events
    add_agent(laptop_, "Laptop",
              {{"Communication", 1.0}, {"UserInterface", 1.0}, {"AreaDivisionAlgorithm", 1.0},
               {"HumanIdentificationDisplay", 1.0}});
    for (int i = 1; i <= o_.patrollers; ++i) {
      add_agent(fmt::format("load-p-{:03}", i), "Patroller",
                {{"Communication", 1.0}, {"Movement", 1.0}, {"SuspiciousObjectDetection", 1.0}});
    }
    for (auto& a : agents_) {
      auto w = cd::Writer<cadre_AgentState>::create(
          *pp_, *agents_topic_, cd::profiles::liveliness_writer(a.msg.agent.id.value(), std::chrono::milliseconds{o_.lease_ms}));
      if (!w) return std::unexpected(w.error());
      a.writer.emplace(std::move(*w));
    }
    say(fmt::format("setup incarnation={}", o_.incarnation));
    return write_states();
  }

  // Waits (at most timeout) for samples, takes them, keeps liveliness and heartbeats going.
  cadre::Result<void> pump(std::int64_t timeout_ms) {
    flush_writers();
    auto fired = waitset_->wait(std::chrono::milliseconds{std::max<std::int64_t>(0, timeout_ms)});
    if (!fired) return std::unexpected(fired.error());
    take_assignments();
    take_acks();
    if (refused_) return cadre::fail(cadre::ErrorCode::kConflict, "the service refused incarnation {}", o_.incarnation);
    const std::int64_t t = now_ms();
    if (t - last_assert_ms_ >= o_.lease_ms / 5) {
      if (auto ok = pp_->assert_liveliness(); !ok) return ok;
      last_assert_ms_ = t;
    }
    if (t - last_state_ms_ >= o_.lease_ms / 2) {
      if (auto ok = write_states(); !ok) return ok;
    }
    // Resend the unacknowledged events after a second without progress (reliable transport
    // makes this rare; it covers a leader that changed). A resent event keeps its first write
    // time for the latency.
    for (Sender* s : {&lap_, &ach_}) {
      if (!s->unacked.empty() && t - s->last_progress_ms > 1000) {
        for (auto& [seq, p] : s->unacked) {
          if (auto ok = s->writer->write(*p.sample); !ok) return ok;
        }
        s->last_progress_ms = t;
        ++s->resends;
      }
    }
    flush_writers();
    return {};
  }

  // With --write-batch on, Cyclone keeps each writer's samples in its packet until it is full
  // or flushed: every pump flushes before it waits and before it returns.
  void flush_writers() const {
    lap_.writer->flush();
    ach_.writer->flush();
    for (const auto& a : agents_) {
      if (a.writer) a.writer->flush();
    }
  }

  // cycle: `achieved` for the PatrolAreas the patrollers were assigned, --window in flight.
  cadre::Result<void> send_achieved() {
    while (!to_achieve_.empty() && ach_.in_flight() < o_.window) {
      const std::uint64_t goal = to_achieve_.front();
      to_achieve_.pop_front();
      if (auto ok = send(ach_, reorg::GoalAchieved{reorg::GoalId{goal}}); !ok) return ok;
    }
    return {};
  }
  std::uint64_t total_acked() const { return lap_.acked + ach_.acked; }

  // Pumps until pred() or the setup timeout.
  template <typename Pred>
  cadre::Result<void> until(Pred pred, std::string_view what) {
    const std::int64_t until = now_ms() + o_.setup_timeout_ms;
    while (!pred()) {
      if (g_stop.load()) return cadre::fail(cadre::ErrorCode::kInternal, "stopped while waiting for {}", what);
      if (now_ms() > until) return cadre::fail(cadre::ErrorCode::kInternal, "timed out waiting for {}", what);
      if (auto ok = pump(50); !ok) return ok;
    }
    return {};
  }

  // The one goal of class `cls` the laptop holds, 0 if none.
  std::uint64_t laptop_goal(std::string_view cls) const {
    for (const auto& [g, h] : held_) {
      if (h.agent == laptop_ && h.cls == cls) return g;
    }
    return 0;
  }

  cadre::Result<void> send_event(std::string cls, std::uint64_t pursued, reorg::Params params) {
    reorg::AppEvent e{reorg::EventClassId{std::move(cls)}, std::move(params), reorg::GoalId{pursued}};
    return send(lap_, std::move(e));
  }

  cadre::Result<void> send_patrol(std::uint64_t divide) {
    reorg::Params p;
    p["area_id"] = fmt::format("L{}", lap_.next_seq);
    p["area"] = reorg::Polygon{{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    return send_event("patrol", divide, std::move(p));
  }

  cadre::Result<std::uint64_t> setup() {
    if (auto ok = until([&] { return laptop_goal("InteractWithUser") != 0; }, "InteractWithUser on the laptop"); !ok) {
      return std::unexpected(ok.error());
    }
    const std::uint64_t interact = laptop_goal("InteractWithUser");
    say(fmt::format("setup interact={}", interact));
    reorg::Params p;
    p["area"] = reorg::Polygon{{0, 0}, {100, 0}, {100, 100}, {0, 100}};
    if (auto ok = send_event("monitor", interact, std::move(p)); !ok) return std::unexpected(ok.error());
    if (auto ok = until([&] { return laptop_goal("DivideArea") != 0; }, "DivideArea on the laptop"); !ok) {
      return std::unexpected(ok.error());
    }
    const std::uint64_t divide = laptop_goal("DivideArea");
    say(fmt::format("setup divide={}", divide));
    return divide;
  }

  cadre::Result<void> run_rate(std::uint64_t divide_goal) {
    // `rejected`: the same event on a goal that does not exist; the organization rejects it,
    // which still goes through intake, the log, the journal, the followers and the ack.
    const std::uint64_t divide = o_.kind == "rejected" ? 1'000'000'000 : divide_goal;
    const std::int64_t start = now_ms();
    const auto warm_end = start + static_cast<std::int64_t>(o_.warmup_s * 1000);
    const auto end = warm_end + static_cast<std::int64_t>(o_.seconds * 1000);
    // --rate: the patrol events due by now (cycle: half the rate; the achieved reports follow).
    const double patrol_rate = o_.kind == "cycle" ? o_.rate / 2.0 : o_.rate;
    const std::int64_t start_us = now_us();
    std::uint64_t paced = 0;
    std::uint64_t acked_at_warm = 0;
    std::int64_t warm_mark = -1;
    std::uint64_t last_second_acked = total_acked();
    std::int64_t next_second = warm_end + 1000;
    int second = 0;
    while (!g_stop.load()) {
      std::int64_t wait_ms = 20;
      if (patrol_rate > 0) {
        const double elapsed_s = static_cast<double>(now_us() - start_us) / 1e6;
        const auto due = static_cast<std::uint64_t>(elapsed_s * patrol_rate);
        while (paced < due && lap_.in_flight() < o_.window) {
          if (auto ok = send_patrol(divide); !ok) return ok;
          ++paced;
        }
        const double next_s = static_cast<double>(paced + 1) / patrol_rate;
        wait_ms = std::clamp<std::int64_t>(static_cast<std::int64_t>((next_s - elapsed_s) * 1000.0), 0, 20);
      } else {
        while (lap_.in_flight() < o_.window) {
          if (auto ok = send_patrol(divide); !ok) return ok;
        }
      }
      if (auto ok = send_achieved(); !ok) return ok;
      if (auto ok = pump(wait_ms); !ok) return ok;
      const std::int64_t t = now_ms();
      if (warm_mark < 0 && t >= warm_end) {
        warm_mark = t;
        acked_at_warm = total_acked();
        last_second_acked = total_acked();
        record_from_us_ = now_us();
      }
      if (warm_mark >= 0 && t >= next_second) {
        ++second;
        say(fmt::format("second {} acked {}", second, total_acked() - last_second_acked));
        last_second_acked = total_acked();
        next_second += 1000;
      }
      if (t >= end) {
        const double secs = static_cast<double>(t - warm_mark) / 1000.0;
        const std::uint64_t n = total_acked() - acked_at_warm;
        say(fmt::format("result kind={} acked={} seconds={:.3f} rate={:.0f} offered_rate={:.0f} acks_with_rejection={} "
                        "goals={} epoch={} total_acked={} achieved_acked={} resends={} lost_total={} lost_overtaken={}",
                        o_.kind, n, secs, static_cast<double>(n) / secs, o_.rate, lap_.rejected + ach_.rejected,
                        held_.size(), epoch_, total_acked(), ach_.acked, lap_.resends + ach_.resends, lost_total_, lost_overtaken_));
        // Inputs written in the measured seconds and still unacknowledged at the end.
        std::size_t open = 0;
        for (const Sender* s : {&lap_, &ach_}) {
          for (const auto& [seq, p] : s->unacked) open += p.written_us >= record_from_us_ ? 1 : 0;
        }
        std::sort(latencies_ms_.begin(), latencies_ms_.end());
        say(fmt::format("latency n={} open={} p50_ms={:.2f} p90_ms={:.2f} p99_ms={:.2f} p999_ms={:.2f} max_ms={:.2f}",
                        latencies_ms_.size(), open, rank(latencies_ms_, 0.50), rank(latencies_ms_, 0.90),
                        rank(latencies_ms_, 0.99), rank(latencies_ms_, 0.999),
                        latencies_ms_.empty() ? 0.0 : latencies_ms_.back()));
        return {};
      }
    }
    return cadre::fail(cadre::ErrorCode::kInternal, "stopped");
  }

  cadre::Result<void> run_spread(std::uint64_t divide) {
    for (int i = 0; i < o_.spread_events; ++i) {
      if (auto ok = send_patrol(divide); !ok) return ok;
    }
    const std::uint64_t last = lap_.next_seq - 1;
    if (auto ok = until([&] { return lap_.acked >= last; }, "the spread events' acks"); !ok) return ok;
    // The patrollers that hold no goal now.
    auto without_goal = [&] {
      std::set<std::string> holders;
      for (const auto& [g, h] : held_) holders.insert(h.agent);
      std::vector<std::string> out;
      for (const auto& a : agents_) {
        const std::string& id = a.msg.agent.id.value();
        if (id != laptop_ && !holders.contains(id)) out.push_back(id);
      }
      return out;
    };
    // A patroller whose state reached the service after the spread events were placed gets no
    // goal from them (the IED policy keeps assignments where they are): after 2 s without one on
    // every patroller, one more patrol event per patroller without a goal, as often as needed.
    const std::int64_t give_up = now_ms() + o_.setup_timeout_ms;
    while (true) {
      const std::int64_t wait_until = now_ms() + 2000;
      while (!without_goal().empty() && now_ms() < wait_until) {
        if (g_stop.load()) return cadre::fail(cadre::ErrorCode::kInternal, "stopped while waiting for the goals");
        if (auto ok = pump(50); !ok) return ok;
      }
      const std::vector<std::string> idle = without_goal();
      if (idle.empty()) break;
      if (now_ms() > give_up) {
        return cadre::fail(cadre::ErrorCode::kInternal, "timed out waiting for a goal on every patroller");
      }
      for (std::size_t i = 0; i < idle.size(); ++i) {
        if (auto ok = send_patrol(divide); !ok) return ok;
      }
      say(fmt::format("setup {} patrollers without a goal: as many more patrol events", idle.size()));
    }
    say(fmt::format("ready agents={} goals={} rejected={} epoch={}", agents_.size(), held_.size(), lap_.rejected, epoch_));
    bool stdin_open = true;
    while (!g_stop.load() && stdin_open) {
      pollfd fd{STDIN_FILENO, POLLIN, 0};
      if (::poll(&fd, 1, 0) > 0) {
        char buf[256];
        if (::read(STDIN_FILENO, buf, sizeof buf) <= 0) stdin_open = false;
      }
      if (auto ok = pump(50); !ok) return ok;
    }
    return {};
  }

  // Prints every assignment change with the monotonic time it was taken (steady_clock us, the
  // same clock as every process on this host): `T assigned GOAL AGENT EPOCH`, `T withdrawn GOAL`.
  cadre::Result<void> run_observe() {
    observe_ = true;
    while (!g_stop.load()) {
      if (auto ok = pump(200); !ok) return ok;
    }
    return {};
  }

  const Options& options() const { return o_; }
  // Acks of this incarnation below a watermark acknowledged before (see the header).
  std::uint64_t lost_total() const { return lost_total_; }

 private:
  struct AgentSlot {
    wire::AgentStateMessage msg;
    std::optional<cd::Writer<cadre_AgentState>> writer;
  };
  struct Held {
    std::string agent;
    std::string cls;
  };
  struct Pending {
    cd::OwnedSample<cadre_Event> sample;
    std::int64_t written_us = 0;  // the first write (steady_clock)
  };
  // One sender (source id): its numbering in o_.incarnation, what is unacknowledged.
  struct Sender {
    explicit Sender(std::string id) : source(std::move(id)) {}
    std::string source;
    std::optional<cd::Writer<cadre_Event>> writer;
    std::uint64_t next_seq = 1;
    std::uint64_t acked = 0;        // the highest watermark acknowledged in o_.incarnation
    std::uint64_t acked_epoch = 0;  // the term of the ack that raised it last
    std::uint64_t lost_at = 0;      // the last lower watermark counted as lost (0: none)
    std::uint64_t lost_open = 0;    // regressions below `acked` that no ack has overtaken yet
    std::uint64_t rejected = 0;
    std::uint64_t resends = 0;
    std::int64_t last_progress_ms = 0;
    std::map<std::uint64_t, Pending> unacked;
    [[nodiscard]] std::int64_t in_flight() const { return static_cast<std::int64_t>(next_seq - 1 - acked); }
  };

  cadre::Result<void> send(Sender& s, wire::EventBody body) {
    wire::EventMessage m{wire::SenderId{s.source}, s.next_seq, std::move(body), o_.incarnation};
    auto sample = wire::to_wire(m);
    const std::int64_t t = now_us();
    if (auto ok = s.writer->write(*sample); !ok) return ok;
    if (s.unacked.empty()) s.last_progress_ms = now_ms();
    s.unacked.emplace(s.next_seq, Pending{std::move(sample), t});
    ++s.next_seq;
    return {};
  }

  void add_agent(const std::string& id, const std::string& type, const std::map<std::string, double>& caps) {
    AgentSlot a;
    a.msg.agent.id = reorg::AgentId{id};
    a.msg.agent.types.emplace_back(type);
    for (const auto& [c, v] : caps) a.msg.agent.possesses[reorg::CapabilityId{c}] = v;
    a.msg.status = wire::agent_status::kReady;
    a.msg.heartbeat = 0;
    agents_.push_back(std::move(a));
  }

  cadre::Result<void> write_states() {
    for (auto& a : agents_) {
      ++a.msg.heartbeat;
      auto s = wire::to_wire(a.msg);
      if (auto ok = a.writer->write(*s); !ok) return ok;
    }
    last_state_ms_ = now_ms();
    return {};
  }

  void take_assignments() {
    (void)assignments_reader_->for_each_taken([&](auto s) {
      const std::uint64_t goal = s->goal_id;
      if (!s.valid()) {
        if (s.instance_state() == cd::InstanceState::kDisposed) {
          held_.erase(goal);
          if (observe_) say(fmt::format("{} withdrawn {}", now_us(), goal));
        }
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m || m->epoch < epoch_) return;
      epoch_ = m->epoch;
      if (observe_) say(fmt::format("{} assigned {} {} {}", now_us(), goal, m->assignment.agent.value(), m->epoch));
      held_[goal] = Held{m->assignment.agent.value(), m->goal_class.value()};
      if (o_.kind == "cycle" && o_.mode == "rate" && m->assignment.agent.value() != laptop_ &&
          m->goal_class.value() == "PatrolArea" && reported_.insert(goal).second) {
        to_achieve_.push_back(goal);
      }
    });
  }

  void take_acks() {
    const std::int64_t t_us = now_us();
    (void)acks_reader_->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) return;
      Sender* snd = m->source.value() == lap_.source ? &lap_ : m->source.value() == ach_.source ? &ach_ : nullptr;
      if (snd == nullptr) return;
      if (m->min_incarnation != 0 && o_.incarnation <= m->min_incarnation) {
        say(fmt::format("refused {} incarnation={} min_incarnation={} reason={}", snd->source, o_.incarnation,
                        m->min_incarnation, m->rejected_reason));
        refused_ = true;
        return;
      }
      if (m->incarnation != o_.incarnation) return;
      if (m->applied < snd->acked) {
        // Acknowledged inputs above m->applied are gone from this ack's state. Counted once per
        // lower watermark: a leader that lost them repeats that ack until the run ends.
        if (m->applied != snd->lost_at) {
          snd->lost_at = m->applied;
          ++lost_total_;
          ++snd->lost_open;
          say(fmt::format("lost sender={} had={} now={} epoch={} had_epoch={} replica={}", snd->source, snd->acked,
                          m->applied, m->epoch, snd->acked_epoch, m->replica.value()));
        }
        return;
      }
      if (m->applied == snd->acked) return;
      if (m->rejected_seq > snd->acked && ++snd->rejected <= 3) {
        say(fmt::format("rejected {} {} {}", snd->source, m->rejected_seq, m->rejected_reason));
      }
      snd->acked = m->applied;
      snd->acked_epoch = m->epoch;
      lost_overtaken_ += snd->lost_open;
      snd->lost_open = 0;
      snd->lost_at = 0;
      snd->last_progress_ms = now_ms();
      for (auto it = snd->unacked.begin(); it != snd->unacked.end() && it->first <= snd->acked;) {
        if (record_from_us_ > 0 && it->second.written_us >= record_from_us_) {
          latencies_ms_.push_back(static_cast<double>(t_us - it->second.written_us) / 1000.0);
        }
        (void)snd->writer->unregister(*it->second.sample);
        it = snd->unacked.erase(it);
      }
    });
  }

  Options o_;
  std::string laptop_ = "load-laptop";
  std::optional<cd::Participant> pp_;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic_;
  std::optional<cd::Topic<cadre_Event>> events_topic_;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic_;
  std::optional<cd::Topic<cadre_Ack>> acks_topic_;
  std::optional<cd::Reader<cadre_Assignment>> assignments_reader_;
  std::optional<cd::Reader<cadre_Ack>> acks_reader_;
  Sender lap_{"bridge/load-laptop"};
  Sender ach_{"bridge/load-patrollers"};
  std::deque<std::uint64_t> to_achieve_;
  std::set<std::uint64_t> reported_;
  std::optional<cd::Waitset> waitset_;
  std::optional<cd::ReadCondition> assignments_cond_;
  std::optional<cd::ReadCondition> acks_cond_;
  std::vector<AgentSlot> agents_;
  std::map<std::uint64_t, Held> held_;
  std::uint64_t epoch_ = 0;
  bool observe_ = false;
  bool refused_ = false;
  std::uint64_t lost_total_ = 0;
  std::uint64_t lost_overtaken_ = 0;
  std::int64_t record_from_us_ = 0;  // latencies of inputs written from here on (0: not yet)
  std::vector<double> latencies_ms_;
  std::int64_t last_assert_ms_ = 0;
  std::int64_t last_state_ms_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (!parse(argc, argv, o)) {
    std::fputs("reorgd_load: bad flags (see --help)\n", stderr);
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);
  std::signal(SIGPIPE, SIG_IGN);
  Load load{o};
  if (auto ok = load.create(); !ok) {
    fmt::print(stderr, "reorgd_load: {}\n", ok.error().message);
    return 1;
  }
  if (o.mode == "observe") {
    auto ok = load.run_observe();
    if (!ok) fmt::print(stderr, "reorgd_load: {}\n", ok.error().message);
    return ok ? 0 : 1;
  }
  auto divide = load.setup();
  if (!divide) {
    fmt::print(stderr, "reorgd_load: {}\n", divide.error().message);
    return 1;
  }
  auto ok = o.mode == "rate" ? load.run_rate(*divide) : load.run_spread(*divide);
  if (!ok) {
    fmt::print(stderr, "reorgd_load: {}\n", ok.error().message);
    return 1;
  }
  if (load.lost_total() > 0) {
    fmt::print(stderr, "reorgd_load: {} acknowledged watermark regressions (lost lines above)\n", load.lost_total());
    return 1;
  }
  return 0;
}
