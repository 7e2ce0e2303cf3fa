#include "cadre/dds/profiles.hpp"

namespace cadre::dds::profiles {

Qos state_topic() { return Qos{}.reliable().transient_local().keep_last(1); }

Qos owned_topic() { return state_topic().exclusive_ownership(); }

Qos queue_topic() { return Qos{}.reliable().transient_local().keep_last(1); }

Qos raft_topic() { return Qos{}.reliable().keep_last(256); }

Qos liveliness_writer(std::string_view id, Duration lease) {
  return Qos{}.liveliness(LivelinessKind::kManualByParticipant, lease).autodispose(false).user_data(id);
}

Qos replica_writer(std::string_view replica_id, std::int32_t strength) {
  return Qos{}.ownership_strength(strength).autodispose(false).user_data(replica_id);
}

Qos sender_writer(std::string_view sender_id) { return Qos{}.autodispose(false).user_data(sender_id); }

}  // namespace cadre::dds::profiles
