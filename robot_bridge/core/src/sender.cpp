#include "cadre/bridge/sender.hpp"

#include <algorithm>
#include <chrono>

namespace cadre::bridge {

std::uint64_t next_incarnation(std::int64_t utc_ms, std::uint64_t above) {
  const std::uint64_t now = utc_ms > 0 ? static_cast<std::uint64_t>(utc_ms) : 1;
  if (above == UINT64_MAX) return UINT64_MAX;  // cannot happen with clock values; never wraps to 0
  return std::max(now, above + 1);
}

std::int64_t utc_ms_now() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

bool AckGate::admit_term(std::uint64_t term) {
  if (term < highest_term_) return false;
  highest_term_ = term;
  return true;
}

AckDecision AckGate::take(const AckView& ack) {
  AckDecision d;
  if (ack.source != source_) {
    d.why = "another sender's";
    return d;
  }
  if (!admit_term(ack.term)) {
    d.why = "of an older term";
    return d;
  }
  if (ack.min_incarnation != 0 && ack.min_incarnation >= incarnation_) {
    d.kind = AckDecision::kRefused;
    d.renew_above = std::max({ack.min_incarnation, ack.incarnation, incarnation_});
    return d;
  }
  if (ack.incarnation != incarnation_) {
    d.why = "of another incarnation";
    return d;
  }
  if (ack.watermark <= watermark_) {
    d.why = "no newer watermark";
    return d;
  }
  d.kind = AckDecision::kWatermark;
  d.watermark = ack.watermark;
  if (ack.min_incarnation == 0 && ack.rejected_seq > watermark_ && ack.rejected_seq <= ack.watermark) {
    d.rejected_seq = ack.rejected_seq;
    d.reason = ack.reason;
  }
  watermark_ = ack.watermark;
  return d;
}

void AckGate::renew(std::uint64_t incarnation) {
  incarnation_ = incarnation;
  watermark_ = 0;
}

}  // namespace cadre::bridge
