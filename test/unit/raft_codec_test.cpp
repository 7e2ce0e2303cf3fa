// Raft message codec (services/reorg/raft/codec.hpp): round trips of every libraft message type
// with edge values, the memory layout libraft frees, every prefix and trailing bytes rejected,
// the limits, and failing allocations. A counting raft_heap is installed for every test: each
// test ends with no raft_malloc'd byte outstanding and no foreign free, or it fails.
#include <sys/mman.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include <gtest/gtest.h>

#include "cadre/reorg/raft/codec.hpp"

namespace cadre::reorg::raft {
namespace {

constexpr std::uint64_t kMax64 = std::numeric_limits<std::uint64_t>::max();

// ---- a raft_heap that counts what is live and fails the allocation it is told to -----------

class CountingHeap {
 public:
  void install() {
    heap_ = raft_heap{this, &CountingHeap::malloc_, &CountingHeap::free_, &CountingHeap::calloc_,
                      &CountingHeap::realloc_, &CountingHeap::aligned_alloc_, &CountingHeap::aligned_free_};
    raft_heap_set(&heap_);
  }
  static void uninstall() { raft_heap_set_default(); }

  [[nodiscard]] std::size_t live() const { return live_.size(); }
  [[nodiscard]] std::size_t foreign_frees() const { return foreign_frees_; }
  [[nodiscard]] std::size_t allocations() const { return allocations_; }
  // The k-th allocation from now on (0: the next one) returns NULL; -1: none fails.
  void fail_at(long k) {
    fail_at_ = k;
    allocations_ = 0;
  }

 private:
  static CountingHeap& self(void* data) { return *static_cast<CountingHeap*>(data); }
  bool should_fail() {
    const bool f = fail_at_ >= 0 && static_cast<long>(allocations_) == fail_at_;
    ++allocations_;
    return f;
  }
  void* track(void* p) {
    if (p != nullptr) live_[p] = true;
    return p;
  }
  void untrack(void* p) {
    if (p == nullptr) return;
    if (live_.erase(p) == 0) ++foreign_frees_;
  }
  static void* malloc_(void* data, std::size_t n) {
    CountingHeap& h = self(data);
    return h.should_fail() ? nullptr : h.track(std::malloc(n));
  }
  static void free_(void* data, void* p) {
    self(data).untrack(p);
    std::free(p);
  }
  static void* calloc_(void* data, std::size_t n, std::size_t size) {
    CountingHeap& h = self(data);
    return h.should_fail() ? nullptr : h.track(std::calloc(n, size));
  }
  static void* realloc_(void* data, void* p, std::size_t n) {
    CountingHeap& h = self(data);
    if (h.should_fail()) return nullptr;  // p stays valid and live
    void* q = std::realloc(p, n);
    if (q == nullptr) return nullptr;
    if (p != nullptr) h.live_.erase(p);
    return h.track(q);
  }
  static void* aligned_alloc_(void* data, std::size_t alignment, std::size_t n) {
    CountingHeap& h = self(data);
    return h.should_fail() ? nullptr : h.track(std::aligned_alloc(alignment, n));
  }
  static void aligned_free_(void* data, std::size_t /*alignment*/, void* p) { free_(data, p); }

