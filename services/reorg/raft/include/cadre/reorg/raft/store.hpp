// RaftStore: the durable part of one Raft server (term, vote, log entries, snapshot), as the
// raft_io of this folder needs it (io.hpp). Every call is synchronous: when it returns without
// error the data is durable (SqliteRaftStore: one transaction, synchronous=FULL), so the io
// can fire libraft's callback afterwards. MemoryRaftStore is the same contract in memory (for
// the deterministic simulations), with fault injection.
//
//   auto s = SqliteRaftStore::open("/var/lib/cadre/r1.db");
//   s->bootstrap(bytes);   // once, on a new store: entry 1 (term 1) = a RAFT_CHANGE entry whose
//                          // payload is raft_configuration_encode()'s bytes (libraft decodes it)
//   s->append(first_index, entries);                 // consecutive, after the last one
//   LoadedState st = *s->load();                     // what raft_io.load returns
//
// Indexes: entries are numbered 1, 2, ...; after a snapshot at index S with trailing T, the
// store keeps entries from max(1, S - T + 1) on; `start_index` is the index of entries[0]
// (S + 1 when the snapshot replaced them all, 1 for a new store).
// Thread-safety: one owner.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"

namespace cadre::reorg::raft {

struct StoredEntry {
  std::uint64_t term = 0;
  std::uint8_t type = 0;  // RAFT_COMMAND, RAFT_BARRIER, RAFT_CHANGE
  std::string data;       // the entry's payload bytes
  bool operator==(const StoredEntry&) const = default;
};

struct StoredSnapshot {
  std::uint64_t index = 0;  // of the last entry it includes
  std::uint64_t term = 0;   // of that entry
  std::string configuration;  // encode_configuration() bytes (codec.hpp)
  std::uint64_t configuration_index = 0;
  std::string data;           // the FSM's snapshot bytes
  bool operator==(const StoredSnapshot&) const = default;
};

struct LoadedState {
  std::uint64_t term = 0;
  std::uint64_t voted_for = 0;  // 0: none in this term
  std::optional<StoredSnapshot> snapshot;
  std::uint64_t start_index = 1;  // index of entries[0]
  std::vector<StoredEntry> entries;
};

class RaftStore {
 public:
  virtual ~RaftStore() = default;
  [[nodiscard]] virtual Result<LoadedState> load() = 0;
  // A new store only (no term, no entries, no snapshot): entry 1 = a RAFT_CHANGE entry of term 1
  // carrying `configuration` (libraft's raft_configuration_encode bytes), and term 1;
  // kConflict if the store is not new.
  [[nodiscard]] virtual Result<void> bootstrap(const std::string& configuration) = 0;
  // Forces the configuration (raft_recover): appends a RAFT_CHANGE entry with it, term = last term.
  [[nodiscard]] virtual Result<void> recover(const std::string& configuration) = 0;
  // Sets the term and clears the vote (one transaction).
  [[nodiscard]] virtual Result<void> set_term(std::uint64_t term) = 0;
  [[nodiscard]] virtual Result<void> set_vote(std::uint64_t server_id) = 0;
  // Appends entries at first_index, which must be (last index + 1), or any index after the
  // snapshot when the log is empty; kConflict otherwise (nothing written).
  [[nodiscard]] virtual Result<void> append(std::uint64_t first_index, std::span<const StoredEntry> entries) = 0;
  // Deletes the entries at index and after (index >= 1; nothing happens past the last one).
  [[nodiscard]] virtual Result<void> truncate(std::uint64_t index) = 0;
  // Stores `s` as the one snapshot (replacing the old one) and, in the same transaction:
  // trailing == 0 (a snapshot installed from the leader): deletes every entry;
  // trailing > 0 (taken locally): deletes the entries at or before s.index - trailing.
  [[nodiscard]] virtual Result<void> put_snapshot(const StoredSnapshot& s, std::uint64_t trailing) = 0;
  [[nodiscard]] virtual Result<std::optional<StoredSnapshot>> get_snapshot() = 0;
  // Sizes, for status and tests.
  [[nodiscard]] virtual std::uint64_t entry_count() = 0;
};

// In memory, same contract. `fail_next` makes the next mutating call fail with kIo and change
// nothing (a full disk); `copy()` gives an independent store with the same contents (a replica
// restarted on an old journal).
class MemoryRaftStore final : public RaftStore {
 public:
  Result<LoadedState> load() override;
  Result<void> bootstrap(const std::string& configuration) override;
  Result<void> recover(const std::string& configuration) override;
  Result<void> set_term(std::uint64_t term) override;
  Result<void> set_vote(std::uint64_t server_id) override;
  Result<void> append(std::uint64_t first_index, std::span<const StoredEntry> entries) override;
  Result<void> truncate(std::uint64_t index) override;
  Result<void> put_snapshot(const StoredSnapshot& s, std::uint64_t trailing) override;
  Result<std::optional<StoredSnapshot>> get_snapshot() override;
  std::uint64_t entry_count() override { return entries_.size(); }
  [[nodiscard]] std::unique_ptr<MemoryRaftStore> copy() const { return std::make_unique<MemoryRaftStore>(*this); }
  bool fail_next = false;

 private:
  std::uint64_t term_ = 0;
  std::uint64_t vote_ = 0;
  std::optional<StoredSnapshot> snapshot_;
  std::uint64_t start_index_ = 1;
  std::vector<StoredEntry> entries_;
};

}  // namespace cadre::reorg::raft
