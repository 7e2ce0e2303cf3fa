#include "cadre/reorg/raft/io.hpp"

#include <algorithm>
#include <cstring>
#include <optional>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "cadre/reorg/raft/codec.hpp"

namespace cadre::reorg::raft {

namespace {

CadreIo& self(raft_io* io) { return *static_cast<CadreIo*>(io->impl); }

void set_error(raft_io* io, const Error& e) {
  std::snprintf(io->errmsg, RAFT_ERRMSG_BUF_SIZE, "%s", e.message.c_str());
}

// Entries as libraft's load expects them: one raft_malloc'd array, every payload in one batch.
int copy_entries(const std::vector<StoredEntry>& in, raft_entry** out, std::size_t* n) {
  *out = nullptr;
  *n = 0;
  if (in.empty()) return 0;
  std::size_t total = 0;
  for (const auto& e : in) total += e.data.size();
  auto* entries = static_cast<raft_entry*>(raft_calloc(in.size(), sizeof(raft_entry)));
  void* batch = raft_malloc(std::max<std::size_t>(total, 1));
  if (entries == nullptr || batch == nullptr) {
    raft_free(entries);
    raft_free(batch);
    return RAFT_NOMEM;
  }
  auto* cursor = static_cast<char*>(batch);
  for (std::size_t i = 0; i < in.size(); ++i) {
    entries[i].term = in[i].term;
    entries[i].type = static_cast<decltype(entries[i].type)>(in[i].type);
    entries[i].buf.base = cursor;
    entries[i].buf.len = in[i].data.size();
    entries[i].batch = batch;
    if (!in[i].data.empty()) std::memcpy(cursor, in[i].data.data(), in[i].data.size());
    cursor += in[i].data.size();
  }
  *out = entries;
  *n = in.size();
  return 0;
}

// A raft_malloc'd raft_snapshot with one raft_malloc'd buffer, as libraft frees it.
int to_raft_snapshot(const StoredSnapshot& s, raft_snapshot** out) {
  auto* snap = static_cast<raft_snapshot*>(raft_calloc(1, sizeof(raft_snapshot)));
  if (snap == nullptr) return RAFT_NOMEM;
  snap->index = s.index;
  snap->term = s.term;
  snap->configuration_index = s.configuration_index;
  raft_configuration_init(&snap->configuration);
  if (auto ok = decode_configuration(s.configuration, snap->configuration); !ok) {
    raft_free(snap);
    return RAFT_CORRUPT;
  }
  snap->bufs = static_cast<raft_buffer*>(raft_calloc(1, sizeof(raft_buffer)));
  void* data = raft_malloc(std::max<std::size_t>(s.data.size(), 1));
  if (snap->bufs == nullptr || data == nullptr) {
    raft_free(snap->bufs);
    raft_free(data);
    raft_configuration_close(&snap->configuration);
    raft_free(snap);
    return RAFT_NOMEM;
  }
  if (!s.data.empty()) std::memcpy(data, s.data.data(), s.data.size());
  snap->bufs[0].base = data;
  snap->bufs[0].len = s.data.size();
  snap->n_bufs = 1;
  *out = snap;
  return 0;
}

// A RAFT_CHANGE entry's payload is libraft's own encoding of the configuration (raft_start
// decodes it with configurationDecode), not cadre's codec.
std::optional<std::string> change_entry(const raft_configuration& conf) {
  raft_buffer buf{};
  if (raft_configuration_encode(&conf, &buf) != 0) return std::nullopt;
  std::string out{static_cast<const char*>(buf.base), buf.len};
  raft_free(buf.base);
  return out;
}

}  // namespace

struct CadreIo::Impl {
  static int init(raft_io* io, raft_id id, const char* address) {
    self(io).id_ = id;
    self(io).address_ = address != nullptr ? address : "";
    return 0;
  }

  static void close(raft_io* io, raft_io_close_cb cb) {
    CadreIo& s = self(io);
    s.closing_ = true;
    s.tick_cb_ = nullptr;
    s.recv_cb_ = nullptr;
    // Requests still pending complete with their own status: their writes are already in the
    // store (every write is synchronous). Completing appends with RAFT_CANCELED made libraft 0.15
    // cut its log back once per append, past its end with several in flight (appendLeaderCb:
    // a crash, simulation seed 214), and leaked a cancelled snapshot_get's snapshot.
    std::deque<Pending> pending;
    pending.swap(s.pending_);
    for (auto& p : pending) p.fire(0);
    if (cb != nullptr) cb(io);
  }

