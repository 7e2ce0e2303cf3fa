// CadreIo: cadre's raft_io (libraft's seam for disk and network). libraft never touches a file
// or a socket: it calls this io, which keeps Raft's durable state in a RaftStore (store.hpp:
// SQLite in cadre-reorgd, memory in simulations) and sends messages through a Transport (the
// cadre/raft DDS topic in cadre-reorgd, an in-memory network in simulations).
//
//   CadreIo io{store, transport, clock, seed};
//   raft_init(&raft, io.io(), &fsm, id, address);   // libraft drives it from here
//   ...each loop iteration:
//   io.deliver(bytes);          // a message that arrived for this server (decoded, validated)
//   io.run_pending();           // completions that are due, then the tick if msecs have passed
//
// The contract it keeps (services/reorg/raft/README.md has the whole list, with the libraft
// source that relies on each point):
//   - every callback (append, send, snapshot_put, snapshot_get) fires later, from run_pending(),
//     never inside the call that requested it, in the order they fall due (request order unless
//     disk_latency_ms was lowered while some were pending: harmless, the writes are synchronous);
//   - append, snapshot_put, set_term, set_vote and truncate write to the store synchronously, so
//     the data is durable (SqliteRaftStore: synchronous=FULL) before any callback that reports
//     it fires (with `disk_latency_ms`, the callback is held back for that long, as the fixture does);
//   - a store failure is reported to libraft (RAFT_IOERR on the call or its callback) and logged;
//   - send encodes the message at once (libraft may free it after the callback) and hands the
//     bytes to the transport; the callback then reports success: Raft tolerates lost messages;
//   - load/snapshot_get return raft_malloc'd memory in the layout libraft frees (one batch for
//     entries, bufs[0] for snapshot data);
//   - time() is the injected clock (ms); random() a seeded generator.
// Thread-safety: none; the thread that owns the raft instance calls everything.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <utility>
#include <random>
#include <string>
#include <string_view>

#include "cadre/reorg/raft/libraft.hpp"

#include "cadre/common/error.hpp"
#include "cadre/reorg/raft/store.hpp"

namespace cadre::reorg::raft {

class Transport {
 public:
  virtual ~Transport() = default;
  // Best effort, asynchronous: queue `bytes` for server `to`. An error means it was not queued
  // (libraft is told RAFT_NOCONNECTION and retries later).
  [[nodiscard]] virtual Result<void> send(std::uint64_t to, std::string bytes) = 0;
};

class CadreIo {
 public:
  using Clock = std::function<std::int64_t()>;  // ms, monotonic
  using Log = std::function<void(const std::string&)>;
  CadreIo(RaftStore& store, Transport& transport, Clock clock, std::uint64_t seed, Log log = {});
  ~CadreIo();
  CadreIo(const CadreIo&) = delete;
  CadreIo& operator=(const CadreIo&) = delete;

  [[nodiscard]] raft_io* io() { return &io_; }
  // A message for this server. Invalid bytes are logged and dropped (counted in rejected()).
  void deliver(std::string_view bytes);
  // Fires the completions that are due and the tick when it is due. Returns how many callbacks ran.
  std::size_t run_pending();
  // When run_pending() next has something to do (ms, the clock's scale), for a loop's wait.
  [[nodiscard]] std::int64_t next_due_ms() const;
  [[nodiscard]] bool started() const { return tick_cb_ != nullptr; }
  [[nodiscard]] std::uint64_t rejected() const { return rejected_; }
  [[nodiscard]] std::uint64_t clamped() const { return clamped_; }  // results the clamp lowered
  // The first write to the store that failed (a full disk, a lost file), if any: the replica
  // cannot keep what it is sent, so its process exits (Replica reports it as fatal).
  [[nodiscard]] const std::optional<std::string>& write_failure() const { return write_failure_; }

  // Simulation knobs: callbacks of disk operations are held back this long; a stopped io
  // delivers nothing, ticks never and fires no callback (a SIGSTOPped process).
  std::int64_t disk_latency_ms = 0;
  bool paused = false;
  // libraft 0.15 answers an AppendEntries that needs no write (a heartbeat, or entries it has)
  // at once, with its last *stored* index, which may hold stale entries of an old term; a new
  // leader that has appended at that index then takes them as a match (and counts them towards
  // commit), and the follower never converges (services/reorg/raft/README.md, "libraft's
  // heartbeat match"). The io clamps such an immediate success to what the message proved:
  // prev_log_index + n_entries (the Raft paper's matchIndex). Results sent later (after a
  // write, or a snapshot install) report exactly what was written and are left alone.
  // Off only to show the bug in a test.
  bool clamp_heartbeat_match = true;
  // libraft asks for a tick every heartbeat period and checks its election timer only then, so a
  // follower notices a dead leader up to a heartbeat late. Nonzero: tick at least this often
  // (ms). Extra ticks are harmless: libraft compares time() with its timers on each one.
  unsigned max_tick_ms = 0;

  struct Impl;  // the C callbacks' side (io.cpp)

 private:
  friend struct Impl;
  struct Pending {
    std::int64_t due_ms = 0;
    std::function<void(int canceled)> fire;  // canceled: nonzero overrides the request's status
  };
  void defer(std::int64_t due_ms, std::function<void(int)> fire);
  void note(const std::string& line) const;
  void failed_write(const std::string& line);

  raft_io io_{};
  RaftStore& store_;
  Transport& transport_;
  Clock clock_;
  Log log_;
  std::mt19937_64 random_;
  std::uint64_t id_ = 0;
  std::string address_;
  unsigned tick_ms_ = 0;
  std::int64_t last_tick_ms_ = 0;
  raft_io_tick_cb tick_cb_ = nullptr;
  raft_io_recv_cb recv_cb_ = nullptr;
  std::deque<Pending> pending_;
  std::uint64_t rejected_ = 0;
  std::uint64_t last_index_ = 0;  // of the last stored entry (the snapshot's when there is none)
  // While deliver() hands an AppendEntries to libraft: its sender and prev_log_index + n_entries.
  std::optional<std::pair<std::uint64_t, std::uint64_t>> in_append_entries_;
  std::uint64_t clamped_ = 0;
  std::optional<std::string> write_failure_;
  bool closing_ = false;
};

}  // namespace cadre::reorg::raft
