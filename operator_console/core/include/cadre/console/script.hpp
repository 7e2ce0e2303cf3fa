// What cadre-console --script / --exec decide without DDS: whether a `wait` condition holds on the
// Model, what to say when it does not, which pending identification requests the `autoanswer`
// rules answer, and where a script line is ("FILE:LINE" or "--exec command N") for its errors.
//
//   WaitProgress w = WaitProgress::start(model, cmd);       // remembers the last event seen
//   while (!w.met(model)) poll();                           // then: w.describe(model) on timeout
//   AutoAnswers rules;  rules.add(AutoAnswerCmd{...});
//   for (const auto& [request, ied] : rules.due(model)) send(IdentifyCmd{request.object, ied});
//   std::string where = script_location("demo.script", 7);  // "demo.script:7"
//
// Thread-safety: none; values owned by one thread.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "cadre/console/command.hpp"
#include "cadre/console/model.hpp"

namespace cadre::console {

class WaitProgress {
 public:
  // A wait starting now: events already in the model do not count for kEvent.
  [[nodiscard]] static WaitProgress start(const Model& model, WaitCmd cmd);
  [[nodiscard]] bool met(const Model& model) const;
  // "wait: 2 Active PatrolArea goal(s) (there are 1)", for the timeout error and the result line.
  [[nodiscard]] std::string describe(const Model& model) const;
  [[nodiscard]] const WaitCmd& command() const { return cmd_; }

 private:
  WaitCmd cmd_;
  std::uint64_t after_event_ = 0;  // kEvent: only events numbered above this
};

// The first pending request for `object` ("next": the lowest goal id), skipping `answered`.
[[nodiscard]] std::optional<IdentificationRequest> pending_request(const Model& model, std::string_view object,
                                                                   const std::set<std::uint64_t>& answered = {});

class AutoAnswers {
 public:
  void add(const AutoAnswerCmd& rule);  // `off` drops every rule
  [[nodiscard]] bool empty() const { return rules_.empty(); }
  // The pending requests a rule answers and not yet returned (each request goal once), with
  // the answer (true: ied). A request without a known position matches only rules without `near`.
  [[nodiscard]] std::vector<std::pair<IdentificationRequest, bool>> due(const Model& model);
  // Marks a request answered by other means (an explicit `answer`), so no rule answers it again.
  void answered(std::uint64_t goal) { answered_.insert(goal); }
  [[nodiscard]] const std::set<std::uint64_t>& answered() const { return answered_; }

 private:
  std::vector<AutoAnswerCmd> rules_;
  std::set<std::uint64_t> answered_;
};

// "FILE:LINE" for a --script line (1-based), "--exec command N" when `script` is empty.
[[nodiscard]] std::string script_location(const std::string& script, std::size_t line);

}  // namespace cadre::console
