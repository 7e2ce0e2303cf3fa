// libFuzzer target: any bytes through the Raft message codec (services/reorg/raft/codec.hpp):
// decode_message and decode_configuration. With ASan's leak checker on, a leak is a finding too.
//
// Invariants checked (abort = finding):
//   - a rejected input leaves DecodedMessage::message zeroed (nothing half-owned);
//   - an accepted message names a known type, a sender id > 0, server_address == address.c_str(),
//     and, for append_entries, libraft's layout (entries NULL iff none; one non-NULL batch that
//     holds the payloads in order);
//   - it re-encodes, with its own sender, to exactly the input (the encoding is canonical) and
//     that decodes again to equal fields; release_message then frees everything;
//   - an accepted configuration re-encodes to the input and decodes again to equal servers; a
//     rejected one leaves the output empty.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "cadre/reorg/raft/codec.hpp"

using namespace cadre::reorg::raft;

namespace {

void check(bool ok) {
  if (!ok) std::abort();
}

bool same_buffer(const raft_buffer& a, const raft_buffer& b) {
  return a.len == b.len && (a.len == 0 || std::memcmp(a.base, b.base, a.len) == 0);
}

bool same_conf(const raft_configuration& a, const raft_configuration& b) {
  if (a.n != b.n) return false;
  for (unsigned i = 0; i < a.n; ++i) {
    const raft_server &x = a.servers[i], &y = b.servers[i];
    if (x.id != y.id || x.role != y.role || std::strcmp(x.address, y.address) != 0) return false;
  }
  return true;
}

bool same(const raft_message& a, const raft_message& b) {
  if (a.type != b.type || a.server_id != b.server_id || std::strcmp(a.server_address, b.server_address) != 0)
    return false;
  switch (a.type) {
    case RAFT_IO_REQUEST_VOTE: {
      const auto &x = a.request_vote, &y = b.request_vote;
      return x.term == y.term && x.candidate_id == y.candidate_id && x.last_log_index == y.last_log_index &&
             x.last_log_term == y.last_log_term && x.disrupt_leader == y.disrupt_leader && x.pre_vote == y.pre_vote;
    }
    case RAFT_IO_REQUEST_VOTE_RESULT: {
      const auto &x = a.request_vote_result, &y = b.request_vote_result;
      return x.term == y.term && x.vote_granted == y.vote_granted && x.pre_vote == y.pre_vote;
    }
    case RAFT_IO_APPEND_ENTRIES: {
      const auto &x = a.append_entries, &y = b.append_entries;
      if (x.term != y.term || x.prev_log_index != y.prev_log_index || x.prev_log_term != y.prev_log_term ||
          x.leader_commit != y.leader_commit || x.n_entries != y.n_entries)
        return false;
      for (unsigned i = 0; i < x.n_entries; ++i) {
        const raft_entry &p = x.entries[i], &q = y.entries[i];
        if (p.term != q.term || p.type != q.type || !same_buffer(p.buf, q.buf)) return false;
      }
      return true;
    }
    case RAFT_IO_APPEND_ENTRIES_RESULT: {
      const auto &x = a.append_entries_result, &y = b.append_entries_result;
      return x.term == y.term && x.rejected == y.rejected && x.last_log_index == y.last_log_index;
    }
    case RAFT_IO_INSTALL_SNAPSHOT: {
      const auto &x = a.install_snapshot, &y = b.install_snapshot;
      return x.term == y.term && x.last_index == y.last_index && x.last_term == y.last_term &&
             x.conf_index == y.conf_index && same_conf(x.conf, y.conf) && same_buffer(x.data, y.data);
    }
    case RAFT_IO_TIMEOUT_NOW: {
      const auto &x = a.timeout_now, &y = b.timeout_now;
      return x.term == y.term && x.last_log_index == y.last_log_index && x.last_log_term == y.last_log_term;
    }
    default: return false;
  }
}

bool zeroed(const raft_message& m) {
  raft_message z;
  std::memset(&z, 0, sizeof z);
  return std::memcmp(&m, &z, sizeof m) == 0;
}

void check_layout(const raft_append_entries& a) {
  if (a.n_entries == 0) {
    check(a.entries == nullptr);
    return;
  }
  check(a.entries != nullptr);
  const auto* batch = static_cast<const std::uint8_t*>(a.entries[0].batch);
  check(batch != nullptr);
  std::size_t offset = 0;
  for (unsigned i = 0; i < a.n_entries; ++i) {
    check(a.entries[i].batch == batch && a.entries[i].buf.base == batch + offset);
    offset += a.entries[i].buf.len;
  }
}

void fuzz_message(std::string_view in) {
  DecodedMessage d;
  if (!decode_message(in, d)) {
    check(zeroed(d.message));
    return;
  }
  const raft_message& m = d.message;
  check(m.server_id != 0 && m.server_address == d.address.c_str());
  if (m.type == RAFT_IO_APPEND_ENTRIES) check_layout(m.append_entries);
  if (m.type == RAFT_IO_INSTALL_SNAPSHOT) check(m.install_snapshot.data.base != nullptr);

  auto again = encode_message(m, m.server_id, d.address);
  check(again.has_value() && *again == in);
  DecodedMessage e;
  check(decode_message(*again, e).has_value());
  check(same(m, e.message));
  release_message(e.message);
  release_message(d.message);
  check(d.message.type != RAFT_IO_APPEND_ENTRIES || d.message.append_entries.entries == nullptr);
}

void fuzz_configuration(std::string_view in) {
  raft_configuration c;
  raft_configuration_init(&c);
  if (!decode_configuration(in, c)) {
    check(c.n == 0 && c.servers == nullptr);
    return;
  }
  auto again = encode_configuration(c);
  check(again.has_value() && *again == in);
  raft_configuration back;
  raft_configuration_init(&back);
  check(decode_configuration(*again, back).has_value());
  check(same_conf(c, back));
  raft_configuration_close(&back);
  raft_configuration_close(&c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view in(reinterpret_cast<const char*>(data), size);
  fuzz_message(in);
  fuzz_configuration(in);
  return 0;
}
