// Waitset: block until a reader has data, a status changes, or another thread wakes it.
//
//   auto ws = Waitset::create(pp);
//   auto rc = ReadCondition::create(reader.handle());            // unread samples, any state
//   ws->attach(rc->handle(), kAgentsToken);
//   ws->attach(tracker->condition(), kLivenessToken);             // LivelinessTracker events
//   while (!stopping) {
//     auto fired = ws->wait(200ms);                               // empty on timeout
//     for (dds_attach_t t : *fired) if (t == Waitset::kWakeToken) ...;  // wake(): shutdown etc.
//   }
//   // another thread: stopping = true; ws->wake();
//
// Conditions are owned by the caller and must outlive their attachment (deleting a condition
// detaches it). wake() is the one call meant for other threads (a guard condition).
// Thread-safety: wait() from one thread; wake() from any thread.
#pragma once

#include <cstdint>
#include <vector>

#include <dds/dds.h>

#include "cadre/common/error.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/qos.hpp"

namespace cadre::dds {

class GuardCondition {
 public:
  [[nodiscard]] static Result<GuardCondition> create(const Participant& participant);
  [[nodiscard]] Result<void> trigger() const;
  // Reads and clears the trigger: true when it was set.
  [[nodiscard]] Result<bool> take() const;
  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }

 private:
  explicit GuardCondition(Entity e) : entity_(std::move(e)) {}
  Entity entity_;
};

class ReadCondition {
 public:
  // mask: sample/view/instance states, e.g. DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE |
  // DDS_ANY_INSTANCE_STATE (the default): triggers while the reader holds unread samples.
  [[nodiscard]] static Result<ReadCondition> create(dds_entity_t reader, std::uint32_t mask = kUnread);
  static constexpr std::uint32_t kUnread = DDS_NOT_READ_SAMPLE_STATE | DDS_ANY_VIEW_STATE | DDS_ANY_INSTANCE_STATE;
  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }

 private:
  explicit ReadCondition(Entity e) : entity_(std::move(e)) {}
  Entity entity_;
};

class Waitset {
 public:
  static constexpr dds_attach_t kWakeToken = -1;
  static constexpr std::size_t kMaxTriggered = 32;

  [[nodiscard]] static Result<Waitset> create(const Participant& participant);

  // condition: a read condition, guard condition, or an entity (its status condition: enable
  // the statuses with dds_set_status_mask). token comes back from wait(); not kWakeToken.
  [[nodiscard]] Result<void> attach(dds_entity_t condition, dds_attach_t token);
  [[nodiscard]] Result<void> detach(dds_entity_t condition);
  // The tokens of the triggered conditions (at most kMaxTriggered), empty on timeout.
  // A wake() shows up once as kWakeToken and is then cleared.
  [[nodiscard]] Result<std::vector<dds_attach_t>> wait(Duration timeout);
  [[nodiscard]] Result<void> wake() const { return wake_.trigger(); }

  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }

 private:
  Waitset(Entity e, GuardCondition wake) : wake_(std::move(wake)), entity_(std::move(e)) {}
  GuardCondition wake_;  // declared first: deleted after the waitset
  Entity entity_;
};

}  // namespace cadre::dds
