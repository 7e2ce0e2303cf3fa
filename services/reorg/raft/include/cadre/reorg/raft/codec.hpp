// Binary encoding of libraft's messages and configurations, for a transport that carries bytes
// (the cadre/raft DDS topic) and for the store (a snapshot's configuration).
//
//   std::string bytes = encode_message(msg);             // msg as libraft gave it to io->send
//   DecodedMessage d;  auto ok = decode_message(bytes, d);  // validated; d.message for recv_cb
//
// Format: little-endian fixed-width integers, a 4-byte magic "CRM1", the message type, the
// sender's server id, then the type's fields in header order; entries as (term u64, type u8,
// length u32, bytes); configurations as (count u32, then id u64, role u8, address length u16,
// address bytes). decode_message checks every length against what is left and the limits below
// and returns kInvalidInput / kTooLarge naming the field; it never reads past the input.
// Memory: decode_message allocates what libraft takes ownership of in recv_cb with raft_malloc,
// as libraft's own io does: for append_entries one raft_malloc'd batch holding every entry's
// payload (entries[i].batch = that batch, entries[i].buf.base points into it) and a
// raft_malloc'd entries array; for install_snapshot a raft_malloc'd data buffer and a
// configuration built with raft_configuration_add. release_message frees all of it (for a
// message that is not handed to libraft, or on a decoding error, which releases by itself).
// Thread-safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <raft.h>

#include "cadre/common/error.hpp"

namespace cadre::reorg::raft {

inline constexpr std::size_t kMaxEntriesPerMessage = 1u << 16;
inline constexpr std::size_t kMaxEntryBytes = 64u << 20;
inline constexpr std::size_t kMaxMessageBytes = 512u << 20;
inline constexpr std::size_t kMaxServers = 64;
inline constexpr std::size_t kMaxAddressBytes = 256;

[[nodiscard]] std::string encode_message(const raft_message& m);

struct DecodedMessage {
  raft_message message{};   // server_id = the sender; server_address points into `address`
  std::string address;
};
// On success `out` owns raft_malloc'd memory as described above (hand it to recv_cb or call
// release_message). On failure nothing is left allocated.
[[nodiscard]] Result<void> decode_message(std::string_view bytes, DecodedMessage& out);
void release_message(raft_message& m);

[[nodiscard]] std::string encode_configuration(const raft_configuration& c);
// `out` must be raft_configuration_init'ed and empty; on failure it is left empty.
[[nodiscard]] Result<void> decode_configuration(std::string_view bytes, raft_configuration& out);

}  // namespace cadre::reorg::raft
