#include "cadre/sim_world/server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cadre/sim_client/camera_framing.hpp"

namespace cadre::sim_world {
namespace {

using arcos::UniqueFd;

std::unexpected<Error> posix_fail(const std::string& what) {
  const int e = errno;
  return fail(ErrorCode::kIo, "{}: {} (errno {})", what, std::strerror(e), e);
}

Result<UniqueFd> listen_tcp(int port) {
  UniqueFd fd(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return posix_fail("socket(AF_INET)");
  const int one = 1;
  ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    return posix_fail(fmt::format("bind 127.0.0.1:{}", port));
  }
  if (::listen(fd.get(), 4) != 0) return posix_fail(fmt::format("listen 127.0.0.1:{}", port));
  return fd;
}

Result<UniqueFd> listen_unix(const std::string& path, int type) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof a.sun_path) {
    return fail(ErrorCode::kInvalidInput, "socket path '{}' is longer than {} bytes (use a shorter --run-dir)", path,
                sizeof a.sun_path - 1);
  }
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  UniqueFd fd(::socket(AF_UNIX, type | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (!fd.valid()) return posix_fail("socket(AF_UNIX) for " + path);
  ::unlink(path.c_str());   // a stale file from a killed run
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) return posix_fail("bind " + path);
  if (::listen(fd.get(), 4) != 0) return posix_fail("listen " + path);
  return fd;
}

UniqueFd accept_one(int listener) {
  return UniqueFd(::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK));
}

struct CameraClient {
  UniqueFd fd;
  std::vector<std::uint8_t> pending;
  std::size_t sent = 0;
  std::uint32_t sequence = 0;
};

struct Slot {
  std::size_t robot = 0;
  RobotEndpoints endpoints;
  UniqueFd base_listener, can_listener, camera_listener;
  int can_fd = -1;   // owned by the World's FrameStream; watched here for hang-ups
  std::optional<CameraClient> camera;
  CameraLinkInfo camera_info;
  TimePoint next_frame{};
};

}  // namespace

struct SimServer::Impl {
  World* world = nullptr;
  ServerConfig config;
  std::vector<Slot> slots;
  std::vector<std::uint8_t> jpeg;
  std::chrono::nanoseconds frame_period{200'000'000};
  std::vector<RobotEndpoints> endpoints;

  ~Impl() {
    for (auto& s : slots) {
      if (s.endpoints.can_path) ::unlink(s.endpoints.can_path->c_str());
      if (s.endpoints.camera_path) ::unlink(s.endpoints.camera_path->c_str());
    }
  }

