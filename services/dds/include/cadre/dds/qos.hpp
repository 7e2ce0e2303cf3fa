// Qos: an owning, copyable builder over dds_qos_t.
//
//   Qos q = Qos{}.reliable().transient_local().keep_last(1)
//                .liveliness(LivelinessKind::kManualByParticipant, 500ms)
//                .autodispose(false).user_data("robot-17");
//   auto w = Writer<cadre_AgentState>::create(participant, topic, q);
//
// Only the policies you set are set: the rest come from the topic (for the policies set on the
// topic's QoS) and then from Cyclone's defaults (writers RELIABLE, readers BEST_EFFORT, VOLATILE,
// KEEP_LAST 1, AUTOMATIC liveliness with an infinite lease, SHARED ownership, autodispose on).
// Durations are std::chrono; kInfinite is DDS_INFINITY.
// Thread-safety: a plain value; do not share one Qos between threads while modifying it.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string_view>

#include <dds/dds.h>

namespace cadre::dds {

using Duration = std::chrono::nanoseconds;
inline constexpr Duration kInfinite = Duration::max();  // == DDS_INFINITY

[[nodiscard]] constexpr dds_duration_t to_dds(Duration d) noexcept { return d.count(); }

enum class LivelinessKind { kAutomatic, kManualByParticipant, kManualByTopic };

class Qos {
 public:
  Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&&) noexcept = default;
  Qos& operator=(Qos&&) noexcept = default;
  ~Qos() = default;

  // max_blocking: how long a write may block when the history is full (KEEP_ALL or resource limits).
  Qos& reliable(Duration max_blocking = std::chrono::milliseconds{100});
  Qos& best_effort();
  Qos& transient_local();
  Qos& volatile_durability();
  Qos& keep_last(std::int32_t depth);
  Qos& keep_all();
  // Writers offer, readers request. RxO: offered kind >= requested, offered lease <= requested.
  // On a participant only kAutomatic is accepted: it sets the participant's lease.
  Qos& liveliness(LivelinessKind kind, Duration lease);
  Qos& exclusive_ownership();  // must match on readers and writers
  Qos& shared_ownership();
  Qos& ownership_strength(std::int32_t strength);  // writers; changeable later (Writer::set_strength)
  // On (Cyclone's default) a writer that goes away disposes its instances; off, readers see
  // NOT_ALIVE_NO_WRITERS instead and a withdrawn instance must be disposed explicitly.
  Qos& autodispose(bool on);
  Qos& user_data(std::string_view bytes);   // travels in discovery; read by LivelinessTracker
  Qos& entity_name(std::string_view name);  // travels in discovery; for diagnostics
  // Copies every policy that `defaults` sets and this one does not.
  Qos& merge(const Qos& defaults);

  [[nodiscard]] const dds_qos_t* get() const noexcept { return qos_.get(); }
  [[nodiscard]] dds_qos_t* get() noexcept { return qos_.get(); }

 private:
  struct Deleter {
    void operator()(dds_qos_t* q) const noexcept { dds_delete_qos(q); }
  };
  std::unique_ptr<dds_qos_t, Deleter> qos_;
};

}  // namespace cadre::dds
