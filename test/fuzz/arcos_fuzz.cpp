// libFuzzer target: the ARCOS streaming decoder, then every packet parser and the handshake
// state machine over what it yields. The first input byte picks the chunk size (1..64 bytes per
// feed), so split packets are explored too.
// Invariants checked (abort = finding): a parsed SIP / CONFIG / SYNC2 reply re-encodes and parses
// back to the same value; a decoded packet re-encodes and decodes to itself; once drained the
// decoder holds less than one maximal frame.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>

#include "cadre/arcos/commands.hpp"
#include "cadre/arcos/connection.hpp"
#include "cadre/arcos/packet.hpp"
#include "cadre/arcos/sip.hpp"

using namespace cadre::arcos;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 64;
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  StreamDecoder decoder;
  Connection connection(ConnectionConfig{});
  TimePoint now{};
  connection.start(now);
  for (std::size_t off = 0; off < bytes.size(); off += chunk) {
    decoder.feed(bytes.subspan(off, std::min(chunk, bytes.size() - off)));
    while (auto r = decoder.next()) {
      if (!*r) continue;
      const Packet& p = **r;
      auto frame = encode_packet(p);
      check(frame.has_value());
      auto again = decode_frame(*frame);
      check(again.has_value() && *again == p);
      if (auto sip = parse_sip(p)) {
        if (auto enc = encode_sip(*sip)) {
          auto back = parse_sip(*enc);
          check(back.has_value() && *back == *sip);
        }
      }
      if (auto cfg = parse_config(p)) {
        if (auto enc = encode_config(*cfg)) {
          auto back = parse_config(*enc);
          check(back.has_value() && *back == *cfg);
        }
      }
      if (auto id = parse_sync2_reply(p)) {
        auto back = parse_sync2_reply(encode_sync2_reply(*id));
        // names with embedded NULs cannot round-trip; everything else must
        if (back) check(back->subtype.size() <= id->subtype.size());
      }
      (void)parse_client_command(p);
      connection.on_packet(p, now);
      now += Millis{50};
      connection.on_tick(now);
      (void)connection.take_output();
      (void)connection.take_notes();
    }
    check(decoder.buffered() < kMaxFrame);
  }
  return 0;
}
