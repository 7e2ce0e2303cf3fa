#include "cadre/console/dds/console_node.hpp"

#include <algorithm>
#include <deque>
#include <set>
#include <utility>

#include <fmt/format.h>

#include "cadre/bridge/sender.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/liveliness.hpp"
#include "cadre/dds/profiles.hpp"
#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace cadre::console::dds {

namespace cd = ::cadre::dds;
namespace wire = ::cadre::reorg::wire;

namespace {

wire::CommandKind to_wire_kind(OutKind k) {
  switch (k) {
    case OutKind::kMonitor: return wire::CommandKind::kMonitor;
    case OutKind::kIdentify: return wire::CommandKind::kIdentify;
    case OutKind::kRaise: return wire::CommandKind::kRaise;
    case OutKind::kAchieved: return wire::CommandKind::kAchieved;
    case OutKind::kFailed: return wire::CommandKind::kFailed;
    case OutKind::kSetPossesses: return wire::CommandKind::kSetPossesses;
    case OutKind::kDecommission: return wire::CommandKind::kDecommission;
    case OutKind::kReadmit: return wire::CommandKind::kReadmit;
    case OutKind::kPin: return wire::CommandKind::kPin;
    case OutKind::kUnpin: return wire::CommandKind::kUnpin;
    case OutKind::kForbid: return wire::CommandKind::kForbid;
    case OutKind::kAllow: return wire::CommandKind::kAllow;
    case OutKind::kReorganize: return wire::CommandKind::kReorganize;
    case OutKind::kAddReplica: return wire::CommandKind::kAddReplica;
    case OutKind::kPromoteReplica: return wire::CommandKind::kPromoteReplica;
    case OutKind::kRemoveReplica: return wire::CommandKind::kRemoveReplica;
  }
  return wire::CommandKind::kReorganize;
}

wire::ObjectClass to_wire_class(ObjectClass c) {
  switch (c) {
    case ObjectClass::kUnknown: return wire::ObjectClass::kUnknown;
    case ObjectClass::kSuspicious: return wire::ObjectClass::kSuspicious;
    case ObjectClass::kIed: return wire::ObjectClass::kIed;
    case ObjectClass::kInert: return wire::ObjectClass::kInert;
  }
  return wire::ObjectClass::kUnknown;
}

ObjectClass from_wire_class(wire::ObjectClass c) {
  switch (c) {
    case wire::ObjectClass::kUnknown: return ObjectClass::kUnknown;
    case wire::ObjectClass::kSuspicious: return ObjectClass::kSuspicious;
    case wire::ObjectClass::kIed: return ObjectClass::kIed;
    case wire::ObjectClass::kInert: return ObjectClass::kInert;
  }
  return ObjectClass::kUnknown;
}

std::string truncated(std::string s) {
  if (s.size() > wire::kMaxTextLength) s.resize(wire::kMaxTextLength);
  return s;
}

}  // namespace

struct ConsoleNode::Impl {
  NodeConfig config;
  Model* model = nullptr;
  std::optional<cd::Participant> participant;
  std::optional<cd::Topic<cadre_AgentState>> agents_topic;
  std::optional<cd::Topic<cadre_GoalInstance>> goals_topic;
  std::optional<cd::Topic<cadre_Assignment>> assignments_topic;
  std::optional<cd::Topic<cadre_OperatorCommand>> commands_topic;
  std::optional<cd::Topic<cadre_Ack>> acks_topic;
  std::optional<cd::Topic<cadre_ObjectReport>> objects_topic;
  std::optional<cd::Topic<cadre_ReplicaStatus>> replicas_topic;
  std::optional<cd::Reader<cadre_AgentState>> agents_reader;
  std::optional<cd::Reader<cadre_GoalInstance>> goals_reader;
  std::optional<cd::Reader<cadre_Assignment>> assignments_reader;
  std::optional<cd::Reader<cadre_Ack>> acks_reader;
  std::optional<cd::Reader<cadre_ObjectReport>> objects_reader;
  std::optional<cd::Reader<cadre_ReplicaStatus>> replicas_reader;
  std::unique_ptr<cd::LivelinessTracker> agents_liveness;
  std::unique_ptr<cd::LivelinessTracker> replicas_liveness;
  std::optional<cd::Writer<cadre_AgentState>> state_writer;
  std::optional<cd::Writer<cadre_OperatorCommand>> command_writer;

