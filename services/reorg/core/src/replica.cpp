#include "cadre/reorg/replica.hpp"

#include <algorithm>
#include <tuple>

#include "cadre/reorg/codec.hpp"

namespace cadre::reorg {

namespace {
constexpr std::size_t kTailEntries = 4096;
constexpr std::size_t kRejectionsKept = 4096;
}  // namespace

std::string_view to_string(Intake i) {
  switch (i) {
    case Intake::kApplied: return "applied";
    case Intake::kRejected: return "rejected";
    case Intake::kDuplicate: return "duplicate";
    case Intake::kBuffered: return "buffered";
    case Intake::kRefused: return "refused";
  }
  return "?";
}

std::string input_json(const LogEntry& e) {
  return e.input_json.empty() ? encode(e.envelope.input).dump() : e.input_json;
}

ReplicaLog::ReplicaLog(ControlComponent control) : control_(std::move(control)) {}

std::uint64_t ReplicaLog::watermark(const std::string& source) const {
  auto it = watermarks_.find(source);
  return it == watermarks_.end() ? 0 : it->second;
}

std::optional<std::string> ReplicaLog::rejection(const std::string& source, std::uint64_t seq) const {
  auto it = rejections_.find({source, seq});
  if (it == rejections_.end()) return std::nullopt;
  return it->second;
}

StepReport ReplicaLog::apply_entry(const LogEntry& e, std::string* reason) {
  last_index_ = e.index;
  watermarks_[e.envelope.source] = e.envelope.seq;
  tail_.push_back(e);
  if (tail_.size() > kTailEntries) tail_.pop_front();
  // A batch ends before an entry of another epoch (a predecessor's open batch, in a journal).
  if (control_.has_deferred() && e.epoch != batch_epoch_) (void)control_.flush();
  batch_epoch_ = e.epoch;
  auto r = control_.defer(e.envelope.input);
  if (!r) {
    *reason = r.error().message;
    rejections_[{e.envelope.source, e.envelope.seq}] = *reason;
    if (rejections_.size() > kRejectionsKept) rejections_.erase(rejections_.begin());
  }
  return e.closes_batch ? control_.flush() : StepReport{};
}

StepReport ReplicaLog::close_batch() {
  in_batch_ = false;
  if (!control_.has_deferred()) return {};
  if (!tail_.empty()) tail_.back().closes_batch = true;
  return control_.flush();
}

IntakeResult ReplicaLog::submit(const Envelope& e, std::uint64_t epoch) {
  IntakeResult out;
  if (e.source.empty() || e.source.size() > kMaxSourceLength) {
    out.what = Intake::kRefused;
    out.reason = fmt::format("a sender id must have 1 to {} characters", kMaxSourceLength);
    return out;
  }
  if (e.seq == 0) {
    out.what = Intake::kRefused;
    out.reason = "sequence numbers start at 1";
    return out;
  }
  const std::uint64_t mark = watermark(e.source);
  if (e.seq <= mark) {
    out.what = Intake::kDuplicate;
    return out;
  }
  if (e.seq > mark + 1) {
    auto& pending = buffered_[e.source];
    if (pending.size() >= kMaxBufferedPerSource && !pending.contains(e.seq)) {
      out.what = Intake::kRefused;
      out.reason = fmt::format("{} inputs already wait for number {} from '{}'", pending.size(), mark + 1, e.source);
      return out;
    }
    pending.emplace(e.seq, e);
    out.what = Intake::kBuffered;
    return out;
  }
  // In order: apply it and whatever was waiting behind it.
  Envelope next = e;
  bool first = true;
  while (true) {
    LogEntry entry{last_index_ + 1, epoch, next, !in_batch_, encode(next.input).dump()};
    std::string reason;
    StepReport report = apply_entry(entry, &reason);
    if (first) {
      out.what = reason.empty() ? Intake::kApplied : Intake::kRejected;
      out.reason = reason;
      first = false;
    }
    out.logged.push_back(std::move(entry));
    out.reports.push_back(std::move(report));
    auto pending = buffered_.find(e.source);
    if (pending == buffered_.end()) break;
    auto it = pending->second.find(watermark(e.source) + 1);
    if (it == pending->second.end()) break;
    next = std::move(it->second);
    pending->second.erase(it);
    if (pending->second.empty()) buffered_.erase(pending);
  }
  return out;
}

Result<StepReport> ReplicaLog::replay(const LogEntry& e) {
  if (e.index != last_index_ + 1) {
    return fail(ErrorCode::kConflict, "log entry {} does not follow {}", e.index, last_index_);
  }
  if (e.envelope.seq != watermark(e.envelope.source) + 1) {
    return fail(ErrorCode::kConflict, "log entry {} carries input {} of '{}', expected {}", e.index, e.envelope.seq,
                e.envelope.source, watermark(e.envelope.source) + 1);
  }
  std::string reason;
  StepReport report = apply_entry(e, &reason);
  // Drop a buffered copy the backup may hold from before it was a backup.
  if (auto it = buffered_.find(e.envelope.source); it != buffered_.end()) {
    std::erase_if(it->second, [&](const auto& kv) { return kv.first <= e.envelope.seq; });
  }
  return report;
}

bool ReplicaLog::holds_entries_after(std::uint64_t index) const {
  return index >= last_index_ || (!tail_.empty() && tail_.front().index <= index + 1);
}

std::vector<LogEntry> ReplicaLog::entries_after(std::uint64_t index) const {
  std::vector<LogEntry> out;
  if (index >= last_index_) return out;
  if (tail_.empty() || tail_.front().index > index + 1) return out;  // too old: needs a snapshot
  for (const auto& e : tail_) {
    if (e.index > index) out.push_back(e);
  }
  return out;
}

ReplicaLog::Snapshot ReplicaLog::snapshot() const { return {control_.state(), last_index_, watermarks_}; }

Result<ReplicaLog> ReplicaLog::restore(const Organization& org, Snapshot s) {
  auto cc = ControlComponent::restore(org, std::move(s.state));
  if (!cc) return std::unexpected(cc.error());
  ReplicaLog log{std::move(*cc)};
  log.last_index_ = s.last_index;
  log.watermarks_ = std::move(s.watermarks);
  return log;
}

// --- election -------------------------------------------------------------------------------

std::uint64_t next_epoch(std::uint64_t highest_seen, std::int32_t strength) {
  const auto slot = static_cast<std::uint64_t>(std::clamp<std::int64_t>(strength, 0, static_cast<std::int64_t>(kEpochSlots) - 1));
  return (highest_seen / kEpochSlots + 1) * kEpochSlots + slot;
}

ElectionDecision decide(const ReplicaView& self, const std::vector<ReplicaView>& peers, bool grace_elapsed) {
  auto rank = [](const ReplicaView& v) { return std::tie(v.epoch, v.strength, v.id); };
  std::uint64_t max_epoch = self.epoch;
  const ReplicaView* other_primary = nullptr;
  for (const auto& p : peers) {
    max_epoch = std::max(max_epoch, p.epoch);
    if (p.alive && p.primary && p.id != self.id && (other_primary == nullptr || rank(p) > rank(*other_primary))) {
      other_primary = &p;
    }
  }
  ElectionDecision d;
  if (self.primary) {
    if (other_primary != nullptr && rank(*other_primary) > rank(self)) {
      d.what = ElectionDecision::What::kStepDown;
      d.epoch = other_primary->epoch;
      d.leader = other_primary->id;
    } else {
      d.leader = self.id;
      d.epoch = self.epoch;
    }
    return d;
  }
  if (other_primary != nullptr) {
    d.leader = other_primary->id;
    d.epoch = other_primary->epoch;
    return d;
  }
  if (!grace_elapsed) return d;
  // A replica whose log may have diverged (it waits for a snapshot) is the last resort.
  auto candidate = [](const ReplicaView& v) {
    return std::make_tuple(!v.needs_snapshot, v.last_index, v.strength, std::cref(v.id));
  };
  const ReplicaView* best = &self;
  for (const auto& p : peers) {
    if (p.alive && !p.primary && p.id != self.id && candidate(p) > candidate(*best)) best = &p;
  }
  if (best == &self) {
    d.what = ElectionDecision::What::kBecomePrimary;
    d.epoch = next_epoch(max_epoch, self.strength);
    d.leader = self.id;
  } else {
    d.leader = best->id;
  }
  return d;
}

}  // namespace cadre::reorg
