#include "cadre/can/payload_bus.hpp"

#include <cmath>
#include <set>

#include <fmt/format.h>

#include "cadre/can/frame.hpp"
#include "cadre/can/text_format.hpp"

namespace cadre::can {

std::string_view to_string(PayloadKind kind) {
  switch (kind) {
    case PayloadKind::kTraceDetector: return "trace detector";
    case PayloadKind::kGripper: return "gripper";
  }
  return "unknown";
}

std::string_view capability_of(PayloadKind kind) {
  switch (kind) {
    case PayloadKind::kTraceDetector: return kExplosiveDeviceDetection;
    case PayloadKind::kGripper: return kExplosiveDeviceDisposal;
  }
  return {};
}

PayloadBusConfig default_payload_config() {
  return PayloadBusConfig{{
      {PayloadKind::kTraceDetector, kDefaultTraceDetectorNode, std::chrono::milliseconds{100}, 3,
       std::chrono::milliseconds{0}},
      {PayloadKind::kGripper, kDefaultGripperNode, std::chrono::milliseconds{100}, 3, std::chrono::milliseconds{0}},
  }};
}

Result<void> validate(const PayloadBusConfig& config) {
  std::set<std::uint8_t> ids;
  std::set<PayloadKind> kinds;
  for (const auto& n : config.nodes) {
    if (!is_valid_node(n.id)) return fail(ErrorCode::kInvalidInput, "{} node id {} outside 1..127", to_string(n.kind), n.id.value);
    if (!ids.insert(n.id.value).second) return fail(ErrorCode::kInvalidInput, "node id 0x{:02X} used twice", n.id.value);
    if (!kinds.insert(n.kind).second) return fail(ErrorCode::kInvalidInput, "more than one {} node", to_string(n.kind));
    if (n.heartbeat_period.count() <= 0) {
      return fail(ErrorCode::kInvalidInput, "{} node 0x{:02X}: heartbeat period must be positive", to_string(n.kind),
                  n.id.value);
    }
    if (n.missed_heartbeats < 1) {
      return fail(ErrorCode::kInvalidInput, "{} node 0x{:02X}: missed_heartbeats must be at least 1", to_string(n.kind),
                  n.id.value);
    }
    if (n.lapse_grace.count() < 0 || n.lapse_grace > std::chrono::minutes{1}) {
      return fail(ErrorCode::kInvalidInput, "{} node 0x{:02X}: lapse_grace must be in 0..60000 ms", to_string(n.kind),
                  n.id.value);
    }
  }
  return {};
}

Result<PayloadBus> PayloadBus::create(FrameStream& stream, PayloadBusConfig config) {
  if (auto ok = validate(config); !ok) return std::unexpected(ok.error());
  return PayloadBus(stream, std::move(config));
}

PayloadBus::PayloadBus(FrameStream& stream, PayloadBusConfig config) : stream_(&stream) {
  for (auto& n : config.nodes) nodes_.push_back(Node{n, {}, {}, false, false, 0, 0.0});
}

Result<void> PayloadBus::send_nmt_all(NmtCommand command) {
  for (const auto& n : nodes_) {
    if (auto ok = stream_->send(encode_nmt(command, n.config.id)); !ok) {
      return fail(ok.error().code, "NMT {} to {} node 0x{:02X}: {}", to_string(command), to_string(n.config.kind),
                  n.config.id.value, ok.error().message);
    }
  }
  return {};
}

Result<void> PayloadBus::start(TimePoint /*now*/) {
  started_ = true;
  return send_nmt_all(NmtCommand::kStart);
}

Result<void> PayloadBus::stop(TimePoint /*now*/) {
  started_ = false;
  return send_nmt_all(NmtCommand::kStop);
}

PayloadBus::Node* PayloadBus::find(NodeId id) {
  for (auto& n : nodes_) {
    if (n.config.id == id) return &n;
  }
  return nullptr;
}

PayloadBus::Node* PayloadBus::find(PayloadKind kind) {
  for (auto& n : nodes_) {
    if (n.config.kind == kind) return &n;
  }
  return nullptr;
}

bool PayloadBus::alive(const Node& n, TimePoint now) const {
  if (!n.last_heartbeat) return false;
  return now - *n.last_heartbeat <= n.config.heartbeat_period * n.config.missed_heartbeats;
}

bool PayloadBus::held(const Node& n, TimePoint now) const {
  if (!n.last_heartbeat) return false;
  return now - *n.last_heartbeat <= n.config.heartbeat_period * n.config.missed_heartbeats + n.config.lapse_grace;
}

void PayloadBus::problem(std::uint64_t& counter, std::string text) {
  ++counter;
  last_problem_ = std::move(text);
}

void PayloadBus::handle(const can_frame& f, TimePoint now, BusUpdate& update) {
  ++counters_.frames;
  if (is_error_frame(f)) {
    auto e = decode_error_frame(f);
    update.bus_errors.push_back(e.text);
    problem(counters_.bus_errors, "CAN bus error: " + e.text);
    return;
  }
  const auto cob = split_cob_id(f.can_id);
  Node* node = cob ? find(cob->node) : nullptr;
  if (!cob || node == nullptr || cob->function == FunctionCode::kNmt || cob->function == FunctionCode::kRpdo1) {
    // Not from a configured node (NMT and RPDOs are the host's own traffic, seen on a shared bus).
    problem(counters_.unknown_cob_id, fmt::format("ignored frame {} (no configured node sends it)", format_frame(f)));
    return;
  }
  const auto data = payload(f);
  const auto kind = to_string(node->config.kind);
  switch (cob->function) {
    case FunctionCode::kHeartbeat: {
      auto state = decode_heartbeat(data);
      if (!state) {
        problem(counters_.malformed, fmt::format("{} node 0x{:02X}: {}", kind, node->config.id.value, state.error().message));
        return;
      }
      ++counters_.heartbeats;
      node->last_heartbeat = now;
      node->state = *state;
      if (*state == NmtState::kBootUp && started_) {
        // The node (re)booted: it waits in pre-operational until told to start.
        ++counters_.restarts;
        if (auto ok = stream_->send(encode_nmt(NmtCommand::kStart, node->config.id)); !ok) {
          problem(counters_.receive_errors, "NMT start after boot-up: " + ok.error().message);
        }
      }
      return;
    }
    case FunctionCode::kEmcy: {
      auto emcy = decode_emcy(data);
      if (!emcy) {
        problem(counters_.malformed, fmt::format("{} node 0x{:02X}: {}", kind, node->config.id.value, emcy.error().message));
        return;
      }
      ++counters_.emergencies;
      node->emcy_fault = emcy->error_code != kEmcyErrorReset;
      update.emergencies.push_back(NodeEmergency{node->config.id, *emcy});
      return;
    }
    case FunctionCode::kTpdo1: {
      if (node->state != NmtState::kOperational) {
        problem(counters_.not_operational,
                fmt::format("{} node 0x{:02X}: PDO dropped, node not operational", kind, node->config.id.value));
        return;
      }
      if (node->config.kind == PayloadKind::kTraceDetector) {
        auto r = decode_trace_reading(data);
        if (!r) {
          problem(counters_.malformed, fmt::format("node 0x{:02X}: {}", node->config.id.value, r.error().message));
          return;
        }
        node->fault = r->fault();
        last_trace_ = *r;
        update.traces.push_back(*r);
      } else {
        auto s = decode_gripper_status(data);
        if (!s) {
          problem(counters_.malformed, fmt::format("node 0x{:02X}: {}", node->config.id.value, s.error().message));
          return;
        }
        node->fault = s->fault();
        last_gripper_ = *s;
        update.gripper.push_back(*s);
      }
      ++counters_.pdos;
      return;
    }
    case FunctionCode::kNmt:
    case FunctionCode::kRpdo1: return;  // handled above
  }
}

BusUpdate PayloadBus::step(TimePoint now) {
  BusUpdate update;
  for (int i = 0; i < kMaxFramesPerStep; ++i) {
    auto got = stream_->receive(std::chrono::milliseconds{0});
    if (!got) {
      if (got.error().code == ErrorCode::kInvalidInput) {  // one bad record, consumed; keep going
        problem(counters_.malformed, got.error().message);
        continue;
      }
      ++counters_.receive_errors;
      last_problem_ = got.error().message;
      update.stream_error = got.error();
      break;
    }
    if (!*got) break;
    handle(**got, now, update);
  }
  for (auto& n : nodes_) {
    const bool is_alive = held(n, now);
    const bool operational = n.state == NmtState::kOperational;
    const bool fault = n.fault || n.emcy_fault;
    const double value = is_alive && operational && !fault ? 1.0 : 0.0;
    if (value != n.capability) {
      std::string reason;
      if (value == 1.0) {
        reason = "operational, heartbeat present";
      } else if (!is_alive) {
        reason = fmt::format("heartbeat lost (none for {} periods of {} ms + {} ms grace)", n.config.missed_heartbeats,
                             n.config.heartbeat_period.count(), n.config.lapse_grace.count());
      } else if (!operational) {
        reason = fmt::format("node {}", n.state ? to_string(*n.state) : "silent");
      } else {
        reason = "fault reported";
      }
      update.capability_changes.push_back(CapabilityChange{std::string(capability_of(n.config.kind)), value,
                                                           fmt::format("{} node 0x{:02X}: {}", to_string(n.config.kind),
                                                                       n.config.id.value, reason)});
      n.capability = value;
    }
  }
  return update;
}

Result<PayloadBus::Node*> PayloadBus::ready(PayloadKind kind, TimePoint now) {
  Node* n = find(kind);
  if (n == nullptr) return fail(ErrorCode::kNotFound, "no {} node is configured on this bus", to_string(kind));
  if (!held(*n, now) || n->state != NmtState::kOperational) {
    return fail(ErrorCode::kConflict, "{} node 0x{:02X} is not operational ({})", to_string(kind), n->config.id.value,
                !held(*n, now) ? std::string_view("no heartbeat") : to_string(*n->state));
  }
  return n;
}

Result<std::uint8_t> PayloadBus::send_trace(TraceCommand command, TimePoint now) {
  auto n = ready(PayloadKind::kTraceDetector, now);
  if (!n) return std::unexpected(n.error());
  command.sequence = (*n)->next_sequence;
  const auto bytes = encode(command);
  if (auto ok = stream_->send(make_frame(cob_id(FunctionCode::kRpdo1, (*n)->config.id), bytes)); !ok) {
    return std::unexpected(ok.error());
  }
  return (*n)->next_sequence++;
}

Result<std::uint8_t> PayloadBus::request_sample(TimePoint now) {
  return send_trace(TraceCommand{TraceCommandKind::kSample, 0, 0, 0}, now);
}

Result<std::uint8_t> PayloadBus::request_sample_at(double x_m, double y_m, TimePoint now) {
  auto to_dm = [](double m) -> std::optional<std::int16_t> {
    const double dm = std::round(m * 10.0);
    if (!std::isfinite(dm) || dm < -32768.0 || dm > 32767.0) return std::nullopt;
    return static_cast<std::int16_t>(dm);
  };
  const auto x = to_dm(x_m);
  const auto y = to_dm(y_m);
  if (!x || !y) {
    return fail(ErrorCode::kInvalidInput, "sample position ({}, {}) m outside +-3276.7 m", x_m, y_m);
  }
  return send_trace(TraceCommand{TraceCommandKind::kSampleAt, 0, *x, *y}, now);
}

Result<std::uint8_t> PayloadBus::request_self_test(TimePoint now) {
  return send_trace(TraceCommand{TraceCommandKind::kSelfTest, 0, 0, 0}, now);
}

Result<std::uint8_t> PayloadBus::command_gripper(GripperCommandKind kind, std::uint8_t force_pct, TimePoint now) {
  if (force_pct > 100) return fail(ErrorCode::kInvalidInput, "gripper force {} % above 100", force_pct);
  auto n = ready(PayloadKind::kGripper, now);
  if (!n) return std::unexpected(n.error());
  const auto bytes = encode(GripperCommand{kind, force_pct, (*n)->next_sequence});
  if (auto ok = stream_->send(make_frame(cob_id(FunctionCode::kRpdo1, (*n)->config.id), bytes)); !ok) {
    return std::unexpected(ok.error());
  }
  return (*n)->next_sequence++;
}

double PayloadBus::capability(std::string_view name) const {
  for (const auto& n : nodes_) {
    if (capability_of(n.config.kind) == name) return n.capability;
  }
  return 0.0;
}

std::vector<NodeHealth> PayloadBus::health(TimePoint now) const {
  std::vector<NodeHealth> out;
  for (const auto& n : nodes_) {
    out.push_back(NodeHealth{n.config.kind, n.config.id, n.state, n.last_heartbeat, alive(n, now),
                             n.fault || n.emcy_fault, n.capability});
  }
  return out;
}

}  // namespace cadre::can
