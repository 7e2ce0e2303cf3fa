#include "cadre/reorg/journal.hpp"

#include <fmt/format.h>

#include "cadre/reorg/codec.hpp"

namespace cadre::reorg {

using nlohmann::json;

std::string encode_text(const LogEntry& e) {
  // The same document as encode(e).dump(), with the input's JSON text put in as it is.
  return fmt::format(R"({{"closes_batch":{},"epoch":{},"index":{},"input":{},"seq":{},"source":{}}})", e.closes_batch,
                     e.epoch, e.index, input_json(e), e.envelope.seq, json(e.envelope.source).dump());
}

json encode(const LogEntry& e) {
  return {{"index", e.index}, {"epoch", e.epoch}, {"source", e.envelope.source}, {"seq", e.envelope.seq},
          {"input", encode(e.envelope.input)}, {"closes_batch", e.closes_batch}};
}

Result<LogEntry> decode_log_entry(const json& j) {
  if (!j.is_object()) return fail(ErrorCode::kInvalidInput, "a log entry is an object");
  for (const char* key : {"index", "epoch", "seq"}) {
    if (!j.contains(key) || !j[key].is_number_unsigned()) {
      return fail(ErrorCode::kInvalidInput, "log entry: '{}' must be a non-negative integer", key);
    }
  }
  if (!j.contains("source") || !j["source"].is_string()) return fail(ErrorCode::kInvalidInput, "log entry: no 'source'");
  if (!j.contains("input")) return fail(ErrorCode::kInvalidInput, "log entry: no 'input'");
  auto input = decode_input(j["input"]);
  if (!input) return fail(ErrorCode::kInvalidInput, "log entry: {}", input.error().message);
  bool closes_batch = true;  // journals written before batches: every entry was its own batch
  if (j.contains("closes_batch")) {
    if (!j["closes_batch"].is_boolean()) return fail(ErrorCode::kInvalidInput, "log entry: 'closes_batch' must be a boolean");
    closes_batch = j["closes_batch"].get<bool>();
  }
  return LogEntry{j["index"].get<std::uint64_t>(), j["epoch"].get<std::uint64_t>(),
                  Envelope{j["source"].get<std::string>(), j["seq"].get<std::uint64_t>(), std::move(*input)},
                  closes_batch};
}

json encode(const ReplicaLog::Snapshot& s) {
  json marks = json::object();
  for (const auto& [source, seq] : s.watermarks) marks[source] = seq;
  return {{"state", encode(s.state)}, {"last_index", s.last_index}, {"watermarks", marks}};
}

Result<ReplicaLog::Snapshot> decode_snapshot(const json& j) {
  if (!j.is_object() || !j.contains("state") || !j.contains("last_index") || !j.contains("watermarks")) {
    return fail(ErrorCode::kInvalidInput, "a snapshot has 'state', 'last_index' and 'watermarks'");
  }
  auto state = decode_state(j["state"]);
  if (!state) return fail(ErrorCode::kInvalidInput, "snapshot: {}", state.error().message);
  if (!j["last_index"].is_number_unsigned() || !j["watermarks"].is_object()) {
    return fail(ErrorCode::kInvalidInput, "snapshot: bad 'last_index' or 'watermarks'");
  }
  ReplicaLog::Snapshot s{std::move(*state), j["last_index"].get<std::uint64_t>(), {}};
  for (const auto& [source, seq] : j["watermarks"].items()) {
    if (!seq.is_number_unsigned()) return fail(ErrorCode::kInvalidInput, "snapshot: watermark of '{}'", source);
    s.watermarks.emplace(source, seq.get<std::uint64_t>());
  }
  return s;
}

Result<ReplicaLog> recover(const Organization& org, Recovered r) {
  if (!r.snapshot) return fail(ErrorCode::kNotFound, "the journal holds no snapshot");
  auto log = ReplicaLog::restore(org, std::move(*r.snapshot));
  if (!log) return std::unexpected(log.error());
  for (const auto& e : r.entries) {
    if (e.index <= log->last_index()) continue;  // covered by the snapshot
    auto ok = log->replay(e);
    if (!ok) return fail(ErrorCode::kInvalidInput, "journal entry {}: {}", e.index, ok.error().message);
  }
  // The journal may end inside a batch (the primary stopped before it closed it, or this was a
  // backup that had part of one): what it has is reasoned about now, as a new primary would.
  (void)log->close_batch();
  return log;
}

Result<void> MemoryJournal::append(std::span<const LogEntry> entries) {
  if (fail_next_append) {
    fail_next_append = false;
    return fail(ErrorCode::kIo, "injected journal failure");
  }
  for (const auto& e : entries) entries_.push_back(encode(e));
  return {};
}

Result<void> MemoryJournal::save_snapshot(const ReplicaLog::Snapshot& s, std::uint64_t epoch) {
  snapshot_ = encode(s);
  epoch_ = std::max(epoch_, epoch);
  std::erase_if(entries_, [&](const json& e) { return e["index"].get<std::uint64_t>() <= s.last_index; });
  return {};
}

Result<void> MemoryJournal::save_epoch(std::uint64_t epoch) {
  epoch_ = std::max(epoch_, epoch);
  return {};
}

Result<Recovered> MemoryJournal::load() {
  Recovered r;
  r.epoch = epoch_;
  if (snapshot_) {
    auto s = decode_snapshot(*snapshot_);
    if (!s) return std::unexpected(s.error());
    r.snapshot = std::move(*s);
  }
  for (const auto& j : entries_) {
    auto e = decode_log_entry(j);
    if (!e) return std::unexpected(e.error());
    r.entries.push_back(std::move(*e));
  }
  return r;
}

}  // namespace cadre::reorg
