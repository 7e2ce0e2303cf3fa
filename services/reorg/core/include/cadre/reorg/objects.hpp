// The team's object table: one object per physical thing, whoever reports it. An organization
// names the event its robots raise when they find an object (ObjectPolicy in organization.hpp,
// the organization file's `objects:` section); every such report goes through the table before the goal model
// sees it:
//  - a report naming a known object by the table's id ("object-N", e.g. its carrier saying
//    where it has the object now, or a robot that recognised it) is that object, wherever it
//    is: its position becomes the report's (the object moved) and the report goes no further;
//  - within the gate of a known object (found by any robot, identified, carried or disposed:
//    whatever state its goals are in), it is that object: its position estimate is refined and
//    the report goes no further (no new goal). The gate is `gate_m`, widened to 3 sigma of the
//    combined uncertainty when both the report and the object have one (the report's
//    `sigma_param`, position_sigma: the bridge's confirmed-detection sigma);
//  - the refinement weighs the report against the estimate by their variances when both are
//    known (the estimate at most kMaxWeight times a report), else by report count;
//  - otherwise it is a new object: the table gives it the next id ("object-1", "object-2", ...:
//    unique across robots, role instances and restarts, since the table is replicated state),
//    the report's id parameter is replaced by it, and the goal model creates its goals;
//  - a later event about a known object (`defuse`, raised on its identification goal) gets the
//    table's position estimate, refined by every report since its goals were made (refined()).
// An object is never raised twice: its entry stays (up to kMaxObjects, then the oldest go).
//
//   ObjectTable t{policy};
//   auto r = t.associate(event, "bridge/patroller-1");   // r.merged, or r.event to apply
//
// Deterministic: the same reports in the same order give the same table on every replica.
// Thread-safety: none; one owner.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "cadre/common/error.hpp"
#include "cadre/reorg/goal_tree.hpp"
#include "cadre/reorg/organization.hpp"
#include "cadre/reorg/value.hpp"

namespace cadre::reorg {

struct TrackedObject {
  std::string id;             // "object-N"
  Point position;             // the mean of its reports (the last kMaxWeight count fully)
  double sigma_m = 0.0;       // the estimate's 1-sigma uncertainty (m); 0: not known
  std::uint64_t reports = 0;  // how many reports it has merged (the first included)
  std::string first_reporter;
  std::string last_reporter;
};

class ObjectTable {
 public:
  static constexpr std::size_t kMaxObjects = 16'384;
  static constexpr std::uint64_t kMaxWeight = 20;  // a position estimate follows a moved object
  static constexpr double kMinSigma = 0.02;         // an estimate's sigma never falls below this (m)
  static constexpr double kGateSigmas = 3.0;        // the gate's width in combined sigmas

  ObjectTable() = default;
  explicit ObjectTable(std::optional<ObjectPolicy> policy) : policy_(std::move(policy)) {}

  struct Association {
    bool merged = false;        // a known object: apply nothing
    std::string object;         // the table's id of the object
    std::optional<AppEvent> event;  // not merged: the report to apply, its id parameter replaced
    std::string log;            // one line saying what happened
  };
  // Whether `e` is an object report under the policy (and so goes through associate()).
  [[nodiscard]] bool is_report(const AppEvent& e) const { return policy_ && e.cls == policy_->report; }
  // A report lacking a point position, or with a sigma that is not a finite number >= 0, is
  // not associated: kInvalidInput (the input is rejected). The sigma parameter is removed from
  // the event passed on.
  [[nodiscard]] Result<Association> associate(const AppEvent& report, const std::string& reporter);

  // Another event about a known object (its id parameter names one: "object-N", as the goals
  // made from its report carry it, e.g. `defuse` raised on its identification goal): the same
  // event with the position parameter set to the table's estimate, which later reports refined
  // after the goals were made. Nothing for any other event.
  [[nodiscard]] std::optional<AppEvent> refined(const AppEvent& e) const;

  [[nodiscard]] const std::map<std::uint64_t, TrackedObject>& objects() const { return objects_; }
  // Whether `id` ("object-N") names an object the table holds.
  [[nodiscard]] bool contains(std::string_view id) const { return find(id) != nullptr; }
  [[nodiscard]] std::uint64_t merged() const { return merged_; }
  [[nodiscard]] const std::optional<ObjectPolicy>& policy() const { return policy_; }

  // Snapshots: the table as JSON, and back (checked: ids, positions, counters).
  [[nodiscard]] nlohmann::json encode() const;
  [[nodiscard]] static Result<ObjectTable> decode(std::optional<ObjectPolicy> policy, const nlohmann::json& j);
  // Folded into the state digest.
  [[nodiscard]] std::string digest_text() const;

 private:
  [[nodiscard]] const TrackedObject* find(std::string_view id) const;
  std::optional<ObjectPolicy> policy_;
  std::map<std::uint64_t, TrackedObject> objects_;  // by number, oldest first
  std::uint64_t next_ = 1;
  std::uint64_t merged_ = 0;
};

}  // namespace cadre::reorg