  std::uint64_t heartbeat = 0;
  std::int64_t last_assert_ms = -1'000'000;
  std::int64_t last_state_ms = -1'000'000;
  bridge::AckGate gate{"", 0};  // this console id and incarnation, the highest ack term

  struct Queued {
    std::uint64_t id = 0;   // submit()'s number, never renumbered
    std::uint64_t seq = 0;  // on the wire, in gate.incarnation()
    Outgoing out;
    std::optional<cd::OwnedSample<cadre_OperatorCommand>> sample;  // once sent
    std::int64_t sent_ms = 0;
  };
  std::deque<Queued> queue;  // front: in flight once sent
  std::uint64_t next_id = 1;
  std::uint64_t next_seq = 1;
  void push(Outgoing out) { queue.push_back(Queued{next_id++, next_seq++, std::move(out), std::nullopt, 0}); }
  std::map<std::uint64_t, Outcome> outcomes;
  std::set<std::uint64_t> divided;  // DivideArea goals this console has divided

  Result<void> write_state(std::int64_t now_ms) {
    if (!state_writer) return {};
    wire::AgentStateMessage st;
    st.agent.id = reorg::AgentId{config.agent_id};
    for (const auto& t : config.agent_types) st.agent.types.emplace_back(t);
    for (const auto& [c, v] : config.possesses) st.agent.possesses[reorg::CapabilityId{c}] = v;
    if (const auto& d = model->vocabulary().divide; d && !config.divide) st.agent.possesses[d->capability] = 0.0;
    if (config.pose) st.pose = wire::Pose{config.pose->x, config.pose->y, config.pose->theta};
    st.status = wire::agent_status::kReady;
    st.heartbeat = ++heartbeat;
    auto sample = wire::to_wire(st);
    if (auto ok = state_writer->write(*sample); !ok) return ok;
    last_state_ms = now_ms;
    return {};
  }

  void take_agents(std::int64_t now_ms) {
    auto drained = agents_reader->for_each_taken([&](auto s) {
      if (!s.valid()) {
        if (s.instance_state() != cd::InstanceState::kAlive && s->agent_id != nullptr) {
          model->on_agent_lost(s->agent_id, now_ms);
        }
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m) return;
      agents_liveness->note_sample(s.publication_handle(), m->agent.id.value());
      AgentInfo a;
      a.id = m->agent.id.value();
      for (const auto& t : m->agent.types) a.types.push_back(t.value());
      for (const auto& [c, v] : m->agent.possesses) a.possesses[c.value()] = v;
      a.pose = Pose{m->pose.x, m->pose.y, m->pose.theta};
      a.status = m->status;
      a.alive = s.instance_state() == cd::InstanceState::kAlive;
      model->on_agent(a, now_ms);
    });
    (void)drained;
    for (const auto& e : agents_liveness->poll()) {
      if (e.id.empty()) continue;
      if (e.change == cd::LivenessChange::kLost) model->on_agent_lost(e.id, now_ms);
      if (e.change == cd::LivenessChange::kRegained) {
        auto it = model->agents().find(e.id);
        if (it != model->agents().end() && !it->second.alive) {
          AgentInfo a = it->second;
          a.alive = true;
          model->on_agent(a, now_ms);
        }
      }
    }
  }

