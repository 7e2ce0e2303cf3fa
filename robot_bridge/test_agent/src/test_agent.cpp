#include "cadre/test_agent/test_agent.hpp"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <utility>

#include <fmt/format.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace cadre::test_agent {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;
using reorg::AgentId;
using reorg::GoalId;

namespace {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string cur;
  std::istringstream in{s};
  while (std::getline(in, cur, sep)) out.push_back(cur);
  return out;
}

std::optional<double> to_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  double v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<std::int64_t> to_int(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::int64_t v = 0;
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, v);
  if (ec != std::errc{} || p != end) return std::nullopt;
  return v;
}

std::optional<reorg::Point> to_point(const std::string& s) {
  auto xy = split(s, ',');
  if (xy.size() != 2) return std::nullopt;
  auto x = to_double(xy[0]);
  auto y = to_double(xy[1]);
  if (!x || !y) return std::nullopt;
  return reorg::Point{*x, *y};
}

reorg::Value to_value(const std::string& s) {
  if (s.rfind("s:", 0) == 0) return s.substr(2);
  if (s.find(';') != std::string::npos) {
    reorg::Polygon poly;
    for (const auto& part : split(s, ';')) {
      auto p = to_point(part);
      if (!p) return s;
      poly.push_back(*p);
    }
    return poly;
  }
  if (auto p = to_point(s)) return *p;
  if (s == "true") return true;
  if (s == "false") return false;
  if (auto i = to_int(s)) return *i;
  if (auto d = to_double(s)) return *d;
  return s;
}

Result<GoalId> to_goal(const std::string& s) {
  auto v = to_int(s);
  if (!v || *v < 1) return fail(ErrorCode::kInvalidInput, "goal id '{}': expected a number >= 1", s);
  return GoalId{static_cast<std::uint64_t>(*v)};
}

}  // namespace

Result<std::map<std::string, double>> parse_possesses(const std::string& text) {
  std::map<std::string, double> out;
  if (text.empty()) return out;
  for (const auto& item : split(text, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      return fail(ErrorCode::kInvalidInput, "possesses '{}': expected capability=value", item);
    }
    auto v = to_double(item.substr(eq + 1));
    if (!v || *v < 0.0 || *v > 1.0) {
      return fail(ErrorCode::kInvalidInput, "possesses '{}': the value must be a number in [0, 1]", item);
    }
    out[item.substr(0, eq)] = *v;
  }
  return out;
}

struct TestAgent::Impl {
  Config config;
  Output out;
  std::string source;  // "bridge/<id>"
  std::optional<cd::Participant> participant;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic;
  std::optional<cd::Topic<cadre_Event>> events_topic;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic;
  std::optional<cd::Topic<cadre_Ack>> acks_topic;
  std::optional<cd::Writer<cadre_AgentState>> state_writer;
  std::optional<cd::Writer<cadre_Event>> event_writer;
  std::optional<cd::Reader<cadre_Assignment>> assignments_reader;
  std::optional<cd::Reader<cadre_Ack>> acks_reader;

  struct Held {
    std::string role;
    std::string cls;
    std::uint64_t epoch = 0;
  };
  std::map<std::uint64_t, Held> held;  // goal id -> what this agent pursues
  std::uint64_t highest_epoch = 0;
  std::uint64_t next_seq = 1;
  std::uint64_t acked = 0;
  struct Pending {
    cd::OwnedSample<cadre_Event> sample;
    std::int64_t sent_ms = 0;
  };
  std::map<std::uint64_t, Pending> unacked;
  std::int64_t last_assert_ms = 0;

  Result<void> send(wire::EventBody body, std::int64_t now_ms) {
    wire::EventMessage m{wire::SenderId{source}, next_seq, std::move(body)};
    Pending p{wire::to_wire(m), now_ms};
    if (auto ok = event_writer->write(*p.sample); !ok) return ok;
    unacked.emplace(next_seq, std::move(p));
    ++next_seq;
    return {};
  }

