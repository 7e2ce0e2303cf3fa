// The strong identifier types of the runtime models.
#pragma once

#include <compare>
#include <cstdint>

#include <fmt/format.h>

#include "cadre/common/strong_id.hpp"

namespace cadre::reorg {

using GoalClassId = StrongId<struct GoalClassTag>;
using EventClassId = StrongId<struct EventClassTag>;
using RoleId = StrongId<struct RoleTag>;
using CapabilityId = StrongId<struct CapabilityTag>;
using AgentTypeId = StrongId<struct AgentTypeTag>;
using AgentId = StrongId<struct AgentTag>;

// A goal instance id is issued by the goal tree in creation order: 1, 2, 3, ...
// Replicas that apply the same events in the same order issue the same ids.
struct GoalId {
  std::uint64_t value = 0;
  auto operator<=>(const GoalId&) const = default;
};

// Where a model element was written, for diagnostics ("ied.yaml:12:5").
struct SourceLocation {
  std::string file;
  int line = 0;    // 1-based; 0 when unknown (built in code)
  int column = 0;  // 1-based
};

}  // namespace cadre::reorg

template <>
struct fmt::formatter<cadre::reorg::GoalId> : fmt::formatter<std::uint64_t> {
  auto format(cadre::reorg::GoalId id, fmt::format_context& ctx) const {
    return fmt::formatter<std::uint64_t>::format(id.value, ctx);
  }
};
