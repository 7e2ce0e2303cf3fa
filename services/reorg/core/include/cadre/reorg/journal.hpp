// Journal: the port through which a replica makes its log durable (invariant 5: state survives
// kill -9 of any process and a restart of every replica). The core owns the interface; the
// SQLite implementation is services/reorg/journal; MemoryJournal is the test fake.
//
//   journal.append(entries);             // durable when it returns (one transaction)
//   journal.save_snapshot(snap, epoch);  // and forget the entries it covers
//   auto r = journal.load();              // snapshot + the entries after it, in order
//
// Thread-safety: one owner at a time.
#pragma once

#include <optional>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "cadre/reorg/replica.hpp"

namespace cadre::reorg {

struct Recovered {
  std::optional<ReplicaLog::Snapshot> snapshot;
  std::vector<LogEntry> entries;  // after the snapshot, in index order
  std::uint64_t epoch = 0;        // the highest epoch this replica has seen
};

class Journal {
 public:
  virtual ~Journal() = default;
  [[nodiscard]] virtual Result<void> append(std::span<const LogEntry> entries) = 0;
  [[nodiscard]] virtual Result<void> save_snapshot(const ReplicaLog::Snapshot& s, std::uint64_t epoch) = 0;
  [[nodiscard]] virtual Result<void> save_epoch(std::uint64_t epoch) = 0;
  [[nodiscard]] virtual Result<Recovered> load() = 0;
};

// Rebuilds a replica from what a journal recovered: the snapshot, then its entries replayed.
[[nodiscard]] Result<ReplicaLog> recover(const Organization& org, Recovered r);

// In memory, with failure injection: `fail_next_append` makes the next append fail with kIo.
class MemoryJournal final : public Journal {
 public:
  Result<void> append(std::span<const LogEntry> entries) override;
  Result<void> save_snapshot(const ReplicaLog::Snapshot& s, std::uint64_t epoch) override;
  Result<void> save_epoch(std::uint64_t epoch) override;
  Result<Recovered> load() override;
  bool fail_next_append = false;

 private:
  std::optional<nlohmann::json> snapshot_;
  std::vector<nlohmann::json> entries_;
  std::uint64_t epoch_ = 0;
};

// The journal's document formats (JSON), shared by every implementation.
[[nodiscard]] nlohmann::json encode(const LogEntry& e);
// encode(e).dump(), without encoding the input again when the entry has its input_json.
[[nodiscard]] std::string encode_text(const LogEntry& e);
[[nodiscard]] Result<LogEntry> decode_log_entry(const nlohmann::json& j);
[[nodiscard]] nlohmann::json encode(const ReplicaLog::Snapshot& s);
[[nodiscard]] Result<ReplicaLog::Snapshot> decode_snapshot(const nlohmann::json& j);

}  // namespace cadre::reorg
