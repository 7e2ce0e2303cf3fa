#include "cadre/dds/entity.hpp"

#include <map>
#include <mutex>
#include <string>

#include <fmt/format.h>

#include "cadre/dds/reader.hpp"
#include "cadre/dds/writer.hpp"

namespace cadre::dds {

// --- Entity ----------------------------------------------------------------------------------

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    (void)reset();
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

Entity::~Entity() { (void)reset(); }

Result<void> Entity::reset() {
  const dds_entity_t h = std::exchange(handle_, 0);
  if (h <= 0) return {};
  const dds_return_t rc = dds_delete(h);
  // A parent deleted first took this one with it (dds_delete is recursive).
  if (rc == DDS_RETCODE_ALREADY_DELETED || rc == DDS_RETCODE_BAD_PARAMETER) return {};
  return check(rc, "dds_delete");
}

// --- domains created with an explicit config ---------------------------------------------------

struct Participant::Domain {
  Entity entity;
  std::string config;
};

namespace {

std::mutex& domains_mutex() {
  static std::mutex m;
  return m;
}
std::map<std::uint32_t, std::weak_ptr<Participant::Domain>>& domains() {
  static std::map<std::uint32_t, std::weak_ptr<Participant::Domain>> d;
  return d;
}

Result<std::shared_ptr<Participant::Domain>> domain_with_config(std::uint32_t id, const std::string& config) {
  std::lock_guard lock{domains_mutex()};
  auto& table = domains();
  if (auto it = table.find(id); it != table.end()) {
    if (auto existing = it->second.lock()) {
      if (existing->config != config) {
        return fail(ErrorCode::kConflict, "domain {} already exists in this process with another config", id);
      }
      return existing;
    }
  }
  const dds_entity_t h = dds_create_domain(id, config.c_str());
  if (h == DDS_RETCODE_PRECONDITION_NOT_MET) {
    return fail(ErrorCode::kConflict,
                "domain {} already exists in this process (created without this config, e.g. from CYCLONEDDS_URI)",
                id);
  }
  auto checked = check_value(h, fmt::format("dds_create_domain({})", id));
  if (!checked) return std::unexpected(std::move(checked.error()));
  auto domain = std::make_shared<Participant::Domain>(Participant::Domain{Entity{h}, config});
  table[id] = domain;
  return domain;
}

}  // namespace

// --- Participant ---------------------------------------------------------------------------------

Result<Participant> Participant::create(std::uint32_t domain_id, const ParticipantOptions& options) {
  std::shared_ptr<Domain> domain;
  if (options.config) {
    auto d = domain_with_config(domain_id, *options.config);
    if (!d) return std::unexpected(std::move(d.error()));
    domain = std::move(*d);
  }
  Qos qos;
  if (!options.name.empty()) qos.entity_name(options.name);
  if (!options.user_data.empty()) qos.user_data(options.user_data);
  if (options.lease) qos.liveliness(LivelinessKind::kAutomatic, *options.lease);
  const dds_entity_t h = dds_create_participant(domain_id, qos.get(), nullptr);
  auto checked = check_value(h, fmt::format("dds_create_participant(domain {})", domain_id));
  if (!checked) return std::unexpected(std::move(checked.error()));
  return Participant{std::move(domain), Entity{h}, domain_id};
}

Result<void> Participant::reset() {
  auto r = entity_.reset();
  domain_.reset();
  return r;
}

Result<void> Participant::assert_liveliness() const { return cadre::dds::assert_liveliness(entity_.get()); }

Result<void> assert_liveliness(dds_entity_t participant_or_writer) {
  return check(dds_assert_liveliness(participant_or_writer), "dds_assert_liveliness");
}

// --- topics, writers, readers --------------------------------------------------------------------

namespace detail {

Result<Entity> create_topic(dds_entity_t participant, const dds_topic_descriptor_t& desc, std::string_view name,
                            const Qos& qos) {
  const std::string n{name};
  const dds_entity_t h = dds_create_topic(participant, &desc, n.c_str(), qos.get(), nullptr);
  auto checked = check_value(h, fmt::format("dds_create_topic({}, {})", n, desc.m_typename));
  if (!checked) return std::unexpected(std::move(checked.error()));
  return Entity{h};
}

Result<Entity> create_writer(dds_entity_t participant, dds_entity_t topic, const Qos& qos,
                             std::string_view topic_name) {
  const dds_entity_t h = dds_create_writer(participant, topic, qos.get(), nullptr);
  auto checked = check_value(h, fmt::format("dds_create_writer({})", topic_name));
  if (!checked) return std::unexpected(std::move(checked.error()));
  return Entity{h};
}

Result<void> set_ownership_strength(dds_entity_t writer, std::int32_t strength, std::string_view topic_name) {
  Qos qos;
  if (auto r = check(dds_get_qos(writer, qos.get()), fmt::format("dds_get_qos({})", topic_name)); !r) return r;
  qos.ownership_strength(strength);
  return check(dds_set_qos(writer, qos.get()), fmt::format("dds_set_qos(strength {}, {})", strength, topic_name));
}

Result<bool> wait_for_acks(dds_entity_t writer, Duration timeout, std::string_view topic_name) {
  const dds_return_t rc = dds_wait_for_acks(writer, to_dds(timeout));
  if (rc == DDS_RETCODE_TIMEOUT) return false;
  if (auto r = check(rc, fmt::format("dds_wait_for_acks({})", topic_name)); !r) return std::unexpected(r.error());
  return true;
}

Result<std::uint32_t> matched_readers(dds_entity_t writer, std::string_view topic_name) {
  dds_publication_matched_status_t st{};
  if (auto r = check(dds_get_publication_matched_status(writer, &st),
                     fmt::format("dds_get_publication_matched_status({})", topic_name));
      !r) {
    return std::unexpected(r.error());
  }
  return st.current_count;
}

Result<dds_instance_handle_t> instance_handle(dds_entity_t entity, std::string_view what) {
  dds_instance_handle_t h = 0;
  if (auto r = check(dds_get_instance_handle(entity, &h), fmt::format("dds_get_instance_handle({})", what)); !r) {
    return std::unexpected(r.error());
  }
  return h;
}

Result<Entity> create_reader(dds_entity_t participant, dds_entity_t topic, const Qos& qos,
                             std::string_view topic_name) {
  const dds_entity_t h = dds_create_reader(participant, topic, qos.get(), nullptr);
  auto checked = check_value(h, fmt::format("dds_create_reader({})", topic_name));
  if (!checked) return std::unexpected(std::move(checked.error()));
  return Entity{h};
}

Result<std::uint32_t> matched_writers(dds_entity_t reader, std::string_view topic_name) {
  dds_subscription_matched_status_t st{};
  if (auto r = check(dds_get_subscription_matched_status(reader, &st),
                     fmt::format("dds_get_subscription_matched_status({})", topic_name));
      !r) {
    return std::unexpected(r.error());
  }
  return st.current_count;
}

Result<std::vector<dds_instance_handle_t>> matched_publications(dds_entity_t reader, std::string_view topic_name) {
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
    auto checked = check_value(n, fmt::format("dds_get_matched_publications({})", topic_name));
    if (!checked) return std::unexpected(std::move(checked.error()));
    const auto count = static_cast<std::size_t>(*checked);
    if (count <= handles.size()) {
      handles.resize(count);
      return handles;
    }
    handles.resize(count);  // more matched than room: the count is the total, try again
  }
}

Result<std::size_t> take_loan(dds_entity_t reader_or_condition, bool take, std::uint32_t mask,
                              std::vector<void*>& buffers, std::vector<dds_sample_info_t>& infos,
                              std::string_view topic_name) {
  const std::size_t max = infos.size();
  const auto maxs = static_cast<std::uint32_t>(max);
  dds_return_t n = 0;
  if (mask == 0) {
    n = take ? dds_take(reader_or_condition, buffers.data(), infos.data(), max, maxs)
             : dds_read(reader_or_condition, buffers.data(), infos.data(), max, maxs);
  } else {
    n = take ? dds_take_mask(reader_or_condition, buffers.data(), infos.data(), max, maxs, mask)
             : dds_read_mask(reader_or_condition, buffers.data(), infos.data(), max, maxs, mask);
  }
  auto checked = check_value(n, fmt::format("{}({})", take ? "dds_take" : "dds_read", topic_name));
  if (!checked) return std::unexpected(std::move(checked.error()));
  return static_cast<std::size_t>(*checked);
}

void return_loan(dds_entity_t reader_or_condition, std::vector<void*>& buffers, std::size_t count) noexcept {
  // Fails only when the reader is gone already, and then Cyclone has freed its loan itself.
  (void)dds_return_loan(reader_or_condition, buffers.data(), static_cast<std::int32_t>(count));
}

}  // namespace detail
}  // namespace cadre::dds
