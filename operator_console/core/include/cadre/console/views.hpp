// The console's views of a Model, as text (tables, the goal tree, a character map of the
// monitored area) and as JSON (one document per view). Pure functions of the model, so the
// same model gives byte-identical output (golden tests: test/unit/golden/console/).
//
//   std::string t = render_text(View::kMap, model, ViewOptions{.map_width = 60, .map_height = 16});
//   std::string j = render_json(View::kAssignments, model, {});   // one line, no trailing newline
//
// Map legend: '.' monitored area, 'a' 'b' ... PatrolArea subareas (id order), '1'..'9' 'A'..'Z'
// live agents with a pose, 'x' a lost agent, '*' suspicious object, '?' awaiting the operator,
// '!' IED, 'o' inert. y grows upwards. Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "cadre/console/command.hpp"
#include "cadre/console/model.hpp"

namespace cadre::console {

struct ViewOptions {
  int map_width = 60;   // characters inside the frame, >= 4
  int map_height = 16;  // rows inside the frame, >= 2
  std::size_t events = 20;  // the newest N events in the events view (0: all)
  std::vector<std::string> in_flight;  // the status view's commands awaiting an ack
  std::string console_id;              // the status view's sender id
};

[[nodiscard]] std::string render_text(View view, const Model& model, const ViewOptions& options);
[[nodiscard]] std::string render_json(View view, const Model& model, const ViewOptions& options);
// The interactive live view: status line, map, assignments, pending requests, newest events.
[[nodiscard]] std::string render_dashboard(const Model& model, const ViewOptions& options);

// A value as the views show it: polygons as "N pts", points as "(x, y)".
[[nodiscard]] std::string short_value(const reorg::Value& v);

}  // namespace cadre::console
