#include "cadre/bridge_dds/agent_link.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "cadre/dds/entity.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"

namespace cadre::bridge_dds {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

struct AgentLink::Impl {
  LinkConfig config;
  std::string source;
  std::optional<cd::Participant> participant;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic;
  std::optional<cd::Topic<cadre_Event>> events_topic;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic;
  std::optional<cd::Topic<cadre_Ack>> acks_topic;
  std::optional<cd::Topic<cadre_ObjectReport>> objects_topic;
  std::optional<cd::Writer<cadre_AgentState>> state_writer;
  std::optional<cd::Writer<cadre_Event>> event_writer;
  std::optional<cd::Writer<cadre_ObjectReport>> object_writer;
  std::optional<cd::Reader<cadre_Assignment>> assignments_reader;
  std::optional<cd::Reader<cadre_Ack>> acks_reader;
  std::optional<cd::Reader<cadre_AgentState>> agents_reader;
  std::optional<cd::Reader<cadre_ObjectReport>> objects_reader;
  std::map<std::string, wire::AgentStateMessage> team;
  std::map<std::string, wire::ObjectReportMessage> objects;

  wire::AgentStateMessage state;
  std::int64_t last_state_ms = 0;
  std::int64_t last_assert_ms = 0;
  std::map<std::uint64_t, HeldGoal> held;
  std::uint64_t held_epoch = 0;  // the term `held` is of
  bridge::AckGate gate{"", 0};   // the highest term, this source's incarnation and watermark
  std::map<std::uint64_t, reorg::wire::EventMessage> sent;  // of this incarnation, for unregister by key
  std::map<std::string, double> sigmas;   // report()'s sigma per object id
  std::deque<std::string> sigma_order;    // oldest first, at most kMaxSigmas

