#include "cadre/can_emulator/payload_nodes.hpp"

#include <algorithm>
#include <cmath>

#include "cadre/can/frame.hpp"

namespace cadre::can_emulator {

using can::FunctionCode;
using can::NmtCommand;

// --- EmulatedNode ----------------------------------------------------------------------------

EmulatedNode::EmulatedNode(NodeId id, std::chrono::milliseconds heartbeat_period)
    : id_(id), heartbeat_period_(heartbeat_period) {
  CADRE_EXPECTS(can::is_valid_node(id));
  CADRE_EXPECTS(heartbeat_period.count() > 0);
}

void EmulatedNode::emit(std::vector<can_frame>& out, const can_frame& frame) const {
  if (!silent_) out.push_back(frame);
}

void EmulatedNode::enter(NmtState state, TimePoint now, std::vector<can_frame>& out) {
  state_ = state;
  emit(out, can::encode_heartbeat(id_, state_));
  next_heartbeat_ = now + heartbeat_period_;
}

void EmulatedNode::receive(const can_frame& frame, TimePoint now, std::vector<can_frame>& out) {
  if (silent_ || !booted_) return;  // a cut wire / not powered yet
  if (frame.can_id == 0x000) {
    auto nmt = can::decode_nmt(can::payload(frame));
    if (!nmt) {
      count_malformed();
      return;
    }
    if (nmt->target != can::kAllNodes && nmt->target != id_) return;
    switch (nmt->command) {
      case NmtCommand::kStart: enter(NmtState::kOperational, now, out); break;
      case NmtCommand::kStop: enter(NmtState::kStopped, now, out); break;
      case NmtCommand::kEnterPreOperational: enter(NmtState::kPreOperational, now, out); break;
      case NmtCommand::kResetNode:
        on_reset();
        [[fallthrough]];
      case NmtCommand::kResetCommunication:
        emit(out, can::encode_heartbeat(id_, NmtState::kBootUp));
        enter(NmtState::kPreOperational, now, out);
        break;
    }
    return;
  }
  if (frame.can_id == can::cob_id(FunctionCode::kRpdo1, id_)) {
    if (state_ == NmtState::kOperational) on_rpdo(can::payload(frame), now, out);
    return;
  }
  // Anything else is other nodes' traffic.
}

void EmulatedNode::tick(TimePoint now, std::vector<can_frame>& out) {
  if (!booted_) {
    booted_ = true;
    // Power-on: boot-up, then pre-operational (a node waits for NMT start).
    emit(out, can::encode_heartbeat(id_, NmtState::kBootUp));
    enter(NmtState::kPreOperational, now, out);
  }
  if (was_silent_ && !silent_) next_heartbeat_ = now;  // the wire is back: speak at once
  was_silent_ = silent_;
  on_tick(now, state_ == NmtState::kOperational, out);
  if (now >= next_heartbeat_) {
    emit(out, can::encode_heartbeat(id_, state_));
    next_heartbeat_ = now + heartbeat_period_;
  }
}

// --- TraceDetectorEmulator -------------------------------------------------------------------

TraceDetectorEmulator::TraceDetectorEmulator(TraceDetectorConfig config, TraceSceneFn scene)
    : EmulatedNode(config.id, config.heartbeat_period), config_(config), scene_(std::move(scene)) {
  CADRE_EXPECTS(config.background_ppb <= config.peak_ppb);
}

void TraceDetectorEmulator::set_fault(std::uint8_t bits) {
  const std::uint8_t fault = bits == 0 ? std::uint8_t{0} : static_cast<std::uint8_t>((bits & can::kTraceKnownStatus) | can::kTraceFault);
  if (fault != fault_) pending_emcy_fault_ = fault;
  fault_ = fault;
}

void TraceDetectorEmulator::on_reset() {
  samples_ = 0;
  last_request_.reset();
  if (fault_ != 0) pending_emcy_fault_ = fault_;  // a hardware fault survives a reset
}

void TraceDetectorEmulator::on_rpdo(std::span<const std::uint8_t> data, TimePoint /*now*/,
                                    std::vector<can_frame>& out) {
  auto command = can::decode_trace_command(data);
  if (!command) {
    count_malformed();
    return;
  }
  if (command->kind == can::TraceCommandKind::kIdle) return;

  SampleRequest request;
  request.sequence = command->sequence;
  if (command->kind == can::TraceCommandKind::kSampleAt) {
    request.x_m = command->x_dm / 10.0;
    request.y_m = command->y_dm / 10.0;
  }
  ++samples_;
  last_request_ = request;

  can::TraceReading r;
  r.sequence = command->sequence;
  r.sample_count = static_cast<std::uint8_t>(samples_ & 0xFF);
  r.temperature_c = config_.temperature_c;
  if (fault_ != 0) {
    r.status = fault_;
  } else if (command->kind == can::TraceCommandKind::kSelfTest) {
    r.concentration_ppb = config_.background_ppb;
    r.confidence_pct = 100;
    r.status = can::kTraceSelfTestOk;
  } else {
    const TraceScene scene = scene_ ? scene_(request) : TraceScene{};
    if (scene.ied_within_reach) {
      const double strength = std::clamp(std::isfinite(scene.strength) ? scene.strength : 0.0, 0.0, 1.0);
      const double span = static_cast<double>(config_.peak_ppb - config_.background_ppb);
      r.concentration_ppb = static_cast<std::uint16_t>(config_.background_ppb + std::lround(span * strength));
      r.alarm = r.concentration_ppb >= config_.alarm_ppb ? can::TraceAlarm::kAlarm : can::TraceAlarm::kTrace;
      r.confidence_pct = 90;
      if (strength >= 1.0) r.status = can::kTraceSaturated;
    } else {
      r.concentration_ppb = config_.background_ppb;
      r.alarm = can::TraceAlarm::kNone;
      r.confidence_pct = 95;
    }
  }
  emit(out, can::make_frame(can::cob_id(FunctionCode::kTpdo1, id()), can::encode(r)));
}

void TraceDetectorEmulator::on_tick(TimePoint /*now*/, bool /*operational*/, std::vector<can_frame>& out) {
  if (pending_emcy_fault_ && !silent() && state() != NmtState::kStopped) {
    can::Emergency e;
    e.error_code = *pending_emcy_fault_ != 0 ? can::kEmcySensor : can::kEmcyErrorReset;
    e.error_register = *pending_emcy_fault_ != 0 ? std::uint8_t{0x01} : std::uint8_t{0x00};
    e.vendor[0] = *pending_emcy_fault_;
    emit(out, can::encode_emcy(id(), e));
    pending_emcy_fault_.reset();
  }
}

// --- GripperEmulator -------------------------------------------------------------------------

GripperEmulator::GripperEmulator(GripperConfig config)
    : EmulatedNode(config.id, config.heartbeat_period),
      config_(config),
      position_pct_(std::min<double>(config.initial_position_pct, 100.0)),
      target_pct_(position_pct_),
      state_(position_pct_ >= 100.0 ? can::GripperState::kOpen : can::GripperState::kIdle) {
  CADRE_EXPECTS(config.speed_pct_per_s > 0.0);
  CADRE_EXPECTS(config.status_period.count() > 0);
}

can::GripperStatus GripperEmulator::status() const {
  can::GripperStatus s;
  s.state = state_;
  s.position_pct = static_cast<std::uint8_t>(std::clamp(std::lround(position_pct_), 0L, 100L));
  if (state_ == can::GripperState::kHolding) {
    s.force_dn = static_cast<std::uint16_t>(std::lround(config_.rated_force_n * 10.0 * force_pct_ / 100.0));
  }
  s.sequence = sequence_;
  s.faults = faults_;
  return s;
}

void GripperEmulator::set_fault(std::uint8_t bits) {
  const auto faults = static_cast<std::uint8_t>(bits & can::kGripperKnownFaults);
  if (faults != faults_) pending_emcy_fault_ = faults;
  faults_ = faults;
  if (faults_ != 0) {
    state_ = can::GripperState::kFault;
    target_pct_ = position_pct_;
  } else if (state_ == can::GripperState::kFault) {
    state_ = can::GripperState::kIdle;
  }
}

void GripperEmulator::on_reset() {
  target_pct_ = position_pct_;
  force_pct_ = 0;
  sequence_ = 0;
  if (faults_ == 0) state_ = can::GripperState::kIdle;
  if (faults_ != 0) pending_emcy_fault_ = faults_;
}

void GripperEmulator::publish(std::vector<can_frame>& out, TimePoint now) {
  emit(out, can::make_frame(can::cob_id(FunctionCode::kTpdo1, id()), can::encode(status())));
  published_state_ = state_;
  next_status_ = now + config_.status_period;
}

void GripperEmulator::on_rpdo(std::span<const std::uint8_t> data, TimePoint now, std::vector<can_frame>& out) {
  auto command = can::decode_gripper_command(data);
  if (!command) {
    count_malformed();
    return;
  }
  if (faults_ != 0) {  // refused: the status shows the fault and the old sequence
    publish(out, now);
    return;
  }
  sequence_ = command->sequence;
  force_pct_ = command->force_pct;
  switch (command->kind) {
    case can::GripperCommandKind::kStop:
      target_pct_ = position_pct_;
      force_pct_ = 0;
      state_ = can::GripperState::kIdle;
      break;
    case can::GripperCommandKind::kOpen:
      target_pct_ = 100.0;
      state_ = position_pct_ >= 100.0 ? can::GripperState::kOpen : can::GripperState::kOpening;
      break;
    case can::GripperCommandKind::kClose:
      target_pct_ = object_pct_ && position_pct_ >= *object_pct_ ? *object_pct_ : 0.0;
      state_ = can::GripperState::kClosing;
      break;
    case can::GripperCommandKind::kHold:
      target_pct_ = position_pct_;
      state_ = can::GripperState::kHolding;
      break;
  }
  publish(out, now);
}

void GripperEmulator::on_tick(TimePoint now, bool operational, std::vector<can_frame>& out) {
  const double dt_s = last_tick_ ? std::chrono::duration<double>(now - *last_tick_).count() : 0.0;
  last_tick_ = now;
  if (faults_ == 0 && dt_s > 0.0 && position_pct_ != target_pct_) {
    const double travel = config_.speed_pct_per_s * dt_s;
    position_pct_ = position_pct_ < target_pct_ ? std::min(target_pct_, position_pct_ + travel)
                                                : std::max(target_pct_, position_pct_ - travel);
  }
  if (position_pct_ == target_pct_) {
    if (state_ == can::GripperState::kOpening) state_ = can::GripperState::kOpen;
    if (state_ == can::GripperState::kClosing) {
      state_ = object_pct_ && target_pct_ > 0.0 && target_pct_ == *object_pct_ ? can::GripperState::kHolding
                                                                                : can::GripperState::kClosed;
    }
  }
  if (pending_emcy_fault_ && !silent() && state() != NmtState::kStopped) {
    can::Emergency e;
    e.error_code = *pending_emcy_fault_ != 0 ? can::kEmcyCurrent : can::kEmcyErrorReset;
    e.error_register = *pending_emcy_fault_ != 0 ? std::uint8_t{0x03} : std::uint8_t{0x00};  // generic + current
    e.vendor[0] = *pending_emcy_fault_;
    emit(out, can::encode_emcy(id(), e));
    pending_emcy_fault_.reset();
  }
  if (operational && (state_ != published_state_ || now >= next_status_)) publish(out, now);
}

// --- EmulatedCanBus --------------------------------------------------------------------------

Result<void> EmulatedCanBus::step(TimePoint now) {
  std::vector<can_frame> out;
  for (int i = 0; i < 1024; ++i) {
    auto got = stream_->receive(std::chrono::milliseconds{0});
    if (!got) {
      if (got.error().code == ErrorCode::kInvalidInput) {
        ++malformed_;
        continue;
      }
      return std::unexpected(got.error());
    }
    if (!*got) break;
    ++frames_in_;
    for (auto* node : nodes_) node->receive(**got, now, out);
  }
  for (auto* node : nodes_) node->tick(now, out);
  for (const auto& f : out) {
    if (auto ok = stream_->send(f); !ok) return std::unexpected(ok.error());
    ++frames_out_;
  }
  return {};
}

}  // namespace cadre::can_emulator
