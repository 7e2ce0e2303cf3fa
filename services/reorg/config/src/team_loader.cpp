// parse_team: a team file (config/README.md) into config::Team, against a loaded organization.
#include <algorithm>
#include <array>
#include <exception>

#include <fmt/format.h>

#include "cadre/reorg/config/loader.hpp"

#include "reader.hpp"

namespace cadre::reorg::config {

namespace detail {

OrgNames::OrgNames(const Organization& org) {
  for (const auto& c : org.capabilities) caps.add(c.id.value());
  for (const auto& e : org.goals.events) events.add(e.id.value());
  for (const auto& g : org.goals.goals) goals.add(g.id.value());
  for (const auto& r : org.roles) roles.add(r.id.value());
  for (const auto& t : org.agent_types) types.add(t.id.value());
}

namespace {
constexpr std::array<std::string_view, 3> kAgentKeys{"id", "types", "possesses"};
}  // namespace

std::optional<Agent> read_agent(Reader& r, const Val& v, const Organization& org, const OrgNames& names,
                                NameTable& agents) {
  auto item = open_id_item(r, v, "agent", kAgentKeys, &agents);
  if (!item) return std::nullopt;
  const std::string& what = item->map.what();
  Agent a;
  a.id = AgentId{item->id};
  a.where = r.where(v.mark);
  if (auto t = item->map.require(r, "types", fmt::format("a list of agent types of {}", org.name))) {
    if (auto list = open_list(r, *t, fmt::format("'types' of {}", what), "a list of agent type names")) {
      if (list->empty()) {
        r.error(t->mark, fmt::format("{} has no types", what), "at least one agent type");
      }
      for (const auto& x : *list) {
        auto id = read_id(r, x, fmt::format("a type of {}", what));
        if (!id || !names.types.check(r, *id, x.mark)) continue;
        if (std::find(a.types.begin(), a.types.end(), AgentTypeId{*id}) != a.types.end()) {
          r.error(x.mark, fmt::format("type '{}' is listed twice for {}", *id, what), "each type once");
          continue;
        }
        a.types.push_back(AgentTypeId{*id});
      }
    }
  }
  a.possesses = org.type_possesses(a.types);
  if (auto p = item->map.get("possesses")) {
    auto m = MapView::open(r, *p, fmt::format("'possesses' of {}", what));
    if (m) {
      for (const auto& [key, value] : m->entries()) {
        auto x = read_unit(r, value, fmt::format("possesses {} of {}", quote(key.name), what));
        if (!is_id(key.name)) {
          r.error(key.mark, fmt::format("the capability name {} in {}", quote(key.name), what),
                  id_expectation());
          continue;
        }
        if (!names.caps.check(r, key.name, key.mark) || !x) continue;
        a.possesses[CapabilityId{key.name}] = *x;
      }
    }
  }
  return a;
}

}  // namespace detail

const Agent* Team::find_agent(const AgentId& id) const {
  auto it = std::find_if(agents.begin(), agents.end(), [&](const Agent& a) { return a.id == id; });
  return it == agents.end() ? nullptr : &*it;
}

namespace {

using detail::MapView;
using detail::Reader;
using detail::Val;

constexpr std::size_t kMaxAgents = 65536;
constexpr std::array<std::string_view, 4> kTeamKeys{"team", "organization", "description", "agents"};

void read_team(Reader& r, const Val& top, const Organization& org, Team& team) {
  auto m = MapView::open(r, top, "the team file");
  if (!m) return;
  m->check_keys(r, kTeamKeys);
  team.where = r.where(top.mark);
  if (auto v = m->require(r, "team", "the team's name"))
    team.name = detail::read_id(r, *v, "the team's name").value_or("");
  if (auto v = m->require(r, "organization", fmt::format("the organization's name, '{}'", org.name))) {
    if (auto name = detail::read_string(r, *v, "the organization of the team")) {
      team.organization = *name;
      if (*name != org.name) {
        r.error(v->mark, fmt::format("the team is for organization {}", detail::quote(*name)),
                fmt::format("'{}' (the organization it is loaded with)", org.name));
        return;  // every name below would be reported as unknown
      }
    }
  }
  if (auto v = m->get("description"))
    team.description = detail::read_string(r, *v, "the description").value_or("");
  auto v = m->require(r, "agents", "a list of {id, types, possesses} maps");
  if (!v) return;
  auto items = detail::open_list(r, *v, "'agents'", "a list of {id, types, possesses} maps");
  if (!items) return;
  if (items->size() > kMaxAgents) {
    r.too_large(v->mark, fmt::format("'agents' has {} entries", items->size()),
                fmt::format("at most {}", kMaxAgents));
    return;
  }
  if (items->empty()) r.error(v->mark, "the team has no agents", "at least one agent");
  const detail::OrgNames names{org};
  detail::NameTable agents{"agent"};
  for (const auto& item : *items) {
    if (auto a = detail::read_agent(r, item, org, names, agents)) team.agents.push_back(std::move(*a));
    if (r.is_too_large()) return;
  }
}

// Policies written in the organization file that name agents this team does not have.
void warn_policy_agents(const Organization& org, const Team& team, const std::string& file,
                        std::vector<Diagnostic>& warnings) {
  auto missing = [&](const AgentId& id) { return team.find_agent(id) == nullptr; };
  for (const auto& pin : org.policies.assignment.pins) {
    if (!missing(pin.agent)) continue;
    warnings.push_back(
        {Diagnostic::Severity::kWarning, pin.where,
         fmt::format("the pin of '{}' names agent '{}', which team '{}' ({}) does not have: those "
                     "goals stay unassigned",
                     pin.goal_class, pin.agent, team.name, file)});
  }
  for (const auto& rr : org.policies.assignment.role_restrictions) {
    for (const auto& id : rr.agents) {
      if (!missing(id)) continue;
      warnings.push_back(
          {Diagnostic::Severity::kWarning, rr.where,
           fmt::format("the restriction of role '{}' names agent '{}', which team '{}' ({}) does "
                       "not have",
                       rr.role, id, team.name, file)});
    }
  }
}

}  // namespace

Result<Team> parse_team(std::string_view yaml_text, const std::string& file_name, const Organization& org,
                        std::vector<Diagnostic>* warnings) {
  try {
    Reader r{file_name};
    auto top = detail::load_document(r, yaml_text, "team");
    if (!top) return std::unexpected(r.take_error());
    Team team;
    read_team(r, *top, org, team);
    if (!r.ok()) return std::unexpected(r.take_error());
    if (warnings != nullptr) warn_policy_agents(org, team, file_name, *warnings);
    return team;
  } catch (const std::exception& e) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly ({})", file_name, e.what());
  } catch (...) {
    return fail(ErrorCode::kInternal, "{}: error: the loader failed unexpectedly", file_name);
  }
}

Result<Team> load_team(const std::string& path, const Organization& org, std::vector<Diagnostic>* warnings) {
  auto text = detail::read_text_file(path);
  if (!text) return std::unexpected(text.error());
  return parse_team(*text, path, org, warnings);
}

}  // namespace cadre::reorg::config