  static int load(raft_io* io, raft_term* term, raft_id* voted_for, raft_snapshot** snapshot, raft_index* start_index,
                  raft_entry** entries, std::size_t* n_entries) {
    CadreIo& s = self(io);
    auto st = s.store_.load();
    if (!st) {
      set_error(io, st.error());
      s.note(fmt::format("raft load: {}", st.error().message));
      return RAFT_IOERR;
    }
    *term = st->term;
    s.last_index_ = st->start_index + st->entries.size() - 1;
    *voted_for = st->voted_for;
    *start_index = st->start_index;
    *snapshot = nullptr;
    if (st->snapshot) {
      if (int rv = to_raft_snapshot(*st->snapshot, snapshot); rv != 0) return rv;
    }
    if (int rv = copy_entries(st->entries, entries, n_entries); rv != 0) {
      if (*snapshot != nullptr) {
        raft_configuration_close(&(*snapshot)->configuration);
        raft_free((*snapshot)->bufs[0].base);
        raft_free((*snapshot)->bufs);
        raft_free(*snapshot);
        *snapshot = nullptr;
      }
      return rv;
    }
    return 0;
  }

  static int start(raft_io* io, unsigned msecs, raft_io_tick_cb tick, raft_io_recv_cb recv) {
    CadreIo& s = self(io);
    s.tick_ms_ = s.max_tick_ms != 0 && s.max_tick_ms < msecs ? s.max_tick_ms : msecs;
    s.tick_cb_ = tick;
    s.recv_cb_ = recv;
    s.last_tick_ms_ = s.clock_();
    return 0;
  }

  static int bootstrap(raft_io* io, const raft_configuration* conf) {
    CadreIo& s = self(io);
    auto bytes = change_entry(*conf);
    if (!bytes) return RAFT_NOMEM;
    auto ok = s.store_.bootstrap(*bytes);
    if (!ok) {
      set_error(io, ok.error());
      return ok.error().code == ErrorCode::kConflict ? RAFT_CANTBOOTSTRAP : RAFT_IOERR;
    }
    return 0;
  }

  static int recover(raft_io* io, const raft_configuration* conf) {
    CadreIo& s = self(io);
    auto bytes = change_entry(*conf);
    if (!bytes) return RAFT_NOMEM;
    auto ok = s.store_.recover(*bytes);
    if (!ok) {
      set_error(io, ok.error());
      return RAFT_IOERR;
    }
    s.last_index_ += 1;
    return 0;
  }

  static int set_term(raft_io* io, raft_term term) {
    CadreIo& s = self(io);
    auto ok = s.store_.set_term(term);
    if (!ok) {
      set_error(io, ok.error());
      s.failed_write(fmt::format("raft set_term {}: {}", term, ok.error().message));
      return RAFT_IOERR;
    }
    return 0;
  }

  static int set_vote(raft_io* io, raft_id server_id) {
    CadreIo& s = self(io);
    auto ok = s.store_.set_vote(server_id);
    if (!ok) {
      set_error(io, ok.error());
      s.failed_write(fmt::format("raft set_vote {}: {}", server_id, ok.error().message));
      return RAFT_IOERR;
    }
    return 0;
  }

  static int send(raft_io* io, raft_io_send* req, const raft_message* message, raft_io_send_cb cb) {
    CadreIo& s = self(io);
    req->cb = cb;
    int status = 0;
    if (s.closing_) {
      status = RAFT_CANCELED;
    } else {
      raft_message copy = *message;  // shallow: a result carries no pointers
      if (s.clamp_heartbeat_match && copy.type == RAFT_IO_APPEND_ENTRIES_RESULT &&
          copy.append_entries_result.rejected == 0 && s.in_append_entries_ &&
          s.in_append_entries_->first == copy.server_id &&
          copy.append_entries_result.last_log_index > s.in_append_entries_->second) {
        copy.append_entries_result.last_log_index = s.in_append_entries_->second;
        ++s.clamped_;
      }
      auto bytes = encode_message(copy.type == RAFT_IO_APPEND_ENTRIES_RESULT ? copy : *message, s.id_, s.address_);
      if (!bytes) {
        s.note(fmt::format("raft: cannot send a message of type {}: {}", message->type, bytes.error().message));
        status = RAFT_NOCONNECTION;
      } else if (auto ok = s.transport_.send(message->server_id, std::move(*bytes)); !ok) {
        status = RAFT_NOCONNECTION;
      }
    }
    s.defer(s.clock_(), [req, status](int canceled) {
      if (req->cb != nullptr) req->cb(req, canceled != 0 ? canceled : status);
    });
    return 0;
  }

