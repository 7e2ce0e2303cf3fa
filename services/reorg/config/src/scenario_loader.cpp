// parse_scenario: a scenario file (config/README.md) into config::Scenario, against a loaded
// organization (and, when given, a team). Checks what can be checked before running: names,
// parameter types, that an event's goal class has a trigger on it, that achieved/failed name
// leaves. Which live instance a GoalRef means is decided when the scenario runs.
#include <algorithm>
#include <array>
#include <exception>
#include <set>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cadre/reorg/config/loader.hpp"

#include "reader.hpp"

namespace cadre::reorg::config {

std::string_view to_string(ScenarioStep::Kind k) {
  switch (k) {
    case ScenarioStep::Kind::kEvent:
      return "event";
    case ScenarioStep::Kind::kAchieved:
      return "achieved";
    case ScenarioStep::Kind::kFailed:
      return "failed";
    case ScenarioStep::Kind::kAgentLost:
      return "agent_lost";
    case ScenarioStep::Kind::kAgentAdded:
      return "agent_added";
    case ScenarioStep::Kind::kPossesses:
      return "possesses";
    case ScenarioStep::Kind::kCommand:
      return "command";
  }
  return "?";
}

namespace {

using detail::Key;
using detail::MapView;
using detail::NameTable;
using detail::Reader;
using detail::Val;

constexpr std::size_t kMaxSteps = 100000;
constexpr std::array<std::string_view, 3> kScenarioKeys{"scenario", "description", "steps"};
constexpr std::array<ScenarioStep::Kind, 7> kKinds{
    ScenarioStep::Kind::kEvent,     ScenarioStep::Kind::kAchieved,   ScenarioStep::Kind::kFailed,
    ScenarioStep::Kind::kAgentLost, ScenarioStep::Kind::kAgentAdded, ScenarioStep::Kind::kPossesses,
    ScenarioStep::Kind::kCommand};
constexpr std::array<std::string_view, 12> kStepKeys{"event",       "achieved",  "failed",  "agent_lost",
                                                     "agent_added", "possesses", "command", "label",
                                                     "goal",        "params",    "agent",   "role"};
constexpr std::array<std::string_view, 3> kGoalRefKeys{"id", "class", "params"};
constexpr std::array<std::string_view, 3> kPossessesKeys{"agent", "capability", "value"};
constexpr std::array<std::string_view, 6> kCommands{"decommission", "readmit", "pin",
                                                    "unpin",        "forbid",  "allow"};

// The keys a step of this kind may have besides its kind key and `label`.
std::vector<std::string_view> extra_keys(ScenarioStep::Kind kind, std::string_view command) {
  switch (kind) {
    case ScenarioStep::Kind::kEvent:
      return {"goal", "params"};
    case ScenarioStep::Kind::kCommand:
      if (command == "decommission" || command == "readmit") return {"agent"};
      if (command == "pin") return {"goal", "agent"};
      if (command == "unpin") return {"goal"};
      if (command == "forbid" || command == "allow") return {"role", "agent"};
      return {"goal", "agent", "role"};  // unknown command: reported on its own
    default:
      return {};
  }
}

class ScenarioReader {
 public:
  ScenarioReader(Reader& r, const Organization& org, const Team* team)
      : r_(r), org_(org), names_(org), check_agents_(team != nullptr) {
    if (team != nullptr) {
      for (const auto& a : team->agents) agents_.add(a.id.value());
    }
  }

  void read(const Val& top, Scenario& out) {
    auto m = MapView::open(r_, top, "the scenario file");
    if (!m) return;
    m->check_keys(r_, kScenarioKeys);
    out.where = r_.where(top.mark);
    if (auto v = m->require(r_, "scenario", "the scenario's name")) {
      out.name = detail::read_id(r_, *v, "the scenario's name").value_or("");
    }
    if (auto v = m->get("description"))
      out.description = detail::read_string(r_, *v, "the description").value_or("");
    auto v = m->require(r_, "steps", "a list of steps");
    if (!v) return;
    auto items = detail::open_list(r_, *v, "'steps'", "a list of steps");
    if (!items) return;
    if (items->size() > kMaxSteps) {
      r_.too_large(v->mark, fmt::format("'steps' has {} entries", items->size()),
                   fmt::format("at most {}", kMaxSteps));
      return;
    }
    for (std::size_t i = 0; i < items->size(); ++i) {
      if (auto step = read_step((*items)[i], i + 1)) out.steps.push_back(std::move(*step));
      if (r_.is_too_large()) return;
    }
  }

