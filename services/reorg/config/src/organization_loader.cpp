// parse_organization: an organization file (config/README.md) into cadre::reorg::Organization.
//
// Order of work: capabilities, events, goal classes (all ids first, then the references between
// them), roles, agent types, policies. Names are resolved against what the file declares, with a
// suggestion for near misses. Only when all of that is clean is validate(Organization) run, so a
// problem is reported once, at the place where it is written.
#include <algorithm>
#include <array>
#include <exception>
#include <limits>
#include <set>

#include <fmt/format.h>

#include "cadre/reorg/config/loader.hpp"

#include "reader.hpp"

namespace cadre::reorg::config {
namespace {

using detail::IdItem;
using detail::Key;
using detail::MapView;
using detail::NameTable;
using detail::Reader;
using detail::Val;

// Caps that keep every accepted file cheap to check: validate() walks ancestor chains with a
// linear lookup, O(G^2) per trigger or precedence for G goal classes in a chain, so those three
// are capped lower than the rest (a cap of 512 costs under a second in the worst shape).
constexpr std::size_t kMaxDeclared = 4096;
constexpr std::size_t kMaxGoalClasses = 256;
constexpr std::size_t kMaxGoalRelations = 512;  // triggers, and precedences

constexpr std::array<std::string_view, 10> kTopKeys{"organization", "description", "capabilities", "events",
                                                    "goals",        "roles",       "agent_types",  "policies",
                                                    "objects",      "console"};
constexpr std::array<std::string_view, 6> kConsoleKeys{"agent_type", "monitor", "objects", "identify", "areas", "divide"};
constexpr std::array<std::string_view, 4> kConsoleMonitorKeys{"goal", "event", "area_param", "params"};
constexpr std::array<std::string_view, 4> kConsoleObjectKeys{"goals", "positive", "id_param", "position_param"};
constexpr std::array<std::string_view, 2> kConsoleIdentifyKeys{"goal", "answer"};
constexpr std::array<std::string_view, 4> kConsoleAreaKeys{"monitored", "subareas", "area_param", "name_param"};
constexpr std::array<std::string_view, 6> kConsoleDivideKeys{"goal",       "event",      "area_param",
                                                             "name_param", "capability", "workers"};
constexpr std::array<std::string_view, 5> kObjectKeys{"report", "id_param", "position_param", "gate_m",
                                                     "sigma_param"};
constexpr std::array<std::string_view, 2> kCapabilityKeys{"id", "description"};
constexpr std::array<std::string_view, 3> kEventKeys{"id", "params", "description"};
constexpr std::array<std::string_view, 4> kGoalsKeys{"root", "classes", "triggers", "precedes"};
constexpr std::array<std::string_view, 5> kGoalClassKeys{"id", "params", "decomposition", "children",
                                                         "description"};
constexpr std::array<std::string_view, 5> kTriggerKeys{"from", "to", "on", "negative", "removes_all"};
constexpr std::array<std::string_view, 2> kPrecedenceKeys{"before", "after"};
constexpr std::array<std::string_view, 6> kRoleKeys{"id",  "requires", "achieves",
                                                    "rcf", "weights",  "description"};
constexpr std::array<std::string_view, 3> kAgentTypeKeys{"id", "possesses", "description"};
constexpr std::array<std::string_view, 3> kPolicyKeys{"assignment", "reorganization", "behavioural"};
constexpr std::array<std::string_view, 4> kAssignmentKeys{"max_goals_per_agent", "one_role_per_agent",
                                                          "role_restrictions", "pins"};
constexpr std::array<std::string_view, 4> kRestrictionKeys{"role", "only", "agents", "types"};
constexpr std::array<std::string_view, 3> kPinKeys{"goal", "match", "agent"};
constexpr std::array<std::string_view, 5> kReorgKeys{"least_workload", "stability", "on_change",
                                                     "degrade_threshold", "balance_tolerance"};
constexpr std::array<std::string_view, 2> kBehaviouralKeys{"on", "action"};
constexpr std::array<std::string_view, 6> kParamTypes{"bool", "int", "real", "string", "point", "polygon"};
constexpr std::array<std::string_view, 2> kDecompositions{"and", "or"};
constexpr std::array<std::string_view, 4> kRcfKinds{"mean", "minimum", "geometric_mean", "weighted_mean"};
constexpr std::array<std::string_view, 2> kReorgModes{"partial", "full"};
constexpr std::array<std::string_view, 3> kBehaviouralTriggers{"unassignable", "agent_lost", "reorganized"};
constexpr std::array<std::string_view, 2> kBehaviouralActions{"escalate", "log"};

struct Names {
  NameTable caps{"capability"};
  NameTable events{"event class"};
  NameTable goals{"goal class"};
  NameTable roles{"role"};
  NameTable types{"agent type"};
};

class OrganizationReader {
 public:
  // `console`: where the `console:` section goes (it is checked either way).
  OrganizationReader(Reader& r, std::optional<ConsoleSection>* console) : r_(r), console_(console) {}

  void read(const Val& top, Organization& org) {
    auto m = MapView::open(r_, top, "the organization file");
    if (!m) return;
    m->check_keys(r_, kTopKeys);
    if (auto v = m->require(r_, "organization", "the organization's name")) {
      if (auto name = detail::read_id(r_, *v, "the organization's name")) org.name = *name;
    }
    if (auto v = m->get("description")) (void)detail::read_string(r_, *v, "the description");
    if (auto v = m->require(r_, "capabilities", "a list of {id, description} maps"))
      read_capabilities(*v, org);
    if (auto v = m->get("events")) read_events(*v, org);
    if (auto v = m->require(r_, "goals", "a map with root, classes, triggers and precedes"))
      read_goals(*v, org);
    if (auto v = m->require(r_, "roles", "a list of {id, requires, achieves} maps")) read_roles(*v, org);
    if (auto v = m->require(r_, "agent_types", "a list of {id, possesses} maps")) read_agent_types(*v, org);
    if (auto v = m->get("policies")) read_policies(*v, org);
    if (auto v = m->get("objects")) read_objects(*v, org);
    // Last: it names goals, events, parameters, roles and types, and defaults to objects:.
    if (auto v = m->get("console")) read_console(*v, org);
  }