  void take_goals(std::int64_t now_ms) {
    (void)goals_reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) return;
      model->on_goal(GoalInfo{m->epoch, std::move(m->goal)}, now_ms);
    });
    (void)assignments_reader->for_each_taken([&](auto s) {
      if (!s.valid()) {
        if (s.instance_state() == cd::InstanceState::kDisposed) model->on_assignment_withdrawn(s->goal_id, now_ms);
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m) return;
      model->on_assignment(AssignmentInfo{m->epoch, m->assignment, m->goal_class.value(), std::move(m->params)},
                           now_ms);
    });
    (void)objects_reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) return;
      model->on_object(ObjectReportInfo{m->object.value(), m->position, from_wire_class(m->classification),
                                        m->confidence, m->reported_by.value(), m->pending_identification},
                       now_ms);
    });
  }

  void take_replicas(std::int64_t now_ms) {
    (void)replicas_reader->for_each_taken([&](auto s) {
      if (!s.valid()) {
        if (s.instance_state() != cd::InstanceState::kAlive && s->replica_id != nullptr) {
          model->on_replica_lost(s->replica_id, now_ms);
        }
        return;
      }
      auto m = wire::from_wire(s.data());
      if (!m) return;
      replicas_liveness->note_sample(s.publication_handle(), m->replica.value());
      model->on_replica(ReplicaInfo{m->replica.value(), m->epoch, m->primary,
                                    s.instance_state() == cd::InstanceState::kAlive},
                        now_ms);
    });
    for (const auto& e : replicas_liveness->poll()) {
      if (e.id.empty()) continue;
      if (e.change == cd::LivenessChange::kLost) model->on_replica_lost(e.id, now_ms);
      if (e.change == cd::LivenessChange::kRegained) {
        auto it = model->replicas().find(e.id);
        if (it != model->replicas().end()) {
          ReplicaInfo r = it->second;
          r.alive = true;
          model->on_replica(r, now_ms);
        }
      }
    }
  }

  void take_acks(std::int64_t now_ms) {
    (void)acks_reader->for_each_taken([&](auto s) {
      if (!s.valid()) return;
      auto m = wire::from_wire(s.data());
      if (!m) return;
      const bridge::AckDecision d = gate.take({m->source.value(), m->epoch, m->incarnation, m->applied,
                                               m->rejected_seq, m->rejected_reason, m->min_incarnation});
      if (d.kind == bridge::AckDecision::kRefused) {
        renew(d.renew_above, now_ms);
        return;
      }
      if (d.kind != bridge::AckDecision::kWatermark) return;
      while (!queue.empty() && queue.front().sample && queue.front().seq <= d.watermark) {
        Queued& q = queue.front();
        const bool rejected = d.rejected_seq == q.seq;
        Outcome o{q.id, q.out.note, rejected, rejected ? std::string{d.reason} : ""};
        (void)command_writer->unregister(**q.sample);
        if (o.rejected) {
          model->note(EventKind::kRejected, fmt::format("rejected #{} '{}': {}", o.seq, o.note, o.reason), now_ms);
        } else {
          model->note(EventKind::kAcked, fmt::format("applied #{} '{}'", o.seq, o.note), now_ms);
        }
        outcomes[o.seq] = std::move(o);
        queue.pop_front();
      }
    });
  }

  // The service refused this incarnation (it forgot this console id, or another run of it is
  // newer): nothing queued was applied; a new incarnation, every queued command renumbered from 1
  // in order, the one in flight sent again at once under its new number.
  void renew(std::uint64_t above, std::int64_t now_ms) {
    const std::uint64_t old = gate.incarnation();
    gate.renew(bridge::next_incarnation(bridge::utc_ms_now(), above));
    next_seq = 1;
    for (Queued& q : queue) {
      if (q.sample) (void)command_writer->unregister(**q.sample);
      q.sample.reset();
      q.seq = next_seq++;
    }
    model->note(EventKind::kIncarnation,
                fmt::format("the service refused incarnation {} (start above {}): now incarnation {}, {} "
                            "commands renumbered from 1",
                            old, above, gate.incarnation(), queue.size()),
                now_ms);
  }

  // The console's agent as AreaDivider: divide each newly assigned DivideArea goal once.
  void divide_assigned() {
    const auto& d = model->vocabulary().divide;
    if (config.agent_id.empty() || !config.divide || !d) return;
    for (const auto& [g, a] : model->assignments()) {
      if (a.goal_class != d->goal.value() || a.assignment.agent.value() != config.agent_id || divided.contains(g)) continue;
      auto it = a.params.find(std::string_view{d->area_param});
      if (it == a.params.end() || !std::holds_alternative<reorg::Polygon>(it->second)) continue;
      divided.insert(g);
      std::size_t parts = config.divide_parts;
      if (parts == 0) {
        for (const auto& entry : model->agents()) {  // not a structured binding: clang 14 cannot capture those
          const AgentInfo& ag = entry.second;
          const bool able = std::all_of(d->worker_capabilities.begin(), d->worker_capabilities.end(), [&](const auto& c) {
            auto p = ag.possesses.find(c.value());
            return p != ag.possesses.end() && p->second > 0;
          });
          if (ag.alive && able && !d->worker_capabilities.empty()) ++parts;
        }
        parts = std::max<std::size_t>(parts, 1);
      }
      for (const auto& sub : divide_area(std::get<reorg::Polygon>(it->second), parts)) {
        Outgoing o;
        o.kind = OutKind::kRaise;
        o.input = reorg::AppEvent{d->event, {{d->name_param, sub.id}, {d->area_param, sub.area}}, reorg::GoalId{g}};
        o.note = fmt::format("{} {} (dividing #{})", d->event.value(), sub.id, g);
        push(std::move(o));
      }
      Outgoing done;
      done.kind = OutKind::kAchieved;
      done.input = reorg::GoalAchieved{reorg::GoalId{g}};
      done.note = fmt::format("achieved #{} {} ({} subareas)", g, d->goal.value(), parts);
      push(std::move(done));
    }
  }

  Result<void> send_queued(std::int64_t now_ms) {
    if (queue.empty()) return {};
    Queued& q = queue.front();
    if (!q.sample) {
      wire::CommandMessage m;
      m.console = wire::SenderId{config.console_id};
      m.seq = q.seq;
      m.incarnation = gate.incarnation();
      m.kind = to_wire_kind(q.out.kind);
      m.input = q.out.input;
      if (q.out.identification) {
        m.identification = wire::Identification{wire::ObjectId{q.out.identification->first},
                                                to_wire_class(q.out.identification->second)};
      }
      m.note = truncated(q.out.note);
      m.replica = q.out.replica;
      q.sample.emplace(wire::to_wire(m));
      q.sent_ms = now_ms;
      return command_writer->write(**q.sample);
    }
    if (now_ms - q.sent_ms >= config.resend_ms) {
      q.sent_ms = now_ms;
      return command_writer->write(**q.sample);
    }
    return {};
  }
};

