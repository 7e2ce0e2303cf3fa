#include "cadre/dds/waitset.hpp"

#include <algorithm>
#include <array>

namespace cadre::dds {

Result<GuardCondition> GuardCondition::create(const Participant& participant) {
  auto h = check_value(dds_create_guardcondition(participant.handle()), "dds_create_guardcondition");
  if (!h) return std::unexpected(std::move(h.error()));
  return GuardCondition{Entity{*h}};
}

Result<void> GuardCondition::trigger() const {
  return check(dds_set_guardcondition(entity_.get(), true), "dds_set_guardcondition");
}

Result<bool> GuardCondition::take() const {
  bool was = false;
  if (auto r = check(dds_take_guardcondition(entity_.get(), &was), "dds_take_guardcondition"); !r) {
    return std::unexpected(r.error());
  }
  return was;
}

Result<ReadCondition> ReadCondition::create(dds_entity_t reader, std::uint32_t mask) {
  auto h = check_value(dds_create_readcondition(reader, mask), "dds_create_readcondition");
  if (!h) return std::unexpected(std::move(h.error()));
  return ReadCondition{Entity{*h}};
}

Result<Waitset> Waitset::create(const Participant& participant) {
  auto wake = GuardCondition::create(participant);
  if (!wake) return std::unexpected(std::move(wake.error()));
  auto h = check_value(dds_create_waitset(participant.handle()), "dds_create_waitset");
  if (!h) return std::unexpected(std::move(h.error()));
  Waitset ws{Entity{*h}, std::move(*wake)};
  if (auto r = check(dds_waitset_attach(ws.entity_.get(), ws.wake_.handle(), kWakeToken), "dds_waitset_attach(wake)");
      !r) {
    return std::unexpected(r.error());
  }
  return ws;
}

Result<void> Waitset::attach(dds_entity_t condition, dds_attach_t token) {
  if (token == kWakeToken) return fail(ErrorCode::kInvalidInput, "waitset token {} is reserved", kWakeToken);
  return check(dds_waitset_attach(entity_.get(), condition, token), "dds_waitset_attach");
}

Result<void> Waitset::detach(dds_entity_t condition) {
  return check(dds_waitset_detach(entity_.get(), condition), "dds_waitset_detach");
}

Result<std::vector<dds_attach_t>> Waitset::wait(Duration timeout) {
  std::array<dds_attach_t, kMaxTriggered> fired{};
  const dds_return_t n = dds_waitset_wait(entity_.get(), fired.data(), fired.size(), to_dds(timeout));
  auto count = check_value(n, "dds_waitset_wait");
  if (!count) return std::unexpected(std::move(count.error()));
  const auto used = std::min(static_cast<std::size_t>(*count), fired.size());
  std::vector<dds_attach_t> out(fired.begin(), fired.begin() + static_cast<std::ptrdiff_t>(used));
  for (dds_attach_t t : out) {
    if (t == kWakeToken) {
      auto cleared = wake_.take();
      if (!cleared) return std::unexpected(std::move(cleared.error()));
    }
  }
  return out;
}

}  // namespace cadre::dds
