#include "cadre/reorg/raft/service_fsm.hpp"

#include <fmt/format.h>

namespace cadre::reorg::raft {

ServiceFsm::ServiceFsm(Organization org, ReplicatedState initial, Log log)
    : org_(std::move(org)), state_(std::move(initial)), log_(std::move(log)) {}

void ServiceFsm::apply(std::uint64_t index, std::string_view command) {
  auto c = decode_command(command);
  Result<Applied> a = c ? state_.apply(*c, index) : std::unexpected(c.error());
  if (!a) {
    ++skipped_;
    if (log_) log_(fmt::format("log entry {} skipped: {}", index, a.error().message));
    // The index still counts as applied, so that every replica moves past it alike.
    a = state_.apply(Command{}, index);
    if (!a) return;
  }
  applied_.emplace_back(index, std::move(*a));
}

std::string ServiceFsm::snapshot() { return state_.snapshot(); }

Result<void> ServiceFsm::restore(std::string_view bytes) {
  auto s = ReplicatedState::restore(org_, bytes, state_.retention());
  if (!s) return std::unexpected(s.error());
  state_ = std::move(*s);
  applied_.clear();
  restored_ = true;
  return {};
}

std::vector<std::pair<std::uint64_t, Applied>> ServiceFsm::take_applied() {
  std::vector<std::pair<std::uint64_t, Applied>> out;
  out.swap(applied_);
  return out;
}

bool ServiceFsm::take_restored() { return std::exchange(restored_, false); }

}  // namespace cadre::reorg::raft