 private:
  std::optional<std::vector<Val>> list(const Val& v, std::string_view what, std::string_view expected,
                                       std::size_t max = kMaxDeclared) {
    auto items = detail::open_list(r_, v, what, expected);
    if (!items) return std::nullopt;
    if (items->size() > max) {
      r_.too_large(v.mark, fmt::format("{} has {} entries", what, items->size()),
                   fmt::format("at most {}", max));
      return std::nullopt;
    }
    return items;
  }

  std::string text(const MapView& m, std::string_view key) {
    auto v = m.get(key);
    if (!v) return {};
    return detail::read_string(r_, *v, fmt::format("'{}' of {}", key, m.what())).value_or("");
  }

  // A reference to a declared name: spelling, then the table.
  std::optional<std::string> ref(const Val& v, const NameTable& table, std::string_view what) {
    auto id = detail::read_id(r_, v, what);
    if (!id || !table.check(r_, *id, v.mark)) return std::nullopt;
    return id;
  }

  std::vector<ParamSpec> read_param_specs(const Val& v, std::string_view owner) {
    std::vector<ParamSpec> out;
    auto m = MapView::open(r_, v, fmt::format("the params of {}", owner));
    if (!m) return out;
    for (const auto& [key, value] : m->entries()) {
      if (!detail::is_id(key.name)) {
        r_.error(key.mark, fmt::format("parameter name {} of {}", detail::quote(key.name), owner),
                 detail::id_expectation());
        continue;
      }
      auto type =
          detail::read_choice(r_, value, fmt::format("the type of parameter '{}'", key.name), kParamTypes);
      if (!type) continue;
      out.push_back(ParamSpec{key.name, *param_type_from_string(*type), r_.where(key.mark)});
    }
    return out;
  }

  // `name: value in [0, 1]` with names from `table` (achieves, possesses). `on_key` sees each
  // known name with its key, for checks beyond the table.
  template <typename Id, typename OnKey>
  std::map<Id, double> read_unit_map(const Val& v, const NameTable& table, std::string_view what,
                                     OnKey on_key) {
    std::map<Id, double> out;
    auto m = MapView::open(r_, v, std::string(what));
    if (!m) return out;
    for (const auto& [key, value] : m->entries()) {
      auto x =
          detail::read_unit(r_, value, fmt::format("the value of {} in {}", detail::quote(key.name), what));
      if (!detail::is_id(key.name)) {
        r_.error(key.mark, fmt::format("the name {} in {}", detail::quote(key.name), what),
                 detail::id_expectation());
        continue;
      }
      if (!table.check(r_, key.name, key.mark)) continue;
      on_key(key);
      if (x) out.emplace(Id{key.name}, *x);
    }
    return out;
  }

  // --- sections --------------------------------------------------------------------------------

  void read_capabilities(const Val& v, Organization& org) {
    auto items = list(v, "'capabilities'", "a list of {id, description} maps");
    if (!items) return;
    for (const auto& item : *items) {
      auto c = detail::open_id_item(r_, item, "capability", kCapabilityKeys, &names_.caps);
      if (!c) continue;
      org.capabilities.push_back(
          Capability{CapabilityId{c->id}, text(c->map, "description"), r_.where(item.mark)});
    }
  }

  void read_events(const Val& v, Organization& org) {
    auto items = list(v, "'events'", "a list of {id, params, description} maps");
    if (!items) return;
    for (const auto& item : *items) {
      auto e = detail::open_id_item(r_, item, "event class", kEventKeys, &names_.events);
      if (!e) continue;
      EventClass ev;
      ev.id = EventClassId{e->id};
      if (auto p = e->map.get("params")) ev.params = read_param_specs(*p, e->map.what());
      ev.description = text(e->map, "description");
      ev.where = r_.where(item.mark);
      org.goals.events.push_back(std::move(ev));
    }
  }

  void read_goals(const Val& v, Organization& org) {
    auto m = MapView::open(r_, v, "'goals'");
    if (!m) return;
    m->check_keys(r_, kGoalsKeys);
    auto classes = m->require(r_, "classes", "a list of goal classes {id, params, decomposition, children}");
    if (classes) read_goal_classes(*classes, org);
    if (auto root = m->require(r_, "root", "the name of the root goal class")) {
      if (auto id = ref(*root, names_.goals, "the root goal class")) org.goals.root = GoalClassId{*id};
    }
    if (auto t = m->get("triggers")) read_triggers(*t, org);
    if (auto p = m->get("precedes")) read_precedences(*p, org);
  }

  void read_goal_classes(const Val& v, Organization& org) {
    auto items =
        list(v, "'classes'", "a list of goal classes {id, params, decomposition, children}", kMaxGoalClasses);
    if (!items) return;
    struct PendingChild {
      std::string id;
      YAML::Mark mark;
    };
    std::vector<PendingChild> pending;
    for (const auto& item : *items) {
      auto g = detail::open_id_item(r_, item, "goal class", kGoalClassKeys, &names_.goals);
      if (!g) continue;
      GoalClass gc;
      gc.id = GoalClassId{g->id};
      gc.where = r_.where(item.mark);
      gc.description = text(g->map, "description");
      if (auto p = g->map.get("params")) gc.params = read_param_specs(*p, g->map.what());
      if (auto c = g->map.get("children")) {
        if (auto kids =
                list(*c, fmt::format("the children of {}", g->map.what()), "a list of goal class names")) {
          std::set<std::string> seen;
          for (const auto& kid : *kids) {
            auto id = detail::read_id(r_, kid, fmt::format("a child of {}", g->map.what()));
            if (!id) continue;
            if (!seen.insert(*id).second) {
              r_.error(kid.mark, fmt::format("child '{}' is listed twice in {}", *id, g->map.what()),
                       "each child once");
              continue;
            }
            gc.children.push_back(GoalClassId{*id});
            pending.push_back({*id, kid.mark});
          }
        }
      }
      const Key* decomposition_key = g->map.key("decomposition");
      if (auto d = g->map.get("decomposition")) {
        if (auto word = detail::read_choice(r_, *d, fmt::format("the decomposition of {}", g->map.what()),
                                            kDecompositions)) {
          gc.decomposition = *word == "or" ? Decomposition::kOr : Decomposition::kAnd;
        }
        if (gc.children.empty() && decomposition_key != nullptr) {
          r_.error(decomposition_key->mark,
                   fmt::format("{} has a decomposition but no children", g->map.what()),
                   "'children: [...]' with it, or no decomposition on a leaf goal");
        }
      } else if (!gc.children.empty()) {
        r_.error(g->map.mark(),
                 fmt::format("missing key 'decomposition' in {}, which has children", g->map.what()),
                 "'decomposition: and' or 'decomposition: or'");
      }
      org.goals.goals.push_back(std::move(gc));
    }
    for (const auto& c : pending) (void)names_.goals.check(r_, c.id, c.mark);
  }

