#include "cadre/reorg/dds/mapping.hpp"

#include <cmath>
#include <cstring>
#include <set>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>

#include "cadre/reorg/codec.hpp"
#include "cadre/reorg/score.hpp"

namespace cadre::reorg::wire {

namespace {

// --- writing: everything through Cyclone's allocator, freed by dds_sample_free -----------------

char* dup(std::string_view s) {
  auto* p = static_cast<char*>(dds_alloc(s.size() + 1));
  if (!s.empty()) std::memcpy(p, s.data(), s.size());
  p[s.size()] = '\0';
  return p;
}

template <typename Seq, typename Elem>
void alloc_seq(Seq& seq, std::size_t n) {
  seq._length = static_cast<std::uint32_t>(n);
  seq._maximum = static_cast<std::uint32_t>(n);
  seq._release = true;
  if (n == 0) {
    seq._buffer = nullptr;
    return;
  }
  void* raw = dds_alloc(n * sizeof(Elem));
  std::memset(raw, 0, n * sizeof(Elem));
  seq._buffer = static_cast<Elem*>(raw);
}

// --- reading: validate, never trust a length, a pointer, an enum or a double -----------------

std::string_view view(const char* s) { return s == nullptr ? std::string_view{} : std::string_view{s}; }

// An enum or bool field as the integer it holds: loading an out-of-range value through the
// enum type would be undefined behaviour in C++, and a peer can send anything.
template <typename E>
std::int64_t raw_value(const E& e) {
  if constexpr (sizeof(E) == 1) {
    std::uint8_t v = 0;
    std::memcpy(&v, &e, 1);
    return v;
  } else {
    static_assert(sizeof(E) == sizeof(std::int32_t));
    std::int32_t v = 0;
    std::memcpy(&v, &e, sizeof v);
    return v;
  }
}

Result<bool> bool_field(const bool& b, std::string_view field) {
  const std::int64_t v = raw_value(b);
  if (v != 0 && v != 1) return fail(ErrorCode::kInvalidInput, "{} is not a boolean ({})", field, v);
  return v == 1;
}

std::unexpected<Error> within(std::string_view where, Error e) {
  e.message = fmt::format("{}: {}", where, e.message);
  return std::unexpected(std::move(e));
}

Result<std::string> id_field(const char* s, std::string_view field) {
  const std::string_view v = view(s);
  if (v.empty()) return fail(ErrorCode::kInvalidInput, "{} is empty", field);
  if (v.size() > kMaxIdLength) {
    return fail(ErrorCode::kTooLarge, "{} is {} bytes long (limit {})", field, v.size(), kMaxIdLength);
  }
  for (char c : v) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) return fail(ErrorCode::kInvalidInput, "{} contains control character 0x{:02x}", field, u);
  }
  return std::string{v};
}

Result<std::string> text_field(const char* s, std::string_view field, std::size_t limit) {
  const std::string_view v = view(s);
  if (v.size() > limit) return fail(ErrorCode::kTooLarge, "{} is {} bytes long (limit {})", field, v.size(), limit);
  return std::string{v};
}

Result<double> finite(double v, std::string_view field) {
  if (!std::isfinite(v)) return fail(ErrorCode::kInvalidInput, "{} is not a finite number", field);
  return v;
}

Result<double> unit_interval(double v, std::string_view field) {
  if (!std::isfinite(v)) return fail(ErrorCode::kInvalidInput, "{} is not a finite number", field);
  if (v < 0.0 || v > 1.0) return fail(ErrorCode::kInvalidInput, "{} = {} is outside [0, 1]", field, v);
  return v;
}

Result<std::uint64_t> positive(std::uint64_t v, std::string_view field) {
  if (v == 0) return fail(ErrorCode::kInvalidInput, "{} is 0 (must be >= 1)", field);
  return v;
}

template <typename Seq>
Result<void> seq_shape(const Seq& seq, std::string_view field, std::size_t limit) {
  if (seq._length > limit) {
    return fail(ErrorCode::kTooLarge, "{} has {} elements (limit {})", field, seq._length, limit);
  }
  if (seq._length > 0 && seq._buffer == nullptr) {
    return fail(ErrorCode::kInvalidInput, "{} has length {} but no buffer", field, seq._length);
  }
  return {};
}

Result<Point> point_from_wire(const cadre_Point2& p, std::string_view field) {
  if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
    return fail(ErrorCode::kInvalidInput, "{} has a coordinate that is not a finite number", field);
  }
  return Point{p.x, p.y};
}

// `#define`d by the generated headers as plain ints; the casts keep -Wsign-conversion quiet.
constexpr std::int64_t k(auto e) { return static_cast<std::int64_t>(e); }

