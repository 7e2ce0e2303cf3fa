#include "cadre/reorg/intake.hpp"

#include <algorithm>
#include <iterator>

#include <fmt/format.h>

namespace cadre::reorg {

std::uint64_t Intake::base(const ReplicatedState& state, const std::string& source, std::uint64_t incarnation) {
  auto rec = state.sender(source);
  if (!rec || rec->incarnation != incarnation) return 0;
  return rec->watermark;
}

Intake::OfferResult Intake::offer(Envelope e, const ReplicatedState& state, std::int64_t now_ms) {
  OfferResult out;
  const auto rec = state.sender(e.source);
  if (rec && rec->incarnation == e.incarnation && e.seq <= rec->watermark) {
    out.what = Offer::kDuplicate;
    out.ack = Ack{e.source, e.incarnation, rec->watermark, 0, 0, {}, 0};
    return out;
  }
  auto it = by_sender_.find(e.source);
  if (it == by_sender_.end()) {
    if (by_sender_.size() >= limits_.senders) {
      out.what = Offer::kDropped;
      out.reason = fmt::format("{} senders already wait", by_sender_.size());
      return out;
    }
    it = by_sender_.emplace(e.source, Sender{e.incarnation, {}, 0, -1, 1}).first;
  }
  Sender& s = it->second;
  if (e.incarnation != s.incarnation) {
    if (e.incarnation < s.incarnation) {
      // An older incarnation than one already waiting: the state refuses it once it is its turn;
      // here it is simply not kept (the newer incarnation's inputs are).
      out.what = Offer::kDropped;
      out.reason = fmt::format("incarnation {} is older than {}", e.incarnation, s.incarnation);
      return out;
    }
    total_ -= s.waiting.size();
    s = Sender{e.incarnation, {}, 0, -1, 1};
  }
  if (e.seq <= s.proposed || s.waiting.contains(e.seq)) {
    out.what = Offer::kQueued;  // already proposed or waiting: nothing to add
    return out;
  }
  if (s.waiting.size() >= limits_.per_sender || total_ >= limits_.total) {
    // Full: a lower number is the one the sender needs next, so it takes the place of the
    // highest waiting (which the sender resends); otherwise a sender whose window is wider than
    // the limit would wait for ever behind inputs that can never be proposed.
    if (s.waiting.empty() || e.seq >= s.waiting.rbegin()->first) {
      out.what = Offer::kDropped;
      out.reason = fmt::format("{} inputs from '{}' already wait", s.waiting.size(), e.source);
      return out;
    }
    s.waiting.erase(std::prev(s.waiting.end()));
    --total_;
  }
  const std::uint64_t seq = e.seq;
  s.waiting.emplace(seq, std::move(e));
  ++total_;
  const std::uint64_t next = std::max(base(state, it->first, s.incarnation), s.proposed) + 1;
  s.expected = next;
  if (s.waiting.begin()->first != next && s.gap_since_ms < 0) s.gap_since_ms = now_ms;
  return out;
}

std::vector<Envelope> Intake::take(std::size_t max, const ReplicatedState& state) {
  std::vector<Envelope> out;
  for (auto& [source, s] : by_sender_) {
    if (out.size() >= max) break;
    std::uint64_t next = std::max(base(state, source, s.incarnation), s.proposed) + 1;
    // What the state already covers is gone.
    while (!s.waiting.empty() && s.waiting.begin()->first < next) {
      s.waiting.erase(s.waiting.begin());
      --total_;
    }
    while (!s.waiting.empty() && s.waiting.begin()->first == next && out.size() < max) {
      out.push_back(std::move(s.waiting.begin()->second));
      s.waiting.erase(s.waiting.begin());
      --total_;
      s.proposed = next++;
    }
    s.expected = next;
    if (s.waiting.empty() || s.waiting.begin()->first == next) s.gap_since_ms = -1;
  }
  return out;
}

void Intake::applied(const ReplicatedState& state) {
  for (auto it = by_sender_.begin(); it != by_sender_.end();) {
    Sender& s = it->second;
    const std::uint64_t b = base(state, it->first, s.incarnation);
    while (!s.waiting.empty() && s.waiting.begin()->first <= b) {
      s.waiting.erase(s.waiting.begin());
      --total_;
    }
    // Nothing waits and every proposal is applied: forget the sender (the state has its record).
    if (s.waiting.empty() && s.proposed <= b) {
      it = by_sender_.erase(it);
    } else {
      ++it;
    }
  }
}

void Intake::reset() {
  by_sender_.clear();
  total_ = 0;
}

std::vector<StuckSender> Intake::stuck(std::int64_t now_ms) const {
  std::vector<StuckSender> out;
  for (const auto& [source, s] : by_sender_) {
    if (s.gap_since_ms < 0 || s.waiting.empty() || now_ms - s.gap_since_ms < limits_.stuck_after_ms) continue;
    out.push_back({source, s.incarnation, s.expected, s.waiting.begin()->first, s.waiting.size()});
  }
  return out;
}

}  // namespace cadre::reorg