  raft_heap heap_{};
  std::unordered_map<void*, bool> live_;
  std::size_t foreign_frees_ = 0;
  std::size_t allocations_ = 0;
  long fail_at_ = -1;
};

// An anonymous read-only mapping of zero pages: a large buffer that costs no memory until read.
class ZeroPages {
 public:
  explicit ZeroPages(std::size_t n) : n_(n) {
    p_ = mmap(nullptr, n_, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  }
  ~ZeroPages() {
    if (p_ != MAP_FAILED) munmap(p_, n_);
  }
  ZeroPages(const ZeroPages&) = delete;
  ZeroPages& operator=(const ZeroPages&) = delete;
  [[nodiscard]] bool ok() const { return p_ != MAP_FAILED; }
  [[nodiscard]] void* data() const { return p_; }
  [[nodiscard]] std::string_view view() const { return {static_cast<const char*>(p_), n_}; }

 private:
  std::size_t n_;
  void* p_;
};

class RaftCodec : public ::testing::Test {
 protected:
  void SetUp() override { heap_.install(); }
  void TearDown() override {
    EXPECT_EQ(heap_.live(), 0u) << "raft_malloc'd blocks leaked";
    EXPECT_EQ(heap_.foreign_frees(), 0u) << "raft_free of memory raft_malloc did not give";
    CountingHeap::uninstall();
  }
  CountingHeap heap_;
};

// ---- building messages ------------------------------------------------------------------------

raft_message blank(unsigned short type) {
  raft_message m;
  std::memset(&m, 0, sizeof m);
  m.type = type;
  m.server_id = 99;  // the destination, as libraft gives it to send: not encoded
  m.server_address = "destination";
  return m;
}

// Entries whose payloads live in this object (not raft_malloc'd), for encoding.
struct Entries {
  std::vector<std::string> payloads;
  std::vector<raft_entry> entries;
  void add(raft_term term, unsigned short type, std::string payload) {
    payloads.push_back(std::move(payload));
    entries.push_back(raft_entry{term, type, {nullptr, 0}, nullptr});
  }
  void into(raft_append_entries& a) {
    for (std::size_t i = 0; i < entries.size(); ++i) {  // payloads may have moved since add()
      entries[i].buf.base = payloads[i].empty() ? nullptr : payloads[i].data();
      entries[i].buf.len = payloads[i].size();
    }
    a.entries = entries.empty() ? nullptr : entries.data();
    a.n_entries = static_cast<unsigned>(entries.size());
  }
};

// A configuration built with raft_configuration_add (so raft_malloc'd), closed by the destructor.
struct Conf {
  raft_configuration c{};
  Conf() { raft_configuration_init(&c); }
  ~Conf() { raft_configuration_close(&c); }
  Conf(const Conf&) = delete;
  Conf& operator=(const Conf&) = delete;
  Conf& add(raft_id id, const std::string& address, int role) {
    EXPECT_EQ(raft_configuration_add(&c, id, address.c_str(), role), 0);
    return *this;
  }
};

std::string bytes_of(const raft_buffer& b) { return b.len == 0 ? std::string() : std::string(static_cast<const char*>(b.base), b.len); }

void expect_same_conf(const raft_configuration& want, const raft_configuration& got) {
  ASSERT_EQ(got.n, want.n);
  if (want.n == 0) {
    EXPECT_EQ(got.servers, nullptr);
  }
  for (unsigned i = 0; i < want.n; ++i) {
    EXPECT_EQ(got.servers[i].id, want.servers[i].id) << "server " << i;
    EXPECT_EQ(got.servers[i].role, want.servers[i].role) << "server " << i;
    EXPECT_STREQ(got.servers[i].address, want.servers[i].address) << "server " << i;
  }
}

// libraft's layout for received entries: NULL for none; else one batch, payloads in order in it.
void expect_libraft_layout(const raft_append_entries& a) {
  if (a.n_entries == 0) {
    EXPECT_EQ(a.entries, nullptr);
    return;
  }
  ASSERT_NE(a.entries, nullptr);
  const auto* batch = static_cast<const char*>(a.entries[0].batch);
  ASSERT_NE(batch, nullptr);
  std::size_t offset = 0;
  for (unsigned i = 0; i < a.n_entries; ++i) {
    EXPECT_EQ(a.entries[i].batch, batch) << "entry " << i;
    EXPECT_EQ(a.entries[i].buf.base, batch + offset) << "entry " << i;
    offset += a.entries[i].buf.len;
  }
}

void expect_same(const raft_message& want, const raft_message& got) {
  ASSERT_EQ(got.type, want.type);
  switch (want.type) {
    case RAFT_IO_REQUEST_VOTE: {
      const auto &w = want.request_vote, &g = got.request_vote;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.candidate_id, w.candidate_id);
      EXPECT_EQ(g.last_log_index, w.last_log_index);
      EXPECT_EQ(g.last_log_term, w.last_log_term);
      EXPECT_EQ(g.disrupt_leader, w.disrupt_leader);
      EXPECT_EQ(g.pre_vote, w.pre_vote);
      break;
    }
    case RAFT_IO_REQUEST_VOTE_RESULT: {
      const auto &w = want.request_vote_result, &g = got.request_vote_result;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.vote_granted, w.vote_granted);
      EXPECT_EQ(g.pre_vote, w.pre_vote);
      break;
    }
    case RAFT_IO_APPEND_ENTRIES: {
      const auto &w = want.append_entries, &g = got.append_entries;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.prev_log_index, w.prev_log_index);
      EXPECT_EQ(g.prev_log_term, w.prev_log_term);
      EXPECT_EQ(g.leader_commit, w.leader_commit);
      ASSERT_EQ(g.n_entries, w.n_entries);
      for (unsigned i = 0; i < w.n_entries; ++i) {
        EXPECT_EQ(g.entries[i].term, w.entries[i].term) << "entry " << i;
        EXPECT_EQ(g.entries[i].type, w.entries[i].type) << "entry " << i;
        EXPECT_EQ(bytes_of(g.entries[i].buf), bytes_of(w.entries[i].buf)) << "entry " << i;
      }
      expect_libraft_layout(g);
      break;
    }
    case RAFT_IO_APPEND_ENTRIES_RESULT: {
      const auto &w = want.append_entries_result, &g = got.append_entries_result;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.rejected, w.rejected);
      EXPECT_EQ(g.last_log_index, w.last_log_index);
      break;
    }
    case RAFT_IO_INSTALL_SNAPSHOT: {
      const auto &w = want.install_snapshot, &g = got.install_snapshot;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.last_index, w.last_index);
      EXPECT_EQ(g.last_term, w.last_term);
      EXPECT_EQ(g.conf_index, w.conf_index);
      expect_same_conf(w.conf, g.conf);
      EXPECT_EQ(bytes_of(g.data), bytes_of(w.data));
      EXPECT_NE(g.data.base, nullptr);  // raft_free'd by libraft, even when empty
      EXPECT_EQ(g.data.len, w.data.len);
      break;
    }
    case RAFT_IO_TIMEOUT_NOW: {
      const auto &w = want.timeout_now, &g = got.timeout_now;
      EXPECT_EQ(g.term, w.term);
      EXPECT_EQ(g.last_log_index, w.last_log_index);
      EXPECT_EQ(g.last_log_term, w.last_log_term);
      break;
    }
    default: FAIL() << "unknown type " << want.type;
  }
}