Result<Value> value_from_wire(const cadre_ParamValue& v) {
  const std::int64_t d = raw_value(v._d);
  switch (d) {
    case k(cadre_PARAM_BOOL): {
      auto b = bool_field(v._u.b, "bool value");
      if (!b) return std::unexpected(std::move(b.error()));
      return Value{*b};
    }
    case k(cadre_PARAM_INT):
      return Value{static_cast<std::int64_t>(v._u.i)};
    case k(cadre_PARAM_REAL): {
      auto r = finite(v._u.r, "real value");
      if (!r) return std::unexpected(std::move(r.error()));
      return Value{*r};
    }
    case k(cadre_PARAM_STRING): {
      auto s = text_field(v._u.s, "string value", kMaxStringValue);
      if (!s) return std::unexpected(std::move(s.error()));
      return Value{std::move(*s)};
    }
    case k(cadre_PARAM_POINT): {
      auto p = point_from_wire(v._u.point, "point value");
      if (!p) return std::unexpected(std::move(p.error()));
      return Value{*p};
    }
    case k(cadre_PARAM_POLYGON): {
      const cadre_Polygon2& poly = v._u.polygon;
      if (auto r = seq_shape(poly, "polygon", kMaxPolygonPoints); !r) return std::unexpected(std::move(r.error()));
      Polygon out;
      out.reserve(poly._length);
      for (std::uint32_t i = 0; i < poly._length; ++i) {
        auto p = point_from_wire(poly._buffer[i], fmt::format("polygon point {}", i));
        if (!p) return std::unexpected(std::move(p.error()));
        out.push_back(*p);
      }
      return Value{std::move(out)};
    }
    default:
      return fail(ErrorCode::kInvalidInput, "unknown parameter kind {}", d);
  }
}

void value_to_wire(const Value& v, cadre_ParamValue& out) {
  std::visit(
      [&out](const auto& x) {
        using X = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<X, bool>) {
          out._d = cadre_PARAM_BOOL;
          out._u.b = x;
        } else if constexpr (std::is_same_v<X, std::int64_t>) {
          out._d = cadre_PARAM_INT;
          out._u.i = x;
        } else if constexpr (std::is_same_v<X, double>) {
          out._d = cadre_PARAM_REAL;
          out._u.r = x;
        } else if constexpr (std::is_same_v<X, std::string>) {
          out._d = cadre_PARAM_STRING;
          out._u.s = dup(x);
        } else if constexpr (std::is_same_v<X, Point>) {
          out._d = cadre_PARAM_POINT;
          out._u.point = cadre_Point2{x.x, x.y};
        } else {
          static_assert(std::is_same_v<X, Polygon>);
          out._d = cadre_PARAM_POLYGON;
          alloc_seq<cadre_Polygon2, cadre_Point2>(out._u.polygon, x.size());
          for (std::size_t i = 0; i < x.size(); ++i) out._u.polygon._buffer[i] = cadre_Point2{x[i].x, x[i].y};
        }
      },
      v);
}

std::string key_text(std::string_view id) {
  // For messages about a sample whose own key is bad: a short, printable excerpt.
  std::string out;
  for (char c : id.substr(0, 40)) {
    const auto u = static_cast<unsigned char>(c);
    out.push_back(u < 0x20 || u == 0x7f ? '?' : c);
  }
  if (id.size() > 40) out += "...";
  return out;
}

