// The safety checker both simulations use (raft_sim.hpp over cadre's io, raft_fixture_sim.hpp
// over libraft's fixture io), one replica at a time: every acknowledged input applied exactly
// once (each "go" n names one goal instance), no input applied more than once, and equal
// digests at equal applied index.
//
//   std::optional<std::pair<std::uint64_t, StateDigests>> first;
//   for (each live replica) check_replica(name, state, clients, first, problems);
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "cadre/reorg/replicated.hpp"

namespace cadre::reorg::sim {

// Clients: a range of clients with `source` and `acked` (the n of their acknowledged inputs).
template <typename Clients>
void check_replica(const std::string& name, const ReplicatedState& state, const Clients& clients,
                   std::optional<std::pair<std::uint64_t, StateDigests>>& first, std::vector<std::string>& problems) {
  std::map<std::int64_t, int> count;
  for (const auto& [id, g] : state.control().goals().instances()) {
    if (g.cls.value() != "Go") continue;
    auto it = g.params.find("n");
    if (it != g.params.end()) ++count[std::get<std::int64_t>(it->second)];
  }
  for (const auto& [n, k] : count) {
    if (k > 1) problems.push_back(fmt::format("{}: input n={} applied {} times", name, n, k));
  }
  for (const auto& c : clients) {
    for (std::int64_t n : c.acked) {
      if (!count.contains(n)) problems.push_back(fmt::format("{}: acknowledged input n={} of {} is lost", name, n, c.source));
    }
  }
  const auto d = digests(state);
  const std::uint64_t idx = state.applied_index();
  if (first && first->first == idx && first->second != d) {
    problems.push_back(fmt::format("{}: digests differ from another replica at index {}", name, idx));
  }
  if (!first) first = std::pair{idx, d};
}

}  // namespace cadre::reorg::sim
