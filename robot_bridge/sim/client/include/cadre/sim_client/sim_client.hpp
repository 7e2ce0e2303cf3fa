// The bridge's side of cadre-sim's payload sockets: what a robot config's `can: sim:/path` and
// `camera: sim:/path` open. The base needs nothing here: cadre-sim serves ARCOS on TCP
// 127.0.0.1:<port>, which arcos::open_transport("127.0.0.1:8101") already speaks.
//
//   if (auto path = sim_path(cfg.can)) stream = connect_sim_can(*path);      // can::FrameStream
//   if (auto path = sim_path(cfg.camera)) source = connect_sim_camera(*path); // camera::FrameSource
//
// connect_sim_can: socket(AF_UNIX, SOCK_SEQPACKET) + connect + can::adopt_frame_fd; one record is
// one can_frame, as over the kernel's CAN_RAW, so PayloadBus runs unchanged. kIo naming the path
// and errno when the simulator is not there. The stream does not reconnect: when cadre-sim goes
// away send() fails ("the other end is closed"); call connect_sim_can again.
//
// connect_sim_camera: a camera::FrameSource over the framing of camera_framing.hpp. It connects
// at once (kIo if it cannot). next() waits up to `timeout` for a frame, and when several are
// queued returns the newest (older ones are skipped: a camera feed, not a log). When the
// simulator closes the socket or is not there, next() returns kIo saying so and the next call
// tries to reconnect; so a restarted cadre-sim is picked up again without recreating the source.
// A corrupt header or an undecodable JPEG is kInvalidInput and the connection is dropped (the
// stream cannot be resynchronised). Frames are CV_8UC3 BGR of the header's size.
// Thread-safety: one thread per object.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "cadre/camera/frame_source.hpp"
#include "cadre/can/frame_stream.hpp"
#include "cadre/common/error.hpp"

namespace cadre::sim_client {

// "sim:/tmp/cadre-sim/patroller-1.can" -> "/tmp/cadre-sim/patroller-1.can"; anything else -> nullopt.
[[nodiscard]] std::optional<std::string> sim_path(std::string_view spec);

[[nodiscard]] Result<std::unique_ptr<can::FrameStream>> connect_sim_can(const std::string& path);

struct SimCameraOptions {
  std::chrono::milliseconds timeout{1000};   // next() waits at most this long for a frame
  camera::Clock clock = camera::steady_clock();
};
[[nodiscard]] Result<std::unique_ptr<camera::FrameSource>> connect_sim_camera(const std::string& path,
                                                                              SimCameraOptions options = {});

}  // namespace cadre::sim_client
