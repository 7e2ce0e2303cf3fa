#include "cadre/console/model.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace cadre::console {

namespace {

std::optional<std::string> string_param(const reorg::Params& p, std::string_view name) {
  auto it = p.find(name);
  if (it == p.end()) return std::nullopt;
  if (const auto* s = std::get_if<std::string>(&it->second)) return *s;
  return std::nullopt;
}

std::optional<reorg::Point> point_param(const reorg::Params& p, std::string_view name) {
  auto it = p.find(name);
  if (it == p.end()) return std::nullopt;
  if (const auto* s = std::get_if<reorg::Point>(&it->second)) return *s;
  return std::nullopt;
}

std::string point_text(const std::optional<reorg::Point>& p) {
  if (!p) return "(?)";
  return fmt::format("({:g}, {:g})", p->x, p->y);
}

bool listed(const std::vector<reorg::GoalClassId>& classes, const reorg::GoalClassId& c) {
  return std::find(classes.begin(), classes.end(), c) != classes.end();
}

// "#7 PatrolArea(A)", "#9 IdentifyObject(o1)": the object or area name, when the vocabulary has one.
std::string goal_label(const Vocabulary& v, const reorg::GoalInstance& g) {
  std::string s = fmt::format("#{} {}", g.id.value, g.cls.value());
  if (v.objects && listed(v.objects->goals, g.cls)) {
    if (auto o = string_param(g.params, v.objects->id_param)) s += "(" + *o + ")";
  }
  if (v.areas && !v.areas->name_param.empty() && listed(v.areas->subareas, g.cls)) {
    if (auto it = g.params.find(std::string_view{v.areas->name_param}); it != g.params.end()) {
      if (const auto* a = std::get_if<std::string>(&it->second)) s += "(" + *a + ")";
    }
  }
  return s;
}

}  // namespace

std::vector<std::string> unavailable(const Vocabulary& v) {
  std::vector<std::string> out;
  if (!v.monitor) out.emplace_back("monitor: no console.monitor");
  if (!v.identify) out.emplace_back("identify: no console.identify");
  if (!v.objects) out.emplace_back("objects from goals: no console.objects (only the service's object reports)");
  if (!v.areas) out.emplace_back("the map's areas: no console.areas");
  if (!v.divide) out.emplace_back("area division by the console's agent: no console.divide");
  if (v.agent_type.value().empty()) out.emplace_back("the console's agent: no console.agent_type");
  return out;
}

std::string_view to_string(ObjectClass c) {
  switch (c) {
    case ObjectClass::kUnknown: return "unknown";
    case ObjectClass::kSuspicious: return "suspicious";
    case ObjectClass::kIed: return "ied";
    case ObjectClass::kInert: return "inert";
  }
  return "unknown";
}

std::string_view to_string(EventKind k) {
  switch (k) {
    case EventKind::kAgentJoined: return "agent joined";
    case EventKind::kAgentLost: return "agent lost";
    case EventKind::kAgentBack: return "agent back";
    case EventKind::kReorganized: return "reorganized";
    case EventKind::kObjectFound: return "object found";
    case EventKind::kIdentificationRequested: return "identification requested";
    case EventKind::kGoal: return "goal";
    case EventKind::kPrimary: return "primary";
    case EventKind::kNoPrimary: return "no primary";
    case EventKind::kAcked: return "acked";
    case EventKind::kRejected: return "rejected";
    case EventKind::kIncarnation: return "incarnation";
  }
  return "goal";
}

Model::Model(std::string agent_id, std::int64_t start_ms, Vocabulary vocabulary, std::string source)
    : agent_id_(std::move(agent_id)), start_ms_(start_ms), vocabulary_(std::move(vocabulary)), source_(std::move(source)) {}

void Model::set_own_pose(std::optional<Pose> pose) {
  own_pose_ = pose;
  ++version_;
}

Error Model::unavailable_error(std::string_view name, std::string_view part) const {
  return Error{ErrorCode::kConflict,
               fmt::format("{}: unavailable: the organization file{} has no console.{} section (config/README.md)", name,
                           source_.empty() ? std::string{} : " (" + source_ + ")", part)};
}

