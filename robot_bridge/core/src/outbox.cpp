#include "cadre/bridge/outbox.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "cadre/reorg/codec.hpp"

namespace cadre::bridge {

namespace {

constexpr int kStateVersion = 2;  // 1: no incarnation (read and upgraded)
constexpr std::size_t kMaxStateBytes = std::size_t{64} << 20;

// The one place POSIX errors become cadre errors here.
std::unexpected<Error> posix_error(std::string_view what, const std::string& path) {
  const int e = errno;
  return fail(ErrorCode::kIo, "{} '{}': {}", what, path, std::strerror(e));
}

class Fd {
 public:
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() {
    if (fd_ >= 0) ::close(fd_);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  [[nodiscard]] int get() const { return fd_; }
  [[nodiscard]] int release() { return std::exchange(fd_, -1); }

 private:
  int fd_;
};

reorg::Input to_input(const OutboxBody& b) {
  return std::visit([](const auto& x) { return reorg::Input{x}; }, b);
}

}  // namespace

FileStateStore::~FileStateStore() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

Result<void> FileStateStore::lock() {
  if (lock_fd_ >= 0) return {};
  const std::string path = path_ + ".lock";
  Fd fd{::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)};
  if (fd.get() < 0) return posix_error("cannot create the lock file", path);
  while (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    if (errno == EWOULDBLOCK) {
      return fail(ErrorCode::kConflict, "state file '{}' is in use by another process (it holds '{}')", path_,
                  path);
    }
    return posix_error("cannot lock", path);
  }
  lock_fd_ = fd.release();
  return {};
}

Result<void> prepare_state_dir(const std::string& dir) {
  if (dir.empty()) return fail(ErrorCode::kInvalidInput, "state dir: must not be empty");
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(ErrorCode::kIo, "state dir '{}': cannot be created: {}", dir, ec.message());
  if (!std::filesystem::is_directory(dir, ec)) {
    return fail(ErrorCode::kIo, "state dir '{}': not a directory", dir);
  }
  // A file made and removed, not access(2): it also catches a read-only file system.
  const std::string probe = (std::filesystem::path{dir} / fmt::format(".cadre-probe-{}", ::getpid())).string();
  {
    Fd fd{::open(probe.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0600)};
    if (fd.get() < 0) {
      const int e = errno;
      return fail(ErrorCode::kIo, "state dir '{}': cannot write in it: {}", dir, std::strerror(e));
    }
  }
  if (::unlink(probe.c_str()) != 0) return posix_error("state dir: cannot remove", probe);
  return {};
}

std::string state_path(const std::string& dir, const std::string& name) {
  const std::filesystem::path p{name};
  if (p.is_absolute()) return name;
  return (std::filesystem::path{dir} / p).string();
}

Result<std::optional<std::string>> FileStateStore::load() {
  std::error_code ec;
  if (!std::filesystem::exists(path_, ec)) {
    if (ec) return fail(ErrorCode::kIo, "state file '{}': {}", path_, ec.message());
    return std::optional<std::string>{};
  }
  const auto size = std::filesystem::file_size(path_, ec);
  if (ec) return fail(ErrorCode::kIo, "state file '{}': {}", path_, ec.message());
  if (size > kMaxStateBytes) return fail(ErrorCode::kTooLarge, "state file '{}' is {} bytes", path_, size);
  std::ifstream in{path_, std::ios::binary};
  if (!in) return posix_error("cannot read state file", path_);
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return posix_error("cannot read state file", path_);
  return std::optional<std::string>{s.str()};
}

Result<void> FileStateStore::save(const std::string& document) {
  const std::string tmp = path_ + ".tmp";
  {
    Fd fd{::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)};
    if (fd.get() < 0) return posix_error("cannot create", tmp);
    std::size_t off = 0;
    while (off < document.size()) {
      const ssize_t n = ::write(fd.get(), document.data() + off, document.size() - off);
      if (n < 0) {
        if (errno == EINTR) continue;
        return posix_error("cannot write", tmp);
      }
      off += static_cast<std::size_t>(n);
    }
    if (::fsync(fd.get()) != 0) return posix_error("cannot fsync", tmp);
    if (::close(fd.release()) != 0) return posix_error("cannot close", tmp);
  }
  if (::rename(tmp.c_str(), path_.c_str()) != 0) return posix_error("cannot rename over", path_);
  std::string dir = std::filesystem::path{path_}.parent_path().string();
  if (dir.empty()) dir = ".";
  Fd d{::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)};
  if (d.get() >= 0) (void)::fsync(d.get());  // best effort: the rename is done either way
  return {};
}

