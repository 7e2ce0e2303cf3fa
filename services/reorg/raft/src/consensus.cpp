#include "cadre/reorg/raft/consensus.hpp"

#include <algorithm>
#include <cstring>
#include <utility>

#include <fmt/format.h>

namespace cadre::reorg::raft {

std::uint64_t server_id(std::string_view name) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h == 0 ? 1 : h;
}

namespace {

// A request libraft holds until its callback: the libraft struct first, then what we need.
template <typename Req>
struct Request {
  Req req{};
  Consensus::Done done;
};

Error raft_error(int rv, std::string_view what, struct ::raft* r) {
  const char* msg = (r != nullptr && r->errmsg[0] != '\0') ? raft_errmsg(r) : raft_strerror(rv);
  ErrorCode code = ErrorCode::kInternal;
  switch (rv) {
    case RAFT_NOTLEADER:
    case RAFT_LEADERSHIPLOST:
    case RAFT_CANTCHANGE:
    case RAFT_BUSY:
    case RAFT_DUPLICATEID:
    case RAFT_BADID:
    case RAFT_BADROLE: code = ErrorCode::kConflict; break;
    case RAFT_NOTFOUND: code = ErrorCode::kNotFound; break;
    case RAFT_IOERR:
    case RAFT_NOSPACE:
    case RAFT_CORRUPT: code = ErrorCode::kIo; break;
    case RAFT_TOOBIG: code = ErrorCode::kTooLarge; break;
    default: break;
  }
  return Error{code, fmt::format("{}: {} ({})", what, msg != nullptr ? msg : "?", rv)};
}

void finish(Consensus::Done& done, int status, std::uint64_t index, std::string_view what) {
  if (!done) return;
  if (status == 0) {
    done(index);
  } else {
    done(std::unexpected(Error{status == RAFT_LEADERSHIPLOST || status == RAFT_NOTLEADER ? ErrorCode::kConflict
                                                                                            : ErrorCode::kInternal,
                               fmt::format("{}: {} ({})", what, raft_strerror(status), status)}));
  }
}

}  // namespace

namespace {
FsmBinding& binding(raft_fsm* fsm) { return *static_cast<FsmBinding*>(fsm->data); }

int fsm_apply(raft_fsm* fsm, const raft_buffer* buf, void** result) {
  FsmBinding& b = binding(fsm);
  // libraft sets last_applied to this entry's index right after apply returns.
  const std::uint64_t index = raft_last_applied(b.raft) + 1;
  b.machine->apply(index, std::string_view{static_cast<const char*>(buf->base), buf->len});
  *result = nullptr;
  return 0;
}

int fsm_snapshot(raft_fsm* fsm, raft_buffer* bufs[], unsigned* n_bufs) {
  FsmBinding& b = binding(fsm);
  std::string bytes = b.machine->snapshot();
  auto* array = static_cast<raft_buffer*>(raft_calloc(1, sizeof(raft_buffer)));
  void* data = raft_malloc(std::max<std::size_t>(bytes.size(), 1));
  if (array == nullptr || data == nullptr) {
    raft_free(array);
    raft_free(data);
    return RAFT_NOMEM;
  }
  std::memcpy(data, bytes.data(), bytes.size());
  array[0].base = data;
  array[0].len = bytes.size();
  *bufs = array;
  *n_bufs = 1;
  return 0;
}

int fsm_restore(raft_fsm* fsm, raft_buffer* buf) {
  FsmBinding& b = binding(fsm);
  auto ok = b.machine->restore(std::string_view{static_cast<const char*>(buf->base), buf->len});
  if (!ok) {
    if (b.log) b.log(fmt::format("raft: cannot restore a snapshot of {} bytes: {}", buf->len, ok.error().message));
    return RAFT_CORRUPT;
  }
  raft_free(buf->base);  // restore takes ownership of the buffer on success
  return 0;
}
}  // namespace

void bind(FsmBinding& b, StateMachine& machine) {
  b.machine = &machine;
  b.fsm = raft_fsm{};
  b.fsm.version = 1;
  b.fsm.data = &b;
  b.fsm.apply = &fsm_apply;
  b.fsm.snapshot = &fsm_snapshot;
  b.fsm.restore = &fsm_restore;
}

