#include "cadre/arcos/connection.hpp"

#include "cadre/arcos/commands.hpp"

namespace cadre::arcos {

const char* to_string(LinkState s) {
  switch (s) {
    case LinkState::kIdle: return "idle";
    case LinkState::kSync0: return "sync0";
    case LinkState::kSync1: return "sync1";
    case LinkState::kSync2: return "sync2";
    case LinkState::kClosingStale: return "closing-stale";
    case LinkState::kOpening: return "opening";
    case LinkState::kConnected: return "connected";
    case LinkState::kFailed: return "failed";
  }
  return "?";
}

void Connection::enter(LinkState s, TimePoint now, Millis timeout) {
  state_ = s;
  deadline_ = now + timeout;
}

void Connection::start(TimePoint now) {
  attempts_ = 0;
  silent_tries_ = 0;
  failure_.reset();
  identity_.reset();
  params_.reset();
  robot_config_.reset();
  heard_since_restart_ = false;
  send(encode_command(Command::kPulse));   // SYNC0
  enter(LinkState::kSync0, now, config_.step_timeout);
}

void Connection::restart(TimePoint now, const std::string& why) {
  ++attempts_;
  if (!heard_since_restart_) ++silent_tries_;
  else silent_tries_ = 0;
  heard_since_restart_ = false;
  if (attempts_ > config_.max_attempts) {
    failure_ = Error{ErrorCode::kIo, fmt::format("arcos: handshake failed after {} attempts (last: {})",
                                                  attempts_ - 1, why)};
    state_ = LinkState::kFailed;
    return;
  }
  notes_.push_back(fmt::format("handshake restart {}: {}", attempts_, why));
  send(encode_command(Command::kPulse));   // SYNC0
  enter(LinkState::kSync0, now, config_.step_timeout);
}

void Connection::on_packet(const Packet& packet, TimePoint now) {
  heard_since_restart_ = true;
  const bool sip = is_standard_sip(packet.type);
  switch (state_) {
    case LinkState::kIdle:
    case LinkState::kFailed:
    case LinkState::kConnected:
      return;
    case LinkState::kClosingStale:
      return;   // SIPs still draining; the timer restarts the handshake
    case LinkState::kSync0:
    case LinkState::kSync1:
    case LinkState::kSync2: {
      if (sip) {
        ++stale_closes_;
        notes_.push_back("robot still open from a previous connection (SIP during sync): CLOSE and resync");
        send(encode_command(Command::kClose));
        enter(LinkState::kClosingStale, now, config_.close_wait);
        return;
      }
      const auto expected = static_cast<std::uint8_t>(static_cast<int>(state_) - static_cast<int>(LinkState::kSync0));
      if (packet.type != expected) {
        restart(now, fmt::format("reply type 0x{:02X} during {}", packet.type, to_string(state_)));
        return;
      }
      if (state_ == LinkState::kSync0) {
        send(encode_command(Command::kOpen));   // SYNC1
        enter(LinkState::kSync1, now, config_.step_timeout);
      } else if (state_ == LinkState::kSync1) {
        send(encode_command(Command::kClose));  // SYNC2
        enter(LinkState::kSync2, now, config_.step_timeout);
      } else {
        auto id = parse_sync2_reply(packet);
        if (!id) {
          restart(now, id.error().message);
          return;
        }
        auto params = params_for_subtype(id->subtype);
        if (!params) {
          failure_ = params.error();
          state_ = LinkState::kFailed;
          return;
        }
        if (params->guessed) {
          notes_.push_back(fmt::format("warning: unknown P3-AT subtype '{}', using p3at-sh parameters", id->subtype));
        }
        identity_ = std::move(*id);
        params_ = std::move(*params);
        send(encode_command(Command::kOpen));
        send(encode_command(Command::kPulse));
        if (config_.request_config) send(*encode_command_int(Command::kConfig, 0));
        heard_while_opening_ = false;
        enter(LinkState::kOpening, now, config_.config_timeout);
      }
      return;
    }
    case LinkState::kOpening:
      if (packet.type == kConfigPacket) {
        auto c = parse_config(packet);
        if (c) robot_config_ = std::move(*c);
        else notes_.push_back("CONFIG reply ignored: " + c.error().message);
        finish_opening(now);
        return;
      }
      if (sip) {
        heard_while_opening_ = true;
        if (!config_.request_config) finish_opening(now);
      }
      return;
  }
}

void Connection::finish_opening(TimePoint now) {
  // Stop first, then enable (notes §1.9, p2os #64: never enable onto a stale command).
  send(*encode_command_int(Command::kVel, 0));
  send(*encode_command_int(Command::kRVel, 0));
  if (config_.enable_sonar) send(*encode_command_int(Command::kSonar, 1));
  if (config_.enable_motors) send(*encode_command_int(Command::kEnable, 1));
  enter(LinkState::kConnected, now, Millis{0});
  attempts_ = 0;
  silent_tries_ = 0;
}

void Connection::on_tick(TimePoint now) {
  if (now < deadline_) return;
  switch (state_) {
    case LinkState::kSync0:
    case LinkState::kSync1:
    case LinkState::kSync2:
      restart(now, fmt::format("no reply in {}", to_string(state_)));
      return;
    case LinkState::kClosingStale:
      heard_since_restart_ = true;   // it was talking: not a silent try
      restart(now, "closed the previous connection");
      return;
    case LinkState::kOpening:
      if (heard_while_opening_) {
        notes_.push_back("no CONFIG reply; going on with the subtype's parameters");
        finish_opening(now);
      } else {
        restart(now, "no SIP after OPEN");
      }
      return;
    default: return;
  }
}

void Connection::shutdown() {
  send(encode_command(Command::kStop));
  send(*encode_command_int(Command::kEnable, 0));
  send(encode_command(Command::kClose));
  state_ = LinkState::kIdle;
}

std::vector<std::vector<std::uint8_t>> Connection::take_output() { return std::exchange(output_, {}); }
std::vector<std::string> Connection::take_notes() { return std::exchange(notes_, {}); }

}  // namespace cadre::arcos
