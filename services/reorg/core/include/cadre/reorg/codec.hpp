// JSON encoding of the Control Component's inputs and state: what the journal stores and what
// replicas exchange. Decoding validates everything (types, ranges, names' shape) and never
// throws: a bad document is an Error with the JSON path of the problem.
//
//   nlohmann::json j = encode(Input{AgentLost{AgentId{"p1"}}});
//   Result<Input> back = decode_input(j);           // == the original
//   Result<ControlState> s = decode_state(encode(cc.state()));
//
// Values keep their type: {"int": 3}, {"real": 0.5}, {"string": "A"}, {"bool": true},
// {"point": [x, y]}, {"polygon": [[x, y], ...]}; so a round trip is exact.
// Thread-safety: pure functions.
#pragma once

#include <nlohmann/json.hpp>

#include "cadre/common/error.hpp"
#include "cadre/reorg/control.hpp"

namespace cadre::reorg {

[[nodiscard]] nlohmann::json encode(const Value& v);
[[nodiscard]] nlohmann::json encode(const Params& p);
[[nodiscard]] nlohmann::json encode(const Agent& a);
[[nodiscard]] nlohmann::json encode(const Assignment& a);
[[nodiscard]] nlohmann::json encode(const GoalInstance& g);
[[nodiscard]] nlohmann::json encode(const Input& in);
[[nodiscard]] nlohmann::json encode(const ControlState& s);

[[nodiscard]] Result<Value> decode_value(const nlohmann::json& j);
[[nodiscard]] Result<Params> decode_params(const nlohmann::json& j);
[[nodiscard]] Result<Agent> decode_agent(const nlohmann::json& j);
[[nodiscard]] Result<Assignment> decode_assignment(const nlohmann::json& j);
[[nodiscard]] Result<GoalInstance> decode_goal(const nlohmann::json& j);
[[nodiscard]] Result<Input> decode_input(const nlohmann::json& j);
[[nodiscard]] Result<ControlState> decode_state(const nlohmann::json& j);

}  // namespace cadre::reorg
