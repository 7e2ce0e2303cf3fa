// RAII owners of Cyclone DDS entities: Entity (any handle), Participant, Topic<T>.
//
//   ParticipantOptions o;  o.user_data = "robot-17";  o.lease = 1s;
//   auto pp = Participant::create(domain_id, o);
//   if (!pp) return fail(...);                       // Result: never throws
//   auto topic = Topic<cadre_AgentState>::create(*pp, "cadre/agents", cadre_AgentState_desc,
//                                                profiles::state_topic());
//   pp->assert_liveliness();                          // MANUAL_BY_PARTICIPANT writers
//
// Owners are move-only; the destructor deletes the entity (dds_delete is recursive: deleting a
// participant deletes its topics, readers, writers, conditions and waitsets, and the owners of
// those then find their handle already deleted, which they ignore). reset() deletes now and
// reports a failure.
//
// Domains and config: with ParticipantOptions::config (inline XML or "file://..." URIs, the same
// syntax as CYCLONEDDS_URI) the participant's domain is created explicitly with that config and
// shared by every participant created in this process for the same domain id and config; it is
// deleted with the last of them. Without it, Cyclone creates the domain from CYCLONEDDS_URI.
// Mixing the two for one domain id in one process is an error (kConflict).
// Thread-safety: creating participants is thread-safe; one owner object is not.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include <dds/dds.h>

#include "cadre/common/error.hpp"
#include "cadre/dds/error.hpp"
#include "cadre/dds/qos.hpp"

namespace cadre::dds {

class Entity {
 public:
  Entity() noexcept = default;
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept;
  ~Entity();

  [[nodiscard]] dds_entity_t get() const noexcept { return handle_; }
  [[nodiscard]] explicit operator bool() const noexcept { return handle_ > 0; }
  // Deletes the entity now; an already deleted one (its parent went first) is not an error.
  [[nodiscard]] Result<void> reset();
  // Gives up ownership without deleting.
  [[nodiscard]] dds_entity_t release() noexcept { return std::exchange(handle_, 0); }

 private:
  dds_entity_t handle_ = 0;
};

struct ParticipantOptions {
  std::optional<std::string> config;  // inline XML or file:// URIs; see the header comment
  std::string name;                   // entity name in discovery
  std::string user_data;              // participant user_data in discovery
  std::optional<Duration> lease;      // participant lease (overrides Discovery/LeaseDuration)
};

class Participant {
 public:
  [[nodiscard]] static Result<Participant> create(std::uint32_t domain_id,
                                                  const ParticipantOptions& options = {});

  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }
  [[nodiscard]] std::uint32_t domain_id() const noexcept { return domain_id_; }
  // Renews the liveliness of every MANUAL_BY_PARTICIPANT writer of this participant.
  // Sends one message per call: call it from the main loop every lease/5 or so.
  [[nodiscard]] Result<void> assert_liveliness() const;
  // Deletes the participant (and its children) now, and lets go of its domain.
  [[nodiscard]] Result<void> reset();

  struct Domain;  // an explicitly created domain, shared by participants (entity.cpp)

 private:
  Participant(std::shared_ptr<Domain> domain, Entity entity, std::uint32_t domain_id)
      : domain_(std::move(domain)), entity_(std::move(entity)), domain_id_(domain_id) {}
  std::shared_ptr<Domain> domain_;  // declared first: destroyed after the participant
  Entity entity_;
  std::uint32_t domain_id_ = 0;
};

// dds_assert_liveliness on a participant (MANUAL_BY_PARTICIPANT) or a writer (MANUAL_BY_TOPIC).
[[nodiscard]] Result<void> assert_liveliness(dds_entity_t participant_or_writer);

namespace detail {
[[nodiscard]] Result<Entity> create_topic(dds_entity_t participant, const dds_topic_descriptor_t& desc,
                                          std::string_view name, const Qos& qos);
}  // namespace detail

// A topic whose samples are the generated C type T (desc is its idlc descriptor, e.g.
// cadre_AgentState_desc). Reader<T> and Writer<T> need a Topic<T>, so the type is checked once.
template <typename T>
class Topic {
 public:
  [[nodiscard]] static Result<Topic> create(const Participant& participant, std::string_view name,
                                            const dds_topic_descriptor_t& desc, const Qos& qos = Qos{}) {
    if (desc.m_size != sizeof(T)) {
      return fail(ErrorCode::kInvalidInput, "topic {}: descriptor {} has size {}, the sample type {}", name,
                  desc.m_typename, desc.m_size, sizeof(T));
    }
    auto e = detail::create_topic(participant.handle(), desc, name, qos);
    if (!e) return std::unexpected(std::move(e.error()));
    return Topic{std::move(*e), std::string{name}, &desc};
  }

  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }
  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  [[nodiscard]] const dds_topic_descriptor_t& descriptor() const noexcept { return *desc_; }

 private:
  Topic(Entity e, std::string name, const dds_topic_descriptor_t* desc)
      : entity_(std::move(e)), name_(std::move(name)), desc_(desc) {}
  Entity entity_;
  std::string name_;
  const dds_topic_descriptor_t* desc_ = nullptr;
};

}  // namespace cadre::dds