  // Never two epochs at once: a batch that brings a newer epoch first prints `epoch N`, then
  // withdraws every goal the newer primary does not (re)assign to this agent in that batch, then
  // prints what it assigns (goals kept across the change are stated again with the new epoch).
  // A take-over writes every assignment at once, so a kept goal usually arrives in the same
  // batch; if not, it is withdrawn and assigned again.
  void take_assignments() {
    std::vector<wire::AssignmentMessage> batch;
    std::vector<std::uint64_t> disposed;
    auto drained = assignments_reader->for_each_taken([&](auto s) {
      if (!s.valid()) {
        // Disposed: withdrawn. No writers: the primary died; its successor will say more.
        if (s.instance_state() == cd::InstanceState::kDisposed) disposed.push_back(s->goal_id);
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m) {
        out(fmt::format("error ignored assignment: {}", m.error().message));
        return;
      }
      batch.push_back(std::move(*m));
    });
    if (!drained) out(fmt::format("error assignments: {}", drained.error().message));
    std::uint64_t newest = highest_epoch;
    for (const auto& m : batch) newest = std::max(newest, m.epoch);
    if (newest > highest_epoch) {
      highest_epoch = newest;
      out(fmt::format("epoch {}", highest_epoch));
      std::set<std::uint64_t> kept;
      for (const auto& m : batch) {
        if (m.epoch == highest_epoch && m.assignment.agent.value() == config.agent_id) kept.insert(m.assignment.goal.value);
      }
      for (auto it = held.begin(); it != held.end();) {
        if (kept.contains(it->first)) {
          ++it;
          continue;
        }
        out(fmt::format("withdrawn {}", it->first));
        it = held.erase(it);
      }
    }
    for (const auto& m : batch) {
      if (m.epoch < highest_epoch) continue;
      const std::uint64_t goal = m.assignment.goal.value;
      if (m.assignment.agent.value() == config.agent_id) {
        Held h{m.assignment.role.value(), m.goal_class.value(), m.epoch};
        auto it = held.find(goal);
        if (it == held.end() || it->second.role != h.role || it->second.epoch != h.epoch) {
          out(fmt::format("assigned {} {} {} {}", goal, h.role, h.cls, h.epoch));
        }
        held[goal] = std::move(h);
      } else if (held.erase(goal) > 0) {
        out(fmt::format("withdrawn {}", goal));
      }
    }
    for (std::uint64_t goal : disposed) {
      if (held.erase(goal) > 0) out(fmt::format("withdrawn {}", goal));
    }
  }

  void take_acks() {
    auto drained = acks_reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) {
        out(fmt::format("error ignored ack: {}", m.error().message));
        return;
      }
      if (m->source.value() != source || m->applied <= acked) return;
      if (m->rejected_seq > acked) out(fmt::format("rejected {} {}", m->rejected_seq, m->rejected_reason));
      acked = m->applied;
      out(fmt::format("acked {}", acked));
      for (auto it = unacked.begin(); it != unacked.end() && it->first <= acked;) {
        (void)event_writer->unregister(*it->second.sample);  // nobody needs it any more
        it = unacked.erase(it);
      }
    });
    if (!drained) out(fmt::format("error acks: {}", drained.error().message));
  }
};

