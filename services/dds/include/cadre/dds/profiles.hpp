// cadre's topics: their names and the QoS every program uses for them (idl/README.md explains
// each choice). Using these keeps writers and readers of different programs compatible.
//
//   auto topic  = Topic<cadre_AgentState>::create(pp, kAgentsTopic, cadre_AgentState_desc,
//                                                 profiles::state_topic());
//   auto writer = Writer<cadre_AgentState>::create(pp, *topic, profiles::liveliness_writer("robot-17", 500ms));
//   auto reader = Reader<cadre_AgentState>::create(pp, *topic);   // the topic QoS is enough
//   auto goals  = Topic<cadre_GoalInstance>::create(pp, kGoalsTopic, cadre_GoalInstance_desc,
//                                                   profiles::owned_topic());
//   auto gw     = Writer<cadre_GoalInstance>::create(pp, *goals, profiles::replica_writer("reorg-a", 20));
//
// Readers need no QoS of their own: reliability, durability, history and ownership are set on
// the topic and inherited; a reader's default liveliness (AUTOMATIC, infinite lease) accepts
// every writer's offer. Thread-safety: pure functions.
#pragma once

#include <chrono>
#include <cstdint>
#include <string_view>

#include "cadre/dds/qos.hpp"

namespace cadre::dds {

inline constexpr std::string_view kAgentsTopic = "cadre/agents";            // AgentState
inline constexpr std::string_view kEventsTopic = "cadre/events";            // Event
inline constexpr std::string_view kGoalsTopic = "cadre/goals";              // GoalInstance
inline constexpr std::string_view kAssignmentsTopic = "cadre/assignments";  // Assignment
inline constexpr std::string_view kCommandsTopic = "cadre/commands";        // OperatorCommand
inline constexpr std::string_view kAcksTopic = "cadre/acks";                // Ack
inline constexpr std::string_view kObjectsTopic = "cadre/objects";          // ObjectReport
inline constexpr std::string_view kReplicasTopic = "cadre/replicas";        // ReplicaStatus
inline constexpr std::string_view kRaftTopic = "cadre/raft";                // RaftMessage

namespace profiles {

inline constexpr Duration kDefaultAgentLease = std::chrono::milliseconds{500};

// agents, objects, replicas: the latest state per key, also for late joiners.
// reliable, transient-local, keep-last 1.
[[nodiscard]] Qos state_topic();
// goals, assignments, acks: state_topic + EXCLUSIVE ownership (the strongest replica's wins).
[[nodiscard]] Qos owned_topic();
// events, commands: every (sender, seq) is its own instance, kept (keep-last 1 each, so all not
// yet unregistered) by the writer for late-joining readers.
[[nodiscard]] Qos queue_topic();
// raft: Raft's messages, one instance per destination; reliable and volatile, keep-last 256 per
// destination (Raft tolerates what is lost; nothing is kept for late joiners, whom Raft catches up).
[[nodiscard]] Qos raft_topic();

// agents, replicas: MANUAL_BY_PARTICIPANT liveliness with `lease` (the owner calls
// Participant::assert_liveliness every lease/5), user_data = id, autodispose off (a dead
// agent's last state stays readable as NOT_ALIVE_NO_WRITERS).
[[nodiscard]] Qos liveliness_writer(std::string_view id, Duration lease = kDefaultAgentLease);
// goals, assignments, acks: ownership strength, user_data = replica id, autodispose off
// (a withdrawn assignment is disposed explicitly; a dead replica's state stays).
[[nodiscard]] Qos replica_writer(std::string_view replica_id, std::int32_t strength);
// events, commands, objects: user_data = sender id, autodispose off (the sender unregisters
// what has been acknowledged).
[[nodiscard]] Qos sender_writer(std::string_view sender_id);

}  // namespace profiles
}  // namespace cadre::dds