std::string encode(const raft_message& m, raft_id sender = 7, std::string_view address = "replica-7") {
  auto bytes = encode_message(m, sender, address);
  EXPECT_TRUE(bytes) << bytes.error().message;
  return bytes ? *bytes : std::string();
}

// Encode, decode, compare every field and the sender, re-encode to the same bytes, release.
void round_trip(const raft_message& m, raft_id sender = 7, std::string_view address = "replica-7") {
  const std::string bytes = encode(m, sender, address);
  DecodedMessage d;
  auto ok = decode_message(bytes, d);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_EQ(d.message.server_id, sender);
  EXPECT_EQ(d.address, address);
  EXPECT_EQ(d.message.server_address, d.address.c_str());
  expect_same(m, d.message);
  EXPECT_EQ(encode(d.message, sender, address), bytes) << "decode then encode must give the same bytes";
  release_message(d.message);
}

// Every proper prefix fails with kInvalidInput ("truncated"), and leaves nothing allocated.
void expect_every_prefix_rejected(const std::string& bytes, CountingHeap& heap) {
  const std::size_t live = heap.live();  // what the test itself holds
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    DecodedMessage d;
    auto ok = decode_message(std::string_view(bytes).substr(0, cut), d);
    ASSERT_FALSE(ok) << "a prefix of " << cut << " of " << bytes.size() << " bytes was accepted";
    EXPECT_EQ(ok.error().code, ErrorCode::kInvalidInput) << cut;
    EXPECT_NE(ok.error().message.find("truncated"), std::string::npos) << ok.error().message;
    EXPECT_EQ(d.message.type, 0) << cut;
    ASSERT_EQ(heap.live(), live) << "leak after a prefix of " << cut << " bytes: " << ok.error().message;
  }
}

Error decode_error(std::string_view bytes) {
  DecodedMessage d;
  auto ok = decode_message(bytes, d);
  if (ok) {
    release_message(d.message);
    ADD_FAILURE() << "accepted";
    return {};
  }
  EXPECT_EQ(d.message.type, 0);
  return ok.error();
}

// Little-endian pieces, to write hostile inputs by hand.
std::string le(std::uint64_t v, std::size_t width) {
  std::string s;
  for (std::size_t i = 0; i < width; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
  return s;
}
std::string header(unsigned type, raft_id sender = 7, std::string_view address = "a") {
  return std::string("CRM1") + le(type, 1) + le(sender, 8) + le(address.size(), 2) + std::string(address);
}

// ---- the messages used below --------------------------------------------------------------------

raft_message sample_request_vote() {
  raft_message m = blank(RAFT_IO_REQUEST_VOTE);
  m.request_vote = {11, 3, 120, 10, true, false};
  return m;
}

// ---- round trips --------------------------------------------------------------------------------

TEST_F(RaftCodec, RequestVoteRoundTripsEdgeValuesAndBothFlags) {
  for (std::uint64_t v : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{1} << 63, kMax64}) {
    for (int flags = 0; flags < 4; ++flags) {
      raft_message m = blank(RAFT_IO_REQUEST_VOTE);
      m.request_vote = {v, v, v, v, (flags & 1) != 0, (flags & 2) != 0};
      SCOPED_TRACE(testing::Message() << "value " << v << " flags " << flags);
      round_trip(m);
    }
  }
}

TEST_F(RaftCodec, RequestVoteResultRoundTripsTheTriboolPreVote) {
  for (std::uint64_t term : {std::uint64_t{0}, kMax64}) {
    for (bool granted : {false, true}) {
      for (raft_tribool pre : {raft_tribool_unknown, raft_tribool_true, raft_tribool_false}) {
        raft_message m = blank(RAFT_IO_REQUEST_VOTE_RESULT);
        m.request_vote_result = {term, granted, pre};
        SCOPED_TRACE(testing::Message() << term << " " << granted << " " << pre);
        round_trip(m);
      }
    }
  }
}