  Result<void> write_state(std::int64_t now_ms) {
    ++state.heartbeat;
    auto w = wire::to_wire(state);
    if (auto ok = state_writer->write(*w); !ok) return ok;
    last_state_ms = now_ms;
    return {};
  }
  void take_assignments(LinkUpdate& u);
  void take_acks(LinkUpdate& u);
  void take_team(LinkUpdate& u);
};

AgentLink::AgentLink(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
AgentLink::~AgentLink() = default;

const std::string& AgentLink::source() const { return impl_->source; }
std::string AgentLink::source_for(const std::string& agent_id) { return "bridge/" + agent_id; }
std::uint64_t AgentLink::incarnation() const { return impl_->gate.incarnation(); }

Result<void> AgentLink::set_incarnation(std::uint64_t incarnation) {
  Impl& n = *impl_;
  if (incarnation <= n.gate.incarnation()) {
    return fail(ErrorCode::kInvalidInput, "incarnation {} is not above the link's {}", incarnation,
                n.gate.incarnation());
  }
  n.gate.renew(incarnation);
  // The old numbering's instances: the renumbered events reuse some of their keys, the rest
  // would stay registered for nothing.
  Result<void> result;
  for (auto& [seq, event] : n.sent) {
    auto w = wire::to_wire(event);
    if (auto ok = n.event_writer->unregister(*w); !ok && result) result = ok;
  }
  n.sent.clear();
  return result;
}

Result<std::unique_ptr<AgentLink>> AgentLink::create(const LinkConfig& config) {
  if (config.agent_id.empty()) return fail(ErrorCode::kInvalidInput, "agent id: must not be empty");
  if (config.types.empty()) return fail(ErrorCode::kInvalidInput, "agent types: at least one");
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  if (config.incarnation == 0) return fail(ErrorCode::kInvalidInput, "incarnation: must be >= 1");
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->source = source_for(config.agent_id);
  impl->gate = bridge::AckGate{impl->source, config.incarnation};
  cd::ParticipantOptions po;
  po.name = "cadre-bridge/" + config.agent_id;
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
  CADRE_TRY_EMPLACE(impl->objects_topic, cd::Topic<cadre_ObjectReport>::create(p, cd::kObjectsTopic,
                                                                               cadre_ObjectReport_desc,
                                                                               cd::profiles::state_topic()));
  CADRE_TRY_EMPLACE(impl->assignments_reader, cd::Reader<cadre_Assignment>::create(p, *impl->assignments_topic));
  CADRE_TRY_EMPLACE(impl->acks_reader, cd::Reader<cadre_Ack>::create(p, *impl->acks_topic));
  CADRE_TRY_EMPLACE(impl->agents_reader, cd::Reader<cadre_AgentState>::create(p, *impl->agents_topic));
  CADRE_TRY_EMPLACE(impl->objects_reader, cd::Reader<cadre_ObjectReport>::create(p, *impl->objects_topic));
  CADRE_TRY_EMPLACE(impl->event_writer,
                    cd::Writer<cadre_Event>::create(p, *impl->events_topic, cd::profiles::sender_writer(impl->source)));
  CADRE_TRY_EMPLACE(impl->object_writer, cd::Writer<cadre_ObjectReport>::create(
                                             p, *impl->objects_topic, cd::profiles::sender_writer(impl->source)));
  CADRE_TRY_EMPLACE(impl->state_writer,
                    cd::Writer<cadre_AgentState>::create(
                        p, *impl->agents_topic,
                        cd::profiles::liveliness_writer(config.agent_id, std::chrono::milliseconds{config.lease_ms})));
#undef CADRE_TRY_EMPLACE
  impl->state.agent.id = reorg::AgentId{config.agent_id};
  for (const auto& t : config.types) impl->state.agent.types.emplace_back(t);
  return std::unique_ptr<AgentLink>{new AgentLink{std::move(impl)}};
}

Result<void> AgentLink::set_state(const std::map<std::string, double>& possesses, const wire::Pose& pose,
                                  std::uint32_t status, std::int64_t now_ms) {
  Impl& n = *impl_;
  std::map<reorg::CapabilityId, double> caps;
  for (const auto& [c, v] : possesses) caps[reorg::CapabilityId{c}] = std::clamp(v, 0.0, 1.0);
  const bool changed = caps != n.state.agent.possesses || status != n.state.status || n.last_state_ms == 0;
  n.state.agent.possesses = std::move(caps);
  n.state.pose = pose;
  n.state.status = status;
  if (changed) return n.write_state(now_ms);
  return {};
}

wire::EventMessage add_position_sigma(const wire::EventMessage& event, const std::map<std::string, double>& sigmas,
                                      const std::string& object_param, const std::string& sigma_param) {
  const auto* app = std::get_if<reorg::AppEvent>(&event.body);
  if (app == nullptr || sigma_param.empty() || app->params.contains(sigma_param)) return event;
  auto it = app->params.find(object_param);
  const auto* object = it == app->params.end() ? nullptr : std::get_if<std::string>(&it->second);
  if (object == nullptr) return event;
  auto s = sigmas.find(*object);
  if (s == sigmas.end() || !(s->second > 0.0)) return event;
  wire::EventMessage out = event;
  std::get<reorg::AppEvent>(out.body).params.emplace(sigma_param, reorg::Value{s->second});
  return out;
}

Result<void> AgentLink::send(const wire::EventMessage& event) {
  if (event.incarnation != impl_->gate.incarnation()) {
    return fail(ErrorCode::kInvalidInput, "event {} of incarnation {}: the link sends incarnation {}", event.seq,
                event.incarnation, impl_->gate.incarnation());
  }
  const wire::EventMessage out =
      add_position_sigma(event, impl_->sigmas, impl_->config.object_param, impl_->config.sigma_param);
  auto w = wire::to_wire(out);
  if (auto ok = impl_->event_writer->write(*w); !ok) return ok;
  impl_->sent.insert_or_assign(out.seq, out);
  return {};
}

Result<void> AgentLink::forget(std::uint64_t seq) {
  auto it = impl_->sent.find(seq);
  if (it == impl_->sent.end()) return {};
  auto w = wire::to_wire(it->second);
  impl_->sent.erase(it);
  return impl_->event_writer->unregister(*w);
}

Result<void> AgentLink::forget_through(std::uint64_t watermark) {
  while (!impl_->sent.empty() && impl_->sent.begin()->first <= watermark) {
    if (auto ok = forget(impl_->sent.begin()->first); !ok) return ok;
  }
  return {};
}

Result<void> AgentLink::report(const wire::ObjectReportMessage& object, double sigma_m) {
  Impl& n = *impl_;
  if (std::isfinite(sigma_m) && sigma_m > 0.0) {
    const std::string& id = object.object.value();
    if (!n.sigmas.contains(id)) n.sigma_order.push_back(id);
    n.sigmas.insert_or_assign(id, sigma_m);
    while (n.sigma_order.size() > kMaxSigmas) {
      n.sigmas.erase(n.sigma_order.front());
      n.sigma_order.pop_front();
    }
  }
  auto w = wire::to_wire(object);
  return impl_->object_writer->write(*w);
}

void AgentLink::Impl::take_assignments(LinkUpdate& u) {
  std::vector<wire::AssignmentMessage> batch;
  std::vector<std::uint64_t> disposed;
  auto drained = assignments_reader->for_each_taken([&](auto s) {
    if (!s.valid()) {
      if (s.instance_state() == cd::InstanceState::kDisposed) disposed.push_back(s->goal_id);
      return;
    }
    auto m = wire::from_wire(s.data());
    if (!m) {
      u.errors.push_back(fmt::format("ignored assignment: {}", m.error().message));
      return;
    }
    batch.push_back(std::move(*m));
  });
  if (!drained) u.errors.push_back(fmt::format("assignments: {}", drained.error().message));
  bool newest_in_batch = false;
  for (const auto& m : batch) (void)gate.admit_term(m.epoch);  // raises the highest term
  const std::uint64_t term = gate.highest_term();
  for (const auto& m : batch) newest_in_batch = newest_in_batch || m.epoch == term;
  const auto before = held;
  if (newest_in_batch && term > held_epoch) {
    held_epoch = term;
    std::set<std::uint64_t> kept;
    for (const auto& m : batch) {
      if (m.epoch == term && m.assignment.agent.value() == config.agent_id) kept.insert(m.assignment.goal.value);
    }
    std::erase_if(held, [&](const auto& kv) { return !kept.contains(kv.first); });
  }
  for (const auto& m : batch) {
    if (m.epoch < term) continue;  // an older leader's (the term may have come from an ack)
    const std::uint64_t goal = m.assignment.goal.value;
    if (m.assignment.agent.value() == config.agent_id) {
      held[goal] = HeldGoal{goal, m.assignment.role.value(), m.goal_class.value(), m.params, m.epoch};
    } else {
      held.erase(goal);
    }
  }
  for (std::uint64_t g : disposed) held.erase(g);
  u.held_changed = held != before;
}

void AgentLink::Impl::take_acks(LinkUpdate& u) {
  auto drained = acks_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    auto m = wire::from_wire(s.data());
    if (!m) {
      u.errors.push_back(fmt::format("ignored ack: {}", m.error().message));
      return;
    }
    const bridge::AckDecision d = gate.take({m->source.value(), m->epoch, m->incarnation, m->applied,
                                             m->rejected_seq, m->rejected_reason, m->min_incarnation});
    if (d.kind == bridge::AckDecision::kWatermark) {
      if (d.rejected_seq != 0) u.rejected.emplace_back(d.rejected_seq, std::string{d.reason});
      u.acked = d.watermark;
    } else if (d.kind == bridge::AckDecision::kRefused) {
      u.renew_above = std::max(u.renew_above.value_or(0), d.renew_above);
    }
  });
  if (!drained) u.errors.push_back(fmt::format("acks: {}", drained.error().message));
}