Result<Outbox> Outbox::open(std::string sender, StateStore& store, OutboxOptions options) {
  if (sender.empty()) return fail(ErrorCode::kInvalidInput, "outbox: the sender must not be empty");
  if (!options.utc_ms) options.utc_ms = utc_ms_now;
  Outbox box{std::move(sender), store, options};
  auto doc = store.load();
  if (!doc) return std::unexpected(doc.error());
  if (!*doc) {
    box.incarnation_ = next_incarnation(box.options_.utc_ms());
    return box;
  }
  const nlohmann::json j = nlohmann::json::parse(**doc, nullptr, false);
  auto bad = [](std::string_view why) { return fail(ErrorCode::kInvalidInput, "outbox state: {}", why); };
  if (j.is_discarded() || !j.is_object()) return bad("not a JSON object");
  if (!j.contains("version") || !j["version"].is_number_integer() || (j["version"] != 1 && j["version"] != 2)) {
    return bad(fmt::format("unknown version (this bridge reads 1 and {})", kStateVersion));
  }
  const bool v1 = j["version"] == 1;
  if (!j.contains("sender") || !j["sender"].is_string()) return bad("no sender");
  if (j["sender"].get<std::string>() != box.sender_) {
    return fail(ErrorCode::kConflict, "outbox state belongs to sender '{}', not '{}'", j["sender"].get<std::string>(),
                box.sender_);
  }
  if (!v1) {
    if (!j.contains("incarnation") || !j["incarnation"].is_number_unsigned() || j["incarnation"] == 0) {
      return bad("incarnation must be an unsigned integer >= 1");
    }
    box.incarnation_ = j["incarnation"].get<std::uint64_t>();
  }
  if (!j.contains("next_seq") || !j["next_seq"].is_number_unsigned() || !j.contains("acked") ||
      !j["acked"].is_number_unsigned()) {
    return bad("next_seq and acked must be unsigned integers");
  }
  box.next_seq_ = j["next_seq"].get<std::uint64_t>();
  box.acked_ = j["acked"].get<std::uint64_t>();
  if (box.next_seq_ < 1 || box.acked_ >= box.next_seq_) return bad("acked must be below next_seq >= 1");
  if (!j.contains("pending") || !j["pending"].is_array()) return bad("pending must be a list");
  for (const auto& p : j["pending"]) {
    if (!p.is_object() || !p.contains("seq") || !p["seq"].is_number_unsigned() || !p.contains("input")) {
      return bad("a pending entry needs seq and input");
    }
    const auto seq = p["seq"].get<std::uint64_t>();
    if (seq <= box.acked_ || seq >= box.next_seq_ || box.pending_.contains(seq)) {
      return bad(fmt::format("pending seq {} outside (acked, next_seq) or repeated", seq));
    }
    auto in = reorg::decode_input(p["input"]);
    if (!in) return bad(fmt::format("pending seq {}: {}", seq, in.error().message));
    Pending entry;
    if (auto* e = std::get_if<reorg::AppEvent>(&*in)) {
      entry.body = std::move(*e);
    } else if (auto* a = std::get_if<reorg::GoalAchieved>(&*in)) {
      entry.body = *a;
    } else if (auto* f = std::get_if<reorg::GoalFailed>(&*in)) {
      entry.body = *f;
    } else {
      return bad(fmt::format("pending seq {} is not an event, achieved or failed", seq));
    }
    box.pending_.emplace(seq, std::move(entry));
  }
  if (v1) {
    // Numbered before incarnations: the service holds no watermark of this numbering any more,
    // so its pending messages start a new incarnation (renumbered from 1), written now.
    auto r = box.renew(0);
    if (!r) return fail(r.error().code, "upgrading a version 1 outbox state: {}", r.error().message);
    box.upgraded_ = true;
  }
  return box;
}

