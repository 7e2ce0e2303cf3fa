#include "cadre/dds/liveliness.hpp"

#include <utility>

namespace cadre::dds {

std::string_view to_string(LivenessChange c) {
  switch (c) {
    case LivenessChange::kSeen: return "seen";
    case LivenessChange::kLost: return "lost";
    case LivenessChange::kRegained: return "regained";
  }
  return "?";
}

namespace {
struct ListenerDeleter {
  void operator()(dds_listener_t* l) const noexcept { dds_delete_listener(l); }
};
}  // namespace

LivelinessTracker::LivelinessTracker(dds_entity_t reader, Options options, GuardCondition guard)
    : reader_(reader), options_(std::move(options)), guard_(std::move(guard)) {
  if (!options_.id_from_user_data) {
    options_.id_from_user_data = [](std::string_view ud) -> std::optional<std::string> {
      if (ud.empty()) return std::nullopt;
      return std::string{ud};
    };
  }
}

Result<std::unique_ptr<LivelinessTracker>> LivelinessTracker::attach(const Participant& participant,
                                                                      dds_entity_t reader, Options options) {
  auto guard = GuardCondition::create(participant);
  if (!guard) return std::unexpected(std::move(guard.error()));
  std::unique_ptr<LivelinessTracker> self{new LivelinessTracker(reader, std::move(options), std::move(*guard))};

  // The *_change fields of a status accumulate until the status is read or a listener runs, so
  // the first callback would otherwise carry the changes from before the tracker existed (a
  // writer matched before and deleted after reaches the listener as alive 0, not_alive 0).
  // Reading the statuses resets them; the writers matched so far are taken from the list below.
  dds_liveliness_changed_status_t liveliness{};
  if (auto r = check(dds_get_liveliness_changed_status(reader, &liveliness), "dds_get_liveliness_changed_status");
      !r) {
    return std::unexpected(r.error());
  }
  dds_subscription_matched_status_t matched{};
  if (auto r = check(dds_get_subscription_matched_status(reader, &matched), "dds_get_subscription_matched_status");
      !r) {
    return std::unexpected(r.error());
  }
  std::unique_ptr<dds_listener_t, ListenerDeleter> listener{dds_create_listener(self.get())};
  dds_lset_liveliness_changed(listener.get(), &LivelinessTracker::on_liveliness_changed);
  dds_lset_subscription_matched(listener.get(), &LivelinessTracker::on_subscription_matched);
  if (auto r = check(dds_set_listener(reader, listener.get()), "dds_set_listener(liveliness tracker)"); !r) {
    return std::unexpected(r.error());
  }
  // Writers matched before the listener was installed (local ones match inside
  // dds_create_reader) produced their callbacks already: take them as alive now.
  std::vector<dds_instance_handle_t> handles(16);
  for (;;) {
    const dds_return_t n = dds_get_matched_publications(reader, handles.data(), handles.size());
    auto count = check_value(n, "dds_get_matched_publications(liveliness tracker)");
    if (!count) {
      (void)dds_set_listener(reader, nullptr);
      return std::unexpected(std::move(count.error()));
    }
    const auto c = static_cast<std::size_t>(*count);
    if (c <= handles.size()) {
      handles.resize(c);
      break;
    }
    handles.resize(c);
  }
  for (dds_instance_handle_t h : handles) self->writer_alive(h, self->lookup_user_data_id(h));
  return self;
}

LivelinessTracker::~LivelinessTracker() {
  // Waits for a callback in progress; fails harmlessly when the reader is gone already.
  (void)dds_set_listener(reader_, nullptr);
}

std::optional<std::string> LivelinessTracker::lookup_user_data_id(dds_instance_handle_t h) const {
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, h);
  if (ep == nullptr) return std::nullopt;  // no longer matched
  std::optional<std::string> id;
  void* value = nullptr;
  size_t size = 0;
  if (ep->qos != nullptr && dds_qget_userdata(ep->qos, &value, &size) && value != nullptr) {
    id = options_.id_from_user_data(std::string_view{static_cast<const char*>(value), size});
    dds_free(value);
  }
  dds_builtintopic_free_endpoint(ep);
  return id;
}

void LivelinessTracker::on_liveliness_changed(dds_entity_t /*reader*/, const dds_liveliness_changed_status_t st,
                                              void* arg) {
  auto* self = static_cast<LivelinessTracker*>(arg);
  const dds_instance_handle_t h = st.last_publication_handle;
  if (st.alive_count_change > 0) {
    // matched and alive (not_alive 0), or alive again (not_alive -1)
    self->writer_alive(h, self->lookup_user_data_id(h));
  } else if (st.not_alive_count_change > 0) {
    self->writer_not_alive(h, /*removed=*/false);  // lease expired (alive -1)
  } else if (st.alive_count_change < 0) {
    self->writer_not_alive(h, /*removed=*/true);  // removed while alive
  } else if (st.not_alive_count_change < 0) {
    self->writer_removed_while_not_alive(h);
  }
}