void AgentLink::Impl::take_team(LinkUpdate& u) {
  auto agents = agents_reader->for_each_taken([&](auto s) {
    const std::string id = s->agent_id != nullptr ? s->agent_id : "";
    if (!s.valid()) {
      if (s.instance_state() != cd::InstanceState::kAlive) team.erase(id);  // gone or disposed
      return;
    }
    auto m = wire::from_wire(s.data());
    if (!m) {
      u.errors.push_back(fmt::format("ignored agent state: {}", m.error().message));
      return;
    }
    if (m->agent.id.value() != config.agent_id) team[m->agent.id.value()] = std::move(*m);
  });
  if (!agents) u.errors.push_back(fmt::format("agents: {}", agents.error().message));
  auto reports = objects_reader->for_each_taken([&](auto s) {
    if (!s.valid()) return;
    auto m = wire::from_wire(s.data());
    if (!m) {
      u.errors.push_back(fmt::format("ignored object report: {}", m.error().message));
      return;
    }
    objects[m->object.value()] = std::move(*m);
  });
  if (!reports) u.errors.push_back(fmt::format("objects: {}", reports.error().message));
}

Result<LinkUpdate> AgentLink::poll(std::int64_t now_ms) {
  Impl& n = *impl_;
  LinkUpdate u;
  if (now_ms - n.last_assert_ms >= std::max<std::int64_t>(1, n.config.lease_ms / 5)) {
    if (auto ok = n.participant->assert_liveliness(); !ok) return std::unexpected(ok.error());
    n.last_assert_ms = now_ms;
  }
  if (n.last_state_ms != 0 && now_ms - n.last_state_ms >= std::max<std::int64_t>(1, n.config.lease_ms / 2)) {
    if (auto ok = n.write_state(now_ms); !ok) return std::unexpected(ok.error());
  }
  n.take_assignments(u);
  n.take_acks(u);
  n.take_team(u);
  u.held = n.held;
  u.team = n.team;
  u.objects = n.objects;
  u.epoch = n.gate.highest_term();
  u.incarnation = n.gate.incarnation();
  return u;
}

}  // namespace cadre::bridge_dds