TEST_F(RaftCodec, AppendEntriesWithoutEntriesDecodesToANullArray) {
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  m.append_entries = {kMax64, 0, kMax64, 0, nullptr, 0};
  DecodedMessage d;
  ASSERT_TRUE(decode_message(encode(m), d));
  EXPECT_EQ(d.message.append_entries.entries, nullptr);  // libraft's entryBatchesDestroy asserts n == 0
  EXPECT_EQ(d.message.append_entries.n_entries, 0u);
  EXPECT_EQ(heap_.live(), 0u);  // no batch either
  round_trip(m);
}

TEST_F(RaftCodec, AppendEntriesRoundTripsEveryEntryFieldInOneBatch) {
  Entries e;
  e.add(0, RAFT_COMMAND, "");
  e.add(kMax64, RAFT_BARRIER, "x");
  e.add(5, RAFT_CHANGE, std::string(1000, '\0') + "tail");
  e.add(6, RAFT_COMMAND, "");
  e.add(7, RAFT_COMMAND, std::string(1u << 20, 'L'));  // a large payload
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  m.append_entries = {1, 2, 3, 4, nullptr, 0};
  e.into(m.append_entries);
  round_trip(m, kMax64, std::string(kMaxAddressBytes, 'a'));
}

TEST_F(RaftCodec, ManyEntriesUpToTheLimitRoundTrip) {
  Entries many;
  for (unsigned i = 0; i < 1000; ++i) many.add(i, static_cast<unsigned short>(RAFT_COMMAND + i % 3), std::string(i % 17, static_cast<char>('a' + i % 26)));
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  many.into(m.append_entries);
  round_trip(m);

  Entries limit;  // exactly kMaxEntriesPerMessage, all empty: still one (non-NULL) batch
  for (std::size_t i = 0; i < kMaxEntriesPerMessage; ++i) limit.add(i, RAFT_BARRIER, "");
  limit.into(m.append_entries);
  round_trip(m);
}

TEST_F(RaftCodec, DecodedEntriesAreFreedTheWayLibraftFreesThem) {
  Entries e;
  e.add(1, RAFT_COMMAND, "one");
  e.add(1, RAFT_COMMAND, "");
  e.add(2, RAFT_COMMAND, "three");
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  e.into(m.append_entries);
  DecodedMessage d;
  ASSERT_TRUE(decode_message(encode(m), d));
  EXPECT_EQ(heap_.live(), 2u);  // the batch and the array, nothing else
  // recv_append_entries.c's reply path: raft_free(entries[0].batch); raft_free(entries)
  raft_free(d.message.append_entries.entries[0].batch);
  raft_free(d.message.append_entries.entries);
  EXPECT_EQ(heap_.live(), 0u);
}

TEST_F(RaftCodec, AppendEntriesResultRoundTrips) {
  for (std::uint64_t v : {std::uint64_t{0}, std::uint64_t{42}, kMax64}) {
    raft_message m = blank(RAFT_IO_APPEND_ENTRIES_RESULT);
    m.append_entries_result = {v, kMax64 - v, v};
    round_trip(m);
  }
}

TEST_F(RaftCodec, InstallSnapshotWithAnEmptyConfAndNoDataRoundTrips) {
  Conf conf;
  raft_message m = blank(RAFT_IO_INSTALL_SNAPSHOT);
  m.install_snapshot.conf = conf.c;
  round_trip(m);
}

TEST_F(RaftCodec, InstallSnapshotRoundTripsConfServersRolesAddressesAndData) {
  Conf conf;
  conf.add(1, "reorgd-1", RAFT_VOTER)
      .add(kMax64, std::string(kMaxAddressBytes, 'z'), RAFT_STANDBY)
      .add(3, "", RAFT_SPARE)
      .add(4, "10.0.0.4:7000", RAFT_VOTER);
  std::string data(3u << 20, '\0');
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<char>(i * 131 % 251);
  raft_message m = blank(RAFT_IO_INSTALL_SNAPSHOT);
  m.install_snapshot = {kMax64, kMax64, 0, conf.c, kMax64, {data.data(), data.size()}};
  round_trip(m, 1, "");
}

TEST_F(RaftCodec, InstallSnapshotWithTheMostServersRoundTrips) {
  Conf conf;
  for (std::size_t i = 1; i <= kMaxServers; ++i) conf.add(i, "s" + std::to_string(i), static_cast<int>(i % 3));
  raft_message m = blank(RAFT_IO_INSTALL_SNAPSHOT);
  m.install_snapshot.conf = conf.c;
  round_trip(m);
}

TEST_F(RaftCodec, TimeoutNowRoundTrips) {
  for (std::uint64_t v : {std::uint64_t{0}, kMax64}) {
    raft_message m = blank(RAFT_IO_TIMEOUT_NOW);
    m.timeout_now = {v, v, v};
    round_trip(m);
  }
}

// ---- the format ----------------------------------------------------------------------------------