  void read_triggers(const Val& v, Organization& org) {
    auto items = list(v, "'triggers'", "a list of {from, to, on, negative} maps", kMaxGoalRelations);
    if (!items) return;
    for (const auto& item : *items) {
      auto m = MapView::open(r_, item, "a trigger");
      if (!m) continue;
      m->check_keys(r_, kTriggerKeys);
      Trigger t;
      t.where = r_.where(item.mark);
      if (auto x = m->require(r_, "from", "the goal class being pursued when the event occurs")) {
        if (auto id = ref(*x, names_.goals, "'from' of a trigger")) t.from = GoalClassId{*id};
      }
      if (auto x = m->require(r_, "to", "the goal class the trigger creates (or removes)")) {
        if (auto id = ref(*x, names_.goals, "'to' of a trigger")) t.to = GoalClassId{*id};
      }
      if (auto x = m->require(r_, "on", "the event class that fires the trigger")) {
        if (auto id = ref(*x, names_.events, "'on' of a trigger")) t.event = EventClassId{*id};
      }
      if (auto x = m->get("negative"))
        t.negative = detail::read_bool(r_, *x, "'negative' of a trigger").value_or(false);
      if (auto x = m->get("removes_all"))
        t.removes_all = detail::read_bool(r_, *x, "'removes_all' of a trigger").value_or(false);
      org.goals.triggers.push_back(std::move(t));
    }
  }

  void read_precedences(const Val& v, Organization& org) {
    auto items = list(v, "'precedes'", "a list of {before, after} maps", kMaxGoalRelations);
    if (!items) return;
    for (const auto& item : *items) {
      auto m = MapView::open(r_, item, "a precedence");
      if (!m) continue;
      m->check_keys(r_, kPrecedenceKeys);
      Precedence p;
      p.where = r_.where(item.mark);
      if (auto x = m->require(r_, "before", "the goal class that must be achieved first")) {
        if (auto id = ref(*x, names_.goals, "'before' of a precedence")) p.before = GoalClassId{*id};
      }
      if (auto x = m->require(r_, "after", "the goal class that waits")) {
        if (auto id = ref(*x, names_.goals, "'after' of a precedence")) p.after = GoalClassId{*id};
      }
      org.goals.precedences.push_back(std::move(p));
    }
  }

  void read_roles(const Val& v, Organization& org) {
    auto items = list(v, "'roles'", "a list of {id, requires, achieves} maps");
    if (!items) return;
    for (const auto& item : *items) {
      auto m = detail::open_id_item(r_, item, "role", kRoleKeys, &names_.roles);
      if (!m) continue;
      const std::string& what = m->map.what();
      Role role;
      role.id = RoleId{m->id};
      role.where = r_.where(item.mark);
      role.description = text(m->map, "description");
      if (auto x = m->map.get("requires")) {
        if (auto caps = list(*x, fmt::format("'requires' of {}", what), "a list of capability names")) {
          for (const auto& c : *caps) {
            auto id = ref(c, names_.caps, fmt::format("a capability required by {}", what));
            if (!id) continue;
            if (std::find(role.requires_caps.begin(), role.requires_caps.end(), CapabilityId{*id}) !=
                role.requires_caps.end()) {
              r_.error(c.mark, fmt::format("capability '{}' is required twice by {}", *id, what),
                       "each capability once");
              continue;
            }
            role.requires_caps.push_back(CapabilityId{*id});
          }
        }
      }
      if (auto x = m->map.require(r_, "achieves", "a map 'leaf goal class: value in [0, 1]'")) {
        role.achieves = read_unit_map<GoalClassId>(
            *x, names_.goals, fmt::format("'achieves' of {}", what), [&](const Key& key) {
              const GoalClass* g = org.goals.find_goal(GoalClassId{key.name});
              if (g != nullptr && !g->is_leaf()) {
                r_.error(key.mark, fmt::format("{} achieves '{}', which has children", what, key.name),
                         "a leaf goal class (agents pursue leaves)");
              }
            });
      }
      if (auto x = m->map.get("rcf")) {
        if (auto k = detail::read_choice(r_, *x, fmt::format("'rcf' of {}", what), kRcfKinds)) {
          role.rcf = *rcf_kind_from_string(*k);
        }
      }
      if (auto x = m->map.get("weights")) read_weights(*x, m->map, role);
      org.roles.push_back(std::move(role));
    }
  }