struct Consensus::Impl {
  static void apply_cb(struct raft_apply* req, int status, void* /*result*/) {
    auto* r = static_cast<Request<struct raft_apply>*>(req->data);
    finish(r->done, status, req->index, "proposal");
    delete r;
  }
  static void barrier_cb(struct raft_barrier* req, int status) {
    auto* r = static_cast<Request<struct raft_barrier>*>(req->data);
    finish(r->done, status, req->index, "barrier");
    delete r;
  }
  static void change_cb(struct raft_change* req, int status) {
    auto* r = static_cast<Request<struct raft_change>*>(req->data);
    finish(r->done, status, 0, "configuration change");
    delete r;
  }
  static void transfer_cb(struct raft_transfer* req) {
    auto* r = static_cast<Request<struct raft_transfer>*>(req->data);
    if (r->done) r->done(std::uint64_t{0});
    delete r;
  }
};

Consensus::Consensus(ConsensusConfig config, RaftStore& store, Transport& transport, CadreIo::Clock clock,
                     StateMachine& fsm, Log log)
    : config_(std::move(config)),
      store_(store),
      log_(log),
      io_(store, transport, std::move(clock), config_.seed, log),
      id_(server_id(config_.name)),
      raft_(std::make_unique<struct ::raft>()) {
  bind(binding_, fsm);
  binding_.raft = raft_.get();
  binding_.log = log_;
}

Consensus::~Consensus() { close(); }

Result<void> Consensus::start() {
  if (started_) return fail(ErrorCode::kConflict, "raft: already started");
  if (int rv = raft_init(raft_.get(), io_.io(), &binding_.fsm, id_, config_.name.c_str()); rv != 0) {
    return std::unexpected(raft_error(rv, "raft_init", raft_.get()));
  }
  raft_->data = this;
  io_.max_tick_ms = config_.tick_ms;
  raft_set_election_timeout(raft_.get(), config_.election_timeout_ms);
  raft_set_heartbeat_timeout(raft_.get(), config_.heartbeat_timeout_ms);
  raft_set_install_snapshot_timeout(raft_.get(), config_.install_snapshot_timeout_ms);
  raft_set_snapshot_threshold(raft_.get(), config_.snapshot_threshold);
  raft_set_snapshot_trailing(raft_.get(), config_.snapshot_trailing);
  raft_set_pre_vote(raft_.get(), config_.pre_vote);
  // A new store is bootstrapped with the initial members; one with a term keeps its own.
  auto loaded = store_.load();
  if (!loaded) {
    raft_close(raft_.get(), nullptr);
    return fail(loaded.error().code, "raft store: {}", loaded.error().message);
  }
  if (loaded->term == 0 && loaded->entries.empty() && !loaded->snapshot && !config_.members.empty()) {
    raft_configuration conf;
    raft_configuration_init(&conf);
    for (const Member& m : config_.members) {
      if (int rv = raft_configuration_add(&conf, server_id(m.name), m.name.c_str(), m.role); rv != 0) {
        raft_configuration_close(&conf);
        raft_close(raft_.get(), nullptr);
        return fail(ErrorCode::kInvalidInput, "raft configuration: member '{}': {}", m.name, raft_strerror(rv));
      }
    }
    const int rv = raft_bootstrap(raft_.get(), &conf);
    raft_configuration_close(&conf);
    if (rv != 0) {
      Error e = raft_error(rv, "raft_bootstrap", raft_.get());
      raft_close(raft_.get(), nullptr);
      return std::unexpected(e);
    }
  }
  if (int rv = raft_start(raft_.get()); rv != 0) {
    Error e = raft_error(rv, "raft_start", raft_.get());
    raft_close(raft_.get(), nullptr);
    closed_ = true;
    return std::unexpected(e);
  }
  started_ = true;
  return {};
}

void Consensus::close() {
  if (!started_ || closed_) return;
  closed_ = true;
  raft_close(raft_.get(), nullptr);  // our io closes synchronously: everything is released here
}