ConsoleNode::ConsoleNode(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

ConsoleNode::~ConsoleNode() {
  if (!impl_) return;
  impl_->agents_liveness.reset();
  impl_->replicas_liveness.reset();
  impl_->agents_reader.reset();
  impl_->goals_reader.reset();
  impl_->assignments_reader.reset();
  impl_->acks_reader.reset();
  impl_->objects_reader.reset();
  impl_->replicas_reader.reset();
  impl_->state_writer.reset();
  impl_->command_writer.reset();
  impl_->agents_topic.reset();
  impl_->goals_topic.reset();
  impl_->assignments_topic.reset();
  impl_->commands_topic.reset();
  impl_->acks_topic.reset();
  impl_->objects_topic.reset();
  impl_->replicas_topic.reset();
  if (impl_->participant) (void)impl_->participant->reset();
}

Result<std::unique_ptr<ConsoleNode>> ConsoleNode::create(const NodeConfig& config, Model& model) {
  if (config.console_id.empty()) return fail(ErrorCode::kInvalidInput, "console id: must not be empty");
  if (config.lease_ms < 10) return fail(ErrorCode::kInvalidInput, "lease: {} ms is below 10 ms", config.lease_ms);
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  if (impl->config.incarnation == 0) impl->config.incarnation = bridge::next_incarnation(bridge::utc_ms_now());
  impl->gate = bridge::AckGate{config.console_id, impl->config.incarnation};
  impl->model = &model;
  model.set_own_pose(config.agent_id.empty() ? std::nullopt : config.pose);

  cd::ParticipantOptions po;
  po.name = "cadre-console/" + config.console_id;
  po.user_data = config.agent_id.empty() ? config.console_id : config.agent_id;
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

  using cd::profiles::owned_topic;
  using cd::profiles::queue_topic;
  using cd::profiles::state_topic;
  CADRE_TRY_EMPLACE(impl->agents_topic,
                    cd::Topic<cadre_AgentState>::create(p, cd::kAgentsTopic, cadre_AgentState_desc, state_topic()));
  CADRE_TRY_EMPLACE(impl->goals_topic,
                    cd::Topic<cadre_GoalInstance>::create(p, cd::kGoalsTopic, cadre_GoalInstance_desc, owned_topic()));
  CADRE_TRY_EMPLACE(impl->assignments_topic, cd::Topic<cadre_Assignment>::create(p, cd::kAssignmentsTopic,
                                                                                 cadre_Assignment_desc, owned_topic()));
  CADRE_TRY_EMPLACE(impl->commands_topic,
                    cd::Topic<cadre_OperatorCommand>::create(p, cd::kCommandsTopic, cadre_OperatorCommand_desc,
                                                             queue_topic()));
  CADRE_TRY_EMPLACE(impl->acks_topic, cd::Topic<cadre_Ack>::create(p, cd::kAcksTopic, cadre_Ack_desc, owned_topic()));
  CADRE_TRY_EMPLACE(impl->objects_topic, cd::Topic<cadre_ObjectReport>::create(p, cd::kObjectsTopic,
                                                                               cadre_ObjectReport_desc, state_topic()));
  CADRE_TRY_EMPLACE(impl->replicas_topic, cd::Topic<cadre_ReplicaStatus>::create(
                                              p, cd::kReplicasTopic, cadre_ReplicaStatus_desc, state_topic()));
  CADRE_TRY_EMPLACE(impl->agents_reader, cd::Reader<cadre_AgentState>::create(p, *impl->agents_topic));
  CADRE_TRY_EMPLACE(impl->goals_reader, cd::Reader<cadre_GoalInstance>::create(p, *impl->goals_topic));
  CADRE_TRY_EMPLACE(impl->assignments_reader, cd::Reader<cadre_Assignment>::create(p, *impl->assignments_topic));
  CADRE_TRY_EMPLACE(impl->acks_reader, cd::Reader<cadre_Ack>::create(p, *impl->acks_topic));
  CADRE_TRY_EMPLACE(impl->objects_reader, cd::Reader<cadre_ObjectReport>::create(p, *impl->objects_topic));
  CADRE_TRY_EMPLACE(impl->replicas_reader, cd::Reader<cadre_ReplicaStatus>::create(p, *impl->replicas_topic));
  {
    auto t = cd::LivelinessTracker::attach(p, impl->agents_reader->handle());
    if (!t) return fail(t.error().code, "{}", t.error().message);
    impl->agents_liveness = std::move(*t);
  }
  {
    auto t = cd::LivelinessTracker::attach(p, impl->replicas_reader->handle());
    if (!t) return fail(t.error().code, "{}", t.error().message);
    impl->replicas_liveness = std::move(*t);
  }
  CADRE_TRY_EMPLACE(impl->command_writer, cd::Writer<cadre_OperatorCommand>::create(
                                              p, *impl->commands_topic, cd::profiles::sender_writer(config.console_id)));
  if (!config.agent_id.empty()) {
    CADRE_TRY_EMPLACE(impl->state_writer,
                      cd::Writer<cadre_AgentState>::create(
                          p, *impl->agents_topic,
                          cd::profiles::liveliness_writer(config.agent_id, std::chrono::milliseconds{config.lease_ms})));
  }
#undef CADRE_TRY_EMPLACE
  return std::unique_ptr<ConsoleNode>{new ConsoleNode{std::move(impl)}};
}

Result<void> ConsoleNode::poll(std::int64_t now_ms) {
  Impl& n = *impl_;
  if (n.state_writer) {
    if (now_ms - n.last_assert_ms >= std::max<std::int64_t>(1, n.config.lease_ms / 5)) {
      if (auto ok = n.participant->assert_liveliness(); !ok) return ok;
      n.last_assert_ms = now_ms;
    }
    if (now_ms - n.last_state_ms >= std::max<std::int64_t>(1, n.config.lease_ms / 2)) {
      if (auto ok = n.write_state(now_ms); !ok) return ok;
    }
  }
  n.take_replicas(now_ms);
  n.take_agents(now_ms);
  n.take_goals(now_ms);
  n.take_acks(now_ms);
  n.model->settle(now_ms);
  n.divide_assigned();
  return n.send_queued(now_ms);
}

std::uint64_t ConsoleNode::submit(Outgoing out) {
  const std::uint64_t id = impl_->next_id;
  impl_->push(std::move(out));
  return id;
}

std::optional<Outcome> ConsoleNode::outcome(std::uint64_t seq) const {
  auto it = impl_->outcomes.find(seq);
  if (it == impl_->outcomes.end()) return std::nullopt;
  return it->second;
}

std::vector<Outcome> ConsoleNode::take_outcomes() {
  std::vector<Outcome> out;
  for (auto& [seq, o] : impl_->outcomes) out.push_back(std::move(o));
  impl_->outcomes.clear();
  return out;
}

std::vector<std::string> ConsoleNode::in_flight() const {
  std::vector<std::string> out;
  for (const auto& q : impl_->queue) {
    out.push_back(fmt::format("#{} '{}' ({})", q.id, q.out.note, q.sample ? "sent, awaiting ack" : "queued"));
  }
  return out;
}

const std::string& ConsoleNode::console_id() const { return impl_->config.console_id; }
std::uint64_t ConsoleNode::incarnation() const { return impl_->gate.incarnation(); }

}  // namespace cadre::console::dds
