#include "cadre/p3at_emulator/emulator.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/odometry.hpp"

namespace cadre::p3at_emulator {
namespace {

using arcos::Command;

constexpr double kDegToRad = std::numbers::pi / 180.0;

// One controller's velocity towards `target`: speeding up (away from 0) at `acc`, slowing down or
// reversing at `dec`.
double approach(double current, double target, double acc, double dec, double dt) {
  const bool speeding_up = std::abs(target) > std::abs(current) && current * target >= 0.0;
  const double rate = (speeding_up ? acc : dec) * dt;
  return current + std::clamp(target - current, -rate, rate);
}

// The fastest speed from which slowing by `rate` every sub-step of `dt` still stops within
// `distance` (v^2 / 2a + v dt / 2 = d, the discrete stopping distance), capped by `max`, signed.
double profile_speed(double distance, double max, double rate, double dt) {
  const double h = rate * dt / 2.0;
  const double s = std::min(max, -h + std::sqrt(h * h + 2.0 * rate * std::abs(distance)));
  return distance < 0.0 ? -s : s;
}

void put_u8(std::vector<std::uint8_t>& d, std::uint8_t v) { d.push_back(v); }
void put_u16(std::vector<std::uint8_t>& d, std::uint16_t v) {
  d.push_back(static_cast<std::uint8_t>(v & 0xFFu));
  d.push_back(static_cast<std::uint8_t>(v >> 8));
}
std::uint16_t u16_of(double v) { return static_cast<std::uint16_t>(std::clamp(std::lround(v), 0L, 65535L)); }

}  // namespace

P3atEmulator::P3atEmulator(EmulatorConfig config, TimePoint now)
    : config_(std::move(config)),
      params_(arcos::params_for_subtype(config_.identity.subtype).value_or(arcos::RobotParams{})),
      last_integrate_(now),
      next_sip_(now),
      last_command_(now),
      sonar_ranges_(static_cast<std::size_t>(params_.sonar_count), 5000) {
  pose_ = config_.start_pose;
  odo_origin_ = config_.start_pose;
  reset_limits();
  if (config_.start_open) {
    open_ = true;
    sync_stage_ = 3;
    sonar_ = true;
    ++sessions_;
  }
}

void P3atEmulator::reset_limits() {
  const double top_v = params_.max_velocity, top_w = params_.max_rot_velocity;
  max_v_ = config_.max_velocity > 0.0 ? std::min(config_.max_velocity, top_v) : top_v;
  max_w_ = (config_.max_rot_velocity > 0.0 ? std::min(config_.max_rot_velocity, top_w) : top_w) * kDegToRad;
  acc_ = config_.trans_accel;
  dec_ = config_.trans_decel;
  racc_ = config_.rot_accel * kDegToRad;
  rdec_ = config_.rot_decel * kDegToRad;
}

void P3atEmulator::attach(arcos::UniqueFd fd, LinkKind kind) {
  // A network client replacing an earlier one: that client is gone, and its session with it.
  if (kind == LinkKind::kNetwork && ever_attached_ && (open_ || sync_stage_ != 0)) {
    if (open_) ++link_ends_;
    close_session();
  }
  link_ = std::make_unique<arcos::FdTransport>(std::move(fd), "p3at-emulator link");
  link_kind_ = kind;
  ever_attached_ = true;
  decoder_.reset();
}

void P3atEmulator::detach() { link_.reset(); }

void P3atEmulator::set_stall(bool left, bool right) {
  stall_left_ = left;
  stall_right_ = right;
}

void P3atEmulator::set_link_cut(bool cut) {
  if (cut == link_cut_) return;
  drain_link();       // cutting: what was in flight is lost; uncutting: what came during the cut
  decoder_.reset();   // a frame cut in half is lost too
  link_cut_ = cut;
}

void P3atEmulator::set_estop(bool pressed) {
  estop_ = pressed;
  if (pressed) {
    halt();
    motors_ = false;
  }
}

void P3atEmulator::set_sonar_range(int number, std::uint16_t range_mm) {
  if (number >= 0 && static_cast<std::size_t>(number) < sonar_ranges_.size()) {
    sonar_ranges_[static_cast<std::size_t>(number)] = range_mm;
  }
}

int P3atEmulator::commands_received(std::uint8_t number) const {
  const auto it = received_.find(number);
  return it == received_.end() ? 0 : it->second;
}

double P3atEmulator::commanded_v() const { return trans_mode_ == TransMode::kMove ? v_ : v_cmd_; }
double P3atEmulator::commanded_w() const { return rot_mode_ == RotMode::kHeading ? w_ : w_cmd_; }

TimePoint P3atEmulator::next_due() const { return open_ ? next_sip_ : TimePoint::max(); }

bool P3atEmulator::motion_active() const {
  return v_cmd_ != 0.0 || w_cmd_ != 0.0 || v_ != 0.0 || w_ != 0.0 || trans_mode_ == TransMode::kMove ||
         rot_mode_ == RotMode::kHeading;
}

void P3atEmulator::stop() {
  trans_mode_ = TransMode::kVelocity;
  rot_mode_ = RotMode::kVelocity;
  v_cmd_ = 0.0;
  w_cmd_ = 0.0;
  move_left_ = 0.0;
}

void P3atEmulator::halt() {
  stop();
  v_ = 0.0;
  w_ = 0.0;
}

void P3atEmulator::send_raw(const std::vector<std::uint8_t>& frame) {
  if (!link_ || link_cut_) return;
  if (!link_->write(frame)) link_lost();
}

void P3atEmulator::send(const arcos::Packet& p) {
  auto frame = arcos::encode_packet(p);
  CADRE_EXPECTS(frame.has_value());
  send_raw(*frame);
}

void P3atEmulator::close_session() {
  open_ = false;
  sync_stage_ = 0;
  motors_ = false;
  sonar_ = false;
  halt();
}

void P3atEmulator::link_lost() {
  link_.reset();
  decoder_.reset();
  if (link_kind_ != LinkKind::kNetwork) return;   // a cable: the controller carries on
  if (open_) ++link_ends_;
  close_session();   // a TCP client gone: its session ends, the motors stop
}

void P3atEmulator::drain_link() {
  if (!link_) return;
  std::array<std::uint8_t, 512> buf{};
  for (int i = 0; i < 1024 && link_; ++i) {
    auto n = link_->read(buf, Millis{0});
    if (!n) {
      link_lost();
      return;
    }
    if (*n == 0) return;
    bytes_lost_ += *n;
  }
}

void P3atEmulator::handle(const arcos::Packet& packet, TimePoint now) {
  auto cmd = arcos::parse_client_command(packet);
  if (!cmd) return;   // a real controller drops a malformed command too
  ++received_[cmd->number];
  if (!open_) {
    switch (cmd->number) {
      case arcos::kSync0:
        send_raw(arcos::encode_command_raw(arcos::kSync0));
        sync_stage_ = 1;
        return;
      case arcos::kSync1:
        if (sync_stage_ == 1) {
          send_raw(arcos::encode_command_raw(arcos::kSync1));
          sync_stage_ = 2;
        } else if (sync_stage_ == 3) {   // OPEN: a new session
          open_ = true;
          ++sessions_;
          sonar_ = true;   // as MobileSim: ARIA assumes the sonar is on from the start
          motors_ = false;
          halt();
          reset_limits();
          next_sip_ = now;
          last_command_ = now;
          last_integrate_ = now;
        }
        return;
      case arcos::kSync2:
        if (sync_stage_ == 2) {
          send(arcos::encode_sync2_reply(config_.identity));
          sync_stage_ = 3;
        }
        return;
      default: return;   // nothing else before OPEN
    }
  }
  longest_gap_ = std::max(longest_gap_, std::chrono::duration_cast<Millis>(now - last_command_));
  last_command_ = now;
  const int arg = cmd->int_arg.value_or(0);
  const double top_v = params_.max_velocity, top_w = params_.max_rot_velocity * kDegToRad;
  switch (static_cast<Command>(cmd->number)) {
    case Command::kPulse: return;
    case Command::kClose:
      close_session();
      if (link_kind_ == LinkKind::kNetwork && link_) {   // AMRISim ends the TCP session
        ++link_ends_;
        link_.reset();
        decoder_.reset();
      }
      return;
    case Command::kEnable:
      motors_ = arg != 0 && !estop_;
      if (!motors_) halt();
      return;
    case Command::kSonar: sonar_ = arg != 0; return;
    case Command::kVel:
      trans_mode_ = TransMode::kVelocity;
      move_left_ = 0.0;
      v_cmd_ = std::clamp(static_cast<double>(arg), -max_v_, max_v_);
      return;
    case Command::kRVel:
    case Command::kRotate:
      rot_mode_ = RotMode::kVelocity;
      w_cmd_ = std::clamp(static_cast<double>(arg) * kDegToRad, -max_w_, max_w_);
      return;
    case Command::kVel2: {
      const auto packed = static_cast<std::uint16_t>(static_cast<std::int16_t>(arg));
      const double left = static_cast<std::int8_t>(packed >> 8) * params_.vel2_divisor;
      const double right = static_cast<std::int8_t>(packed & 0xFF) * params_.vel2_divisor;
      trans_mode_ = TransMode::kVelocity;
      rot_mode_ = RotMode::kVelocity;
      move_left_ = 0.0;
      v_cmd_ = std::clamp((left + right) / 2.0, -top_v, top_v);
      w_cmd_ = std::clamp((right - left) / 2.0 * params_.diff_conv, -top_w, top_w);
      return;
    }
    case Command::kMove:
      trans_mode_ = arg != 0 ? TransMode::kMove : TransMode::kVelocity;
      move_left_ = static_cast<double>(arg);
      v_cmd_ = 0.0;
      return;
    case Command::kHead: {   // degrees in the odometry frame (the SIP's heading)
      rot_mode_ = RotMode::kHeading;
      heading_target_ = arcos::normalize_angle(odo_origin_.z() + static_cast<double>(arg) * kDegToRad);
      w_cmd_ = 0.0;
      return;
    }
    case Command::kDHead:
      rot_mode_ = RotMode::kHeading;
      heading_target_ = arcos::normalize_angle(pose_.z() + static_cast<double>(arg) * kDegToRad);
      w_cmd_ = 0.0;
      return;
    case Command::kSetV:
      max_v_ = std::clamp(static_cast<double>(std::abs(arg)), 0.0, top_v);
      v_cmd_ = std::clamp(v_cmd_, -max_v_, max_v_);
      return;
    case Command::kSetRv:
      max_w_ = std::clamp(static_cast<double>(std::abs(arg)) * kDegToRad, 0.0, top_w);
      w_cmd_ = std::clamp(w_cmd_, -max_w_, max_w_);
      return;
    case Command::kSetA:   // + acceleration, - deceleration (mm/s^2); 0 changes nothing
      if (arg != 0) (arg > 0 ? acc_ : dec_) = std::min(static_cast<double>(std::abs(arg)), config_.trans_accel_top);
      return;
    case Command::kSetRa:   // deg/s^2
      if (arg != 0) {
        (arg > 0 ? racc_ : rdec_) = std::min(static_cast<double>(std::abs(arg)), config_.rot_accel_top) * kDegToRad;
      }
      return;
    case Command::kStop: stop(); return;
    case Command::kEStop: halt(); return;
    case Command::kSetO: odo_origin_ = pose_; return;
    case Command::kConfig: {
      arcos::RobotConfig c;
      c.robot_type = config_.identity.robot_class;
      c.subtype = config_.identity.subtype;
      c.serial = "SIM";
      c.name = config_.identity.name;
      c.rot_vel_top = u16_of(params_.max_rot_velocity);
      c.trans_vel_top = u16_of(params_.max_velocity);
      c.rot_accel_top = u16_of(config_.rot_accel_top);
      c.trans_accel_top = u16_of(config_.trans_accel_top);
      c.pwm_max = config_.pwm_max;
      c.rot_vel_max = u16_of(max_w_ / kDegToRad);
      c.trans_vel_max = u16_of(max_v_);
      c.rot_accel = u16_of(racc_ / kDegToRad);
      c.rot_decel = u16_of(rdec_ / kDegToRad);
      c.trans_accel = u16_of(acc_);
      c.trans_decel = u16_of(dec_);
      c.sip_cycle = static_cast<std::uint8_t>(config_.sip_period.count());
      c.watchdog = static_cast<std::uint16_t>(config_.watchdog.count());
      c.low_battery = 110;   // decivolts
      c.front_sonar = 1;
      c.rear_sonar = 1;
      c.reset_baud = 2;
      auto reply = arcos::encode_config(c);
      CADRE_EXPECTS(reply.has_value());
      // The tail ARIA reads after ResetBaud (notes §1.6): GyroType, DriftFactor, Aux2Baud,
      // Aux3Baud, TicksMM, ShutdownVoltage, then the firmware version string.
      auto& d = reply->data;
      put_u8(d, 0);
      put_u16(d, 0);
      put_u8(d, 0);
      put_u8(d, 0);
      put_u16(d, 0);
      put_u16(d, 105);   // decivolts
      const std::size_t room = arcos::kMaxPayload - 1 - d.size() - 1;   // type byte, NUL
      const std::string fw = config_.firmware.substr(0, std::min(config_.firmware.size(), room));
      d.insert(d.end(), fw.begin(), fw.end());
      d.push_back(0);
      send(*reply);
      return;
    }
    default: return;   // understood by a real P3-AT, not emulated (counted in received_)
  }
}

void P3atEmulator::sub_step(double dt) {
  if (!can_move()) {
    v_ = 0.0;
    w_ = 0.0;
    return;
  }
  // Translation.
  double ds = 0.0;
  if (trans_mode_ == TransMode::kMove) {
    v_ = approach(v_, profile_speed(move_left_, max_v_, dec_, dt), acc_, dec_, dt);
    ds = v_ * dt;
    if (std::abs(move_left_) < 0.5 || (ds * move_left_ > 0.0 && std::abs(ds) >= std::abs(move_left_))) {
      ds = std::abs(move_left_) < 0.5 ? 0.0 : move_left_;   // arrive exactly, then stop
      trans_mode_ = TransMode::kVelocity;
      move_left_ = 0.0;
      v_cmd_ = 0.0;
      v_ = 0.0;
    } else {
      move_left_ -= ds;
    }
  } else {
    v_ = config_.ramp_velocity_commands ? approach(v_, v_cmd_, acc_, dec_, dt) : v_cmd_;
    ds = v_ * dt;
  }
  // Rotation.
  double dth = 0.0;
  if (rot_mode_ == RotMode::kHeading) {
    const double left = arcos::normalize_angle(heading_target_ - pose_.z());
    w_ = approach(w_, profile_speed(left, max_w_, rdec_, dt), racc_, rdec_, dt);
    dth = w_ * dt;
    if (std::abs(left) < 1e-4 || (dth * left > 0.0 && std::abs(dth) >= std::abs(left))) {
      dth = left;
      rot_mode_ = RotMode::kVelocity;
      w_cmd_ = 0.0;
      w_ = 0.0;
    }
  } else {
    w_ = config_.ramp_velocity_commands ? approach(w_, w_cmd_, racc_, rdec_, dt) : w_cmd_;
    dth = w_ * dt;
  }
  const double mid = pose_.z() + dth / 2.0;
  pose_.x() += ds * std::cos(mid);
  pose_.y() += ds * std::sin(mid);
  pose_.z() = arcos::normalize_angle(pose_.z() + dth);
}

void P3atEmulator::integrate(TimePoint now) {
  while (last_integrate_ < now) {
    const auto dt_d = std::min<TimePoint::duration>(now - last_integrate_, Millis{10});
    last_integrate_ += dt_d;
    sub_step(std::chrono::duration<double>(dt_d).count());
  }
}

void P3atEmulator::send_sip() {
  const double c = std::cos(-odo_origin_.z()), s = std::sin(-odo_origin_.z());
  const double dx = pose_.x() - odo_origin_.x(), dy = pose_.y() - odo_origin_.y();
  const double ox = c * dx - s * dy, oy = s * dx + c * dy;
  double oth = arcos::normalize_angle(pose_.z() - odo_origin_.z());
  if (oth < 0) oth += 2.0 * std::numbers::pi;
  const auto wrap16 = [](double units) {
    return static_cast<std::uint16_t>(static_cast<std::uint32_t>(static_cast<std::int64_t>(std::lround(units))) & 0xFFFFu);
  };
  const bool moving = can_move();
  const double v = moving ? v_ : 0.0, w = moving ? w_ : 0.0;
  arcos::StandardSip sip;
  sip.moving = v != 0.0 || w != 0.0;
  sip.x = wrap16(ox / params_.dist_conv);
  sip.y = wrap16(oy / params_.dist_conv);
  sip.theta = static_cast<std::int16_t>(std::lround(oth / params_.angle_conv) % 4096);
  const double half_diff = w / params_.diff_conv;   // (R - L) / 2 in mm/s
  sip.left_vel = static_cast<std::int16_t>(std::lround((v - half_diff) / params_.vel_conv));
  sip.right_vel = static_cast<std::int16_t>(std::lround((v + half_diff) / params_.vel_conv));
  sip.battery = static_cast<std::uint8_t>(std::lround(config_.battery_v * 10.0));
  sip.stall_bumpers = static_cast<std::uint16_t>((stall_left_ ? arcos::kStallLeft : 0) | (stall_right_ ? arcos::kStallRight : 0));
  sip.flags = static_cast<std::uint16_t>((motors_ ? arcos::kFlagMotorsEnabled : 0) | (sonar_ ? 0x0006 : 0) |
                                         (estop_ ? arcos::kFlagEStop : 0));
  if (sonar_) {
    for (int i = 0; i < config_.sonars_per_sip && !sonar_ranges_.empty(); ++i) {
      sip.sonars.push_back({static_cast<std::uint8_t>(next_sonar_), sonar_ranges_[next_sonar_]});
      next_sonar_ = (next_sonar_ + 1) % sonar_ranges_.size();
    }
  }
  sip.battery_x10 = static_cast<std::uint16_t>(std::lround(config_.battery_v * 10.0));
  sip.charge_state = 0;
  sip.rot_vel = static_cast<std::int16_t>(std::lround(w * 180.0 / std::numbers::pi * 10.0));
  sip.fault_flags = 0;
  sip.lat_vel = 0;
  sip.temperature = -127;
  sip.state_of_charge = 0;
  send(*arcos::encode_sip(sip));
  ++sips_sent_;
}

void P3atEmulator::step(TimePoint now) {
  integrate(now);
  if (link_ && link_cut_) {
    drain_link();   // a cut cable: the bytes are lost, never replayed
  } else if (link_) {
    std::array<std::uint8_t, 512> buf{};
    for (int i = 0; i < 64 && link_; ++i) {
      auto n = link_->read(buf, Millis{0});
      if (!n) {   // EOF on a socket, EIO on a hung-up pty: the link is gone
        link_lost();
        break;
      }
      if (*n == 0) break;
      decoder_.feed(std::span(buf).first(*n));
    }
    while (link_) {   // a CLOSE over the network drops the link: what follows it is not read
      auto r = decoder_.next();
      if (!r) break;
      if (*r) handle(**r, now);
    }
  }
  if (open_ && now - last_command_ > config_.watchdog && motion_active()) {
    halt();
    ++watchdog_trips_;
  }
  if (open_ && now >= next_sip_) {
    send_sip();
    next_sip_ += config_.sip_period;
    if (next_sip_ <= now) next_sip_ = now + config_.sip_period;   // after a long gap, no burst
  }
}

}  // namespace cadre::p3at_emulator