  void read_weights(const Val& v, const MapView& role_map, Role& role) {
    const std::string& what = role_map.what();
    if (role.rcf != RcfKind::kWeightedMean) {
      r_.error(role_map.key("weights")->mark,
               fmt::format("{} has weights but its rcf is '{}'", what, to_string(role.rcf)),
               "'rcf: weighted_mean' with weights, or no weights");
      return;
    }
    auto m = MapView::open(r_, v, fmt::format("'weights' of {}", what));
    if (!m) return;
    std::vector<std::string> required;
    for (const auto& c : role.requires_caps) required.push_back(c.value());
    for (const auto& [key, value] : m->entries()) {
      auto w = detail::read_real(r_, value, fmt::format("the weight of '{}' in {}", key.name, what));
      if (std::find(required.begin(), required.end(), key.name) == required.end()) {
        r_.error(key.mark,
                 fmt::format("{} weights {}, which it does not require", what, detail::quote(key.name)),
                 required.empty() ? std::string("a required capability (it requires none)")
                                  : detail::expected_one_of(required, key.name));
        continue;
      }
      if (!w) continue;
      if (*w < 0.0) {
        r_.error(value.mark, fmt::format("the weight of '{}' in {} is {}", key.name, what, *w),
                 "a weight >= 0");
        continue;
      }
      role.weights.emplace(CapabilityId{key.name}, *w);
    }
    double total = 0.0;
    for (const auto& c : role.requires_caps) {
      auto it = role.weights.find(c);
      total += it == role.weights.end() ? 1.0 : it->second;
    }
    if (!role.requires_caps.empty() && !(total > 0.0)) {
      r_.error(v.mark, fmt::format("every weight of {} is 0", what), "at least one positive weight");
    }
  }

  void read_agent_types(const Val& v, Organization& org) {
    auto items = list(v, "'agent_types'", "a list of {id, possesses} maps");
    if (!items) return;
    for (const auto& item : *items) {
      auto m = detail::open_id_item(r_, item, "agent type", kAgentTypeKeys, &names_.types);
      if (!m) continue;
      AgentType t;
      t.id = AgentTypeId{m->id};
      t.where = r_.where(item.mark);
      t.description = text(m->map, "description");
      if (auto x = m->map.get("possesses")) {
        t.possesses = read_unit_map<CapabilityId>(
            *x, names_.caps, fmt::format("'possesses' of {}", m->map.what()), [](const Key&) {});
      }
      org.agent_types.push_back(std::move(t));
    }
  }

  // objects: {report: EVENT, id_param: P, position_param: Q, gate_m: D}; the event must declare
  // P a string and Q a point.
  void read_objects(const Val& v, Organization& org) {
    auto m = MapView::open(r_, v, "'objects'");
    if (!m) return;
    m->check_keys(r_, kObjectKeys);
    ObjectPolicy p;
    p.where = r_.where(v.mark);
    const EventClass* event = nullptr;
    if (auto x = m->require(r_, "report", "the event class that reports an object")) {
      if (auto id = ref(*x, names_.events, "'report' of 'objects'")) {
        p.report = EventClassId{*id};
        event = org.goals.find_event(p.report);
      }
    }
    auto param = [&](std::string_view key, ParamType type, std::string_view type_name, std::string& out) {
      auto x = m->require(r_, key, fmt::format("a {} parameter of the report event", type_name));
      if (!x) return;
      auto name = detail::read_id(r_, *x, fmt::format("'{}' of 'objects'", key));
      if (!name || event == nullptr) return;
      for (const ParamSpec& spec : event->params) {
        if (spec.name != *name) continue;
        if (spec.type != type) {
          r_.error(x->mark, fmt::format("'{}' of 'objects': parameter '{}' of event '{}' is not a {}", key, *name,
                                        event->id.value(), type_name),
                   fmt::format("a {} parameter", type_name));
          return;
        }
        out = *name;
        return;
      }
      r_.error(x->mark, fmt::format("'{}' of 'objects': event '{}' has no parameter '{}'", key, event->id.value(), *name),
               fmt::format("one of its {} parameters", type_name));
    };
    param("id_param", ParamType::kString, "string", p.id_param);
    param("position_param", ParamType::kPoint, "point", p.position_param);
    if (auto x = m->get("gate_m")) {
      if (auto d = detail::read_real(r_, *x, "gate_m")) {
        if (!(*d > 0.0) || *d > 1e6) {
          r_.error(x->mark, fmt::format("gate_m is {}", *d), "a distance in metres above 0 and at most 1e6");
        } else {
          p.gate_m = *d;
        }
      }
    }
    // sigma_param: the report's optional 1-sigma uncertainty (m). The event need not declare it
    // (the object table takes it off before the goal model); if it does, it must be a real.
    if (auto x = m->get("sigma_param")) {
      if (auto name = detail::read_id(r_, *x, "'sigma_param' of 'objects'")) {
        p.sigma_param = *name;
        if (event != nullptr) {
          for (const ParamSpec& spec : event->params) {
            if (spec.name == *name && spec.type != ParamType::kReal) {
              r_.error(x->mark, fmt::format("'sigma_param' of 'objects': parameter '{}' of event '{}' is not a real",
                                            *name, event->id.value()),
                       "a real parameter, or a name the event does not declare");
            }
          }
        }
      }
    }
    if (!p.report.value().empty() && !p.id_param.empty() && !p.position_param.empty()) org.objects = std::move(p);
  }

  // --- console: the operator console's names (ConsoleSection in loader.hpp) ---------------------

  // A name of `kind` among `names`, for the key `key` ("console.monitor.goal"): "KEY: unknown KIND
  // 'NAME'" with the declared names (and a suggestion) otherwise.
  std::optional<std::string> console_name(const Val& x, std::string_view key, std::string_view kind,
                                          const std::vector<std::string>& names) {
    auto id = detail::read_id(r_, x, key);
    if (!id) return std::nullopt;
    if (std::find(names.begin(), names.end(), *id) != names.end()) return id;
    r_.error(x.mark, fmt::format("{}: unknown {} {}", key, kind, detail::quote(*id)),
             names.empty() ? fmt::format("a declared {} (none is declared)", kind) : detail::expected_one_of(names, *id));
    return std::nullopt;
  }

  static std::vector<std::string> goal_names(const Organization& org) {
    std::vector<std::string> v;
    for (const auto& g : org.goals.goals) v.push_back(g.id.value());
    return v;
  }
  static std::vector<std::string> event_names(const Organization& org) {
    std::vector<std::string> v;
    for (const auto& e : org.goals.events) v.push_back(e.id.value());
    return v;
  }

  std::optional<GoalClassId> console_goal(const MapView& m, std::string_view key, const Organization& org,
                                          bool required) {
    const std::string full = fmt::format("{}.{}", m.what(), key);
    auto x = required ? m.require(r_, key, "a goal class of the organization") : m.get(key);
    if (!x) return std::nullopt;
    auto id = console_name(*x, full, "goal class", goal_names(org));
    if (!id) return std::nullopt;
    return GoalClassId{*id};
  }

