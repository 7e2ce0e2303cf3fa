#include "cadre/reorg/organization.hpp"

#include <algorithm>
#include <cmath>

namespace cadre::reorg {

std::string_view to_string(RcfKind k) {
  switch (k) {
    case RcfKind::kMean: return "mean";
    case RcfKind::kMinimum: return "minimum";
    case RcfKind::kGeometricMean: return "geometric_mean";
    case RcfKind::kWeightedMean: return "weighted_mean";
  }
  return "?";
}

std::optional<RcfKind> rcf_kind_from_string(std::string_view s) {
  for (auto k : {RcfKind::kMean, RcfKind::kMinimum, RcfKind::kGeometricMean, RcfKind::kWeightedMean}) {
    if (to_string(k) == s) return k;
  }
  return std::nullopt;
}

std::string_view to_string(ReorgMode m) { return m == ReorgMode::kPartial ? "partial" : "full"; }

namespace {
template <typename T, typename Id>
const T* find_by_id(const std::vector<T>& items, const Id& id) {
  auto it = std::find_if(items.begin(), items.end(), [&](const T& t) { return t.id == id; });
  return it == items.end() ? nullptr : &*it;
}

double lookup(const std::map<CapabilityId, double>& m, const CapabilityId& c) {
  auto it = m.find(c);
  return it == m.end() ? 0.0 : std::clamp(it->second, 0.0, 1.0);
}
}  // namespace

const Role* Organization::find_role(const RoleId& id) const { return find_by_id(roles, id); }
const AgentType* Organization::find_type(const AgentTypeId& id) const { return find_by_id(agent_types, id); }
const Capability* Organization::find_capability(const CapabilityId& id) const {
  return find_by_id(capabilities, id);
}

std::map<CapabilityId, double> Organization::type_possesses(const std::vector<AgentTypeId>& types) const {
  std::map<CapabilityId, double> out;
  for (const auto& t : types) {
    const AgentType* type = find_type(t);
    if (type == nullptr) continue;
    for (const auto& [cap, v] : type->possesses) out[cap] = std::max(out[cap], v);
  }
  return out;
}

double Organization::achieves(const RoleId& role, const GoalClassId& goal) const {
  const Role* r = find_role(role);
  if (r == nullptr) return 0.0;
  auto it = r->achieves.find(goal);
  return it == r->achieves.end() ? 0.0 : std::clamp(it->second, 0.0, 1.0);
}

double Organization::rcf(const Agent& agent, const Role& role) const {
  if (role.requires_caps.empty()) return 1.0;
  double sum = 0.0;
  double min = 1.0;
  double log_sum = 0.0;
  double weighted = 0.0;
  double weight_total = 0.0;
  for (const auto& cap : role.requires_caps) {
    const double v = lookup(agent.possesses, cap);
    if (v <= 0.0) return 0.0;  // every kind: a missing required capability means "cannot play"
    sum += v;
    min = std::min(min, v);
    if (role.rcf == RcfKind::kGeometricMean) log_sum += std::log(v);  // only that kind needs it
    auto w = role.weights.find(cap);
    const double weight = w == role.weights.end() ? 1.0 : w->second;
    weighted += weight * v;
    weight_total += weight;
  }
  const auto n = static_cast<double>(role.requires_caps.size());
  switch (role.rcf) {
    case RcfKind::kMean: return sum / n;
    case RcfKind::kMinimum: return min;
    case RcfKind::kGeometricMean: return std::exp(log_sum / n);
    case RcfKind::kWeightedMean: return weight_total > 0.0 ? weighted / weight_total : 0.0;
  }
  return 0.0;
}

bool Organization::may_play(const Agent& agent, const RoleId& role) const {
  for (const auto& rule : policies.assignment.role_restrictions) {
    if (rule.role != role) continue;
    const bool named = std::find(rule.agents.begin(), rule.agents.end(), agent.id) != rule.agents.end() ||
                       std::any_of(agent.types.begin(), agent.types.end(), [&](const AgentTypeId& t) {
                         return std::find(rule.types.begin(), rule.types.end(), t) != rule.types.end();
                       });
    if (rule.only && !named) return false;
    if (!rule.only && named) return false;
  }
  return true;
}

Score Organization::potential(const Agent& agent, const Role& role, const GoalClassId& goal) const {
  if (!may_play(agent, role.id)) return 0;
  auto it = role.achieves.find(goal);
  if (it == role.achieves.end()) return 0;
  return to_score(std::clamp(it->second, 0.0, 1.0) * rcf(agent, role));
}

std::vector<const Role*> Organization::roles_for(const GoalClassId& goal) const {
  std::vector<const Role*> out;
  for (const auto& r : roles) {
    auto it = r.achieves.find(goal);
    if (it != r.achieves.end() && it->second > 0.0) out.push_back(&r);
  }
  std::sort(out.begin(), out.end(), [](const Role* a, const Role* b) { return a->id < b->id; });
  return out;
}

}  // namespace cadre::reorg
