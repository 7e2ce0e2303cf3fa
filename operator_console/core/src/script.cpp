#include "cadre/console/script.hpp"

#include <cmath>

#include <fmt/format.h>

namespace cadre::console {

namespace {

std::size_t achieved_of(const Model& model, std::string_view goal_class) {
  std::size_t n = 0;
  for (const auto& [id, g] : model.goals()) {
    if (g.goal.cls.value() == goal_class && g.goal.state == reorg::GoalState::kAchieved) ++n;
  }
  return n;
}

std::uint64_t last_event(const Model& model) { return model.events().empty() ? 0 : model.events().back().n; }

}  // namespace

WaitProgress WaitProgress::start(const Model& model, WaitCmd cmd) {
  WaitProgress w;
  w.cmd_ = std::move(cmd);
  w.after_event_ = last_event(model);
  return w;
}

bool WaitProgress::met(const Model& model) const {
  switch (cmd_.what) {
    case WaitCmd::What::kActive: return model.active_of(cmd_.goal_class).size() >= cmd_.count;
    case WaitCmd::What::kAchieved: return achieved_of(model, cmd_.goal_class) >= cmd_.count;
    case WaitCmd::What::kRequest: return pending_request(model, cmd_.text.empty() ? "next" : cmd_.text).has_value();
    case WaitCmd::What::kObjects: return model.objects().size() >= cmd_.count;
    case WaitCmd::What::kEvent:
      for (auto it = model.events().rbegin(); it != model.events().rend() && it->n > after_event_; ++it) {
        if (it->text.find(cmd_.text) != std::string::npos) return true;
      }
      return false;
  }
  return false;
}

std::string WaitProgress::describe(const Model& model) const {
  switch (cmd_.what) {
    case WaitCmd::What::kActive:
      return fmt::format("{} Active {} goal(s) (there are {})", cmd_.count, cmd_.goal_class,
                         model.active_of(cmd_.goal_class).size());
    case WaitCmd::What::kAchieved:
      return fmt::format("{} achieved {} goal(s) (there are {})", cmd_.count, cmd_.goal_class,
                         achieved_of(model, cmd_.goal_class));
    case WaitCmd::What::kRequest: {
      const auto n = model.requests().size();
      return cmd_.text.empty() ? fmt::format("an identification request ({} pending)", n)
                               : fmt::format("an identification request for {} ({} pending for other objects)",
                                             cmd_.text, n);
    }
    case WaitCmd::What::kObjects:
      return fmt::format("{} object(s) (there are {})", cmd_.count, model.objects().size());
    case WaitCmd::What::kEvent:
      return fmt::format("an event containing '{}'", cmd_.text);
  }
  return "?";
}

std::optional<IdentificationRequest> pending_request(const Model& model, std::string_view object,
                                                     const std::set<std::uint64_t>& answered) {
  for (auto& r : model.requests()) {  // in goal id order
    if (answered.contains(r.goal)) continue;
    if (object == "next" || r.object == object) return r;
  }
  return std::nullopt;
}

void AutoAnswers::add(const AutoAnswerCmd& rule) {
  if (rule.off) {
    rules_.clear();
  } else {
    rules_.push_back(rule);
  }
}

std::vector<std::pair<IdentificationRequest, bool>> AutoAnswers::due(const Model& model) {
  std::vector<std::pair<IdentificationRequest, bool>> out;
  if (rules_.empty()) return out;
  for (auto& r : model.requests()) {
    if (answered_.contains(r.goal)) continue;
    for (const auto& rule : rules_) {
      if (rule.near) {
        if (!r.position) continue;
        if (std::hypot(r.position->x - rule.near->x, r.position->y - rule.near->y) > rule.radius_m) continue;
      }
      answered_.insert(r.goal);
      out.emplace_back(r, rule.ied);
      break;
    }
  }
  return out;
}

std::string script_location(const std::string& script, std::size_t line) {
  if (script.empty()) return fmt::format("--exec command {}", line);
  return fmt::format("{}:{}", script, line);
}

}  // namespace cadre::console
