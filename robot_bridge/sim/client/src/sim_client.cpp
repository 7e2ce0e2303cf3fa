#include "cadre/sim_client/sim_client.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cadre/sim_client/camera_framing.hpp"

namespace cadre::sim_client {
namespace {

// The one seam from errno to cadre::Error in this library.
std::unexpected<Error> posix_fail(const std::string& what) {
  const int e = errno;
  return fail(ErrorCode::kIo, "{}: {} (errno {})", what, std::strerror(e), e);
}

Result<int> connect_unix(const std::string& path, int type) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof addr.sun_path) {
    return fail(ErrorCode::kInvalidInput, "sim socket path '{}' is longer than {} bytes", path, sizeof addr.sun_path - 1);
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, type | SOCK_CLOEXEC, 0);
  if (fd < 0) return posix_fail("socket(AF_UNIX) for " + path);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    auto err = posix_fail("connect to cadre-sim at " + path + " (is cadre-sim running with this --run-dir?)");
    ::close(fd);
    return err;
  }
  return fd;
}

class SimCameraSource final : public camera::FrameSource {
 public:
  SimCameraSource(std::string path, SimCameraOptions options) : path_(std::move(path)), options_(std::move(options)) {}
  ~SimCameraSource() override { drop(); }
  SimCameraSource(const SimCameraSource&) = delete;
  SimCameraSource& operator=(const SimCameraSource&) = delete;

  Result<void> open() {
    auto fd = connect_unix(path_, SOCK_STREAM);
    if (!fd) return std::unexpected(fd.error());
    fd_ = *fd;
    buf_.clear();
    return {};
  }

  Result<std::optional<camera::Frame>> next() override {
    if (fd_ < 0) {
      if (auto r = open(); !r) return std::unexpected(r.error());
    }
    using namespace std::chrono;
    const auto deadline = steady_clock::now() + options_.timeout;
    std::optional<std::pair<FrameHeader, std::vector<std::uint8_t>>> newest;
    for (;;) {
      // Take every complete frame already buffered; keep the newest.
      for (;;) {
        if (buf_.size() < kFrameHeaderSize) break;
        auto h = decode_frame_header(buf_);
        if (!h) {
          drop();
          return fail(h.error().code, "sim camera {}: {}", path_, h.error().message);
        }
        if (buf_.size() < kFrameHeaderSize + h->length) break;
        newest.emplace(*h, std::vector<std::uint8_t>(buf_.begin() + kFrameHeaderSize,
                                                     buf_.begin() + static_cast<std::ptrdiff_t>(kFrameHeaderSize + h->length)));
        buf_.erase(buf_.begin(), buf_.begin() + static_cast<std::ptrdiff_t>(kFrameHeaderSize + h->length));
      }
      // Read what is there now; wait only when no frame is complete yet.
      const auto left = duration_cast<milliseconds>(deadline - steady_clock::now());
      const int wait = newest ? 0 : static_cast<int>(std::max<milliseconds::rep>(left.count(), 0));
      pollfd p{fd_, POLLIN, 0};
      const int n = ::poll(&p, 1, wait);
      if (n < 0 && errno != EINTR) return posix_fail("poll on sim camera " + path_);
      if (n <= 0) {
        if (newest) return deliver(*newest);
        if (wait == 0) return fail(ErrorCode::kIo, "sim camera {}: no frame within {} ms", path_, options_.timeout.count());
        continue;
      }
      std::uint8_t chunk[65536];
      const ssize_t got = ::recv(fd_, chunk, sizeof chunk, MSG_DONTWAIT);
      if (got == 0 || (got < 0 && errno != EAGAIN && errno != EINTR)) {
        drop();
        return fail(ErrorCode::kIo, "sim camera {}: cadre-sim closed the connection (reconnecting on the next call)",
                    path_);
      }
      if (got > 0) buf_.insert(buf_.end(), chunk, chunk + got);
    }
  }

  std::string describe() const override { return "sim:" + path_; }

 private:
  Result<std::optional<camera::Frame>> deliver(const std::pair<FrameHeader, std::vector<std::uint8_t>>& f) {
    cv::Mat image;
    try {
      image = cv::imdecode(f.second, cv::IMREAD_COLOR);
    } catch (const cv::Exception& e) {
      drop();
      return fail(ErrorCode::kInvalidInput, "sim camera {}: frame {} does not decode: {}", path_, f.first.sequence, e.what());
    }
    if (image.empty() || image.cols != static_cast<int>(f.first.width) || image.rows != static_cast<int>(f.first.height)) {
      drop();
      return fail(ErrorCode::kInvalidInput, "sim camera {}: frame {} is not a {}x{} JPEG", path_, f.first.sequence,
                  f.first.width, f.first.height);
    }
    camera::Frame out;
    out.image = std::move(image);
    out.sequence = sequence_++;
    out.stamp = options_.clock();
    return std::optional<camera::Frame>(std::move(out));
  }

  void drop() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    buf_.clear();
  }

  std::string path_;
  SimCameraOptions options_;
  int fd_ = -1;
  std::vector<std::uint8_t> buf_;
  std::uint64_t sequence_ = 0;
};

}  // namespace

std::optional<std::string> sim_path(std::string_view spec) {
  constexpr std::string_view kPrefix = "sim:";
  if (spec.size() <= kPrefix.size() || spec.substr(0, kPrefix.size()) != kPrefix) return std::nullopt;
  return std::string(spec.substr(kPrefix.size()));
}

Result<std::unique_ptr<can::FrameStream>> connect_sim_can(const std::string& path) {
  auto fd = connect_unix(path, SOCK_SEQPACKET);
  if (!fd) return std::unexpected(fd.error());
  return can::adopt_frame_fd(*fd, "sim:" + path);
}

Result<std::unique_ptr<camera::FrameSource>> connect_sim_camera(const std::string& path, SimCameraOptions options) {
  auto source = std::make_unique<SimCameraSource>(path, std::move(options));
  if (auto r = source->open(); !r) return std::unexpected(r.error());
  return std::unique_ptr<camera::FrameSource>(std::move(source));
}

}  // namespace cadre::sim_client