  static int append(raft_io* io, raft_io_append* req, const raft_entry entries[], unsigned n, raft_io_append_cb cb) {
    CadreIo& s = self(io);
    req->cb = cb;
    // The index the entries go to: after the last one stored (libraft appends in order, and
    // truncates before it overwrites).
    int status = 0;
    {
      std::vector<StoredEntry> batch;
      batch.reserve(n);
      for (unsigned i = 0; i < n; ++i) {
        batch.push_back({entries[i].term, static_cast<std::uint8_t>(entries[i].type),
                         std::string{static_cast<const char*>(entries[i].buf.base), entries[i].buf.len}});
      }
      // A failed write is reported by the call, not its callback: libraft then drops the entries
      // from its in-memory log at once (appendLeader / appendFollower error paths), before it
      // appends anything after them. (Reported through the callback, later appends would land
      // at the wrong indexes in between.)
      if (auto ok = s.store_.append(s.last_index_ + 1, batch); !ok) {
        set_error(io, ok.error());
        s.failed_write(fmt::format("raft append of {} entries at {}: {}", n, s.last_index_ + 1, ok.error().message));
        req->cb = nullptr;
        return RAFT_IOERR;
      }
      s.last_index_ += n;
    }
    s.defer(s.clock_() + s.disk_latency_ms, [req, status](int canceled) {
      if (req->cb != nullptr) req->cb(req, canceled != 0 ? canceled : status);
    });
    return 0;
  }

  static int truncate(raft_io* io, raft_index index) {
    CadreIo& s = self(io);
    if (auto ok = s.store_.truncate(index); !ok) {
      set_error(io, ok.error());
      s.failed_write(fmt::format("raft truncate {}: {}", index, ok.error().message));
      return RAFT_IOERR;
    }
    s.last_index_ = std::min<std::uint64_t>(s.last_index_, index == 0 ? 0 : index - 1);
    return 0;
  }

  static int snapshot_put(raft_io* io, unsigned trailing, raft_io_snapshot_put* req, const raft_snapshot* snapshot,
                          raft_io_snapshot_put_cb cb) {
    CadreIo& s = self(io);
    req->cb = cb;
    auto conf = encode_configuration(snapshot->configuration);
    if (!conf) {
      set_error(io, conf.error());
      return RAFT_INVALID;
    }
    StoredSnapshot stored{snapshot->index, snapshot->term, std::move(*conf), snapshot->configuration_index, {}};
    std::size_t total = 0;
    for (unsigned i = 0; i < snapshot->n_bufs; ++i) total += snapshot->bufs[i].len;
    stored.data.reserve(total);
    for (unsigned i = 0; i < snapshot->n_bufs; ++i) {
      stored.data.append(static_cast<const char*>(snapshot->bufs[i].base), snapshot->bufs[i].len);
    }
    int status = 0;
    if (auto ok = s.store_.put_snapshot(stored, trailing); !ok) {
      set_error(io, ok.error());
      s.failed_write(fmt::format("raft snapshot at {}: {}", snapshot->index, ok.error().message));
      req->cb = nullptr;
      return RAFT_IOERR;
    }
    if (trailing == 0) {
      s.last_index_ = snapshot->index;  // the snapshot replaced the whole log
    }
    s.defer(s.clock_() + s.disk_latency_ms, [req, status](int canceled) {
      if (req->cb != nullptr) req->cb(req, canceled != 0 ? canceled : status);
    });
    return 0;
  }

