#include <raft.h>

#include <algorithm>
#include <limits>

#include "cadre/reorg/raft/store.hpp"

namespace cadre::reorg::raft {

namespace {
// fail_next: the next mutating call fails as a full disk would, before it changes anything.
Result<void> take_injected_failure(bool& fail_next, std::string_view call) {
  if (!fail_next) return {};
  fail_next = false;
  return fail(ErrorCode::kIo, "memory raft store: {}: injected failure (the disk is full)", call);
}
}  // namespace

// Invariant: start_index_ is the index of entries_[0]; with no entries it is the index the next
// append must use (the snapshot's index + 1, or 1 without a snapshot), so load() returns the
// same start_index as SqliteRaftStore, which derives it.
Result<LoadedState> MemoryRaftStore::load() {
  return LoadedState{term_, vote_, snapshot_, start_index_, entries_};
}

Result<void> MemoryRaftStore::bootstrap(const std::string& configuration) {
  if (auto ok = take_injected_failure(fail_next, "bootstrap"); !ok) return ok;
  if (term_ != 0 || vote_ != 0 || !entries_.empty() || snapshot_) {
    return fail(ErrorCode::kConflict, "memory raft store: bootstrap: the store is not new (term {}, {} entries{})", term_,
                entries_.size(), snapshot_ ? ", a snapshot" : "");
  }
  term_ = 1;
  vote_ = 0;
  start_index_ = 1;
  entries_.push_back(StoredEntry{1, RAFT_CHANGE, configuration});
  return {};
}

Result<void> MemoryRaftStore::recover(const std::string& configuration) {
  if (auto ok = take_injected_failure(fail_next, "recover"); !ok) return ok;
  std::uint64_t last_term = 0;
  if (!entries_.empty()) {
    last_term = entries_.back().term;
  } else if (snapshot_) {
    last_term = snapshot_->term;
  } else {
    return fail(ErrorCode::kConflict, "memory raft store: recover: the store has no entry and no snapshot (bootstrap it)");
  }
  entries_.push_back(StoredEntry{last_term, RAFT_CHANGE, configuration});
  return {};
}

Result<void> MemoryRaftStore::set_term(std::uint64_t term) {
  if (auto ok = take_injected_failure(fail_next, "set_term"); !ok) return ok;
  term_ = term;
  vote_ = 0;
  return {};
}

Result<void> MemoryRaftStore::set_vote(std::uint64_t server_id) {
  if (auto ok = take_injected_failure(fail_next, "set_vote"); !ok) return ok;
  vote_ = server_id;
  return {};
}

Result<void> MemoryRaftStore::append(std::uint64_t first_index, std::span<const StoredEntry> entries) {
  if (auto ok = take_injected_failure(fail_next, "append"); !ok) return ok;
  const std::uint64_t next = start_index_ + entries_.size();
  if (first_index != next) {
    return fail(ErrorCode::kConflict, "memory raft store: append at index {}: the next index is {}", first_index, next);
  }
  entries_.insert(entries_.end(), entries.begin(), entries.end());
  return {};
}

Result<void> MemoryRaftStore::truncate(std::uint64_t index) {
  if (auto ok = take_injected_failure(fail_next, "truncate"); !ok) return ok;
  if (index == 0) return fail(ErrorCode::kInvalidInput, "memory raft store: truncate at index 0 (entries start at 1)");
  if (index <= start_index_) {
    entries_.clear();
    start_index_ = snapshot_ ? snapshot_->index + 1 : 1;
  } else if (index - start_index_ < entries_.size()) {
    entries_.resize(index - start_index_);
  }
  return {};
}

Result<void> MemoryRaftStore::put_snapshot(const StoredSnapshot& s, std::uint64_t trailing) {
  if (auto ok = take_injected_failure(fail_next, "put_snapshot"); !ok) return ok;
  snapshot_ = s;
  // Entries at or before `keep_after` go (all of them when trailing == 0).
  const std::uint64_t keep_after = trailing == 0 ? std::numeric_limits<std::uint64_t>::max() : (s.index > trailing ? s.index - trailing : 0);
  if (keep_after >= start_index_) {
    const std::uint64_t drop = std::min<std::uint64_t>(keep_after - start_index_ + 1, entries_.size());
    entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(drop));
    start_index_ += drop;
  }
  if (entries_.empty()) start_index_ = s.index + 1;
  return {};
}

Result<std::optional<StoredSnapshot>> MemoryRaftStore::get_snapshot() { return snapshot_; }

}  // namespace cadre::reorg::raft