 private:
  std::optional<ScenarioStep> read_step(const Val& v, std::size_t number) {
    const std::string what = fmt::format("step {}", number);
    auto m = MapView::open(r_, v, what);
    if (!m) return std::nullopt;
    m->check_keys(r_, kStepKeys);
    ScenarioStep step;
    step.where = r_.where(v.mark);
    std::vector<const Key*> kinds;
    for (auto k : kKinds) {
      if (const Key* key = m->key(to_string(k))) {
        kinds.push_back(key);
        step.kind = k;
      }
    }
    if (kinds.empty()) {
      std::vector<std::string_view> kind_names;
      for (auto k : kKinds) kind_names.push_back(to_string(k));
      r_.error(v.mark, fmt::format("{} has no step kind", what),
               fmt::format("exactly one of the keys {}", fmt::join(kind_names, ", ")));
      return std::nullopt;
    }
    std::sort(kinds.begin(), kinds.end(),
              [](const Key* a, const Key* b) { return a->mark.pos < b->mark.pos; });
    if (kinds.size() > 1) {
      r_.error(kinds[1]->mark, fmt::format("{} has both '{}' and '{}'", what, kinds[0]->name, kinds[1]->name),
               "exactly one step kind per step");
      return std::nullopt;
    }
    const std::string kind_key{to_string(step.kind)};
    const Val kind_value = *m->get(kind_key);
    if (auto l = m->get("label"))
      step.label = detail::read_string(r_, *l, fmt::format("the label of {}", what)).value_or("");

    if (step.kind == ScenarioStep::Kind::kCommand) {
      step.command =
          detail::read_choice(r_, kind_value, fmt::format("the command of {}", what), kCommands).value_or("");
    }
    const auto extras = extra_keys(step.kind, step.command);
    for (const auto& [key, value] : m->entries()) {
      if (key.name == kind_key || key.name == "label") continue;
      const bool known = std::find(kStepKeys.begin(), kStepKeys.end(), key.name) != kStepKeys.end();
      if (!known || std::find(extras.begin(), extras.end(), key.name) != extras.end()) continue;
      std::string allowed = kind_key;
      for (auto e : extras) allowed += fmt::format(", {}", e);
      const std::string kind_text = step.kind == ScenarioStep::Kind::kCommand
                                        ? fmt::format("a '{}' command", step.command)
                                        : fmt::format("an '{}' step", kind_key);
      r_.error(key.mark, fmt::format("key '{}' does not belong in {} ({})", key.name, what, kind_text),
               fmt::format("only {}, label", allowed));
    }

    switch (step.kind) {
      case ScenarioStep::Kind::kEvent:
        read_event(*m, kind_value, what, step);
        break;
      case ScenarioStep::Kind::kAchieved:
      case ScenarioStep::Kind::kFailed:
        if (auto g = read_goal_ref(kind_value, fmt::format("the goal of {}", what))) {
          step.goal = std::move(*g);
          require_leaf(step.goal, kind_value, kind_key);
        }
        break;
      case ScenarioStep::Kind::kAgentLost:
        step.agent = read_agent_ref(kind_value, fmt::format("the agent of {}", what));
        if (!step.agent.empty()) lost_.insert(step.agent.value());
        break;
      case ScenarioStep::Kind::kAgentAdded: {
        // An agent lost by an earlier step may come back with its id (a robot after a reboot):
        // it is then not a new declaration. Any other known id is a duplicate.
        const std::string id = peek_id(kind_value);
        const bool returning = lost_.contains(id);
        NameTable again{"agent"};
        if (auto a = detail::read_agent(r_, kind_value, org_, names_, returning ? again : agents_))
          step.new_agent = std::move(*a);
        if (returning) lost_.erase(id);
        break;
      }
      case ScenarioStep::Kind::kPossesses:
        read_possesses(kind_value, what, step);
        break;
      case ScenarioStep::Kind::kCommand:
        read_command(*m, what, step);
        break;
    }
    return step;
  }