TestAgent::TestAgent(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

TestAgent::~TestAgent() {
  if (!impl_) return;
  impl_->acks_reader.reset();
  impl_->assignments_reader.reset();
  impl_->event_writer.reset();
  impl_->state_writer.reset();
  impl_->acks_topic.reset();
  impl_->assignments_topic.reset();
  impl_->events_topic.reset();
  impl_->agents_topic.reset();
  if (impl_->participant) (void)impl_->participant->reset();
}

Result<std::unique_ptr<TestAgent>> TestAgent::create(const Config& config, Output out) {
  if (config.agent_id.empty()) return fail(ErrorCode::kInvalidInput, "agent id: must not be empty");
  if (config.types.empty()) return fail(ErrorCode::kInvalidInput, "types: at least one agent type");
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->out = std::move(out);
  impl->source = "bridge/" + config.agent_id;

  cd::ParticipantOptions po;
  po.name = "cadre-test-agent/" + config.agent_id;
  po.user_data = config.agent_id;
  auto pp = cd::Participant::create(config.domain_id, po);
  if (!pp) return fail(pp.error().code, "participant (domain {}): {}", config.domain_id, pp.error().message);
  impl->participant.emplace(std::move(*pp));
  const cd::Participant& p = *impl->participant;

#define CADRE_TRY_EMPLACE(slot, expr)                                \
  do {                                                               \
    auto r_ = (expr);                                                \
    if (!r_) return fail(r_.error().code, "{}", r_.error().message); \
    (slot).emplace(std::move(*r_));                                  \
  } while (false)

  CADRE_TRY_EMPLACE(impl->agents_topic, cd::Topic<cadre_AgentState>::create(p, cd::kAgentsTopic, cadre_AgentState_desc,
                                                                            cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(impl->events_topic,
                    cd::Topic<cadre_Event>::create(p, cd::kEventsTopic, cadre_Event_desc, cd::profiles::queue_topic()));
  CADRE_TRY_EMPLACE(impl->assignments_topic,
                    cd::Topic<cadre_Assignment>::create(p, cd::kAssignmentsTopic, cadre_Assignment_desc,
                                                        cd::profiles::owned_topic()));
  CADRE_TRY_EMPLACE(impl->acks_topic,
                    cd::Topic<cadre_Ack>::create(p, cd::kAcksTopic, cadre_Ack_desc, cd::profiles::owned_topic()));
  CADRE_TRY_EMPLACE(impl->assignments_reader, cd::Reader<cadre_Assignment>::create(p, *impl->assignments_topic));
  CADRE_TRY_EMPLACE(impl->acks_reader, cd::Reader<cadre_Ack>::create(p, *impl->acks_topic));
  CADRE_TRY_EMPLACE(impl->event_writer,
                    cd::Writer<cadre_Event>::create(p, *impl->events_topic, cd::profiles::sender_writer(impl->source)));
  CADRE_TRY_EMPLACE(impl->state_writer,
                    cd::Writer<cadre_AgentState>::create(
                        p, *impl->agents_topic,
                        cd::profiles::liveliness_writer(config.agent_id, std::chrono::milliseconds{config.lease_ms})));
#undef CADRE_TRY_EMPLACE

  wire::AgentStateMessage st;
  st.agent.id = AgentId{config.agent_id};
  for (const auto& t : config.types) st.agent.types.emplace_back(t);
  for (const auto& [c, v] : config.possesses) st.agent.possesses[reorg::CapabilityId{c}] = v;
  st.status = wire::agent_status::kReady;
  st.heartbeat = 1;
  auto sample = wire::to_wire(st);
  if (auto ok = impl->state_writer->write(*sample); !ok) return fail(ok.error().code, "{}", ok.error().message);
  return std::unique_ptr<TestAgent>{new TestAgent{std::move(impl)}};
}

Result<void> TestAgent::handle_line(const std::string& line, std::int64_t now_ms) {
  std::vector<std::string> words;
  for (auto& w : split(line, ' ')) {
    if (!w.empty()) words.push_back(std::move(w));
  }
  if (words.empty()) return {};
  const std::string& verb = words[0];
  if (verb == "achieved" || verb == "failed") {
    if (words.size() != 2) return fail(ErrorCode::kInvalidInput, "{}: expected '{} GOALID'", verb, verb);
    auto g = to_goal(words[1]);
    if (!g) return std::unexpected(g.error());
    if (verb == "achieved") return impl_->send(reorg::GoalAchieved{*g}, now_ms);
    return impl_->send(reorg::GoalFailed{*g}, now_ms);
  }
  if (verb == "event") {
    if (words.size() < 3) return fail(ErrorCode::kInvalidInput, "event: expected 'event CLASS GOALID key=value ...'");
    auto g = to_goal(words[2]);
    if (!g) return std::unexpected(g.error());
    reorg::AppEvent e{reorg::EventClassId{words[1]}, {}, *g};
    for (std::size_t i = 3; i < words.size(); ++i) {
      const auto eq = words[i].find('=');
      if (eq == std::string::npos || eq == 0) {
        return fail(ErrorCode::kInvalidInput, "event parameter '{}': expected key=value", words[i]);
      }
      e.params[words[i].substr(0, eq)] = to_value(words[i].substr(eq + 1));
    }
    return impl_->send(std::move(e), now_ms);
  }
  return fail(ErrorCode::kInvalidInput, "unknown command '{}' (event, achieved, failed)", verb);
}

Result<void> TestAgent::poll(std::int64_t now_ms) {
  Impl& n = *impl_;
  if (now_ms - n.last_assert_ms >= std::max<std::int64_t>(1, n.config.lease_ms / 5)) {
    if (auto ok = n.participant->assert_liveliness(); !ok) return ok;
    n.last_assert_ms = now_ms;
  }
  n.take_assignments();
  n.take_acks();
  for (auto& [seq, pending] : n.unacked) {
    if (now_ms - pending.sent_ms < n.config.resend_ms) continue;
    if (auto ok = n.event_writer->write(*pending.sample); !ok) return ok;
    pending.sent_ms = now_ms;
  }
  return {};
}

}  // namespace cadre::test_agent