  std::optional<EventClassId> console_event(const MapView& m, std::string_view key, const Organization& org) {
    const std::string full = fmt::format("{}.{}", m.what(), key);
    auto x = m.require(r_, key, "an event class of the organization");
    if (!x) return std::nullopt;
    auto id = console_name(*x, full, "event class", event_names(org));
    if (!id) return std::nullopt;
    return EventClassId{*id};
  }

  std::vector<GoalClassId> console_goal_list(const MapView& m, std::string_view key, const Organization& org) {
    std::vector<GoalClassId> out;
    auto x = m.get(key);
    if (!x) return out;
    const std::string full = fmt::format("{}.{}", m.what(), key);
    auto items = list(*x, full, "a list of goal class names");
    for (const auto& item : items.value_or(std::vector<Val>{})) {
      auto id = console_name(item, full, "goal class", goal_names(org));
      if (!id) continue;
      if (std::find(out.begin(), out.end(), GoalClassId{*id}) != out.end()) {
        r_.error(item.mark, fmt::format("{}: goal class '{}' is listed twice", full, *id), "each goal class once");
        continue;
      }
      out.emplace_back(*id);
    }
    return out;
  }

  // A parameter name (at `key` of `m`) that `owner` ("goal class 'X'", "event 'e'") declares with
  // `type` (nullopt: any type).
  std::optional<std::string> console_param(const Val& x, std::string_view full_key, std::string_view owner,
                                           const std::vector<ParamSpec>& specs, std::optional<ParamType> type) {
    auto name = detail::read_id(r_, x, full_key);
    if (!name) return std::nullopt;
    return check_param(x.mark, full_key, *name, owner, specs, type) ? name : std::nullopt;
  }

  bool check_param(const YAML::Mark& at, std::string_view full_key, const std::string& name, std::string_view owner,
                   const std::vector<ParamSpec>& specs, std::optional<ParamType> type) {
    for (const ParamSpec& spec : specs) {
      if (spec.name != name) continue;
      if (type && spec.type != *type) {
        r_.error(at, fmt::format("{}: parameter '{}' of {} is {}", full_key, name, owner, detail::describe_type(spec.type)),
                 fmt::format("a parameter that is {}", detail::describe_type(*type)));
        return false;
      }
      return true;
    }
    std::vector<std::string> names;
    for (const ParamSpec& spec : specs) names.push_back(spec.name);
    r_.error(at, fmt::format("{}: {} has no parameter '{}'", full_key, owner, name),
             names.empty() ? std::string{"a declared parameter (it declares none)"} : detail::expected_one_of(names, name));
    return false;
  }

  // The organization must let `event` be raised while pursuing `goal` (GoalTree::occurred refuses
  // it otherwise).
  void need_trigger(const MapView& m, const Organization& org, const GoalClassId& goal, const EventClassId& event) {
    for (const Trigger& t : org.goals.triggers) {
      if (!t.negative && t.from == goal && t.event == event) return;
    }
    r_.error(m.mark(), fmt::format("{}: no trigger from '{}' on '{}'", m.what(), goal.value(), event.value()),
             fmt::format("a trigger '{{from: {}, on: {}, to: ...}}' in goals.triggers", goal.value(), event.value()));
  }

  void read_console(const Val& v, const Organization& org) {
    auto m = MapView::open(r_, v, "console");
    if (!m) return;
    m->check_keys(r_, kConsoleKeys);
    ConsoleSection c;
    c.where = r_.where(v.mark);
    if (auto x = m->get("agent_type")) {
      std::vector<std::string> types;
      for (const auto& t : org.agent_types) types.push_back(t.id.value());
      if (auto id = console_name(*x, "console.agent_type", "agent type", types)) c.agent_type = AgentTypeId{*id};
    }
    if (auto x = m->get("monitor")) c.monitor = read_console_monitor(*x, org);
    if (auto x = m->get("objects")) c.objects = read_console_objects(*x, org);
    if (auto x = m->get("identify")) c.identify = read_console_identify(*x, org, c.objects);
    if (auto x = m->get("areas")) c.areas = read_console_areas(*x, org);
    if (auto x = m->get("divide")) c.divide = read_console_divide(*x, org);
    if (console_ != nullptr) *console_ = std::move(c);
  }

  std::optional<ConsoleSection::Monitor> read_console_monitor(const Val& v, const Organization& org) {
    auto m = MapView::open(r_, v, "console.monitor");
    if (!m) return std::nullopt;
    m->check_keys(r_, kConsoleMonitorKeys);
    ConsoleSection::Monitor out;
    auto goal = console_goal(*m, "goal", org, true);
    auto event = console_event(*m, "event", org);
    const EventClass* e = event ? org.goals.find_event(*event) : nullptr;
    bool good = goal && e != nullptr;
    if (goal && event) need_trigger(*m, org, *goal, *event);
    const std::string owner = e != nullptr ? fmt::format("event '{}'", e->id.value()) : std::string{};
    if (auto x = m->require(r_, "area_param", "the event's polygon parameter for the operator's area")) {
      if (e != nullptr) {
        if (auto p = console_param(*x, "console.monitor.area_param", owner, e->params, ParamType::kPolygon)) {
          out.area_param = *p;
        } else {
          good = false;
        }
      }
    } else {
      good = false;
    }
    if (auto x = m->get("params"); x && e != nullptr) {
      if (auto p = detail::read_params(r_, *x, e->params, fmt::format("console.monitor.params ({})", owner), false)) {
        out.params = std::move(*p);
        if (out.params.contains(out.area_param)) {
          r_.error(x->mark, fmt::format("console.monitor.params: '{}' is the area_param", out.area_param),
                   "values for the event's other parameters");
          good = false;
        }
      } else {
        good = false;
      }
    }
    if (e != nullptr && !out.area_param.empty()) {
      for (const ParamSpec& spec : e->params) {
        if (spec.name == out.area_param || out.params.contains(spec.name)) continue;
        r_.error(m->mark(), fmt::format("console.monitor: no value for parameter '{}' of {}", spec.name, owner),
                 fmt::format("'params: {{{}: ...}}' (every parameter of the event is needed)", spec.name));
        good = false;
      }
    }
    if (!good) return std::nullopt;
    out.goal = *goal;
    out.event = *event;
    return out;
  }

