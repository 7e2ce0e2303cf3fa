#include "cadre/dds/qos.hpp"

#include <string>

namespace cadre::dds {

namespace {
dds_liveliness_kind_t liveliness_kind(LivelinessKind k) {
  switch (k) {
    case LivelinessKind::kAutomatic: return DDS_LIVELINESS_AUTOMATIC;
    case LivelinessKind::kManualByParticipant: return DDS_LIVELINESS_MANUAL_BY_PARTICIPANT;
    case LivelinessKind::kManualByTopic: return DDS_LIVELINESS_MANUAL_BY_TOPIC;
  }
  return DDS_LIVELINESS_AUTOMATIC;
}
}  // namespace

Qos::Qos() : qos_(dds_create_qos()) {}

Qos::Qos(const Qos& other) : qos_(dds_create_qos()) {
  if (other.qos_) dds_copy_qos(qos_.get(), other.qos_.get());
}

Qos& Qos::operator=(const Qos& other) {
  if (this != &other) {
    Qos copy{other};
    qos_ = std::move(copy.qos_);
  }
  return *this;
}

Qos& Qos::reliable(Duration max_blocking) {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_RELIABLE, dds::to_dds(max_blocking));
  return *this;
}
Qos& Qos::best_effort() {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}
Qos& Qos::transient_local() {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}
Qos& Qos::volatile_durability() {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_VOLATILE);
  return *this;
}
Qos& Qos::keep_last(std::int32_t depth) {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}
Qos& Qos::keep_all() {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_ALL, 0);
  return *this;
}
Qos& Qos::liveliness(LivelinessKind kind, Duration lease) {
  dds_qset_liveliness(qos_.get(), liveliness_kind(kind), dds::to_dds(lease));
  return *this;
}
Qos& Qos::exclusive_ownership() {
  dds_qset_ownership(qos_.get(), DDS_OWNERSHIP_EXCLUSIVE);
  return *this;
}
Qos& Qos::shared_ownership() {
  dds_qset_ownership(qos_.get(), DDS_OWNERSHIP_SHARED);
  return *this;
}
Qos& Qos::ownership_strength(std::int32_t strength) {
  dds_qset_ownership_strength(qos_.get(), strength);
  return *this;
}
Qos& Qos::autodispose(bool on) {
  dds_qset_writer_data_lifecycle(qos_.get(), on);
  return *this;
}
Qos& Qos::user_data(std::string_view bytes) {
  dds_qset_userdata(qos_.get(), bytes.data(), bytes.size());
  return *this;
}
Qos& Qos::entity_name(std::string_view name) {
  std::string copy{name};  // dds_qset_entity_name wants a NUL-terminated string
  dds_qset_entity_name(qos_.get(), copy.c_str());
  return *this;
}
Qos& Qos::merge(const Qos& defaults) {
  if (defaults.qos_) dds_merge_qos(qos_.get(), defaults.qos_.get());
  return *this;
}

}  // namespace cadre::dds