TEST_F(RaftCodec, BytesFollowTheDocumentedFormat) {
  raft_message m = blank(RAFT_IO_TIMEOUT_NOW);
  m.timeout_now = {0x0102030405060708u, 1, kMax64};
  const std::string want = std::string("CRM1") + "\x06" + std::string("\x02\0\0\0\0\0\0\0", 8) +
                           std::string("\x01\0", 2) + "r" + "\x08\x07\x06\x05\x04\x03\x02\x01" +
                           std::string("\x01\0\0\0\0\0\0\0", 8) + std::string(8, '\xff');
  EXPECT_EQ(encode(m, 2, "r"), want);

  raft_message v = blank(RAFT_IO_REQUEST_VOTE);
  v.request_vote = {1, 2, 3, 4, false, true};
  EXPECT_EQ(encode(v).back(), '\x02');  // flags: bit 1 pre_vote
}

TEST_F(RaftCodec, TheDestinationIsNotEncoded) {
  raft_message a = sample_request_vote();
  raft_message b = a;
  b.server_id = 1234;
  b.server_address = "elsewhere";
  EXPECT_EQ(encode(a), encode(b));
}

TEST_F(RaftCodec, EncodeRefusesABadSender) {
  const raft_message m = sample_request_vote();
  EXPECT_EQ(encode_message(m, 0, "a").error().code, ErrorCode::kInvalidInput);
  EXPECT_EQ(encode_message(m, 1, std::string(kMaxAddressBytes + 1, 'a')).error().code, ErrorCode::kTooLarge);
  EXPECT_EQ(encode_message(m, 1, std::string("a\0b", 3)).error().code, ErrorCode::kInvalidInput);
}

// ---- hostile input ------------------------------------------------------------------------------

TEST_F(RaftCodec, EveryTruncationOfEveryTypeIsAnErrorWithoutLeak) {
  Entries e;
  e.add(1, RAFT_COMMAND, "abc");
  e.add(2, RAFT_CHANGE, "");
  e.add(3, RAFT_BARRIER, "de");
  Conf conf;
  conf.add(1, "one", RAFT_VOTER).add(2, "two", RAFT_STANDBY);
  std::string data = "snapshot";
  std::vector<raft_message> all;
  all.push_back(sample_request_vote());
  all.push_back(blank(RAFT_IO_REQUEST_VOTE_RESULT));
  all.push_back(blank(RAFT_IO_APPEND_ENTRIES));
  e.into(all.back().append_entries);
  all.push_back(blank(RAFT_IO_APPEND_ENTRIES_RESULT));
  all.push_back(blank(RAFT_IO_INSTALL_SNAPSHOT));
  all.back().install_snapshot = {1, 2, 3, conf.c, 4, {data.data(), data.size()}};
  all.push_back(blank(RAFT_IO_TIMEOUT_NOW));
  for (const raft_message& m : all) {
    SCOPED_TRACE(testing::Message() << "type " << m.type);
    expect_every_prefix_rejected(encode(m), heap_);
  }
}

TEST_F(RaftCodec, TrailingBytesAreAnErrorWithoutLeak) {
  Entries e;
  e.add(1, RAFT_COMMAND, "abc");
  Conf conf;
  conf.add(1, "one", RAFT_VOTER);
  std::vector<raft_message> all{sample_request_vote(), blank(RAFT_IO_APPEND_ENTRIES), blank(RAFT_IO_INSTALL_SNAPSHOT)};
  e.into(all[1].append_entries);
  all[2].install_snapshot.conf = conf.c;
  const std::size_t live = heap_.live();
  for (const raft_message& m : all) {
    const Error err = decode_error(encode(m) + '\0');
    EXPECT_EQ(err.code, ErrorCode::kInvalidInput);
    EXPECT_NE(err.message.find("1 trailing bytes"), std::string::npos) << err.message;
    EXPECT_EQ(heap_.live(), live);
  }
}

TEST_F(RaftCodec, BadMagicAndUnknownTypesAreNamed) {
  std::string bytes = encode(sample_request_vote());
  bytes[3] = '2';
  EXPECT_NE(decode_error(bytes).message.find("bad magic"), std::string::npos);
  for (unsigned type : {0u, 7u, 255u}) {
    const Error err = decode_error(header(type) + std::string(64, '\0'));
    EXPECT_EQ(err.code, ErrorCode::kInvalidInput);
    EXPECT_NE(err.message.find("unknown message type " + std::to_string(type)), std::string::npos) << err.message;
  }
  raft_message m = blank(9);
  EXPECT_EQ(encode_message(m, 1, "a").error().code, ErrorCode::kInvalidInput);
}