void Model::push(EventKind kind, std::string text, std::int64_t now_ms) {
  events_.push_back(ConsoleEvent{next_event_++, now_ms - start_ms_, kind, std::move(text)});
  while (events_.size() > kMaxEvents) events_.pop_front();
  ++version_;
}

void Model::note(EventKind kind, std::string text, std::int64_t now_ms) { push(kind, std::move(text), now_ms); }

void Model::on_agent(const AgentInfo& a, std::int64_t now_ms) {
  auto it = agents_.find(a.id);
  if (it == agents_.end()) {
    push(EventKind::kAgentJoined, fmt::format("agent joined: {} ({})", a.id, fmt::join(a.types, ",")), now_ms);
  } else if (!it->second.alive && a.alive) {
    push(EventKind::kAgentBack, fmt::format("agent back: {}", a.id), now_ms);
  }
  agents_[a.id] = a;
  ++version_;
}

void Model::on_agent_lost(const std::string& id, std::int64_t now_ms) {
  auto it = agents_.find(id);
  if (it == agents_.end() || !it->second.alive) return;
  it->second.alive = false;
  std::vector<std::string> held;
  for (const auto& [g, a] : assignments_) {
    if (a.assignment.agent.value() == id) held.push_back(fmt::format("#{} {}", g, a.goal_class));
  }
  push(EventKind::kAgentLost,
       held.empty() ? fmt::format("agent lost: {}", id)
                    : fmt::format("agent lost: {} (held {})", id, fmt::join(held, ", ")),
       now_ms);
  lost_since_settle_.insert(id);
}

void Model::adopt_epoch(std::uint64_t epoch, std::int64_t now_ms) {
  if (epoch <= epoch_) return;
  const bool first = epoch_ == 0;
  epoch_ = epoch;
  std::erase_if(goals_, [&](const auto& kv) { return kv.second.epoch < epoch; });
  std::erase_if(assignments_, [&](const auto& kv) { return kv.second.epoch < epoch; });
  if (!first) push(EventKind::kPrimary, fmt::format("a newer primary publishes: epoch {}", epoch), now_ms);
  ++version_;
}

void Model::on_goal(const GoalInfo& g, std::int64_t now_ms) {
  if (g.epoch < epoch_) return;
  adopt_epoch(g.epoch, now_ms);
  const std::uint64_t id = g.goal.id.value;
  auto it = goals_.find(id);
  if (it == goals_.end()) {
    push(EventKind::kGoal, fmt::format("goal {} {}", goal_label(vocabulary_, g.goal), reorg::to_string(g.goal.state)), now_ms);
  } else if (it->second.goal.state != g.goal.state) {
    push(EventKind::kGoal,
         fmt::format("goal {} {} -> {}", goal_label(vocabulary_, g.goal), reorg::to_string(it->second.goal.state),
                     reorg::to_string(g.goal.state)),
         now_ms);
  }
  goals_[id] = g;
  ++version_;
}

void Model::on_assignment(const AssignmentInfo& a, std::int64_t now_ms) {
  if (a.epoch < epoch_) return;
  adopt_epoch(a.epoch, now_ms);
  assignments_[a.assignment.goal.value] = a;
  ++version_;
}

void Model::on_assignment_withdrawn(std::uint64_t goal, std::int64_t /*now_ms*/) {
  if (assignments_.erase(goal) > 0) ++version_;
}

void Model::on_object(const ObjectReportInfo& o, std::int64_t /*now_ms*/) {
  reports_[o.object] = o;
  ++version_;
}

void Model::on_replica(const ReplicaInfo& r, std::int64_t /*now_ms*/) {
  replicas_[r.id] = r;
  ++version_;
}

void Model::on_replica_lost(const std::string& id, std::int64_t /*now_ms*/) {
  auto it = replicas_.find(id);
  if (it == replicas_.end() || !it->second.alive) return;
  it->second.alive = false;
  ++version_;
}

std::optional<ReplicaInfo> Model::primary() const {
  std::optional<ReplicaInfo> best;
  for (const auto& [id, r] : replicas_) {
    if (!r.alive || !r.primary) continue;
    if (!best || r.epoch > best->epoch) best = r;
  }
  return best;
}

