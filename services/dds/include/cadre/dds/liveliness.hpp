// LivelinessTracker: which agent (or replica) behind a reader lost its liveliness, and when it
// came back, by id rather than by Cyclone's writer handle.
//
//   auto rd = Reader<cadre_AgentState>::create(pp, agents_topic);
//   auto tracker = LivelinessTracker::attach(pp, rd->handle());   // right after creating the reader
//   ws.attach(tracker.value()->condition(), kLivenessToken);
//   ... on kLivenessToken:
//   for (const LivenessEvent& e : tracker.value()->poll())
//     if (e.change == LivenessChange::kLost) apply(AgentLost{AgentId{e.id}});
//   ... when taking samples, for writers without user_data:
//   tracker.value()->note_sample(s.publication_handle(), s->agent_id);
//
// Where the id comes from, for each writer (publication handle), the first that gives one:
//  1. the writer's user_data (Qos::user_data / profiles::*_writer put the id there), looked up
//     when the writer is first seen (matched or alive), through `id_from_user_data`;
//  2. note_sample(handle, key) from the first valid sample the owner takes from that writer.
// The id is cached per handle when first seen: Cyclone cannot say whose a handle was once the
// writer is gone (dds_get_matched_publication_data returns NULL in the "removed" callback).
//
// Events are per id: kSeen the first time an id has a live writer, kLost when its last live
// writer loses liveliness (not_alive +1) or disappears while alive (alive -1 with not_alive 0:
// graceful delete, or the participant's lease expired first), kRegained when it has a live
// writer again (the same writer resuming, or a new writer with the same id, e.g. a restart).
// A writer whose id is still unknown reports kLost / kSeen with an empty id and its handle.
//
// Callbacks run on Cyclone threads (and inside local writes); they only queue events and
// trigger condition(). The tracker must be destroyed before its participant; destroying it
// detaches the listener and waits for a running callback to finish.
// Thread-safety: poll(), note_sample(), is_alive(), id_of() may be called from any thread.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <dds/dds.h>

#include "cadre/common/error.hpp"
#include "cadre/dds/entity.hpp"
#include "cadre/dds/waitset.hpp"

namespace cadre::dds {

enum class LivenessChange { kSeen, kLost, kRegained };
[[nodiscard]] std::string_view to_string(LivenessChange c);

struct LivenessEvent {
  LivenessChange change = LivenessChange::kSeen;
  std::string id;                         // empty: the writer's id is not known (yet)
  dds_instance_handle_t publication = 0;  // the writer whose change caused the event
};

class LivelinessTracker {
 public:
  struct Options {
    // user_data bytes -> id; nullopt: no id in it. Default: the whole user_data, if not empty.
    std::function<std::optional<std::string>(std::string_view user_data)> id_from_user_data;
  };

  // Installs liveliness-changed and subscription-matched listeners on `reader` (replacing any
  // listener it had), after reading both statuses (their change counters accumulate until read),
  // and takes the writers already matched as alive.
  [[nodiscard]] static Result<std::unique_ptr<LivelinessTracker>> attach(const Participant& participant,
                                                                         dds_entity_t reader, Options options);
  [[nodiscard]] static Result<std::unique_ptr<LivelinessTracker>> attach(const Participant& participant,
                                                                         dds_entity_t reader) {
    return attach(participant, reader, Options{});
  }
  LivelinessTracker(const LivelinessTracker&) = delete;
  LivelinessTracker& operator=(const LivelinessTracker&) = delete;
  ~LivelinessTracker();

  // The events since the last poll, oldest first; clears the condition.
  [[nodiscard]] std::vector<LivenessEvent> poll();
  // Names the writer of a valid sample (ignored when its id is already known, and for a writer
  // that is gone: a sample taken after its removal must not bring it back).
  void note_sample(dds_instance_handle_t publication, std::string_view id);
  [[nodiscard]] bool is_alive(std::string_view id) const;
  [[nodiscard]] std::optional<std::string> id_of(dds_instance_handle_t publication) const;
  // Triggered while events are queued: attach it to a Waitset.
  [[nodiscard]] dds_entity_t condition() const noexcept { return guard_.handle(); }

 private:
  LivelinessTracker(dds_entity_t reader, Options options, GuardCondition guard);
  static void on_liveliness_changed(dds_entity_t reader, const dds_liveliness_changed_status_t status, void* self);
  static void on_subscription_matched(dds_entity_t reader, const dds_subscription_matched_status_t status,
                                      void* self);
  [[nodiscard]] std::optional<std::string> lookup_user_data_id(dds_instance_handle_t h) const;
  // Each takes mutex_ itself; `id` is what lookup_user_data_id found (looked up outside the lock).
  void writer_alive(dds_instance_handle_t h, const std::optional<std::string>& id);
  void writer_not_alive(dds_instance_handle_t h, bool removed);
  void writer_removed_while_not_alive(dds_instance_handle_t h);
  void writer_known(dds_instance_handle_t h, const std::optional<std::string>& id);

  struct Writer {
    std::string id;  // empty: unknown
    bool alive = false;
  };
  struct Peer {
    int alive_writers = 0;
    bool seen = false;
  };
  // With mutex_ held:
  void set_alive(dds_instance_handle_t h, Writer& w, bool alive);
  void emit(LivenessChange c, const std::string& id, dds_instance_handle_t h);

  dds_entity_t reader_;
  Options options_;
  GuardCondition guard_;
  mutable std::mutex mutex_;
  std::map<dds_instance_handle_t, Writer> writers_;
  std::map<std::string, Peer, std::less<>> peers_;
  std::deque<LivenessEvent> events_;
};

}  // namespace cadre::dds