void LivelinessTracker::on_subscription_matched(dds_entity_t /*reader*/,
                                                const dds_subscription_matched_status_t st, void* arg) {
  auto* self = static_cast<LivelinessTracker*>(arg);
  if (st.current_count_change > 0) self->writer_known(st.last_publication_handle,
                                                      self->lookup_user_data_id(st.last_publication_handle));
}

void LivelinessTracker::writer_known(dds_instance_handle_t h, const std::optional<std::string>& id) {
  if (!id) return;
  std::lock_guard lock{mutex_};
  auto it = writers_.find(h);
  if (it == writers_.end()) {
    writers_.emplace(h, Writer{*id, false});  // liveliness will say whether it is alive
    return;
  }
  if (!it->second.id.empty()) return;
  if (it->second.alive) {
    set_alive(h, it->second, false);  // re-count it under its id
    it->second.id = *id;
    set_alive(h, it->second, true);
  } else {
    it->second.id = *id;
  }
}

void LivelinessTracker::writer_alive(dds_instance_handle_t h, const std::optional<std::string>& id) {
  std::lock_guard lock{mutex_};
  Writer& w = writers_[h];
  if (w.id.empty() && id) w.id = *id;
  set_alive(h, w, true);
}

void LivelinessTracker::writer_not_alive(dds_instance_handle_t h, bool removed) {
  std::lock_guard lock{mutex_};
  auto it = writers_.find(h);
  if (it == writers_.end()) {
    emit(LivenessChange::kLost, {}, h);  // never seen alive: nothing better to say
    return;
  }
  set_alive(h, it->second, false);
  if (removed) writers_.erase(it);
}

void LivelinessTracker::writer_removed_while_not_alive(dds_instance_handle_t h) {
  std::lock_guard lock{mutex_};
  auto it = writers_.find(h);
  if (it == writers_.end()) return;
  set_alive(h, it->second, false);  // reports kLost if it was (wrongly) believed alive
  writers_.erase(it);
}

void LivelinessTracker::set_alive(dds_instance_handle_t h, Writer& w, bool alive) {
  if (w.alive == alive) return;
  w.alive = alive;
  if (w.id.empty()) {
    emit(alive ? LivenessChange::kSeen : LivenessChange::kLost, {}, h);
    return;
  }
  Peer& p = peers_[w.id];
  if (alive) {
    if (p.alive_writers++ == 0) {
      emit(p.seen ? LivenessChange::kRegained : LivenessChange::kSeen, w.id, h);
      p.seen = true;
    }
  } else if (--p.alive_writers == 0) {
    emit(LivenessChange::kLost, w.id, h);
  }
}

void LivelinessTracker::emit(LivenessChange c, const std::string& id, dds_instance_handle_t h) {
  events_.push_back(LivenessEvent{c, id, h});
  // Setting a guard condition takes only Cyclone's own lock of that condition.
  (void)guard_.trigger();
}

std::vector<LivenessEvent> LivelinessTracker::poll() {
  std::lock_guard lock{mutex_};
  std::vector<LivenessEvent> out(std::make_move_iterator(events_.begin()), std::make_move_iterator(events_.end()));
  events_.clear();
  (void)guard_.take();
  return out;
}

void LivelinessTracker::note_sample(dds_instance_handle_t publication, std::string_view id) {
  if (id.empty()) return;
  {
    std::lock_guard lock{mutex_};
    auto it = writers_.find(publication);
    // Unknown handle: the writer is gone already (a sample taken after its removal; every live
    // writer was reported alive before its first sample arrived). Known id: nothing to learn.
    if (it == writers_.end() || !it->second.id.empty()) return;
  }
  writer_known(publication, std::string{id});
}

bool LivelinessTracker::is_alive(std::string_view id) const {
  std::lock_guard lock{mutex_};
  auto it = peers_.find(id);
  return it != peers_.end() && it->second.alive_writers > 0;
}

std::optional<std::string> LivelinessTracker::id_of(dds_instance_handle_t publication) const {
  std::lock_guard lock{mutex_};
  auto it = writers_.find(publication);
  if (it == writers_.end() || it->second.id.empty()) return std::nullopt;
  return it->second.id;
}

}  // namespace cadre::dds