  static int snapshot_get(raft_io* io, raft_io_snapshot_get* req, raft_io_snapshot_get_cb cb) {
    CadreIo& s = self(io);
    req->cb = cb;
    auto got = s.store_.get_snapshot();
    raft_snapshot* snap = nullptr;
    int status = 0;
    if (!got) {
      status = RAFT_IOERR;
      s.note(fmt::format("raft snapshot_get: {}", got.error().message));
    } else if (!*got) {
      status = RAFT_NOTFOUND;
    } else {
      status = to_raft_snapshot(**got, &snap);
    }
    s.defer(s.clock_() + s.disk_latency_ms, [req, snap, status](int canceled) {
      if (req->cb != nullptr) req->cb(req, snap, canceled != 0 ? canceled : status);
    });
    return 0;
  }

  static raft_time time(raft_io* io) { return static_cast<raft_time>(self(io).clock_()); }

  static int random(raft_io* io, int min, int max) {
    if (max <= min) return min;
    std::uniform_int_distribution<int> d{min, max};
    return d(self(io).random_);
  }
};

CadreIo::CadreIo(RaftStore& store, Transport& transport, Clock clock, std::uint64_t seed, Log log)
    : store_(store), transport_(transport), clock_(std::move(clock)), log_(std::move(log)), random_(seed) {
  io_.version = 1;
  io_.impl = this;
  io_.init = &Impl::init;
  io_.close = &Impl::close;
  io_.load = &Impl::load;
  io_.start = &Impl::start;
  io_.bootstrap = &Impl::bootstrap;
  io_.recover = &Impl::recover;
  io_.set_term = &Impl::set_term;
  io_.set_vote = &Impl::set_vote;
  io_.send = &Impl::send;
  io_.append = &Impl::append;
  io_.truncate = &Impl::truncate;
  io_.snapshot_put = &Impl::snapshot_put;
  io_.snapshot_get = &Impl::snapshot_get;
  io_.time = &Impl::time;
  io_.random = &Impl::random;
  io_.async_work = nullptr;
}

CadreIo::~CadreIo() = default;

void CadreIo::note(const std::string& line) const {
  if (log_) log_(line);
}

void CadreIo::failed_write(const std::string& line) {
  if (!write_failure_) write_failure_ = line;
  note(line);
}

void CadreIo::defer(std::int64_t due_ms, std::function<void(int)> fire) {
  // In due order, and in request order among equal due times.
  auto at = std::upper_bound(pending_.begin(), pending_.end(), due_ms,
                             [](std::int64_t d, const Pending& p) { return d < p.due_ms; });
  pending_.insert(at, Pending{due_ms, std::move(fire)});
}

void CadreIo::deliver(std::string_view bytes) {
  if (paused || recv_cb_ == nullptr) return;
  DecodedMessage m;
  if (auto ok = decode_message(bytes, m); !ok) {
    ++rejected_;
    note(fmt::format("raft: dropped a message of {} bytes: {}", bytes.size(), ok.error().message));
    return;
  }
  m.message.server_address = m.address.c_str();
  if (m.message.type == RAFT_IO_APPEND_ENTRIES) {
    const raft_append_entries& ae = m.message.append_entries;
    in_append_entries_ = std::pair{m.message.server_id, ae.prev_log_index + ae.n_entries};
  }
  recv_cb_(&io_, &m.message);  // libraft now owns the message's memory
  in_append_entries_.reset();
}

std::size_t CadreIo::run_pending() {
  if (paused) return 0;
  std::size_t ran = 0;
  const std::int64_t now = clock_();
  // Callbacks may queue new requests: take only those due now, one at a time.
  while (!pending_.empty() && pending_.front().due_ms <= now) {
    Pending p = std::move(pending_.front());
    pending_.pop_front();
    p.fire(0);
    ++ran;
  }
  if (tick_cb_ != nullptr && now - last_tick_ms_ >= static_cast<std::int64_t>(tick_ms_)) {
    last_tick_ms_ = now;
    tick_cb_(&io_);
    ++ran;
  }
  return ran;
}

std::int64_t CadreIo::next_due_ms() const {
  std::int64_t due = tick_cb_ != nullptr ? last_tick_ms_ + static_cast<std::int64_t>(tick_ms_) : clock_() + 1000;
  if (!pending_.empty()) due = std::min(due, pending_.front().due_ms);
  return due;
}

}  // namespace cadre::reorg::raft