  void flush_camera(Slot& s) {
    auto& c = *s.camera;
    while (c.sent < c.pending.size()) {
      const ssize_t n = ::send(c.fd.get(), c.pending.data() + c.sent, c.pending.size() - c.sent, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n > 0) {
        c.sent += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
      drop_camera(s);   // EPIPE, ECONNRESET: the client is gone
      return;
    }
    c.pending.clear();
    c.sent = 0;
  }

  void drop_camera(Slot& s) {
    s.camera.reset();
    s.camera_info.connected = false;
    world->set_camera_link(s.robot, s.camera_info);
  }

  void queue_frame(Slot& s) {
    auto& c = *s.camera;
    if (!c.pending.empty()) {   // the client has not taken the last one: drop, never block
      ++s.camera_info.frames_dropped;
      ++c.sequence;
      return;
    }
    auto frame = world->render_camera(s.robot);
    if (!frame) return;
    jpeg.clear();
    try {
      cv::imencode(".jpg", *frame, jpeg, {cv::IMWRITE_JPEG_QUALITY, config.jpeg_quality});
    } catch (const cv::Exception&) {
      return;
    }
    const auto header = sim_client::encode_frame_header(
        {static_cast<std::uint32_t>(frame->cols), static_cast<std::uint32_t>(frame->rows), c.sequence++,
         static_cast<std::uint32_t>(jpeg.size())});
    c.pending.assign(header.begin(), header.end());
    c.pending.insert(c.pending.end(), jpeg.begin(), jpeg.end());
    c.sent = 0;
    ++s.camera_info.frames_sent;
    flush_camera(s);
  }

  // One poll() over every socket (and `extra`, e.g. stdin); returns extra's revents.
  short poll_io(std::chrono::milliseconds wait, int extra) {
    std::vector<pollfd> fds;
    struct Ref {
      std::size_t slot;
      int what;   // 0 base listener, 1 can listener, 2 camera listener, 3 can client, 4 camera client
    };
    std::vector<Ref> refs;
    for (std::size_t i = 0; i < slots.size(); ++i) {
      auto& s = slots[i];
      const auto add = [&](int fd, short ev, int what) {
        fds.push_back({fd, ev, 0});
        refs.push_back({i, what});
      };
      if (s.base_listener.valid()) add(s.base_listener.get(), POLLIN, 0);
      if (s.can_listener.valid()) add(s.can_listener.get(), POLLIN, 1);
      if (s.camera_listener.valid()) add(s.camera_listener.get(), POLLIN, 2);
      if (s.can_fd >= 0) add(s.can_fd, 0, 3);   // hang-ups only; the bus reads it
      if (s.camera) add(s.camera->fd.get(), static_cast<short>(POLLIN | (s.camera->pending.empty() ? 0 : POLLOUT)), 4);
    }
    if (extra >= 0) fds.push_back({extra, POLLIN, 0});
    const int n = ::poll(fds.data(), fds.size(), static_cast<int>(std::max<long>(wait.count(), 0)));
    if (n <= 0) return 0;
    for (std::size_t k = 0; k < refs.size(); ++k) {
      const short rev = fds[k].revents;
      if (rev == 0) continue;
      auto& s = slots[refs[k].slot];
      switch (refs[k].what) {
        case 0:
          if (auto fd = accept_one(s.base_listener.get()); fd.valid()) {
            const int one = 1;
            ::setsockopt(fd.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            world->attach_base(s.robot, std::move(fd));
          }
          break;
        case 1:
          if (auto fd = accept_one(s.can_listener.get()); fd.valid()) {
            s.can_fd = fd.get();
            world->attach_can(s.robot, can::adopt_frame_fd(fd.release(), "sim-node:" + s.endpoints.robot));
          }
          break;
        case 2:
          if (auto fd = accept_one(s.camera_listener.get()); fd.valid()) {
            s.camera.emplace();
            s.camera->fd = std::move(fd);
            s.camera_info.connected = true;
            world->set_camera_link(s.robot, s.camera_info);
            s.next_frame = {};   // the first frame at the next tick
          }
          break;
        case 3:
          if ((rev & (POLLHUP | POLLERR)) != 0 && s.can_fd == fds[k].fd) {
            world->detach_can(s.robot);
            s.can_fd = -1;
          }
          break;
        case 4:
          if (!s.camera || s.camera->fd.get() != fds[k].fd) break;
          if ((rev & POLLIN) != 0) {
            std::uint8_t sink[256];
            const ssize_t r = ::recv(fds[k].fd, sink, sizeof sink, MSG_DONTWAIT);
            if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) {
              drop_camera(s);
              break;
            }
          }
          if ((rev & (POLLHUP | POLLERR)) != 0) {
            drop_camera(s);
            break;
          }
          if ((rev & POLLOUT) != 0) flush_camera(s);
          break;
        default: break;
      }
    }
    return extra >= 0 ? fds.back().revents : 0;
  }

  void tick(TimePoint now) {
    world->step(now);
    const auto n = static_cast<long>(std::max<std::size_t>(slots.size(), 1));
    for (std::size_t i = 0; i < slots.size(); ++i) {
      auto& s = slots[i];
      if (!s.camera) continue;
      if (s.next_frame == TimePoint{}) {   // stagger robots across one period
        s.next_frame = now + frame_period * static_cast<long>(i) / n;
      }
      if (now < s.next_frame) continue;
      s.next_frame += frame_period;
      if (s.next_frame <= now) s.next_frame = now + frame_period;
      queue_frame(s);
      if (s.camera) world->set_camera_link(s.robot, s.camera_info);
    }
  }
};

SimServer::SimServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SimServer::~SimServer() = default;

Result<std::unique_ptr<SimServer>> SimServer::create(World& world, ServerConfig config) {
  auto impl = std::make_unique<Impl>();
  impl->world = &world;
  impl->config = config;
  impl->frame_period = std::chrono::nanoseconds(static_cast<long>(1e9 / world.spec().camera.rate_hz));
  std::error_code ec;
  std::filesystem::create_directories(config.run_dir, ec);
  if (ec) return fail(ErrorCode::kIo, "cannot create the run directory {}: {}", config.run_dir, ec.message());
  const auto& robots = world.spec().robots;
  if (config.base_port < 1 || config.base_port + static_cast<int>(robots.size()) - 1 > 65535) {
    return fail(ErrorCode::kInvalidInput, "base port {} with {} robots leaves 1..65535", config.base_port, robots.size());
  }
  impl->slots.resize(robots.size());
  for (std::size_t i = 0; i < robots.size(); ++i) {
    auto& s = impl->slots[i];
    const auto& r = robots[i];
    s.robot = i;
    s.endpoints.robot = r.id;
    if (r.devices.base) {
      const int port = config.base_port + static_cast<int>(i);
      auto fd = listen_tcp(port);
      if (!fd) return fail(fd.error().code, "robot '{}': {}", r.id, fd.error().message);
      s.base_listener = std::move(*fd);
      s.endpoints.tcp_port = port;
    }
    if (r.devices.trace_detector || r.devices.gripper) {
      const std::string path = (std::filesystem::path(config.run_dir) / (r.id + ".can")).string();
      s.endpoints.can_path = path;   // set first: removed by ~Impl even if listening fails
      auto fd = listen_unix(path, SOCK_SEQPACKET);
      if (!fd) return fail(fd.error().code, "robot '{}': {}", r.id, fd.error().message);
      s.can_listener = std::move(*fd);
    }
    if (r.devices.camera) {
      const std::string path = (std::filesystem::path(config.run_dir) / (r.id + ".camera")).string();
      s.endpoints.camera_path = path;
      auto fd = listen_unix(path, SOCK_STREAM);
      if (!fd) return fail(fd.error().code, "robot '{}': {}", r.id, fd.error().message);
      s.camera_listener = std::move(*fd);
    }
  }
  for (const auto& s : impl->slots) impl->endpoints.push_back(s.endpoints);
  return std::unique_ptr<SimServer>(new SimServer(std::move(impl)));
}

const std::vector<RobotEndpoints>& SimServer::endpoints() const { return impl_->endpoints; }

std::string SimServer::ready_json() const {
  nlohmann::json j;
  j["world"] = impl_->world->spec().name;
  j["run_dir"] = impl_->config.run_dir;
  auto robots = nlohmann::json::array();
  for (const auto& s : impl_->slots) {
    nlohmann::json r{{"id", s.endpoints.robot}};
    r["base"] = s.endpoints.tcp_port ? nlohmann::json(fmt::format("127.0.0.1:{}", *s.endpoints.tcp_port)) : nlohmann::json(nullptr);
    r["can"] = s.endpoints.can_path ? nlohmann::json("sim:" + *s.endpoints.can_path) : nlohmann::json(nullptr);
    r["camera"] = s.endpoints.camera_path ? nlohmann::json("sim:" + *s.endpoints.camera_path) : nlohmann::json(nullptr);
    robots.push_back(std::move(r));
  }
  j["robots"] = std::move(robots);
  return j.dump();
}

void SimServer::poll_io(std::chrono::milliseconds max_wait) { (void)impl_->poll_io(max_wait, -1); }
void SimServer::tick(TimePoint now) { impl_->tick(now); }

int SimServer::run(int in_fd, std::FILE* out, const volatile std::sig_atomic_t& stop,
                   const std::function<TimePoint()>& clock) {
  std::fprintf(out, "ready %s\n", ready_json().c_str());
  std::fflush(out);
  std::string line_buf;
  bool input_open = in_fd >= 0;
  TimePoint next_tick = clock();
  TimePoint next_status = next_tick + impl_->config.status_period;
  while (stop == 0) {
    const auto now = clock();
    if (now >= next_tick) {
      impl_->tick(now);
      next_tick += impl_->config.tick;
      if (next_tick <= now) next_tick = now + impl_->config.tick;   // overloaded: skip, never burst
      if (impl_->config.status_period.count() > 0 && now >= next_status) {
        std::fprintf(out, "%s\n", impl_->world->status_json().c_str());
        std::fflush(out);
        next_status += impl_->config.status_period;
        if (next_status <= now) next_status = now + impl_->config.status_period;
      }
    }
    // Wake for the next tick or, before it, for a base's SIP: SIPs keep a steady period instead of
    // being quantised to the tick (the World is then stepped at that time, without a camera frame).
    const TimePoint due = std::min(next_tick, impl_->world->next_base_due());
    if (due < next_tick && clock() >= due) {
      impl_->world->step(clock());
      continue;
    }
    // `left` is simulated time; poll() waits real time: time_scale simulated seconds per real one.
    const auto left_sim = due - clock();
    const auto left = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double, std::nano>(static_cast<double>(
            std::chrono::duration_cast<std::chrono::nanoseconds>(left_sim).count()) / impl_->config.time_scale));
    auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(left);
    if (wait < left) wait += std::chrono::milliseconds{1};   // round up: never wake before it
    if (wait.count() < 0) wait = std::chrono::milliseconds{0};
    const short rev = impl_->poll_io(wait, input_open ? in_fd : -1);
    if (input_open && (rev & (POLLIN | POLLHUP | POLLERR)) != 0) {
      char buf[4096];
      const ssize_t n = ::read(in_fd, buf, sizeof buf);
      if (n <= 0) {
        if (n == 0 || (errno != EINTR && errno != EAGAIN)) input_open = false;   // EOF: keep running
        continue;
      }
      line_buf.append(buf, static_cast<std::size_t>(n));
      std::size_t pos;
      while ((pos = line_buf.find('\n')) != std::string::npos) {
        std::string line = line_buf.substr(0, pos);
        line_buf.erase(0, pos + 1);
        if (!line.empty() && line.back() == '\r') line.pop_back();
        if (line.find_first_not_of(" \t") == std::string::npos) continue;
        if (line.find_first_not_of(" \t") == line.find("quit") && line.substr(line.find("quit")).find_first_not_of(" \t", 4) == std::string::npos) {
          std::fprintf(out, "ok quit\n");
          std::fflush(out);
          return 0;
        }
        std::fprintf(out, "%s\n", impl_->world->command(line).c_str());
        std::fflush(out);
      }
      if (line_buf.size() > 4096) {
        std::fprintf(out, "error command line longer than 4096 bytes\n");
        std::fflush(out);
        line_buf.clear();
      }
    }
  }
  return 0;
}

}  // namespace cadre::sim_world