  void read_event(const MapView& m, const Val& kind_value, const std::string& what, ScenarioStep& step) {
    const EventClass* ev = nullptr;
    if (auto id = detail::read_id(r_, kind_value, fmt::format("the event of {}", what))) {
      if (names_.events.check(r_, *id, kind_value.mark)) {
        step.event = EventClassId{*id};
        ev = org_.goals.find_event(step.event);
      }
    }
    if (auto g = m.require(r_, "goal",
                           "the goal instance being pursued when the event occurs: {class: C} or {id: N}")) {
      if (auto ref = read_goal_ref(*g, fmt::format("the goal of {}", what))) {
        step.goal = std::move(*ref);
        if (ev != nullptr && step.goal.cls) check_trigger(*ev, *step.goal.cls, *g);
      }
    }
    if (ev == nullptr) return;
    const auto p = m.get("params");
    const Val params = p ? *p : Val{YAML::Node(), m.mark()};
    if (!p && ev->params.empty()) return;
    if (auto values = detail::read_params(r_, params, ev->params, fmt::format("event '{}'", ev->id), true)) {
      step.params = std::move(*values);
    }
  }

  // GoalTree::occurred fails for an event that no trigger of the pursued class reacts to.
  void check_trigger(const EventClass& ev, const GoalClassId& cls, const Val& at) {
    std::vector<std::string> sources;
    for (const auto& t : org_.goals.triggers) {
      if (t.event != ev.id) continue;
      if (t.from == cls) return;
      if (std::find(sources.begin(), sources.end(), t.from.value()) == sources.end())
        sources.push_back(t.from.value());
    }
    r_.error(at.mark,
             fmt::format("no trigger on event '{}' reacts while pursuing goal class '{}'", ev.id, cls),
             sources.empty()
                 ? std::string("an event that some trigger uses")
                 : fmt::format("the goal being pursued to be of class {}", fmt::join(sources, " or ")));
  }

  void require_leaf(const GoalRef& ref, const Val& at, std::string_view kind) {
    if (!ref.cls) return;
    const GoalClass* g = org_.goals.find_goal(*ref.cls);
    if (g != nullptr && !g->is_leaf()) {
      r_.error(at.mark, fmt::format("'{}' names goal class '{}', which has children", kind, g->id),
               "a leaf goal class (achievement and failure are reported on leaves; parents follow)");
    }
  }

  // {id: N} | {class: C, params: {...}} | C
  std::optional<GoalRef> read_goal_ref(const Val& v, const std::string& what) {
    GoalRef ref;
    ref.where = r_.where(v.mark);
    if (v.node.IsScalar()) {
      auto id = detail::read_id(r_, v, what);
      if (!id || !names_.goals.check(r_, *id, v.mark)) return std::nullopt;
      ref.cls = GoalClassId{*id};
      return ref;
    }
    auto m = MapView::open(r_, v, what);
    if (!m) return std::nullopt;
    m->check_keys(r_, kGoalRefKeys);
    const auto id = m->get("id");
    const auto cls = m->get("class");
    if (id && cls) {
      r_.error(m->key("class")->mark, fmt::format("{} has both 'id' and 'class'", what), "one of them");
      return std::nullopt;
    }
    if (!id && !cls) {
      r_.error(v.mark, fmt::format("{} has neither 'id' nor 'class'", what),
               "{id: N} (a goal instance id) or {class: C, params: {...}}");
      return std::nullopt;
    }
    if (id) {
      if (const Key* k = m->key("params")) {
        r_.error(k->mark, fmt::format("{} has 'params' with 'id'", what), "'params' only with 'class'");
      }
      auto n = detail::read_int(r_, *id, fmt::format("the id of {}", what));
      if (!n) return std::nullopt;
      if (*n < 1) {
        r_.error(id->mark, fmt::format("the id of {} is {}", what, *n), "a goal instance id of at least 1");
        return std::nullopt;
      }
      ref.id = GoalId{static_cast<std::uint64_t>(*n)};
      return ref;
    }
    auto name = detail::read_id(r_, *cls, fmt::format("the class of {}", what));
    if (!name || !names_.goals.check(r_, *name, cls->mark)) return std::nullopt;
    ref.cls = GoalClassId{*name};
    if (auto p = m->get("params")) {
      const GoalClass* g = org_.goals.find_goal(*ref.cls);
      auto values = detail::read_params(r_, *p, g->params, fmt::format("goal class '{}'", g->id), false);
      if (!values) return std::nullopt;
      ref.match = std::move(*values);
    }
    return ref;
  }