// Unwraps a Result<T> into `var`, or returns its error from the enclosing function with the
// sample's context in front.
#define CADRE_WIRE_GET(var, expr, where)                        \
  auto var##_r = (expr);                                        \
  if (!var##_r) return within((where), std::move(var##_r.error())); \
  auto var = std::move(*var##_r)

#define CADRE_WIRE_CHECK(expr, where)                           \
  do {                                                          \
    auto r_ = (expr);                                           \
    if (!r_) return within((where), std::move(r_.error()));     \
  } while (false)

}  // namespace

// --- parameters ---------------------------------------------------------------------------------

void to_wire(const Params& p, cadre_ParamList& out) {
  alloc_seq<cadre_ParamList, cadre_Param>(out, p.size());
  std::size_t i = 0;
  for (const auto& [name, value] : p) {
    out._buffer[i].name = dup(name);
    value_to_wire(value, out._buffer[i].value);
    ++i;
  }
}

Result<Params> params_from_wire(const cadre_ParamList& in) {
  if (auto r = seq_shape(in, "params", kMaxParams); !r) return std::unexpected(std::move(r.error()));
  Params out;
  for (std::uint32_t i = 0; i < in._length; ++i) {
    const cadre_Param& p = in._buffer[i];
    auto name = id_field(p.name, fmt::format("param {} name", i));
    if (!name) return std::unexpected(std::move(name.error()));
    auto value = value_from_wire(p.value);
    if (!value) return within(fmt::format("param '{}'", *name), std::move(value.error()));
    if (out.contains(*name)) return fail(ErrorCode::kInvalidInput, "param '{}' appears twice", *name);
    out.emplace(std::move(*name), std::move(*value));
  }
  return out;
}

// --- agents -------------------------------------------------------------------------------------

OwnedSample<cadre_AgentState> to_wire(const AgentStateMessage& m) {
  OwnedSample<cadre_AgentState> s{cadre_AgentState_desc};
  s->agent_id = dup(m.agent.id.value());
  alloc_seq<dds_sequence_string, char*>(s->types, m.agent.types.size());
  for (std::size_t i = 0; i < m.agent.types.size(); ++i) s->types._buffer[i] = dup(m.agent.types[i].value());
  alloc_seq<dds_sequence_cadre_CapabilityLevel, cadre_CapabilityLevel>(s->capabilities, m.agent.possesses.size());
  std::size_t i = 0;
  for (const auto& [cap, value] : m.agent.possesses) {
    s->capabilities._buffer[i].capability = dup(cap.value());
    s->capabilities._buffer[i].possesses = value;
    ++i;
  }
  s->pose = cadre_Pose2{m.pose.x, m.pose.y, m.pose.theta};
  s->status = m.status;
  s->heartbeat = m.heartbeat;
  return s;
}

Result<AgentStateMessage> from_wire(const cadre_AgentState& w) {
  const std::string head = fmt::format("agent state '{}'", key_text(view(w.agent_id)));
  CADRE_WIRE_GET(id, id_field(w.agent_id, "agent_id"), head);
  AgentStateMessage m;
  m.agent.id = AgentId{id};
  CADRE_WIRE_CHECK(seq_shape(w.types, "types", kMaxListLength), head);
  if (w.types._length == 0) return fail(ErrorCode::kInvalidInput, "{}: types is empty", head);
  std::set<std::string, std::less<>> seen;
  for (std::uint32_t i = 0; i < w.types._length; ++i) {
    CADRE_WIRE_GET(t, id_field(w.types._buffer[i], fmt::format("types[{}]", i)), head);
    if (!seen.insert(t).second) return fail(ErrorCode::kInvalidInput, "{}: agent type '{}' appears twice", head, t);
    m.agent.types.emplace_back(std::move(t));
  }
  CADRE_WIRE_CHECK(seq_shape(w.capabilities, "capabilities", kMaxListLength), head);
  for (std::uint32_t i = 0; i < w.capabilities._length; ++i) {
    const cadre_CapabilityLevel& c = w.capabilities._buffer[i];
    CADRE_WIRE_GET(cap, id_field(c.capability, fmt::format("capabilities[{}]", i)), head);
    CADRE_WIRE_GET(value, unit_interval(c.possesses, fmt::format("possesses of '{}'", cap)), head);
    if (!m.agent.possesses.emplace(CapabilityId{cap}, value).second) {
      return fail(ErrorCode::kInvalidInput, "{}: capability '{}' appears twice", head, cap);
    }
  }
  CADRE_WIRE_GET(x, finite(w.pose.x, "pose.x"), head);
  CADRE_WIRE_GET(y, finite(w.pose.y, "pose.y"), head);
  CADRE_WIRE_GET(theta, finite(w.pose.theta, "pose.theta"), head);
  m.pose = Pose{x, y, theta};
  m.status = w.status;
  m.heartbeat = w.heartbeat;
  return m;
}

// --- events -------------------------------------------------------------------------------------

Input to_input(const EventBody& body) {
  return std::visit([](const auto& b) -> Input { return b; }, body);
}

Envelope to_envelope(const EventMessage& m) {
  return Envelope{m.source.value(), m.seq, to_input(m.body), m.incarnation};
}

OwnedSample<cadre_Event> to_wire(const EventMessage& m) {
  OwnedSample<cadre_Event> s{cadre_Event_desc};
  s->source_id = dup(m.source.value());
  s->seq = m.seq;
  s->incarnation = m.incarnation;
  std::visit(
      [&s](const auto& b) {
        using B = std::decay_t<decltype(b)>;
        if constexpr (std::is_same_v<B, AppEvent>) {
          s->kind = cadre_EVENT_APP;
          s->event_class = dup(b.cls.value());
          s->pursued_goal = b.pursued.value;
          to_wire(b.params, s->params);
        } else {
          s->kind = std::is_same_v<B, GoalAchieved> ? cadre_EVENT_ACHIEVED : cadre_EVENT_FAILED;
          s->event_class = dup("");
          s->pursued_goal = b.goal.value;
          to_wire(Params{}, s->params);
        }
      },
      m.body);
  return s;
}

Result<EventMessage> from_wire(const cadre_Event& w) {
  const std::string first = fmt::format("event '{}'#{}", key_text(view(w.source_id)), w.seq);
  CADRE_WIRE_GET(source, id_field(w.source_id, "source_id"), first);
  CADRE_WIRE_GET(seq, positive(w.seq, "seq"), first);
  const std::string head = fmt::format("event {}#{}", source, seq);
  EventMessage m{SenderId{source}, seq, GoalAchieved{}, w.incarnation};
  CADRE_WIRE_GET(goal, positive(w.pursued_goal, "pursued_goal"), head);
  switch (const std::int64_t kind = raw_value(w.kind)) {
    case k(cadre_EVENT_APP): {
      CADRE_WIRE_GET(cls, id_field(w.event_class, "event_class"), head);
      CADRE_WIRE_GET(params, params_from_wire(w.params), head);
      m.body = AppEvent{EventClassId{cls}, std::move(params), GoalId{goal}};
      break;
    }
    case k(cadre_EVENT_ACHIEVED):
      m.body = GoalAchieved{GoalId{goal}};
      break;
    case k(cadre_EVENT_FAILED):
      m.body = GoalFailed{GoalId{goal}};
      break;
    default:
      return fail(ErrorCode::kInvalidInput, "{}: unknown event kind {}", head, kind);
  }
  return m;
}

// --- goals and assignments ----------------------------------------------------------------------

namespace {
cadre_GoalState to_wire(GoalState s) {
  switch (s) {
    case GoalState::kTriggered: return cadre_GOAL_TRIGGERED;
    case GoalState::kActive: return cadre_GOAL_ACTIVE;
    case GoalState::kAchieved: return cadre_GOAL_ACHIEVED;
    case GoalState::kFailed: return cadre_GOAL_FAILED;
    case GoalState::kObviated: return cadre_GOAL_OBVIATED;
    case GoalState::kRemoved: return cadre_GOAL_REMOVED;
  }
  return cadre_GOAL_REMOVED;
}

Result<GoalState> goal_state_from_wire(std::int64_t v) {
  switch (v) {
    case k(cadre_GOAL_TRIGGERED): return GoalState::kTriggered;
    case k(cadre_GOAL_ACTIVE): return GoalState::kActive;
    case k(cadre_GOAL_ACHIEVED): return GoalState::kAchieved;
    case k(cadre_GOAL_FAILED): return GoalState::kFailed;
    case k(cadre_GOAL_OBVIATED): return GoalState::kObviated;
    case k(cadre_GOAL_REMOVED): return GoalState::kRemoved;
    default: return fail(ErrorCode::kInvalidInput, "unknown goal state {}", v);
  }
}
}  // namespace

OwnedSample<cadre_GoalInstance> to_wire(const GoalMessage& m) {
  OwnedSample<cadre_GoalInstance> s{cadre_GoalInstance_desc};
  s->goal_id = m.goal.id.value;
  s->epoch = m.epoch;
  s->goal_class = dup(m.goal.cls.value());
  to_wire(m.goal.params, s->params);
  s->parent = m.goal.parent ? m.goal.parent->value : 0;
  s->state = to_wire(m.goal.state);
  return s;
}

Result<GoalMessage> from_wire(const cadre_GoalInstance& w) {
  const std::string head = fmt::format("goal {}", w.goal_id);
  CADRE_WIRE_GET(id, positive(w.goal_id, "goal_id"), head);
  CADRE_WIRE_GET(epoch, positive(w.epoch, "epoch"), head);
  CADRE_WIRE_GET(cls, id_field(w.goal_class, "goal_class"), head);
  CADRE_WIRE_GET(params, params_from_wire(w.params), head);
  CADRE_WIRE_GET(state, goal_state_from_wire(raw_value(w.state)), head);
  if (w.parent == id) return fail(ErrorCode::kInvalidInput, "{}: is its own parent", head);
  GoalMessage m;
  m.epoch = epoch;
  m.goal.id = GoalId{id};
  m.goal.cls = GoalClassId{cls};
  m.goal.params = std::move(params);
  if (w.parent != 0) m.goal.parent = GoalId{w.parent};
  m.goal.state = state;
  return m;
}

OwnedSample<cadre_Assignment> to_wire(const AssignmentMessage& m) {
  OwnedSample<cadre_Assignment> s{cadre_Assignment_desc};
  s->goal_id = m.assignment.goal.value;
  s->epoch = m.epoch;
  s->agent_id = dup(m.assignment.agent.value());
  s->role_id = dup(m.assignment.role.value());
  s->potential = m.assignment.potential;
  s->goal_class = dup(m.goal_class.value());
  to_wire(m.params, s->params);
  return s;
}

Result<AssignmentMessage> from_wire(const cadre_Assignment& w) {
  const std::string head = fmt::format("assignment of goal {}", w.goal_id);
  CADRE_WIRE_GET(goal, positive(w.goal_id, "goal_id"), head);
  CADRE_WIRE_GET(epoch, positive(w.epoch, "epoch"), head);
  CADRE_WIRE_GET(agent, id_field(w.agent_id, "agent_id"), head);
  CADRE_WIRE_GET(role, id_field(w.role_id, "role_id"), head);
  if (w.potential < 0 || w.potential > kScoreOne) {
    return fail(ErrorCode::kInvalidInput, "{}: potential {} is outside [0, {}]", head, w.potential, kScoreOne);
  }
  CADRE_WIRE_GET(cls, id_field(w.goal_class, "goal_class"), head);
  CADRE_WIRE_GET(params, params_from_wire(w.params), head);
  AssignmentMessage m;
  m.epoch = epoch;
  m.assignment = Assignment{AgentId{agent}, RoleId{role}, GoalId{goal}, w.potential};
  m.goal_class = GoalClassId{cls};
  m.params = std::move(params);
  return m;
}

// --- objects ------------------------------------------------------------------------------------

std::string_view to_string(ObjectClass c) {
  switch (c) {
    case ObjectClass::kUnknown: return "unknown";
    case ObjectClass::kSuspicious: return "suspicious";
    case ObjectClass::kIed: return "ied";
    case ObjectClass::kInert: return "inert";
  }
  return "?";
}

namespace {
cadre_ObjectClass to_wire(ObjectClass c) {
  switch (c) {
    case ObjectClass::kUnknown: return cadre_OBJECT_UNKNOWN;
    case ObjectClass::kSuspicious: return cadre_OBJECT_SUSPICIOUS;
    case ObjectClass::kIed: return cadre_OBJECT_IED;
    case ObjectClass::kInert: return cadre_OBJECT_INERT;
  }
  return cadre_OBJECT_UNKNOWN;
}

Result<ObjectClass> object_class_from_wire(std::int64_t v) {
  switch (v) {
    case k(cadre_OBJECT_UNKNOWN): return ObjectClass::kUnknown;
    case k(cadre_OBJECT_SUSPICIOUS): return ObjectClass::kSuspicious;
    case k(cadre_OBJECT_IED): return ObjectClass::kIed;
    case k(cadre_OBJECT_INERT): return ObjectClass::kInert;
    default: return fail(ErrorCode::kInvalidInput, "unknown object classification {}", v);
  }
}
}  // namespace

OwnedSample<cadre_ObjectReport> to_wire(const ObjectReportMessage& m) {
  OwnedSample<cadre_ObjectReport> s{cadre_ObjectReport_desc};
  s->object_id = dup(m.object.value());
  s->position = cadre_Point2{m.position.x, m.position.y};
  s->classification = to_wire(m.classification);
  s->confidence = m.confidence;
  s->reported_by = dup(m.reported_by.value());
  s->pending_identification = m.pending_identification;
  return s;
}

Result<ObjectReportMessage> from_wire(const cadre_ObjectReport& w) {
  const std::string head = fmt::format("object report '{}'", key_text(view(w.object_id)));
  CADRE_WIRE_GET(object, id_field(w.object_id, "object_id"), head);
  CADRE_WIRE_GET(position, point_from_wire(w.position, "position"), head);
  CADRE_WIRE_GET(cls, object_class_from_wire(raw_value(w.classification)), head);
  CADRE_WIRE_GET(confidence, unit_interval(w.confidence, "confidence"), head);
  CADRE_WIRE_GET(by, id_field(w.reported_by, "reported_by"), head);
  CADRE_WIRE_GET(pending, bool_field(w.pending_identification, "pending_identification"), head);
  return ObjectReportMessage{ObjectId{object}, position, cls, confidence, AgentId{by}, pending};
}

// --- operator commands --------------------------------------------------------------------------

std::string_view to_string(CommandKind k) {
  switch (k) {
    case CommandKind::kMonitor: return "monitor";
    case CommandKind::kIdentify: return "identify";
    case CommandKind::kRaise: return "raise";
    case CommandKind::kAchieved: return "achieved";
    case CommandKind::kFailed: return "failed";
    case CommandKind::kSetPossesses: return "set-possesses";
    case CommandKind::kDecommission: return "decommission";
    case CommandKind::kReadmit: return "readmit";
    case CommandKind::kPin: return "pin";
    case CommandKind::kUnpin: return "unpin";
    case CommandKind::kForbid: return "forbid";
    case CommandKind::kAllow: return "allow";
    case CommandKind::kReorganize: return "reorganize";
    case CommandKind::kAddReplica: return "add-replica";
    case CommandKind::kPromoteReplica: return "promote-replica";
    case CommandKind::kRemoveReplica: return "remove-replica";
  }
  return "?";
}

bool input_fits(CommandKind kind, const Input& in) {
  switch (kind) {
    case CommandKind::kMonitor:
    case CommandKind::kIdentify:
    case CommandKind::kRaise: return std::holds_alternative<AppEvent>(in);
    case CommandKind::kAchieved: return std::holds_alternative<GoalAchieved>(in);
    case CommandKind::kFailed: return std::holds_alternative<GoalFailed>(in);
    case CommandKind::kSetPossesses: return std::holds_alternative<PossessesChanged>(in);
    case CommandKind::kDecommission: return std::holds_alternative<Decommission>(in);
    case CommandKind::kReadmit: return std::holds_alternative<Readmit>(in);
    case CommandKind::kPin: return std::holds_alternative<PinGoal>(in);
    case CommandKind::kUnpin: return std::holds_alternative<UnpinGoal>(in);
    case CommandKind::kForbid: return std::holds_alternative<ForbidRole>(in);
    case CommandKind::kAllow: return std::holds_alternative<AllowRole>(in);
    case CommandKind::kReorganize: return std::holds_alternative<Reorganize>(in);
    case CommandKind::kAddReplica:
    case CommandKind::kPromoteReplica:
    case CommandKind::kRemoveReplica: return std::holds_alternative<Reorganize>(in);  // unused: a Raft change
  }
  return false;
}

Envelope to_envelope(const CommandMessage& m) { return Envelope{m.console.value(), m.seq, m.input, m.incarnation}; }

namespace {
cadre_CommandKind to_wire(CommandKind kind) {
  switch (kind) {
    case CommandKind::kMonitor: return cadre_CMD_MONITOR;
    case CommandKind::kIdentify: return cadre_CMD_IDENTIFY;
    case CommandKind::kRaise: return cadre_CMD_RAISE;
    case CommandKind::kAchieved: return cadre_CMD_ACHIEVED;
    case CommandKind::kFailed: return cadre_CMD_FAILED;
    case CommandKind::kSetPossesses: return cadre_CMD_SET_POSSESSES;
    case CommandKind::kDecommission: return cadre_CMD_DECOMMISSION;
    case CommandKind::kReadmit: return cadre_CMD_READMIT;
    case CommandKind::kPin: return cadre_CMD_PIN;
    case CommandKind::kUnpin: return cadre_CMD_UNPIN;
    case CommandKind::kForbid: return cadre_CMD_FORBID;
    case CommandKind::kAllow: return cadre_CMD_ALLOW;
    case CommandKind::kReorganize: return cadre_CMD_REORGANIZE;
    case CommandKind::kAddReplica: return cadre_CMD_ADD_REPLICA;
    case CommandKind::kPromoteReplica: return cadre_CMD_PROMOTE_REPLICA;
    case CommandKind::kRemoveReplica: return cadre_CMD_REMOVE_REPLICA;
  }
  return cadre_CMD_REORGANIZE;
}

std::optional<CommandKind> command_kind_from_wire(std::int64_t v) {
  switch (v) {
    case k(cadre_CMD_MONITOR): return CommandKind::kMonitor;
    case k(cadre_CMD_IDENTIFY): return CommandKind::kIdentify;
    case k(cadre_CMD_RAISE): return CommandKind::kRaise;
    case k(cadre_CMD_ACHIEVED): return CommandKind::kAchieved;
    case k(cadre_CMD_FAILED): return CommandKind::kFailed;
    case k(cadre_CMD_SET_POSSESSES): return CommandKind::kSetPossesses;
    case k(cadre_CMD_DECOMMISSION): return CommandKind::kDecommission;
    case k(cadre_CMD_READMIT): return CommandKind::kReadmit;
    case k(cadre_CMD_PIN): return CommandKind::kPin;
    case k(cadre_CMD_UNPIN): return CommandKind::kUnpin;
    case k(cadre_CMD_FORBID): return CommandKind::kForbid;
    case k(cadre_CMD_ALLOW): return CommandKind::kAllow;
    case k(cadre_CMD_REORGANIZE): return CommandKind::kReorganize;
    case k(cadre_CMD_ADD_REPLICA): return CommandKind::kAddReplica;
    case k(cadre_CMD_PROMOTE_REPLICA): return CommandKind::kPromoteReplica;
    case k(cadre_CMD_REMOVE_REPLICA): return CommandKind::kRemoveReplica;
    default: return std::nullopt;
  }
}
}  // namespace

OwnedSample<cadre_OperatorCommand> to_wire(const CommandMessage& m) {
  CADRE_EXPECTS(input_fits(m.kind, m.input));
  CADRE_EXPECTS(m.identification.has_value() == (m.kind == CommandKind::kIdentify));
  OwnedSample<cadre_OperatorCommand> s{cadre_OperatorCommand_desc};
  s->console_id = dup(m.console.value());
  s->seq = m.seq;
  s->incarnation = m.incarnation;
  s->kind = to_wire(m.kind);
  std::string_view agent, role, capability, event_class, object;
  Params params;
  std::visit(
      [&](const auto& in) {
        using I = std::decay_t<decltype(in)>;
        if constexpr (std::is_same_v<I, AppEvent>) {
          event_class = in.cls.value();
          params = in.params;
          s->goal_id = in.pursued.value;
        } else if constexpr (std::is_same_v<I, GoalAchieved> || std::is_same_v<I, GoalFailed> ||
                             std::is_same_v<I, UnpinGoal>) {
          s->goal_id = in.goal.value;
        } else if constexpr (std::is_same_v<I, PossessesChanged>) {
          agent = in.agent.value();
          capability = in.capability.value();
          s->value = in.value;
        } else if constexpr (std::is_same_v<I, Decommission> || std::is_same_v<I, Readmit>) {
          agent = in.agent.value();
        } else if constexpr (std::is_same_v<I, PinGoal>) {
          s->goal_id = in.goal.value;
          agent = in.agent.value();
        } else if constexpr (std::is_same_v<I, ForbidRole> || std::is_same_v<I, AllowRole>) {
          role = in.role.value();
          agent = in.agent.value();
        } else if constexpr (std::is_same_v<I, Reorganize>) {
          s->full = in.mode == ReorgMode::kFull;
        }
        // AgentJoined / AgentLost never fit a command (input_fits above).
      },
      m.input);
  if (m.identification) {
    object = m.identification->object.value();
    s->classification = to_wire(m.identification->classification);
  }
  s->agent_id = dup(agent);
  s->role_id = dup(role);
  s->capability = dup(capability);
  s->event_class = dup(event_class);
  to_wire(params, s->params);
  s->object_id = dup(object);
  s->note = dup(m.note);
  s->replica_id = dup(m.replica);
  return s;
}

Result<CommandMessage> from_wire(const cadre_OperatorCommand& w) {
  const std::string first = fmt::format("command '{}'#{}", key_text(view(w.console_id)), w.seq);
  CADRE_WIRE_GET(console, id_field(w.console_id, "console_id"), first);
  CADRE_WIRE_GET(seq, positive(w.seq, "seq"), first);
  const std::int64_t raw_kind = raw_value(w.kind);
  const std::optional<CommandKind> kind = command_kind_from_wire(raw_kind);
  if (!kind) return fail(ErrorCode::kInvalidInput, "command {}#{}: unknown command kind {}", console, seq, raw_kind);
  const std::string head = fmt::format("command {}#{} ({})", console, seq, to_string(*kind));
  CommandMessage m;
  m.console = SenderId{console};
  m.seq = seq;
  m.incarnation = w.incarnation;
  m.kind = *kind;
  CADRE_WIRE_GET(note, text_field(w.note, "note", kMaxTextLength), head);
  m.note = std::move(note);
  switch (*kind) {
    case CommandKind::kMonitor:
    case CommandKind::kIdentify:
    case CommandKind::kRaise: {
      CADRE_WIRE_GET(cls, id_field(w.event_class, "event_class"), head);
      CADRE_WIRE_GET(goal, positive(w.goal_id, "goal_id"), head);
      CADRE_WIRE_GET(params, params_from_wire(w.params), head);
      m.input = AppEvent{EventClassId{cls}, std::move(params), GoalId{goal}};
      if (*kind == CommandKind::kIdentify) {
        CADRE_WIRE_GET(object, id_field(w.object_id, "object_id"), head);
        CADRE_WIRE_GET(cls_obj, object_class_from_wire(raw_value(w.classification)), head);
        m.identification = Identification{ObjectId{object}, cls_obj};
      }
      break;
    }
    case CommandKind::kAchieved:
    case CommandKind::kFailed:
    case CommandKind::kUnpin: {
      CADRE_WIRE_GET(goal, positive(w.goal_id, "goal_id"), head);
      if (*kind == CommandKind::kAchieved) m.input = GoalAchieved{GoalId{goal}};
      else if (*kind == CommandKind::kFailed) m.input = GoalFailed{GoalId{goal}};
      else m.input = UnpinGoal{GoalId{goal}};
      break;
    }
    case CommandKind::kSetPossesses: {
      CADRE_WIRE_GET(agent, id_field(w.agent_id, "agent_id"), head);
      CADRE_WIRE_GET(cap, id_field(w.capability, "capability"), head);
      CADRE_WIRE_GET(value, unit_interval(w.value, "value"), head);
      m.input = PossessesChanged{AgentId{agent}, CapabilityId{cap}, value};
      break;
    }
    case CommandKind::kDecommission:
    case CommandKind::kReadmit: {
      CADRE_WIRE_GET(agent, id_field(w.agent_id, "agent_id"), head);
      if (*kind == CommandKind::kDecommission) m.input = Decommission{AgentId{agent}};
      else m.input = Readmit{AgentId{agent}};
      break;
    }
    case CommandKind::kPin: {
      CADRE_WIRE_GET(goal, positive(w.goal_id, "goal_id"), head);
      CADRE_WIRE_GET(agent, id_field(w.agent_id, "agent_id"), head);
      m.input = PinGoal{GoalId{goal}, AgentId{agent}};
      break;
    }
    case CommandKind::kForbid:
    case CommandKind::kAllow: {
      CADRE_WIRE_GET(role, id_field(w.role_id, "role_id"), head);
      CADRE_WIRE_GET(agent, id_field(w.agent_id, "agent_id"), head);
      if (*kind == CommandKind::kForbid) m.input = ForbidRole{RoleId{role}, AgentId{agent}};
      else m.input = AllowRole{RoleId{role}, AgentId{agent}};
      break;
    }
    case CommandKind::kReorganize: {
      CADRE_WIRE_GET(full, bool_field(w.full, "full"), head);
      m.input = Reorganize{full ? ReorgMode::kFull : ReorgMode::kPartial};
      break;
    }
    case CommandKind::kAddReplica:
    case CommandKind::kPromoteReplica:
    case CommandKind::kRemoveReplica: {
      CADRE_WIRE_GET(replica, id_field(w.replica_id, "replica_id"), head);
      if (replica.size() > 64) {
        return fail(ErrorCode::kTooLarge, "{}: replica_id is {} bytes long (limit 64)", head, replica.size());
      }
      m.replica = std::move(replica);
      m.input = Reorganize{};
      break;
    }
  }
  return m;
}

// --- acks ---------------------------------------------------------------------------------------

OwnedSample<cadre_Ack> to_wire(const AckMessage& m) {
  OwnedSample<cadre_Ack> s{cadre_Ack_desc};
  s->source_id = dup(m.source.value());
  s->applied = m.applied;
  s->epoch = m.epoch;
  s->replica_id = dup(m.replica.value());
  s->rejected_seq = m.rejected_seq;
  s->rejected_reason = dup(m.rejected_reason);
  s->incarnation = m.incarnation;
  s->min_incarnation = m.min_incarnation;
  return s;
}

Result<AckMessage> from_wire(const cadre_Ack& w) {
  const std::string head = fmt::format("ack for '{}'", key_text(view(w.source_id)));
  CADRE_WIRE_GET(source, id_field(w.source_id, "source_id"), head);
  CADRE_WIRE_GET(replica, id_field(w.replica_id, "replica_id"), head);
  // A refusal (min_incarnation set: the sender's input was not applied, it must start a new
  // incarnation) names a seq beyond the watermark of the incarnation the service holds; a
  // rejection never does.
  if (w.rejected_seq > w.applied && w.min_incarnation == 0) {
    return fail(ErrorCode::kInvalidInput, "{}: rejected_seq {} is beyond the watermark {}", head, w.rejected_seq,
                w.applied);
  }
  CADRE_WIRE_GET(reason, text_field(w.rejected_reason, "rejected_reason", kMaxTextLength), head);
  return AckMessage{SenderId{source}, w.applied,          w.epoch,         ReplicaId{replica},
                    w.rejected_seq,   std::move(reason), w.incarnation, w.min_incarnation};
}

// --- replicas -----------------------------------------------------------------------------------

OwnedSample<cadre_ReplicaStatus> to_wire(const ReplicaStatusMessage& m) {
  OwnedSample<cadre_ReplicaStatus> s{cadre_ReplicaStatus_desc};
  s->replica_id = dup(m.replica.value());
  s->epoch = m.epoch;
  s->primary = m.primary;
  s->last_index = m.last_index;
  s->applied_digest = m.applied_digest;
  s->state_digest = m.state_digest;
  s->leader_id = dup(m.leader.value());
  s->commit_index = m.commit_index;
  alloc_seq<dds_sequence_string, char*>(s->members, m.members.size());
  for (std::size_t i = 0; i < m.members.size(); ++i) s->members._buffer[i] = dup(m.members[i]);
  return s;
}

Result<ReplicaStatusMessage> from_wire(const cadre_ReplicaStatus& w) {
  const std::string head = fmt::format("replica status '{}'", key_text(view(w.replica_id)));
  CADRE_WIRE_GET(replica, id_field(w.replica_id, "replica_id"), head);
  CADRE_WIRE_GET(primary, bool_field(w.primary, "primary"), head);
  ReplicaStatusMessage m{ReplicaId{replica}, w.epoch, primary, w.last_index, w.applied_digest, w.state_digest, {}, 0, {}};
  if (!view(w.leader_id).empty()) {
    CADRE_WIRE_GET(leader, id_field(w.leader_id, "leader_id"), head);
    m.leader = ReplicaId{leader};
  }
  m.commit_index = w.commit_index;
  CADRE_WIRE_CHECK(seq_shape(w.members, "members", kMaxListLength), head);
  for (std::uint32_t i = 0; i < w.members._length; ++i) {
    CADRE_WIRE_GET(member, text_field(w.members._buffer[i], fmt::format("members[{}]", i), kMaxIdLength + 16), head);
    m.members.push_back(std::move(member));
  }
  return m;
}

}  // namespace cadre::reorg::wire