  std::optional<ConsoleSection::Objects> read_console_objects(const Val& v, const Organization& org) {
    auto m = MapView::open(r_, v, "console.objects");
    if (!m) return std::nullopt;
    m->check_keys(r_, kConsoleObjectKeys);
    ConsoleSection::Objects out;
    if (!m->has("goals")) (void)m->require(r_, "goals", "a list of the goal classes whose parameters name an object");
    out.goals = console_goal_list(*m, "goals", org);
    out.positive = console_goal_list(*m, "positive", org);
    if (const Key* k = m->key("positive")) {
      for (const auto& p : out.positive) {
        if (std::find(out.goals.begin(), out.goals.end(), p) == out.goals.end()) {
          r_.error(k->mark, fmt::format("console.objects.positive: '{}' is not one of console.objects.goals", p.value()),
                   "a goal class listed in goals");
        }
      }
    }
    // The names: given, or the objects: section's.
    auto name = [&](std::string_view key, const std::string& fallback, bool required) -> std::string {
      if (auto x = m->get(key)) return detail::read_id(r_, *x, fmt::format("console.objects.{}", key)).value_or("");
      if (!fallback.empty() || !required) return fallback;
      r_.error(m->mark(), fmt::format("missing key '{}' in console.objects (and no objects: section to take it from)", key),
               "the string parameter that names the object");
      return {};
    };
    out.id_param = name("id_param", org.objects ? org.objects->id_param : std::string{}, true);
    out.position_param = name("position_param", org.objects ? org.objects->position_param : std::string{}, false);
    bool good = !out.id_param.empty();
    for (const auto& g : out.goals) {
      const GoalClass* gc = org.goals.find_goal(g);
      if (gc == nullptr) continue;
      const std::string owner = fmt::format("goal class '{}'", g.value());
      const Key* ik = m->key("id_param");
      const Key* pk = m->key("position_param");
      if (!out.id_param.empty() &&
          !check_param(ik != nullptr ? ik->mark : m->key("goals")->mark, "console.objects.id_param", out.id_param, owner,
                       gc->params, ParamType::kString)) {
        good = false;
      }
      if (!out.position_param.empty() &&
          !check_param(pk != nullptr ? pk->mark : m->key("goals")->mark, "console.objects.position_param",
                       out.position_param, owner, gc->params, ParamType::kPoint)) {
        good = false;
      }
    }
    if (!good) return std::nullopt;
    return out;
  }

  std::optional<ConsoleSection::Identify> read_console_identify(const Val& v, const Organization& org,
                                                                const std::optional<ConsoleSection::Objects>& objects) {
    auto m = MapView::open(r_, v, "console.identify");
    if (!m) return std::nullopt;
    m->check_keys(r_, kConsoleIdentifyKeys);
    auto goal = console_goal(*m, "goal", org, true);
    auto answer = console_event(*m, "answer", org);
    if (!goal || !answer) return std::nullopt;
    bool good = true;
    if (!objects) {
      r_.error(m->mark(), "console.identify without console.objects", "a console.objects section (the requests name objects)");
      good = false;
    } else if (std::find(objects->goals.begin(), objects->goals.end(), *goal) == objects->goals.end()) {
      r_.error(m->key("goal")->mark, fmt::format("console.identify.goal: '{}' is not one of console.objects.goals", goal->value()),
               "a goal class listed in console.objects.goals");
      good = false;
    }
    need_trigger(*m, org, *goal, *answer);
    const GoalClass* gc = org.goals.find_goal(*goal);
    const EventClass* e = org.goals.find_event(*answer);
    if (gc != nullptr && e != nullptr) {
      for (const ParamSpec& spec : e->params) {
        if (!check_param(m->key("answer")->mark, "console.identify.answer",
                         spec.name, fmt::format("goal class '{}' (the event's parameters are copied from it)", goal->value()),
                         gc->params, spec.type)) {
          good = false;
        }
      }
    }
    if (!good) return std::nullopt;
    ConsoleSection::Identify out{*goal, *answer, {}};
    if (e != nullptr) {
      for (const ParamSpec& spec : e->params) out.answer_params.push_back(spec.name);
    }
    return out;
  }

  std::optional<ConsoleSection::Areas> read_console_areas(const Val& v, const Organization& org) {
    auto m = MapView::open(r_, v, "console.areas");
    if (!m) return std::nullopt;
    m->check_keys(r_, kConsoleAreaKeys);
    ConsoleSection::Areas out;
    out.monitored = console_goal_list(*m, "monitored", org);
    out.subareas = console_goal_list(*m, "subareas", org);
    bool good = true;
    if (auto x = m->require(r_, "area_param", "the polygon parameter of those goals")) {
      out.area_param = detail::read_id(r_, *x, "console.areas.area_param").value_or("");
      good = !out.area_param.empty();
      for (const auto* classes : {&out.monitored, &out.subareas}) {
        for (const auto& g : *classes) {
          const GoalClass* gc = org.goals.find_goal(g);
          if (gc != nullptr && !out.area_param.empty() &&
              !check_param(x->mark, "console.areas.area_param", out.area_param,
                           fmt::format("goal class '{}'", g.value()), gc->params, ParamType::kPolygon)) {
            good = false;
          }
        }
      }
    } else {
      good = false;
    }
    if (auto x = m->get("name_param")) {
      out.name_param = detail::read_id(r_, *x, "console.areas.name_param").value_or("");
      good = good && !out.name_param.empty();
      for (const auto& g : out.subareas) {
        const GoalClass* gc = org.goals.find_goal(g);
        if (gc != nullptr && !out.name_param.empty() &&
            !check_param(x->mark, "console.areas.name_param", out.name_param, fmt::format("goal class '{}'", g.value()),
                         gc->params, std::nullopt)) {
          good = false;
        }
      }
    }
    if (!good) return std::nullopt;
    return out;
  }