std::vector<std::uint64_t> Model::children_of(std::uint64_t goal) const {
  std::vector<std::uint64_t> out;
  for (const auto& [id, g] : goals_) {
    if (goal == 0 ? !g.goal.parent.has_value() || !goals_.contains(g.goal.parent->value)
                  : (g.goal.parent && g.goal.parent->value == goal)) {
      out.push_back(id);
    }
  }
  return out;
}

std::vector<std::uint64_t> Model::active_of(std::string_view goal_class) const {
  std::vector<std::uint64_t> out;
  for (const auto& [id, g] : goals_) {
    if (g.goal.cls.value() == goal_class && g.goal.state == reorg::GoalState::kActive) out.push_back(id);
  }
  return out;
}

std::vector<ObjectView> Model::objects() const {
  // Per object, the newest goal of each of the vocabulary's object classes.
  struct Acc {
    std::optional<reorg::Point> position;
    std::map<std::string, const GoalInfo*> newest;  // goal class -> its newest goal for the object
  };
  std::map<std::string, Acc> acc;
  const auto& ov = vocabulary_.objects;
  if (ov) {
    for (const auto& [id, g] : goals_) {
      if (!listed(ov->goals, g.goal.cls)) continue;
      auto obj = string_param(g.goal.params, ov->id_param);
      if (!obj) continue;
      Acc& a = acc[*obj];
      if (!a.position && !ov->position_param.empty()) a.position = point_param(g.goal.params, ov->position_param);
      a.newest[g.goal.cls.value()] = &g;  // goals_ is in id order: the newest wins
    }
  }
  for (const auto& [id, r] : reports_) acc[id];
  auto holder = [&](const GoalInfo* g) -> std::string {
    auto it = assignments_.find(g->goal.id.value);
    return it == assignments_.end() ? std::string{} : it->second.assignment.agent.value();
  };
  auto by = [&](const GoalInfo* g) {
    const std::string h = holder(g);
    return fmt::format("{} {}", g->goal.cls.value(), h.empty() ? std::string{"unassigned"} : "by " + h);
  };
  const GoalInfo* none = nullptr;
  std::vector<ObjectView> out;
  for (const auto& entry : acc) {  // no structured binding: clang 14 cannot capture those (`of`)
    const std::string& id = entry.first;
    const Acc& a = entry.second;
    ObjectView v;
    v.id = id;
    v.position = a.position;
    using reorg::GoalState;
    auto of = [&](const reorg::GoalClassId& c) {
      auto it = a.newest.find(c.value());
      return it == a.newest.end() ? none : it->second;
    };
    const GoalInfo* positive = nullptr;
    const GoalInfo* request = vocabulary_.identify ? of(vocabulary_.identify->goal) : nullptr;
    const GoalInfo* active = nullptr;    // the last listed class's Active goal (the furthest step)
    const GoalInfo* achieved = nullptr;  // some goal of the object achieved
    const GoalInfo* first = nullptr;     // the first listed class's goal
    if (ov) {
      for (const auto& c : ov->positive) {
        if (positive == nullptr) positive = of(c);
      }
      for (const auto& c : ov->goals) {
        const GoalInfo* g = of(c);
        if (g == nullptr) continue;
        if (first == nullptr) first = g;
        if (g->goal.state == GoalState::kActive) active = g;
        if (g->goal.state == GoalState::kAchieved) achieved = g;
      }
    }
    if (positive != nullptr) {
      v.classification = ObjectClass::kIed;
      const GoalState s = positive->goal.state;
      v.state = s == GoalState::kActive ? "ied: " + by(positive)
                                        : fmt::format("ied: {} {}", positive->goal.cls.value(), reorg::to_string(s));
    } else if (request != nullptr && request->goal.state == GoalState::kActive) {
      v.state = "awaiting operator";
    } else if (request != nullptr && request->goal.state == GoalState::kAchieved) {
      v.classification = ObjectClass::kInert;
      v.state = "inert (operator)";
    } else if (active != nullptr && active != first) {
      v.state = by(active);
    } else if (achieved != nullptr) {
      v.classification = ObjectClass::kInert;
      v.state = "inert";
    } else if (first != nullptr) {
      v.state = fmt::format("{} {}", first->goal.cls.value(), reorg::to_string(first->goal.state));
    } else {
      v.state = "reported";
    }
    if (auto r = reports_.find(id); r != reports_.end()) {
      v.position = r->second.position;
      v.reported_by = r->second.reported_by;
      v.confidence = r->second.confidence;
      if (v.classification == ObjectClass::kSuspicious && r->second.classification != ObjectClass::kUnknown) {
        v.classification = r->second.classification;
      }
      if (r->second.pending_identification && v.state == "reported") v.state = "awaiting operator";
    }
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<IdentificationRequest> Model::requests() const {
  std::vector<IdentificationRequest> out;
  if (!vocabulary_.identify || !vocabulary_.objects) return out;
  const auto& ov = *vocabulary_.objects;
  for (std::uint64_t id : active_of(vocabulary_.identify->goal.value())) {
    const auto& g = goals_.at(id);
    IdentificationRequest r;
    r.goal = id;
    r.object = string_param(g.goal.params, ov.id_param).value_or("");
    if (!ov.position_param.empty()) r.position = point_param(g.goal.params, ov.position_param);
    if (auto it = assignments_.find(id); it != assignments_.end()) r.holder = it->second.assignment.agent.value();
    out.push_back(std::move(r));
  }
  return out;
}

void Model::settle(std::int64_t now_ms) {
  // The primary: reachable or not, said once per change.
  const auto p = primary();
  if (p && !had_primary_) {
    push(EventKind::kPrimary, fmt::format("primary {} reachable (epoch {})", p->id, p->epoch), now_ms);
  } else if (!p && had_primary_) {
    push(EventKind::kNoPrimary, "no primary reachable", now_ms);
  }
  had_primary_ = p.has_value();

  std::map<std::uint64_t, std::string> now;
  for (const auto& [g, a] : assignments_) {
    now[g] = a.assignment.agent.value() + "/" + a.assignment.role.value();
  }
  if (now != settled_assignments_) {
    std::vector<std::string> changes;
    auto label = [&](std::uint64_t g) {
      if (auto it = goals_.find(g); it != goals_.end()) return goal_label(vocabulary_, it->second.goal);
      if (auto it = assignments_.find(g); it != assignments_.end()) return fmt::format("#{} {}", g, it->second.goal_class);
      return fmt::format("#{}", g);
    };
    auto agent_of = [](const std::string& ar) { return ar.substr(0, ar.find('/')); };
    for (const auto& [g, ar] : now) {
      auto old = settled_assignments_.find(g);
      if (old == settled_assignments_.end()) {
        changes.push_back(fmt::format("{} -> {}", label(g), agent_of(ar)));
      } else if (old->second != ar) {
        changes.push_back(fmt::format("{} {} -> {}", label(g), agent_of(old->second), agent_of(ar)));
      }
    }
    for (const auto& [g, ar] : settled_assignments_) {
      if (!now.contains(g)) changes.push_back(fmt::format("{} {} -> none", label(g), agent_of(ar)));
    }
    std::string text = "reorganized";
    if (!lost_since_settle_.empty()) text += fmt::format(" (lost {})", fmt::join(lost_since_settle_, ", "));
    text += ": ";
    const std::size_t shown = std::min<std::size_t>(changes.size(), 8);
    for (std::size_t i = 0; i < shown; ++i) text += (i > 0 ? "; " : "") + changes[i];
    if (changes.size() > shown) text += fmt::format("; and {} more", changes.size() - shown);
    push(EventKind::kReorganized, std::move(text), now_ms);
    settled_assignments_ = std::move(now);
    lost_since_settle_.clear();
  }

  for (const auto& o : objects()) {
    if (settled_objects_.insert(o.id).second) {
      push(EventKind::kObjectFound, fmt::format("object found: {} at {}", o.id, point_text(o.position)), now_ms);
    }
  }
  std::set<std::uint64_t> open;
  for (const auto& r : requests()) {
    open.insert(r.goal);
    if (!settled_requests_.contains(r.goal)) {
      push(EventKind::kIdentificationRequested,
           fmt::format("identification requested: {} at {} (goal #{}): answer 'identify {} ied|inert'", r.object,
                       point_text(r.position), r.goal, r.object),
           now_ms);
    }
  }
  settled_requests_ = std::move(open);
}

Result<Outgoing> plan(const Model& model, const Command& command, const std::string& note) {
  auto known_agent = [&](std::string_view verb, const std::string& id) -> Result<void> {
    if (model.agents().contains(id)) return {};
    std::vector<std::string> ids;
    for (const auto& [a, info] : model.agents()) ids.push_back(a);
    return fail(ErrorCode::kNotFound, "{}: unknown agent '{}'; known agents: {}", verb, id,
                ids.empty() ? std::string{"none"} : fmt::format("{}", fmt::join(ids, ", ")));
  };
  auto known_goal = [&](std::string_view verb, std::uint64_t g) -> Result<void> {
    if (model.goals().contains(g)) return {};
    return fail(ErrorCode::kNotFound, "{}: unknown goal #{} (see 'goals')", verb, g);
  };
  Outgoing out;
  out.note = note;
  using reorg::AgentId;
  using reorg::GoalId;
  const Vocabulary& vocab = model.vocabulary();
  if (const auto* m = std::get_if<MonitorCmd>(&command)) {
    if (!vocab.monitor) return std::unexpected(model.unavailable_error("monitor", "monitor"));
    const auto& mv = *vocab.monitor;
    auto goals = model.active_of(mv.goal.value());
    if (goals.empty()) {
      return fail(ErrorCode::kConflict,
                  "monitor: no Active {} goal to raise {} on yet; expected the service's initial goal (see 'goals')",
                  mv.goal.value(), mv.event.value());
    }
    std::uint64_t goal = goals.front();
    for (std::uint64_t g : goals) {
      auto it = model.assignments().find(g);
      if (it != model.assignments().end() && it->second.assignment.agent.value() == model.agent_id()) goal = g;
    }
    out.kind = OutKind::kMonitor;
    reorg::Params params = mv.params;
    params.insert_or_assign(mv.area_param, m->area);
    out.input = reorg::AppEvent{mv.event, std::move(params), GoalId{goal}};
    return out;
  }
  if (const auto* i = std::get_if<IdentifyCmd>(&command)) {
    if (!vocab.identify) return std::unexpected(model.unavailable_error("identify", "identify"));
    const auto objects = model.objects();
    const bool known = std::any_of(objects.begin(), objects.end(), [&](const auto& o) { return o.id == i->object; });
    const auto requests = model.requests();
    std::vector<std::string> pending;
    for (const auto& r : requests) pending.push_back(r.object);
    const std::string pending_text = pending.empty() ? "none" : fmt::format("{}", fmt::join(pending, ", "));
    if (!known) {
      std::vector<std::string> ids;
      for (const auto& o : objects) ids.push_back(o.id);
      return fail(ErrorCode::kNotFound, "identify: unknown object '{}'; known objects: {}", i->object,
                  ids.empty() ? std::string{"none"} : fmt::format("{}", fmt::join(ids, ", ")));
    }
    auto r = std::find_if(requests.begin(), requests.end(), [&](const auto& q) { return q.object == i->object; });
    if (r == requests.end()) {
      return fail(ErrorCode::kConflict, "identify: no pending identification request for object '{}'; pending: {}",
                  i->object, pending_text);
    }
    if (i->ied) {
      // The answer event's parameters, from the request goal (the loader checked it declares them all;
      // the service checks the event against its declaration again).
      const auto& g = model.goals().at(r->goal).goal;
      reorg::Params params;
      for (const auto& k : vocab.identify->answer_params) {
        if (auto it = g.params.find(std::string_view{k}); it != g.params.end()) params.emplace(it->first, it->second);
      }
      out.kind = OutKind::kIdentify;
      out.input = reorg::AppEvent{vocab.identify->answer, std::move(params), GoalId{r->goal}};
      out.identification = std::pair{i->object, ObjectClass::kIed};
    } else {
      out.kind = OutKind::kAchieved;
      out.input = reorg::GoalAchieved{GoalId{r->goal}};
    }
    return out;
  }
  if (const auto* p = std::get_if<PossessesCmd>(&command)) {
    if (auto ok = known_agent("possesses", p->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kSetPossesses;
    out.input = reorg::PossessesChanged{AgentId{p->agent}, reorg::CapabilityId{p->capability}, p->value};
    return out;
  }
  if (const auto* d = std::get_if<DecommissionCmd>(&command)) {
    if (auto ok = known_agent("decommission", d->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kDecommission;
    out.input = reorg::Decommission{AgentId{d->agent}};
    return out;
  }
  if (const auto* d = std::get_if<ReadmitCmd>(&command)) {
    if (auto ok = known_agent("readmit", d->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kReadmit;
    out.input = reorg::Readmit{AgentId{d->agent}};
    return out;
  }
  if (const auto* p = std::get_if<PinCmd>(&command)) {
    if (auto ok = known_goal("pin", p->goal); !ok) return std::unexpected(ok.error());
    if (auto ok = known_agent("pin", p->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kPin;
    out.input = reorg::PinGoal{GoalId{p->goal}, AgentId{p->agent}};
    return out;
  }
  if (const auto* u = std::get_if<UnpinCmd>(&command)) {
    if (auto ok = known_goal("unpin", u->goal); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kUnpin;
    out.input = reorg::UnpinGoal{GoalId{u->goal}};
    return out;
  }
  if (const auto* f = std::get_if<ForbidCmd>(&command)) {
    if (auto ok = known_agent("forbid", f->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kForbid;
    out.input = reorg::ForbidRole{reorg::RoleId{f->role}, AgentId{f->agent}};
    return out;
  }
  if (const auto* a = std::get_if<AllowCmd>(&command)) {
    if (auto ok = known_agent("allow", a->agent); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kAllow;
    out.input = reorg::AllowRole{reorg::RoleId{a->role}, AgentId{a->agent}};
    return out;
  }
  if (const auto* a = std::get_if<AchievedCmd>(&command)) {
    if (auto ok = known_goal("achieved", a->goal); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kAchieved;
    out.input = reorg::GoalAchieved{GoalId{a->goal}};
    return out;
  }
  if (const auto* f = std::get_if<FailedCmd>(&command)) {
    if (auto ok = known_goal("failed", f->goal); !ok) return std::unexpected(ok.error());
    out.kind = OutKind::kFailed;
    out.input = reorg::GoalFailed{GoalId{f->goal}};
    return out;
  }
  if (const auto* r = std::get_if<ReorganizeCmd>(&command)) {
    out.kind = OutKind::kReorganize;
    out.input = reorg::Reorganize{r->full ? reorg::ReorgMode::kFull : reorg::ReorgMode::kPartial};
    return out;
  }
  if (const auto* r = std::get_if<ReplicaCmd>(&command)) {
    out.kind = r->what == ReplicaCmd::What::kAdd       ? OutKind::kAddReplica
               : r->what == ReplicaCmd::What::kPromote ? OutKind::kPromoteReplica
                                                        : OutKind::kRemoveReplica;
    out.input = reorg::Reorganize{};
    out.replica = r->replica;
    return out;
  }
  return fail(ErrorCode::kInvalidInput, "this command is not sent to the service");
}

std::vector<Subarea> divide_area(const reorg::Polygon& area, std::size_t parts) {
  std::vector<Subarea> out;
  if (area.empty() || parts == 0) return out;
  double x0 = area[0].x, x1 = area[0].x, y0 = area[0].y, y1 = area[0].y;
  for (const auto& p : area) {
    x0 = std::min(x0, p.x);
    x1 = std::max(x1, p.x);
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
  }
  const bool along_x = (x1 - x0) >= (y1 - y0);
  for (std::size_t i = 0; i < parts; ++i) {
    const double f0 = static_cast<double>(i) / static_cast<double>(parts);
    const double f1 = static_cast<double>(i + 1) / static_cast<double>(parts);
    Subarea s;
    s.id = i < 26 ? std::string(1, static_cast<char>('A' + i)) : fmt::format("S{}", i + 1);
    if (along_x) {
      const double a = x0 + (x1 - x0) * f0, b = x0 + (x1 - x0) * f1;
      s.area = {{a, y0}, {b, y0}, {b, y1}, {a, y1}};
    } else {
      const double a = y0 + (y1 - y0) * f0, b = y0 + (y1 - y0) * f1;
      s.area = {{x0, a}, {x1, a}, {x1, b}, {x0, b}};
    }
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace cadre::console