TEST_F(RaftCodec, ValuesOutsideTheirRangeAreRejectedAndNamed) {
  const std::string u64s4 = std::string(32, '\0');
  struct Case {
    std::string bytes;
    std::string names;
  };
  const std::vector<Case> cases{
      {header(RAFT_IO_REQUEST_VOTE) + u64s4 + "\x04", "request_vote.flags"},
      {header(RAFT_IO_REQUEST_VOTE_RESULT) + le(1, 8) + le(2, 1) + le(0, 1), "vote_granted is 2"},
      {header(RAFT_IO_REQUEST_VOTE_RESULT) + le(1, 8) + le(1, 1) + le(3, 1), "pre_vote 3 is not a raft_tribool"},
      {header(RAFT_IO_APPEND_ENTRIES) + u64s4 + le(1, 4) + le(1, 8) + le(0, 1) + le(0, 4), "entries[0].type"},
      {header(RAFT_IO_APPEND_ENTRIES) + u64s4 + le(1, 4) + le(1, 8) + le(4, 1) + le(0, 4), "entries[0].type"},
      {header(0, 0), "unknown message type"},
      {header(RAFT_IO_TIMEOUT_NOW, 0) + std::string(24, '\0'), "sender.id is 0"},
      {header(RAFT_IO_TIMEOUT_NOW, 1, std::string("a\0", 2)) + std::string(24, '\0'), "sender.address holds a NUL"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(1, 4) + le(0, 8) + le(1, 1) + le(1, 2) + "a" +
           le(0, 8) + le(0, 4),
       "servers[0].id is 0"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(1, 4) + le(1, 8) + le(3, 1) + le(1, 2) + "a" +
           le(0, 8) + le(0, 4),
       "servers[0].role"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(2, 4) + le(1, 8) + le(1, 1) + le(1, 2) + "a" +
           le(1, 8) + le(1, 1) + le(1, 2) + "b" + le(0, 8) + le(0, 4),
       "servers[1].id 1 appears twice"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(2, 4) + le(1, 8) + le(1, 1) + le(1, 2) + "a" +
           le(2, 8) + le(1, 1) + le(1, 2) + "a" + le(0, 8) + le(0, 4),
       "servers[1].address 'a' appears twice"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(1, 4) + le(1, 8) + le(1, 1) + le(2, 2) +
           std::string("a\0", 2) + le(0, 8) + le(0, 4),
       "servers[0].address holds a NUL"},
  };
  for (const Case& c : cases) {
    const Error err = decode_error(c.bytes);
    EXPECT_EQ(err.code, ErrorCode::kInvalidInput) << c.names;
    EXPECT_NE(err.message.find(c.names), std::string::npos) << "want '" << c.names << "' in: " << err.message;
    EXPECT_EQ(heap_.live(), 0u) << c.names;
  }
}

TEST_F(RaftCodec, CountsAndLengthsBeyondTheLimitsAreTooLarge) {
  const std::string u64s4 = std::string(32, '\0');
  struct Case {
    std::string bytes;
    std::string names;
  };
  const std::vector<Case> cases{
      {header(RAFT_IO_APPEND_ENTRIES) + u64s4 + le(kMaxEntriesPerMessage + 1, 4), "65537 entries"},
      {header(RAFT_IO_APPEND_ENTRIES) + u64s4 + le(0xffffffffu, 4), "4294967295 entries"},
      {header(RAFT_IO_APPEND_ENTRIES) + u64s4 + le(1, 4) + le(1, 8) + le(1, 1) + le(kMaxEntryBytes + 1, 4),
       "entries[0].length"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(kMaxServers + 1, 4), "65 servers"},
      {header(RAFT_IO_INSTALL_SNAPSHOT) + std::string(24, '\0') + le(1, 4) + le(1, 8) + le(1, 1) +
           le(kMaxAddressBytes + 1, 2),
       "servers[0].address"},
      {std::string("CRM1") + le(RAFT_IO_TIMEOUT_NOW, 1) + le(1, 8) + le(0xffff, 2), "sender.address"},
  };
  for (const Case& c : cases) {
    const Error err = decode_error(c.bytes);
    EXPECT_EQ(err.code, ErrorCode::kTooLarge) << c.names << ": " << err.message;
    EXPECT_NE(err.message.find(c.names), std::string::npos) << "want '" << c.names << "' in: " << err.message;
  }
  ZeroPages huge(kMaxMessageBytes + 1);
  ASSERT_TRUE(huge.ok());
  EXPECT_EQ(decode_error(huge.view()).code, ErrorCode::kTooLarge);
}

