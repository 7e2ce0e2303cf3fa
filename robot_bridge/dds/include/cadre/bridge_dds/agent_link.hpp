// AgentLink: one robot's presence on DDS (the Execution Component's side of the topics).
// It announces the agent (cadre/agents, MANUAL_BY_PARTICIPANT liveliness, asserted every lease/5
// and the state re-written every lease/2, see services/dds/README.md for why both), follows the
// agent's assignments under the "highest term only" rule, sends the events it is given and
// reports the acks of its own source and incarnation, and publishes object reports
// (cadre/objects). It also keeps the team's announced states (for the area divider) and the
// objects reported so far (for dedupe). No resending and no numbering here: the bridge core's
// Outbox decides what to (re)send and under which incarnation; the link only writes and reads.
//
//   auto link = AgentLink::create({.agent_id = "patroller-1", .types = {"Patroller"}, .domain_id = 7,
//                                  .incarnation = outbox.incarnation()});
//   (*link)->set_state(possesses, pose, status);          // whenever health or pose changes
//   (*link)->send(EventMessage{...});                     // from the outbox, of the link's incarnation
//   LinkUpdate u = *(*link)->poll(now_ms);                // assignments held now, acks
//   if (u.renew_above) { /* outbox.acknowledge(...) renews */ (*link)->set_incarnation(outbox.incarnation()); }
//
// Terms (cadre-reorgd's Raft terms: assignments' and acks' epoch) only grow: a sample of a term
// below the highest seen, of either topic, is an older leader's and is ignored
// (bridge::AckGate). A batch of assignment samples that brings a newer term drops every goal not
// (re)assigned to this agent under it (LinkUpdate::held is the whole set, one term). A disposed
// assignment is withdrawn; one whose writer died is kept until the next leader speaks.
// Acks (bridge::AckGate, robot_bridge/core/include/cadre/bridge/sender.hpp): only those of this
// source count; a refusal of this incarnation is passed up (LinkUpdate::renew_above) for the
// outbox to start a new one; otherwise only a watermark of this incarnation is (LinkUpdate::acked).
// Position uncertainty (issue 13): report(object, sigma_m) remembers the report's 1-sigma
// position uncertainty (the bridge's confirmed detection, ObjectNote::sigma_m), and every later
// event sent whose `object_param` names that object and that has no `sigma_param` goes out with
// it (position_sigma, metres), which the service's object table uses in its association gate;
// without a sigma (0) nothing is added, as old senders do (add_position_sigma).
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/bridge/sender.hpp"
#include "cadre/common/error.hpp"
#include "cadre/reorg/dds/mapping.hpp"

namespace cadre::bridge_dds {

struct LinkConfig {
  std::string agent_id;
  std::vector<std::string> types;
  std::int64_t lease_ms = 500;
  std::uint32_t domain_id = 0;
  std::uint64_t incarnation = 0;  // the sender's (>= 1): Outbox::incarnation()
  std::string object_param = "object";          // the events' parameter naming an object
  std::string sigma_param = "position_sigma";   // the parameter send() adds from report()'s sigma
};

// `event` with `sigma_param` = sigmas[object] added when it is an AppEvent whose `object_param`
// (a string) names an object of `sigmas` with a sigma > 0 and it has no `sigma_param` yet;
// otherwise `event` as it is.
[[nodiscard]] reorg::wire::EventMessage add_position_sigma(const reorg::wire::EventMessage& event,
                                                           const std::map<std::string, double>& sigmas,
                                                           const std::string& object_param,
                                                           const std::string& sigma_param);

struct HeldGoal {
  std::uint64_t goal = 0;
  std::string role;
  std::string goal_class;
  reorg::Params params;
  std::uint64_t epoch = 0;
  bool operator==(const HeldGoal&) const = default;
};

struct LinkUpdate {
  std::map<std::uint64_t, HeldGoal> held;  // what this agent pursues now (one term)
  bool held_changed = false;
  std::uint64_t epoch = 0;                 // the highest term seen (assignments and acks)
  std::uint64_t incarnation = 0;           // the link's; `acked` and `rejected` are of it
  std::optional<std::uint64_t> acked;      // a new ack watermark for this sender's incarnation
  std::vector<std::pair<std::uint64_t, std::string>> rejected;  // seq, reason
  // The service refused this incarnation: start one above this (Outbox::acknowledge with
  // min_incarnation = renew_above), then set_incarnation().
  std::optional<std::uint64_t> renew_above;
  std::vector<std::string> errors;         // samples that failed validation, one line each
  // The other agents' latest announced states (writer alive) and every object reported so far.
  std::map<std::string, reorg::wire::AgentStateMessage> team;
  std::map<std::string, reorg::wire::ObjectReportMessage> objects;
};

class AgentLink {
 public:
  [[nodiscard]] static Result<std::unique_ptr<AgentLink>> create(const LinkConfig& config);
  ~AgentLink();
  AgentLink(const AgentLink&) = delete;
  AgentLink& operator=(const AgentLink&) = delete;

  [[nodiscard]] const std::string& source() const;  // "bridge/<agent id>"
  [[nodiscard]] static std::string source_for(const std::string& agent_id);
  [[nodiscard]] std::uint64_t incarnation() const;
  // The outbox started `incarnation` (above the current one): every event sent under the old one
  // is unregistered and later acks count for the new one only. kInvalidInput if not above.
  [[nodiscard]] Result<void> set_incarnation(std::uint64_t incarnation);
  // The announced state; written at once when it changed, and every lease/2 by poll().
  [[nodiscard]] Result<void> set_state(const std::map<std::string, double>& possesses, const reorg::wire::Pose& pose,
                                       std::uint32_t status, std::int64_t now_ms);
  // kInvalidInput for an event of another incarnation than the link's (nothing written).
  [[nodiscard]] Result<void> send(const reorg::wire::EventMessage& event);
  [[nodiscard]] Result<void> forget(std::uint64_t seq);  // unregister an acknowledged event
  [[nodiscard]] Result<void> forget_through(std::uint64_t watermark);  // every sent seq <= watermark
  // sigma_m: the reported position's 1-sigma uncertainty (m; 0: not estimated), for the events
  // that name the object (see the header comment). The last kMaxSigmas objects' are kept.
  static constexpr std::size_t kMaxSigmas = 1024;
  [[nodiscard]] Result<void> report(const reorg::wire::ObjectReportMessage& object, double sigma_m = 0.0);
  [[nodiscard]] Result<LinkUpdate> poll(std::int64_t now_ms);

  struct Impl;

 private:
  explicit AgentLink(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::bridge_dds