  std::optional<ConsoleSection::Divide> read_console_divide(const Val& v, const Organization& org) {
    auto m = MapView::open(r_, v, "console.divide");
    if (!m) return std::nullopt;
    m->check_keys(r_, kConsoleDivideKeys);
    ConsoleSection::Divide out;
    auto goal = console_goal(*m, "goal", org, true);
    auto event = console_event(*m, "event", org);
    bool good = goal && event;
    if (goal && event) need_trigger(*m, org, *goal, *event);
    const GoalClass* gc = goal ? org.goals.find_goal(*goal) : nullptr;
    const EventClass* e = event ? org.goals.find_event(*event) : nullptr;
    if (auto x = m->require(r_, "area_param", "the polygon parameter of the goal and of the event")) {
      out.area_param = detail::read_id(r_, *x, "console.divide.area_param").value_or("");
      good = good && !out.area_param.empty();
      if (gc != nullptr && !out.area_param.empty() &&
          !check_param(x->mark, "console.divide.area_param", out.area_param, fmt::format("goal class '{}'", goal->value()),
                       gc->params, ParamType::kPolygon)) {
        good = false;
      }
      if (e != nullptr && !out.area_param.empty() &&
          !check_param(x->mark, "console.divide.area_param", out.area_param, fmt::format("event '{}'", event->value()),
                       e->params, ParamType::kPolygon)) {
        good = false;
      }
    } else {
      good = false;
    }
    if (auto x = m->require(r_, "name_param", "the event's string parameter naming a strip")) {
      if (e != nullptr) {
        auto p = console_param(*x, "console.divide.name_param", fmt::format("event '{}'", event->value()), e->params,
                               ParamType::kString);
        if (p) out.name_param = *p;
        good = good && p.has_value();
      }
    } else {
      good = false;
    }
    if (e != nullptr && !out.area_param.empty() && !out.name_param.empty()) {
      for (const ParamSpec& spec : e->params) {
        if (spec.name == out.area_param || spec.name == out.name_param) continue;
        r_.error(m->mark(), fmt::format("console.divide: event '{}' has parameter '{}', which the console cannot fill",
                                        event->value(), spec.name),
                 "an event with only the area and the strip's name");
        good = false;
      }
    }
    if (auto x = m->require(r_, "capability", "the capability the console announces 0 with --no-divide")) {
      std::vector<std::string> caps;
      for (const auto& cap : org.capabilities) caps.push_back(cap.id.value());
      if (auto id = console_name(*x, "console.divide.capability", "capability", caps)) {
        out.capability = CapabilityId{*id};
      } else {
        good = false;
      }
    } else {
      good = false;
    }
    if (auto x = m->require(r_, "workers", "the role whose players get one strip each")) {
      std::vector<std::string> roles;
      for (const auto& role : org.roles) roles.push_back(role.id.value());
      if (auto id = console_name(*x, "console.divide.workers", "role", roles)) {
        out.workers = RoleId{*id};
        for (const auto& role : org.roles) {
          if (role.id == out.workers) out.worker_capabilities = role.requires_caps;
        }
      } else {
        good = false;
      }
    } else {
      good = false;
    }
    if (!good) return std::nullopt;
    out.goal = *goal;
    out.event = *event;
    return out;
  }

  void read_policies(const Val& v, Organization& org) {
    auto m = MapView::open(r_, v, "'policies'");
    if (!m) return;
    m->check_keys(r_, kPolicyKeys);
    if (auto x = m->get("assignment")) read_assignment(*x, org);
    if (auto x = m->get("reorganization")) read_reorganization(*x, org.policies.reorganization);
    if (auto x = m->get("behavioural")) read_behavioural(*x, org);
  }

  void read_assignment(const Val& v, Organization& org) {
    AssignmentPolicies& a = org.policies.assignment;
    auto m = MapView::open(r_, v, "'assignment' policies");
    if (!m) return;
    m->check_keys(r_, kAssignmentKeys);
    if (auto x = m->get("max_goals_per_agent")) {
      if (auto k = detail::read_int(r_, *x, "max_goals_per_agent")) {
        if (*k < 1 || *k > std::numeric_limits<int>::max()) {
          r_.error(x->mark, fmt::format("max_goals_per_agent is {}", *k),
                   "an integer of at least 1 (leave the key out for no limit)");
        } else {
          a.max_goals_per_agent = static_cast<int>(*k);
        }
      }
    }
    if (auto x = m->get("one_role_per_agent")) {
      a.one_role_per_agent = detail::read_bool(r_, *x, "one_role_per_agent").value_or(false);
    }
    if (auto x = m->get("role_restrictions")) {
      auto items = list(*x, "'role_restrictions'", "a list of {role, only, agents, types} maps");
      for (const auto& item : items.value_or(std::vector<Val>{})) read_restriction(item, a);
    }
    if (auto x = m->get("pins")) {
      auto items = list(*x, "'pins'", "a list of {goal, match, agent} maps");
      for (const auto& item : items.value_or(std::vector<Val>{})) read_pin(item, org);
    }
  }

  void read_restriction(const Val& item, AssignmentPolicies& a) {
    auto m = MapView::open(r_, item, "a role restriction");
    if (!m) return;
    m->check_keys(r_, kRestrictionKeys);
    RoleRestriction rr;
    rr.where = r_.where(item.mark);
    if (auto x = m->require(r_, "role", "the role restricted")) {
      if (auto id = ref(*x, names_.roles, "'role' of a role restriction")) rr.role = RoleId{*id};
    }
    if (auto x = m->get("only"))
      rr.only = detail::read_bool(r_, *x, "'only' of a role restriction").value_or(true);
    if (auto x = m->get("agents")) {
      auto ids = list(*x, "'agents' of a role restriction", "a list of agent names");
      for (const auto& id : ids.value_or(std::vector<Val>{})) {
        if (auto s = detail::read_id(r_, id, "an agent of a role restriction"))
          rr.agents.push_back(AgentId{*s});
      }
    }
    if (auto x = m->get("types")) {
      auto ids = list(*x, "'types' of a role restriction", "a list of agent type names");
      for (const auto& id : ids.value_or(std::vector<Val>{})) {
        if (auto s = ref(id, names_.types, "an agent type of a role restriction"))
          rr.types.push_back(AgentTypeId{*s});
      }
    }
    if (!m->has("agents") && !m->has("types")) {
      r_.error(item.mark, "a role restriction names no agents and no types",
               "'agents: [...]' and/or 'types: [...]'");
    }
    a.role_restrictions.push_back(std::move(rr));
  }