Result<void> Outbox::persist() const {
  nlohmann::json pending = nlohmann::json::array();
  for (const auto& [seq, p] : pending_) pending.push_back({{"seq", seq}, {"input", reorg::encode(to_input(p.body))}});
  const nlohmann::json j{{"version", kStateVersion},
                         {"sender", sender_},
                         {"incarnation", incarnation_},
                         {"next_seq", next_seq_},
                         {"acked", acked_},
                         {"pending", std::move(pending)}};
  return store_->save(j.dump());
}

Result<std::uint64_t> Outbox::enqueue(OutboxBody body, TimePoint /*now*/) {
  if (pending_.size() >= options_.max_pending) {
    return fail(ErrorCode::kTooLarge, "outbox: {} messages unacknowledged", pending_.size());
  }
  const std::uint64_t seq = next_seq_;
  pending_.emplace(seq, Pending{std::move(body), std::nullopt});
  ++next_seq_;
  if (auto ok = persist(); !ok) {
    pending_.erase(seq);
    --next_seq_;
    return std::unexpected(ok.error());
  }
  return seq;
}

std::vector<Outgoing> Outbox::due(TimePoint now) {
  std::vector<Outgoing> out;
  for (auto& [seq, p] : pending_) {
    const bool never = !p.sent_at.has_value();
    if (!never && now - *p.sent_at < options_.resend_after) continue;
    out.push_back({sender_, incarnation_, seq, p.body, !never});
    p.sent_at = now;
  }
  return out;
}

Result<AckResult> Outbox::acknowledge(const SenderAck& ack) {
  AckResult r;
  if (ack.min_incarnation != 0 && ack.min_incarnation >= incarnation_) {
    auto renewal = renew(std::max({ack.min_incarnation, ack.incarnation, incarnation_}));
    if (!renewal) return std::unexpected(renewal.error());
    r.renewal = *renewal;
    return r;
  }
  if (ack.incarnation != incarnation_ || ack.watermark <= acked_) return r;
  acked_ = ack.watermark;
  if (next_seq_ <= ack.watermark) next_seq_ = ack.watermark + 1;
  const auto end = pending_.upper_bound(ack.watermark);
  r.dropped = static_cast<std::size_t>(std::distance(pending_.begin(), end));
  pending_.erase(pending_.begin(), end);
  if (auto ok = persist(); !ok) return std::unexpected(ok.error());
  return r;
}

Result<Renewal> Outbox::renew(std::uint64_t above) {
  Renewal r{incarnation_, next_incarnation(options_.utc_ms(), above), above, pending_.size()};
  std::map<std::uint64_t, Pending> renumbered;
  std::uint64_t seq = 0;
  for (const auto& [old_seq, p] : pending_) renumbered.emplace(++seq, Pending{p.body, std::nullopt});
  const auto old = std::make_tuple(incarnation_, next_seq_, acked_);
  std::swap(pending_, renumbered);
  incarnation_ = r.to;
  next_seq_ = seq + 1;
  acked_ = 0;
  if (auto ok = persist(); !ok) {
    std::swap(pending_, renumbered);
    std::tie(incarnation_, next_seq_, acked_) = old;
    return std::unexpected(ok.error());
  }
  return r;
}

}  // namespace cadre::bridge
