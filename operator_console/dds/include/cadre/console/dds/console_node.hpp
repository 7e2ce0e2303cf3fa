// ConsoleNode: the operator console on Cyclone DDS. It feeds a console Model from cadre/agents,
// goals, assignments, objects, replicas and acks, announces the console's own agent (optional),
// and sends the operator's commands on cadre/commands, one at a time, each re-written every
// resend interval until an Ack covers it (then unregistered), like the test agent's events.
//
//   Model model{"laptop", now_ms()};
//   auto id = ConsoleId::acquire(console_lock_dir(), default_console_id(user, host), false);  // identity.hpp
//   auto node = ConsoleNode::create(NodeConfig{.console_id = id->id(), .agent_id = "laptop"}, model);
//   std::uint64_t n = (*node)->submit(*plan(model, cmd, "monitor rect 0 0 9 9"));
//   while (!(*node)->outcome(n)) { (void)(*node)->poll(now_ms()); sleep(20ms); }
//
// Exactly once (cadre/bridge/sender.hpp, the rules every sender shares): the console id is
// stable across runs and each run is a new incarnation (NodeConfig::incarnation, by default the
// UTC ms at create()), numbering its commands 1, 2, 3, ... Acks count only for this console id and
// incarnation, and only of the highest term seen. An ack that refuses the incarnation
// (min_incarnation) starts a new one above it: the commands not yet acknowledged (not applied)
// are renumbered from 1 in order and sent again, and the model notes it (EventKind::kIncarnation).
// submit() returns a number of this run that never changes (outcome(), in_flight() and the notes
// use it); it is the wire seq until a renewal renumbers the wire seqs.
//
// Why one command in flight: an Ack carries the watermark and only the *last* rejected seq;
// with several commands in flight a rejection could be hidden by a later one. Commands
// submitted meanwhile wait in order (shown by in_flight()); nothing is queued while no primary
// is reachable unless the caller submits anyway (the app refuses instead, see its README).
//
// Epochs: goals and assignments older than the highest epoch seen are ignored (Model), acks
// older than the highest ack term (the AckGate).
// The console's agent announces NodeConfig's types, possesses and pose (nullopt: (0, 0, 0), and
// the model is told it has none, so the map leaves it out).
// Area division (the model's vocabulary, console.divide; the IED organization's names in
// parentheses): when the console's agent is assigned a divide.goal (DivideArea) it splits the
// goal's area into strips (divide_parts, or one per live agent that possesses every capability of
// the divide.workers role: Patroller), raises one divide.event (patrol) per strip and then reports
// the goal achieved, all as commands (kRaise, kAchieved). Without NodeConfig::divide it announces
// divide.capability (AreaDivisionAlgorithm) as 0 and divides nothing.
// Thread-safety: one thread.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/console/model.hpp"

namespace cadre::console::dds {

struct NodeConfig {
  std::string console_id;  // the sender of commands: stable, one running console each (ConsoleId)
  std::uint64_t incarnation = 0;  // this run's; 0: bridge::next_incarnation(UTC ms now) at create()
  std::string agent_id;    // the console's agent; "" announces none (an observer)
  std::vector<std::string> agent_types;        // its types (the app: the vocabulary's agent_type)
  std::map<std::string, double> possesses;     // its capabilities (the app: that type's possesses)
  std::optional<Pose> pose;                    // where it is (--pose); nullopt: none (announced 0, 0, 0)
  bool divide = true;            // keep the divide capability and divide assigned areas
  std::size_t divide_parts = 0;  // 0: one strip per live agent able to patrol (at least 1)
  std::int64_t lease_ms = 500;
  std::int64_t resend_ms = 500;
  std::uint32_t domain_id = 0;
};

struct Outcome {
  std::uint64_t seq = 0;  // submit()'s number
  std::string note;
  bool rejected = false;
  std::string reason;
};

class ConsoleNode {
 public:
  [[nodiscard]] static Result<std::unique_ptr<ConsoleNode>> create(const NodeConfig& config, Model& model);
  ~ConsoleNode();
  ConsoleNode(const ConsoleNode&) = delete;
  ConsoleNode& operator=(const ConsoleNode&) = delete;

  // Takes every sample into the model (then Model::settle), asserts liveliness, writes the
  // agent state every lease/2, sends the next queued command, resends the one in flight.
  [[nodiscard]] Result<void> poll(std::int64_t now_ms);
  // Queues a command; its number in this run (see above).
  std::uint64_t submit(Outgoing out);
  // Once acknowledged: applied or rejected. Kept until taken by take_outcomes().
  [[nodiscard]] std::optional<Outcome> outcome(std::uint64_t seq) const;
  [[nodiscard]] std::vector<Outcome> take_outcomes();
  // "#seq note (sent|queued)" for every command not yet acknowledged.
  [[nodiscard]] std::vector<std::string> in_flight() const;
  [[nodiscard]] const std::string& console_id() const;
  [[nodiscard]] std::uint64_t incarnation() const;

  struct Impl;

 private:
  explicit ConsoleNode(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace cadre::console::dds
