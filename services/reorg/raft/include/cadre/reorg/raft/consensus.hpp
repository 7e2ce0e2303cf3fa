// Consensus: one Raft server (libraft's struct raft) over cadre's io (io.hpp), with a C++ state
// machine behind libraft's raft_fsm. cadre-reorgd's loop and the simulations drive it the same way.
//
//   Consensus c{{.id = server_id("r1"), .voters = {...}}, store, transport, clock, fsm};
//   if (auto ok = c.start(); !ok) ...                 // bootstraps a new store with `voters`
//   ...each loop iteration:
//   c.deliver(bytes);                                // what the transport received
//   c.step();                                        // completions and ticks that are due
//   if (c.is_leader()) c.propose(command, [](Result<std::uint64_t> index) { ... });
//
// StateMachine::apply sees each committed command once, in index order; propose's callback
// fires after the command was applied on this server (so it is committed: a majority has it
// durably), or with an error when it will not be (leadership lost, shutdown).
// Server ids are stable numbers derived from the replica names (server_id()).
// Thread-safety: none; one thread owns it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cadre/common/error.hpp"
#include "cadre/reorg/raft/io.hpp"
#include "cadre/reorg/raft/store.hpp"

namespace cadre::reorg::raft {

class StateMachine {
 public:
  virtual ~StateMachine() = default;
  // A committed RAFT_COMMAND entry. Must not fail: a command it cannot use is its to log and skip.
  virtual void apply(std::uint64_t index, std::string_view command) = 0;
  // The whole state as of the last applied index.
  [[nodiscard]] virtual std::string snapshot() = 0;
  // Replaces the state with a snapshot's (an error stops this server's Raft: it is logged).
  [[nodiscard]] virtual Result<void> restore(std::string_view bytes) = 0;
};

// libraft's raft_fsm over a StateMachine, also for a raft instance someone else owns (the
// raft/fixture.h cluster in tests): set `raft` to the instance that uses `fsm` before it applies.
struct FsmBinding {
  raft_fsm fsm{};
  StateMachine* machine = nullptr;
  struct ::raft* raft = nullptr;
  std::function<void(const std::string&)> log;
};
void bind(FsmBinding& b, StateMachine& machine);

// A replica's name ("r1") -> its Raft server id: FNV-1a 64 of the name, never 0.
[[nodiscard]] std::uint64_t server_id(std::string_view name);

struct Member {
  std::string name;      // the replica's name; its server id is server_id(name)
  int role = RAFT_VOTER; // RAFT_VOTER, RAFT_STANDBY or RAFT_SPARE
};

struct ConsensusConfig {
  std::string name;                 // this replica
  std::vector<Member> members;      // the initial configuration, for a new store; empty: join
                                    // (wait for a leader to add this server and send it the log)
  unsigned election_timeout_ms = 300;  // libraft randomizes each timeout in [T, 2T]
  unsigned heartbeat_timeout_ms = 50;
  // Tick libraft at least this often (ms; 0: every heartbeat, libraft's own choice). cadre-reorgd
  // uses 10: a follower then starts its election within 10 ms of its timeout, not 50.
  unsigned tick_ms = 0;
  // A leader that sent a snapshot and heard no result in this long sends it again. libraft's
  // default, 30 s, is what a follower that crashed during an install waits before it catches up.
  unsigned install_snapshot_timeout_ms = 3000;
  unsigned snapshot_threshold = 2048;  // entries applied since the last snapshot
  unsigned snapshot_trailing = 512;    // entries kept after a snapshot, for lagging followers
  bool pre_vote = true;                // a rejoining server does not disrupt a live leader
  std::uint64_t seed = 1;              // for libraft's randomized timeouts
};

class Consensus {
 public:
  using Log = CadreIo::Log;
  Consensus(ConsensusConfig config, RaftStore& store, Transport& transport, CadreIo::Clock clock, StateMachine& fsm,
            Log log = {});
  ~Consensus();
  Consensus(const Consensus&) = delete;
  Consensus& operator=(const Consensus&) = delete;

  [[nodiscard]] Result<void> start();
  void deliver(std::string_view bytes) { io_.deliver(bytes); }
  void step() { (void)io_.run_pending(); }
  [[nodiscard]] std::int64_t next_due_ms() const { return io_.next_due_ms(); }
  // Closes the server (pending proposals fail with a shutdown error). Idempotent.
  void close();

  [[nodiscard]] bool started() const { return started_; }
  // libraft stopped this server for good (a failed write of its term or vote, a snapshot it
  // could not restore): its process should exit and be restarted on its store.
  [[nodiscard]] bool failed() const;
  [[nodiscard]] std::string error_message() const;  // libraft's last error message
  [[nodiscard]] bool is_leader() const;
  [[nodiscard]] std::uint64_t term() const;
  [[nodiscard]] std::uint64_t leader_id() const;  // 0: none known
  [[nodiscard]] std::string leader_name() const;  // "" when none known
  [[nodiscard]] std::uint64_t last_applied() const;
  [[nodiscard]] std::uint64_t commit_index() const;
  [[nodiscard]] std::uint64_t last_index() const;
  [[nodiscard]] std::uint64_t id() const { return id_; }
  [[nodiscard]] const std::string& name() const { return config_.name; }
  // The current configuration: members and roles.
  [[nodiscard]] std::vector<Member> configuration() const;

  using Done = std::function<void(Result<std::uint64_t>)>;  // the applied index, or why not
  [[nodiscard]] Result<void> propose(std::string command, Done done);
  [[nodiscard]] Result<void> barrier(Done done);
  // Membership (Raft configuration changes): a new member joins as a spare, is promoted to voter
  // (libraft catches it up first), or is removed.
  [[nodiscard]] Result<void> add(const std::string& name, Done done);
  [[nodiscard]] Result<void> assign(const std::string& name, int role, Done done);
  [[nodiscard]] Result<void> remove(const std::string& name, Done done);
  [[nodiscard]] Result<void> transfer(const std::string& name, Done done);

  [[nodiscard]] CadreIo& io() { return io_; }

  struct Impl;

 private:
  friend struct Impl;
  template <typename Req, typename Call>
  Result<void> submit(std::string_view what, Done done, Call call);
  ConsensusConfig config_;
  RaftStore& store_;
  Log log_;
  CadreIo io_;
  std::uint64_t id_ = 0;
  std::unique_ptr<struct ::raft> raft_;
  FsmBinding binding_;
  bool started_ = false;
  bool closed_ = false;
};

}  // namespace cadre::reorg::raft