bool Consensus::is_leader() const { return started_ && !closed_ && raft_state(raft_.get()) == RAFT_LEADER; }
bool Consensus::failed() const { return started_ && !closed_ && raft_state(raft_.get()) == RAFT_UNAVAILABLE; }
std::string Consensus::error_message() const {
  const char* m = started_ ? raft_errmsg(raft_.get()) : nullptr;
  return m != nullptr ? m : "";
}
std::uint64_t Consensus::term() const { return raft_->current_term; }
std::uint64_t Consensus::leader_id() const {
  if (!started_ || closed_) return 0;
  raft_id id = 0;
  const char* address = nullptr;
  raft_leader(raft_.get(), &id, &address);
  return id;
}
std::string Consensus::leader_name() const {
  if (!started_ || closed_) return {};
  raft_id id = 0;
  const char* address = nullptr;
  raft_leader(raft_.get(), &id, &address);
  return id == 0 || address == nullptr ? std::string{} : std::string{address};
}
std::uint64_t Consensus::last_applied() const { return started_ ? raft_last_applied(raft_.get()) : 0; }
std::uint64_t Consensus::commit_index() const { return raft_->commit_index; }
std::uint64_t Consensus::last_index() const { return started_ ? raft_last_index(raft_.get()) : 0; }

std::vector<Member> Consensus::configuration() const {
  std::vector<Member> out;
  for (unsigned i = 0; i < raft_->configuration.n; ++i) {
    const raft_server& s = raft_->configuration.servers[i];
    out.push_back({s.address != nullptr ? s.address : fmt::format("#{}", s.id), s.role});
  }
  return out;
}

// A request libraft holds until its callback: allocated here, freed by the callback, or here
// when libraft refuses it at once (`call` returns libraft's code).
template <typename Req, typename Call>
Result<void> Consensus::submit(std::string_view what, Done done, Call call) {
  if (!is_leader()) return fail(ErrorCode::kConflict, "raft: not the leader");
  auto* r = new Request<Req>{};
  r->req.data = r;
  r->done = std::move(done);
  if (int rv = call(&r->req); rv != 0) {
    delete r;
    return std::unexpected(raft_error(rv, what, raft_.get()));
  }
  return {};
}

Result<void> Consensus::propose(std::string command, Done done) {
  if (!is_leader()) return fail(ErrorCode::kConflict, "raft: not the leader");
  raft_buffer buf;
  buf.len = command.size();
  buf.base = raft_malloc(std::max<std::size_t>(command.size(), 1));
  if (buf.base == nullptr) return fail(ErrorCode::kInternal, "raft: out of memory for a {} byte command", command.size());
  std::memcpy(buf.base, command.data(), command.size());
  auto ok = submit<struct raft_apply>("raft_apply", std::move(done), [&](struct raft_apply* req) {
    return raft_apply(raft_.get(), req, &buf, 1, &Impl::apply_cb);
  });
  if (!ok) raft_free(buf.base);  // libraft took it only if it accepted the request
  return ok;
}

Result<void> Consensus::barrier(Done done) {
  return submit<struct raft_barrier>("raft_barrier", std::move(done), [&](struct raft_barrier* req) {
    return raft_barrier(raft_.get(), req, &Impl::barrier_cb);
  });
}

Result<void> Consensus::add(const std::string& name, Done done) {
  return submit<struct raft_change>(fmt::format("add replica '{}'", name), std::move(done), [&](struct raft_change* req) {
    return raft_add(raft_.get(), req, server_id(name), name.c_str(), &Impl::change_cb);
  });
}

Result<void> Consensus::assign(const std::string& name, int role, Done done) {
  return submit<struct raft_change>(fmt::format("assign replica '{}'", name), std::move(done),
                                    [&](struct raft_change* req) {
                                      return raft_assign(raft_.get(), req, server_id(name), role, &Impl::change_cb);
                                    });
}

Result<void> Consensus::remove(const std::string& name, Done done) {
  return submit<struct raft_change>(fmt::format("remove replica '{}'", name), std::move(done),
                                    [&](struct raft_change* req) {
                                      return raft_remove(raft_.get(), req, server_id(name), &Impl::change_cb);
                                    });
}

Result<void> Consensus::transfer(const std::string& name, Done done) {
  return submit<struct raft_transfer>(fmt::format("transfer leadership to '{}'", name), std::move(done),
                                      [&](struct raft_transfer* req) {
                                        return raft_transfer(raft_.get(), req, name.empty() ? 0 : server_id(name),
                                                             &Impl::transfer_cb);
                                      });
}

}  // namespace cadre::reorg::raft