TEST_F(RaftCodec, EncodeRefusesWhatDecodeWouldRefuse) {
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  std::vector<raft_entry> entries(kMaxEntriesPerMessage + 1, raft_entry{1, RAFT_COMMAND, {nullptr, 0}, nullptr});
  m.append_entries.entries = entries.data();
  m.append_entries.n_entries = static_cast<unsigned>(entries.size());
  EXPECT_EQ(encode_message(m, 1, "a").error().code, ErrorCode::kTooLarge);  // libraft sends what a follower lacks

  ZeroPages big(kMaxEntryBytes + 1);
  ASSERT_TRUE(big.ok());
  entries.assign(1, raft_entry{1, RAFT_COMMAND, {big.data(), kMaxEntryBytes + 1}, nullptr});
  m.append_entries.n_entries = 1;
  m.append_entries.entries = entries.data();
  EXPECT_EQ(encode_message(m, 1, "a").error().code, ErrorCode::kTooLarge);
  // Nine entries at the entry limit: the message would pass kMaxMessageBytes.
  entries.assign(9, raft_entry{1, RAFT_COMMAND, {big.data(), kMaxEntryBytes}, nullptr});
  m.append_entries.n_entries = 9;
  m.append_entries.entries = entries.data();
  auto too_big = encode_message(m, 1, "a");
  ASSERT_FALSE(too_big);
  EXPECT_EQ(too_big.error().code, ErrorCode::kTooLarge);
  EXPECT_NE(too_big.error().message.find("more than 536870912"), std::string::npos) << too_big.error().message;

  entries.assign(1, raft_entry{1, 0, {nullptr, 0}, nullptr});
  m.append_entries.n_entries = 1;
  m.append_entries.entries = entries.data();
  EXPECT_EQ(encode_message(m, 1, "a").error().code, ErrorCode::kInvalidInput);  // entry type 0

  ZeroPages huge(kMaxMessageBytes + 1);
  ASSERT_TRUE(huge.ok());
  raft_message s = blank(RAFT_IO_INSTALL_SNAPSHOT);
  s.install_snapshot.data = {huge.data(), kMaxMessageBytes + 1};
  EXPECT_EQ(encode_message(s, 1, "a").error().code, ErrorCode::kTooLarge);
}

TEST_F(RaftCodec, EveryFailingAllocationIsReportedWithoutLeak) {
  Entries e;
  e.add(1, RAFT_COMMAND, "abc");
  e.add(2, RAFT_COMMAND, "de");
  Conf conf;
  conf.add(1, "one", RAFT_VOTER).add(2, "two", RAFT_STANDBY).add(3, "three", RAFT_SPARE);
  std::string data = "snapshot";
  raft_message a = blank(RAFT_IO_APPEND_ENTRIES);
  e.into(a.append_entries);
  raft_message s = blank(RAFT_IO_INSTALL_SNAPSHOT);
  s.install_snapshot = {1, 2, 3, conf.c, 4, {data.data(), data.size()}};
  for (const raft_message* m : {&a, &s}) {
    const std::string bytes = encode(*m);
    const std::size_t live = heap_.live();
    std::size_t failed = 0;
    for (long k = 0;; ++k) {
      heap_.fail_at(k);
      DecodedMessage d;
      auto ok = decode_message(bytes, d);
      heap_.fail_at(-1);
      if (ok) {  // k is past the last allocation decoding makes
        release_message(d.message);
        break;
      }
      ++failed;
      EXPECT_EQ(ok.error().code, ErrorCode::kInternal) << ok.error().message;
      EXPECT_EQ(heap_.live(), live) << "leak when allocation " << k << " fails";
      ASSERT_LT(k, 100);
    }
    EXPECT_GE(failed, m->type == RAFT_IO_APPEND_ENTRIES ? 2u : 7u);  // batch+array; 3x(array+address)+data
  }
}

TEST_F(RaftCodec, ReleaseEmptiesTheMessageSoASecondReleaseDoesNothing) {
  Entries e;
  e.add(1, RAFT_COMMAND, "abc");
  raft_message m = blank(RAFT_IO_APPEND_ENTRIES);
  e.into(m.append_entries);
  DecodedMessage d;
  ASSERT_TRUE(decode_message(encode(m), d));
  release_message(d.message);
  EXPECT_EQ(d.message.append_entries.entries, nullptr);
  EXPECT_EQ(d.message.append_entries.n_entries, 0u);
  release_message(d.message);

  Conf conf;
  conf.add(5, "five", RAFT_VOTER);
  raft_message s = blank(RAFT_IO_INSTALL_SNAPSHOT);
  s.install_snapshot.conf = conf.c;
  ASSERT_TRUE(decode_message(encode(s), d));
  release_message(d.message);
  EXPECT_EQ(d.message.install_snapshot.conf.n, 0u);
  EXPECT_EQ(d.message.install_snapshot.conf.servers, nullptr);
  EXPECT_EQ(d.message.install_snapshot.data.base, nullptr);
  release_message(d.message);
}

// ---- configurations -----------------------------------------------------------------------------

