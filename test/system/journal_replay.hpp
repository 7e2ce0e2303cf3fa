// Reading a stopped cadre-reorgd's journal in a system test: the SQLite Raft store
// (SqliteRaftStore) replayed as every replica's state machine does it: the snapshot's FSM bytes
// (ReplicatedState::restore), then each RAFT_COMMAND entry after it (decode_command +
// ReplicatedState::apply; one that does not decode is applied as an empty command, as
// ServiceFsm does). Barrier and configuration entries do not touch the state.
//
//   auto r = replay_journal(dir + "/r1.db", org);
//   ASSERT_TRUE(r) << r.error().message;
//   EXPECT_EQ(r->state.sender("bridge/laptop")->watermark, 21u);
//
// Only for a journal whose process has stopped, and whose entries are all committed (the test
// waited until every replica reported the same applied and commit index): uncommitted entries of
// an old term would be replayed too. Thread-safety: none (one call at a time per file).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>

#include "cadre/reorg/journal/sqlite_raft_store.hpp"
#include "cadre/reorg/raft/libraft.hpp"
#include "cadre/reorg/replicated.hpp"

namespace cadre::system_test {

struct ReplayedJournal {
  reorg::ReplicatedState state;
  std::uint64_t term = 0;            // the stored Raft term
  std::uint64_t snapshot_index = 0;  // 0: no snapshot
  std::uint64_t last_index = 0;      // of the last stored entry (or the snapshot)
  std::size_t commands = 0;          // RAFT_COMMAND entries replayed after the snapshot
};

inline Result<ReplayedJournal> replay_journal(const std::string& path, const reorg::Organization& org) {
  auto store = reorg::raft::SqliteRaftStore::open(path);
  if (!store) return std::unexpected(store.error());
  auto loaded = (*store)->load();
  if (!loaded) return std::unexpected(loaded.error());
  std::optional<reorg::ReplicatedState> state;
  std::uint64_t snap = 0;
  if (loaded->snapshot) {
    auto s = reorg::ReplicatedState::restore(org, loaded->snapshot->data);
    if (!s) return fail(s.error().code, "{}: snapshot at {}: {}", path, loaded->snapshot->index, s.error().message);
    state.emplace(std::move(*s));
    snap = loaded->snapshot->index;
  } else {
    auto s = reorg::ReplicatedState::start(org, {});
    if (!s) return std::unexpected(s.error());
    state.emplace(std::move(*s));
  }
  ReplayedJournal out{std::move(*state), loaded->term, snap, snap, 0};
  for (std::size_t i = 0; i < loaded->entries.size(); ++i) {
    const std::uint64_t index = loaded->start_index + i;
    out.last_index = std::max(out.last_index, index);
    if (index <= snap) continue;
    const auto& e = loaded->entries[i];
    if (e.type != RAFT_COMMAND) continue;
    auto c = reorg::decode_command(e.data);
    auto a = c ? out.state.apply(*c, index) : out.state.apply(reorg::Command{}, index);
    if (!a) return fail(a.error().code, "{}: entry {}: {}", path, index, a.error().message);
    ++out.commands;
  }
  return out;
}

// The PatrolArea goals of a state, by their area_id parameter (a string): each area id with the
// number of instances that carry it (an event applied twice would make two).
inline std::map<std::string, int> patrol_areas(const reorg::ReplicatedState& s) {
  std::map<std::string, int> out;
  for (const auto& [id, g] : s.control().goals().instances()) {
    if (g.cls.value() != "PatrolArea") continue;
    auto it = g.params.find("area_id");
    if (it == g.params.end()) continue;
    if (const auto* str = std::get_if<std::string>(&it->second)) ++out[*str];
  }
  return out;
}

}  // namespace cadre::system_test