  void read_pin(const Val& item, Organization& org) {
    auto m = MapView::open(r_, item, "a pin");
    if (!m) return;
    m->check_keys(r_, kPinKeys);
    GoalPin pin;
    pin.where = r_.where(item.mark);
    const GoalClass* g = nullptr;
    if (auto x = m->require(r_, "goal", "the leaf goal class pinned")) {
      if (auto id = ref(*x, names_.goals, "'goal' of a pin")) {
        pin.goal_class = GoalClassId{*id};
        g = org.goals.find_goal(pin.goal_class);
        if (g != nullptr && !g->is_leaf()) {
          r_.error(x->mark, fmt::format("pin on goal class '{}', which has children", *id),
                   "a leaf goal class (agents pursue leaves)");
        }
      }
    }
    if (auto x = m->get("match"); x && g != nullptr) {
      if (auto p = detail::read_params(r_, *x, g->params, fmt::format("goal class '{}'", g->id), false)) {
        pin.match = std::move(*p);
      }
    }
    if (auto x = m->require(r_, "agent", "the agent that pursues the pinned goals")) {
      if (auto id = detail::read_id(r_, *x, "'agent' of a pin")) pin.agent = AgentId{*id};
    }
    org.policies.assignment.pins.push_back(std::move(pin));
  }

  void read_reorganization(const Val& v, ReorganizationPolicies& p) {
    auto m = MapView::open(r_, v, "'reorganization' policies");
    if (!m) return;
    m->check_keys(r_, kReorgKeys);
    if (auto x = m->get("least_workload"))
      p.least_workload = detail::read_bool(r_, *x, "least_workload").value_or(true);
    if (auto x = m->get("stability")) p.stability = detail::read_bool(r_, *x, "stability").value_or(true);
    if (auto x = m->get("on_change")) {
      if (auto w = detail::read_choice(r_, *x, "on_change", kReorgModes)) {
        p.on_change = *w == "full" ? ReorgMode::kFull : ReorgMode::kPartial;
      }
    }
    if (auto x = m->get("degrade_threshold"))
      p.degrade_threshold = detail::read_unit(r_, *x, "degrade_threshold").value_or(0.0);
    if (auto x = m->get("balance_tolerance"))
      p.balance_tolerance = detail::read_unit(r_, *x, "balance_tolerance").value_or(p.balance_tolerance);
  }

  void read_behavioural(const Val& v, Organization& org) {
    auto items = list(v, "'behavioural'", "a list of {on, action} maps");
    if (!items) return;
    std::vector<std::string> triggers{kBehaviouralTriggers.begin(), kBehaviouralTriggers.end()};
    for (const auto& e : org.goals.events) triggers.push_back(e.id.value());
    for (const auto& item : *items) {
      auto m = MapView::open(r_, item, "a behavioural policy");
      if (!m) continue;
      m->check_keys(r_, kBehaviouralKeys);
      BehaviouralPolicy b;
      b.where = r_.where(item.mark);
      if (auto x = m->require(
              r_, "on",
              "what the policy reacts to: an event class, unassignable, agent_lost or reorganized")) {
        if (auto on = detail::read_string(r_, *x, "'on' of a behavioural policy")) {
          if (std::find(triggers.begin(), triggers.end(), *on) == triggers.end()) {
            r_.error(x->mark, fmt::format("a behavioural policy on {}", detail::quote(*on)),
                     detail::expected_one_of(triggers, *on));
          } else {
            b.on = *on;
          }
        }
      }
      if (auto x = m->require(r_, "action", "escalate or log")) {
        b.action =
            detail::read_choice(r_, *x, "'action' of a behavioural policy", kBehaviouralActions).value_or("");
      }
      org.policies.behavioural.push_back(std::move(b));
    }
  }

  Reader& r_;
  std::optional<ConsoleSection>* console_ = nullptr;
  Names names_;
};

}  // namespace

Result<OrganizationFile> parse_organization_file(std::string_view yaml_text, const std::string& file_name,
                                                std::vector<Diagnostic>* warnings) {
  try {
    Reader r{file_name};
    auto top = detail::load_document(r, yaml_text, "organization");
    if (!top) return std::unexpected(r.take_error());
    OrganizationFile file;
    Organization& org = file.organization;
    OrganizationReader{r, &file.console}.read(*top, org);
    if (!r.ok()) return std::unexpected(r.take_error());
    org.goals.link();
    for (auto& d : validate(org)) {
      if (d.where.file.empty()) d.where.file = file_name;
      if (d.severity == Diagnostic::Severity::kError) {
        r.error_line(to_string(d));
      } else if (warnings != nullptr) {
        warnings->push_back(std::move(d));
      }
    }
    if (!r.ok()) return std::unexpected(r.take_error());
    return file;
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly ({})", file_name, e.what());
  } catch (...) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly", file_name);
  }
}

Result<Organization> parse_organization(std::string_view yaml_text, const std::string& file_name,
                                        std::vector<Diagnostic>* warnings) {
  auto file = parse_organization_file(yaml_text, file_name, warnings);
  if (!file) return std::unexpected(file.error());
  return std::move(file->organization);
}

Result<OrganizationFile> load_organization_file(const std::string& path, std::vector<Diagnostic>* warnings) {
  auto text = detail::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_organization_file(*text, path, warnings);
}

Result<Organization> load_organization(const std::string& path, std::vector<Diagnostic>* warnings) {
  auto text = detail::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_organization(*text, path, warnings);
}

}  // namespace cadre::reorg::config