TEST_F(RaftCodec, ConfigurationsRoundTrip) {
  Conf empty;
  auto bytes = encode_configuration(empty.c);
  ASSERT_TRUE(bytes);
  EXPECT_EQ(*bytes, le(0, 4));
  Conf back;
  ASSERT_TRUE(decode_configuration(*bytes, back.c));
  expect_same_conf(empty.c, back.c);

  Conf three;
  three.add(1, "alpha", RAFT_VOTER).add(kMax64, "", RAFT_STANDBY).add(9, std::string(kMaxAddressBytes, 'q'), RAFT_SPARE);
  bytes = encode_configuration(three.c);
  ASSERT_TRUE(bytes);
  EXPECT_EQ(bytes->substr(0, 20), le(3, 4) + le(1, 8) + le(RAFT_VOTER, 1) + le(5, 2) + "alpha");
  Conf back3;
  ASSERT_TRUE(decode_configuration(*bytes, back3.c));
  expect_same_conf(three.c, back3.c);
  EXPECT_EQ(*encode_configuration(back3.c), *bytes);
}

TEST_F(RaftCodec, ConfigurationErrorsLeaveTheOutputEmpty) {
  Conf three;
  three.add(1, "alpha", RAFT_VOTER).add(2, "beta", RAFT_STANDBY).add(3, "gamma", RAFT_SPARE);
  const std::string bytes = *encode_configuration(three.c);
  const std::size_t live = heap_.live();
  auto expect_refused = [&](std::string_view in, ErrorCode code, const std::string& names) {
    raft_configuration out;
    raft_configuration_init(&out);
    auto ok = decode_configuration(in, out);
    ASSERT_FALSE(ok) << names;
    EXPECT_EQ(ok.error().code, code) << ok.error().message;
    EXPECT_NE(ok.error().message.find(names), std::string::npos) << "want '" << names << "' in: " << ok.error().message;
    EXPECT_EQ(out.n, 0u);
    EXPECT_EQ(out.servers, nullptr);
    EXPECT_EQ(heap_.live(), live);
  };
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    expect_refused(std::string_view(bytes).substr(0, cut), ErrorCode::kInvalidInput, "truncated");
  }
  expect_refused(bytes + "x", ErrorCode::kInvalidInput, "1 trailing bytes");
  expect_refused(le(kMaxServers + 1, 4), ErrorCode::kTooLarge, "65 servers");
  expect_refused(le(1, 4) + le(0, 8) + le(1, 1) + le(0, 2), ErrorCode::kInvalidInput, "servers[0].id is 0");
  expect_refused(le(1, 4) + le(1, 8) + le(7, 1) + le(0, 2), ErrorCode::kInvalidInput, "servers[0].role 7");
  expect_refused(le(1, 4) + le(1, 8) + le(1, 1) + le(kMaxAddressBytes + 1, 2), ErrorCode::kTooLarge,
                 "servers[0].address");
  expect_refused(le(2, 4) + le(1, 8) + le(1, 1) + le(0, 2) + le(1, 8) + le(1, 1) + le(1, 2) + "b",
                 ErrorCode::kInvalidInput, "servers[1].id 1 appears twice");
}

TEST_F(RaftCodec, EncodeConfigurationRefusesWhatDecodeWouldRefuse) {
  std::string address = "a";
  std::string long_address(kMaxAddressBytes + 1, 'l');
  std::vector<raft_server> servers{{1, address.data(), RAFT_VOTER}};
  raft_configuration c{servers.data(), 1};
  EXPECT_TRUE(encode_configuration(c));
  servers[0] = {0, address.data(), RAFT_VOTER};
  EXPECT_EQ(encode_configuration(c).error().code, ErrorCode::kInvalidInput);
  servers[0] = {1, address.data(), 3};
  EXPECT_EQ(encode_configuration(c).error().code, ErrorCode::kInvalidInput);
  servers[0] = {1, nullptr, RAFT_VOTER};
  EXPECT_EQ(encode_configuration(c).error().code, ErrorCode::kInvalidInput);
  servers[0] = {1, long_address.data(), RAFT_VOTER};
  EXPECT_EQ(encode_configuration(c).error().code, ErrorCode::kTooLarge);
  servers = {{1, address.data(), RAFT_VOTER}, {1, long_address.data() + 1, RAFT_VOTER}};  // 256 bytes: fine
  c = {servers.data(), 2};
  EXPECT_NE(encode_configuration(c).error().message.find("servers[1].id 1 appears twice"), std::string::npos);
  std::string other = "a";
  servers = {{1, address.data(), RAFT_VOTER}, {2, other.data(), RAFT_VOTER}};
  c = {servers.data(), 2};
  EXPECT_NE(encode_configuration(c).error().message.find("servers[1].address 'a' appears twice"), std::string::npos);
  servers.assign(kMaxServers + 1, raft_server{1, address.data(), RAFT_VOTER});
  c = {servers.data(), static_cast<unsigned>(servers.size())};
  EXPECT_EQ(encode_configuration(c).error().code, ErrorCode::kTooLarge);

  raft_message s = blank(RAFT_IO_INSTALL_SNAPSHOT);
  s.install_snapshot.conf = c;  // too many servers inside a message, too
  EXPECT_EQ(encode_message(s, 1, "a").error().code, ErrorCode::kTooLarge);
}

}  // namespace
}  // namespace cadre::reorg::raft
