#include "cadre/arcos/sip.hpp"

namespace cadre::arcos {

// Reads into `field` or returns the reader's error from the enclosing function.
#define ARCOS_READ(field, expr)                             \
  do {                                                      \
    auto arcos_v_ = (expr);                                 \
    if (!arcos_v_) return std::unexpected(arcos_v_.error()); \
    (field) = *arcos_v_;                                    \
  } while (false)

Result<StandardSip> parse_sip(const Packet& packet) {
  if (!is_standard_sip(packet.type)) {
    return fail(ErrorCode::kInvalidInput, "arcos: packet type 0x{:02X} is not a standard SIP", packet.type);
  }
  StandardSip s;
  s.moving = packet.type == kSipMoving;
  ByteReader r(packet.data);
  ARCOS_READ(s.x, r.u16("SIP x"));
  ARCOS_READ(s.y, r.u16("SIP y"));
  ARCOS_READ(s.theta, r.s16("SIP theta"));
  ARCOS_READ(s.left_vel, r.s16("SIP left velocity"));
  ARCOS_READ(s.right_vel, r.s16("SIP right velocity"));
  ARCOS_READ(s.battery, r.u8("SIP battery"));
  ARCOS_READ(s.stall_bumpers, r.u16("SIP stall/bumpers"));
  ARCOS_READ(s.control, r.s16("SIP control"));
  ARCOS_READ(s.flags, r.u16("SIP flags"));
  ARCOS_READ(s.compass, r.u8("SIP compass"));
  std::uint8_t count = 0;
  ARCOS_READ(count, r.u8("SIP sonar count"));
  if (r.remaining() < 3u * count) {
    return fail(ErrorCode::kInvalidInput, "arcos: SIP claims {} sonar readings, {} bytes left", count, r.remaining());
  }
  s.sonars.resize(count);
  for (auto& reading : s.sonars) {
    ARCOS_READ(reading.number, r.u8("sonar number"));
    ARCOS_READ(reading.range, r.u16("sonar range"));
  }
  ARCOS_READ(s.grip_state, r.u8("SIP grip state"));
  ARCOS_READ(s.an_port, r.u8("SIP analog port"));
  ARCOS_READ(s.analog, r.u8("SIP analog"));
  ARCOS_READ(s.digin, r.u8("SIP digital in"));
  ARCOS_READ(s.digout, r.u8("SIP digital out"));
  // Length-driven optional tail: each field only if all of it remains.
  if (r.remaining() >= 2) ARCOS_READ(s.battery_x10, r.u16("battery x10"));
  if (r.remaining() >= 1) ARCOS_READ(s.charge_state, r.u8("charge state"));
  if (r.remaining() >= 2) ARCOS_READ(s.rot_vel, r.s16("rotational velocity"));
  if (r.remaining() >= 2) ARCOS_READ(s.fault_flags, r.u16("fault flags"));
  if (r.remaining() >= 2) ARCOS_READ(s.lat_vel, r.s16("lateral velocity"));
  if (r.remaining() >= 1) ARCOS_READ(s.temperature, r.s8("temperature"));
  if (r.remaining() >= 1) ARCOS_READ(s.state_of_charge, r.u8("state of charge"));
  return s;
}

Result<Packet> encode_sip(const StandardSip& s) {
  Packet p;
  p.type = s.moving ? kSipMoving : kSipStopped;
  auto& d = p.data;
  put_u16(d, s.x);
  put_u16(d, s.y);
  put_s16(d, s.theta);
  put_s16(d, s.left_vel);
  put_s16(d, s.right_vel);
  put_u8(d, s.battery);
  put_u16(d, s.stall_bumpers);
  put_s16(d, s.control);
  put_u16(d, s.flags);
  put_u8(d, s.compass);
  if (s.sonars.size() > 50) {
    return fail(ErrorCode::kTooLarge, "arcos: {} sonar readings do not fit one SIP", s.sonars.size());
  }
  put_u8(d, static_cast<std::uint8_t>(s.sonars.size()));
  for (const auto& reading : s.sonars) {
    put_u8(d, reading.number);
    put_u16(d, reading.range);
  }
  put_u8(d, s.grip_state);
  put_u8(d, s.an_port);
  put_u8(d, s.analog);
  put_u8(d, s.digin);
  put_u8(d, s.digout);
  // The tail up to the last present field.
  int last = -1;
  const bool present[] = {s.battery_x10.has_value(), s.charge_state.has_value(), s.rot_vel.has_value(),
                          s.fault_flags.has_value(), s.lat_vel.has_value(), s.temperature.has_value(),
                          s.state_of_charge.has_value()};
  for (int i = 0; i < 7; ++i) {
    if (present[i]) last = i;
  }
  if (last >= 0) put_u16(d, s.battery_x10.value_or(0));
  if (last >= 1) put_u8(d, s.charge_state.value_or(0));
  if (last >= 2) put_s16(d, s.rot_vel.value_or(0));
  if (last >= 3) put_u16(d, s.fault_flags.value_or(0));
  if (last >= 4) put_s16(d, s.lat_vel.value_or(0));
  if (last >= 5) put_u8(d, static_cast<std::uint8_t>(s.temperature.value_or(0)));
  if (last >= 6) put_u8(d, s.state_of_charge.value_or(0));
  if (d.size() + 1 > kMaxPayload) return fail(ErrorCode::kTooLarge, "arcos: SIP of {} bytes too large", d.size() + 1);
  return p;
}

Result<RobotIdentity> parse_sync2_reply(const Packet& packet) {
  if (packet.type != 2) return fail(ErrorCode::kInvalidInput, "arcos: packet type {} is not a SYNC2 reply", packet.type);
  RobotIdentity id;
  ByteReader r(packet.data);
  ARCOS_READ(id.name, r.cstr("robot name"));
  ARCOS_READ(id.robot_class, r.cstr("robot class"));
  ARCOS_READ(id.subtype, r.cstr("robot subtype"));
  return id;
}

Packet encode_sync2_reply(const RobotIdentity& id) {
  Packet p;
  p.type = 2;
  put_cstr(p.data, id.name);
  put_cstr(p.data, id.robot_class);
  put_cstr(p.data, id.subtype);
  return p;
}

Result<RobotConfig> parse_config(const Packet& packet) {
  if (packet.type != kConfigPacket) {
    return fail(ErrorCode::kInvalidInput, "arcos: packet type 0x{:02X} is not a CONFIG reply", packet.type);
  }
  RobotConfig c;
  ByteReader r(packet.data);
  ARCOS_READ(c.robot_type, r.cstr("config type"));
  ARCOS_READ(c.subtype, r.cstr("config subtype"));
  ARCOS_READ(c.serial, r.cstr("config serial"));
  ARCOS_READ(c.four_mots, r.u8("config 4mots"));
  ARCOS_READ(c.rot_vel_top, r.u16("RotVelTop"));
  ARCOS_READ(c.trans_vel_top, r.u16("TransVelTop"));
  ARCOS_READ(c.rot_accel_top, r.u16("RotAccelTop"));
  ARCOS_READ(c.trans_accel_top, r.u16("TransAccelTop"));
  ARCOS_READ(c.pwm_max, r.u16("PwmMax"));
  ARCOS_READ(c.name, r.cstr("config name"));
  ARCOS_READ(c.sip_cycle, r.u8("SipCycle"));
  ARCOS_READ(c.host_baud, r.u8("HostBaud"));
  ARCOS_READ(c.aux1_baud, r.u8("Aux1Baud"));
  ARCOS_READ(c.has_gripper, r.u16("HasGripper"));
  ARCOS_READ(c.front_sonar, r.u16("FrontSonar"));
  ARCOS_READ(c.rear_sonar, r.u8("RearSonar"));
  ARCOS_READ(c.low_battery, r.u16("LowBattery"));
  ARCOS_READ(c.rev_count, r.u16("RevCount"));
  ARCOS_READ(c.watchdog, r.u16("Watchdog"));
  ARCOS_READ(c.normal_mpacs, r.u8("NormalMPacs"));
  ARCOS_READ(c.stall_val, r.u16("StallVal"));
  ARCOS_READ(c.stall_count, r.u16("StallCount"));
  ARCOS_READ(c.joy_vel, r.u16("JoyVel"));
  ARCOS_READ(c.joy_rot_vel, r.u16("JoyRotVel"));
  ARCOS_READ(c.rot_vel_max, r.u16("RotVelMax"));
  ARCOS_READ(c.trans_vel_max, r.u16("TransVelMax"));
  ARCOS_READ(c.rot_accel, r.u16("RotAccel"));
  ARCOS_READ(c.rot_decel, r.u16("RotDecel"));
  ARCOS_READ(c.rot_kp, r.u16("RotKP"));
  ARCOS_READ(c.rot_kv, r.u16("RotKV"));
  ARCOS_READ(c.rot_ki, r.u16("RotKI"));
  ARCOS_READ(c.trans_accel, r.u16("TransAccel"));
  ARCOS_READ(c.trans_decel, r.u16("TransDecel"));
  ARCOS_READ(c.trans_kp, r.u16("TransKP"));
  ARCOS_READ(c.trans_kv, r.u16("TransKV"));
  ARCOS_READ(c.trans_ki, r.u16("TransKI"));
  ARCOS_READ(c.front_bumps, r.u8("FrontBumps"));
  ARCOS_READ(c.rear_bumps, r.u8("RearBumps"));
  ARCOS_READ(c.has_charger, r.u8("HasCharger"));
  ARCOS_READ(c.sonar_cycle, r.u8("SonarCycle"));
  ARCOS_READ(c.reset_baud, r.u8("ResetBaud"));
  return c;
}

Result<Packet> encode_config(const RobotConfig& c) {
  Packet p;
  p.type = kConfigPacket;
  auto& d = p.data;
  put_cstr(d, c.robot_type);
  put_cstr(d, c.subtype);
  put_cstr(d, c.serial);
  put_u8(d, c.four_mots);
  for (auto v : {c.rot_vel_top, c.trans_vel_top, c.rot_accel_top, c.trans_accel_top, c.pwm_max}) put_u16(d, v);
  put_cstr(d, c.name);
  put_u8(d, c.sip_cycle);
  put_u8(d, c.host_baud);
  put_u8(d, c.aux1_baud);
  put_u16(d, c.has_gripper);
  put_u16(d, c.front_sonar);
  put_u8(d, c.rear_sonar);
  put_u16(d, c.low_battery);
  put_u16(d, c.rev_count);
  put_u16(d, c.watchdog);
  put_u8(d, c.normal_mpacs);
  for (auto v : {c.stall_val, c.stall_count, c.joy_vel, c.joy_rot_vel, c.rot_vel_max, c.trans_vel_max, c.rot_accel,
                 c.rot_decel, c.rot_kp, c.rot_kv, c.rot_ki, c.trans_accel, c.trans_decel, c.trans_kp, c.trans_kv,
                 c.trans_ki}) {
    put_u16(d, v);
  }
  for (auto v : {c.front_bumps, c.rear_bumps, c.has_charger, c.sonar_cycle, c.reset_baud}) put_u8(d, v);
  if (d.size() + 1 > kMaxPayload) {
    return fail(ErrorCode::kTooLarge, "arcos: CONFIG of {} bytes too large (strings too long)", d.size() + 1);
  }
  return p;
}

#undef ARCOS_READ

}  // namespace cadre::arcos
