// Writer<T>: a typed, move-only DataWriter of the generated C type T.
//
//   auto w = Writer<cadre_AgentState>::create(pp, topic, profiles::liveliness_writer("robot-17", 500ms));
//   if (auto r = w->write(*sample); !r) log(r.error().message);
//   w->dispose(*key_sample);            // instance withdrawn: readers see kDisposed
//   w->unregister(*key_sample);         // stop maintaining it (kNoWriters once no writer is left)
//   w->set_strength(100);               // EXCLUSIVE ownership strength, changed at runtime
//
// Every call returns a Result; a call on a deleted writer (its participant went first) is an
// Error (kNotFound / kInvalidInput), never a crash. Write, dispose and unregister are
// thread-safe in Cyclone; the owner object itself is not (do not move it while others write).
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include <dds/dds.h>

#include "cadre/common/error.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/error.hpp"
#include "cadre/dds/qos.hpp"

namespace cadre::dds {

namespace detail {
[[nodiscard]] Result<Entity> create_writer(dds_entity_t participant, dds_entity_t topic, const Qos& qos,
                                           std::string_view topic_name);
[[nodiscard]] Result<void> set_ownership_strength(dds_entity_t writer, std::int32_t strength,
                                                  std::string_view topic_name);
[[nodiscard]] Result<bool> wait_for_acks(dds_entity_t writer, Duration timeout, std::string_view topic_name);
[[nodiscard]] Result<std::uint32_t> matched_readers(dds_entity_t writer, std::string_view topic_name);
[[nodiscard]] Result<dds_instance_handle_t> instance_handle(dds_entity_t entity, std::string_view what);
}  // namespace detail

template <typename T>
class Writer {
 public:
  [[nodiscard]] static Result<Writer> create(const Participant& participant, const Topic<T>& topic,
                                             const Qos& qos = Qos{}) {
    auto e = detail::create_writer(participant.handle(), topic.handle(), qos, topic.name());
    if (!e) return std::unexpected(std::move(e.error()));
    return Writer{std::move(*e), topic.name()};
  }

  [[nodiscard]] Result<void> write(const T& sample) const {
    return checked(dds_write(entity_.get(), &sample), "dds_write");
  }
  // Marks the instance (by the key fields of `key`) disposed: readers see InstanceState::kDisposed.
  [[nodiscard]] Result<void> dispose(const T& key) const {
    return checked(dds_dispose(entity_.get(), &key), "dds_dispose");
  }
  // Sends what this writer's writes since the last flush have left in its packet. Needed only
  // when the domain's config batches writes (Internal/WriteBatch; cadre's configs do not); a no-op otherwise.
  // (Cyclone 0.10's dds_write_flush reports nothing.)
  void flush() const { dds_write_flush(entity_.get()); }
  // This writer stops maintaining the instance (and disposes it if autodispose is on).
  [[nodiscard]] Result<void> unregister(const T& key) const {
    return checked(dds_unregister_instance(entity_.get(), &key), "dds_unregister_instance");
  }
  [[nodiscard]] Result<void> set_strength(std::int32_t strength) const {
    return detail::set_ownership_strength(entity_.get(), strength, topic_name_);
  }
  // MANUAL_BY_TOPIC liveliness (MANUAL_BY_PARTICIPANT: Participant::assert_liveliness).
  [[nodiscard]] Result<void> assert_liveliness() const { return cadre::dds::assert_liveliness(entity_.get()); }
  // True when every matched reliable reader acknowledged everything written; false on timeout.
  [[nodiscard]] Result<bool> wait_for_acks(Duration timeout) const {
    return detail::wait_for_acks(entity_.get(), timeout, topic_name_);
  }
  [[nodiscard]] Result<std::uint32_t> matched_readers() const {
    return detail::matched_readers(entity_.get(), topic_name_);
  }
  // This writer's handle as readers see it in SampleRef::publication_handle().
  [[nodiscard]] Result<dds_instance_handle_t> publication_handle() const {
    return detail::instance_handle(entity_.get(), topic_name_);
  }

  [[nodiscard]] dds_entity_t handle() const noexcept { return entity_.get(); }
  [[nodiscard]] const std::string& topic_name() const noexcept { return topic_name_; }
  [[nodiscard]] Result<void> reset() { return entity_.reset(); }

 private:
  Writer(Entity e, std::string topic_name) : entity_(std::move(e)), topic_name_(std::move(topic_name)) {}
  // The context string is only built on failure: writes stay allocation-free.
  [[nodiscard]] Result<void> checked(dds_return_t rc, std::string_view op) const {
    if (rc >= 0) return {};
    return std::unexpected(to_error(rc, std::string{op} + "(" + topic_name_ + ")"));
  }
  Entity entity_;
  std::string topic_name_;
};

}  // namespace cadre::dds