  // The `id` of an agent map, or "" (read_agent reports what is wrong with it).
  static std::string peek_id(const Val& v) {
    if (!v.node.IsMap()) return {};
    const YAML::Node id = v.node["id"];
    return id && id.IsScalar() ? id.Scalar() : std::string{};
  }

  AgentId read_agent_ref(const Val& v, const std::string& what) {
    auto id = detail::read_id(r_, v, what);
    if (!id) return {};
    if (check_agents_ && !agents_.check(r_, *id, v.mark)) return {};
    return AgentId{*id};
  }

  void read_possesses(const Val& v, const std::string& what, ScenarioStep& step) {
    auto m = MapView::open(r_, v, fmt::format("'possesses' of {}", what));
    if (!m) return;
    m->check_keys(r_, kPossessesKeys);
    if (auto a = m->require(r_, "agent", "the agent whose capability changes")) {
      step.agent = read_agent_ref(*a, fmt::format("the agent of {}", what));
    }
    if (auto c = m->require(r_, "capability", "the capability that changes")) {
      if (auto id = detail::read_id(r_, *c, fmt::format("the capability of {}", what))) {
        if (names_.caps.check(r_, *id, c->mark)) step.capability = CapabilityId{*id};
      }
    }
    if (auto x = m->require(r_, "value", "the new possesses value in [0, 1]")) {
      step.value = detail::read_unit(r_, *x, fmt::format("the value of {}", what)).value_or(0.0);
    }
  }

  void read_command(const MapView& m, const std::string& what, ScenarioStep& step) {
    if (step.command.empty()) return;  // reported by read_choice
    const auto extras = extra_keys(step.kind, step.command);
    auto needs = [&](std::string_view key) {
      return std::find(extras.begin(), extras.end(), key) != extras.end();
    };
    const std::string command_what = fmt::format("the '{}' command of {}", step.command, what);
    if (needs("goal")) {
      if (auto g = m.require(r_, "goal", "the goal: {class: C, params: {...}} or {id: N}")) {
        if (auto ref = read_goal_ref(*g, fmt::format("the goal of {}", command_what))) {
          step.goal = std::move(*ref);
          require_leaf(step.goal, *g, step.command);
        }
      }
    }
    if (needs("role")) {
      if (auto x = m.require(r_, "role", "the role")) {
        if (auto id = detail::read_id(r_, *x, fmt::format("the role of {}", command_what))) {
          if (names_.roles.check(r_, *id, x->mark)) step.role = RoleId{*id};
        }
      }
    }
    if (needs("agent")) {
      if (auto x = m.require(r_, "agent", "the agent"))
        step.agent = read_agent_ref(*x, fmt::format("the agent of {}", command_what));
    }
  }

  Reader& r_;
  const Organization& org_;
  detail::OrgNames names_;
  NameTable agents_{"agent"};
  std::set<std::string, std::less<>> lost_;  // lost by an earlier step and not back yet
  bool check_agents_;
};

}  // namespace

Result<Scenario> parse_scenario(std::string_view yaml_text, const std::string& file_name,
                                const Organization& org, const Team* team) {
  try {
    Reader r{file_name};
    auto top = detail::load_document(r, yaml_text, "scenario");
    if (!top) return std::unexpected(r.take_error());
    Scenario scenario;
    ScenarioReader{r, org, team}.read(*top, scenario);
    if (!r.ok()) return std::unexpected(r.take_error());
    return scenario;
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly ({})", file_name, e.what());
  } catch (...) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly", file_name);
  }
}

Result<Scenario> load_scenario(const std::string& path, const Organization& org, const Team* team) {
  auto text = detail::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_scenario(*text, path, org, team);
}

}  // namespace cadre::reorg::config
