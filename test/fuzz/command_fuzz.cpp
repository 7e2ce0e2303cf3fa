// libFuzzer target: any bytes through the Raft log's binary command format
// (services/reorg/core command_codec.hpp, decode_command_binary).
//
// Invariants checked (abort = finding; ASan and UBSan catch reads out of bounds and undefined
// behaviour, the leak checker leaks):
//   - a rejected input gives an Error of kInvalidInput or kTooLarge with a message;
//   - an accepted command re-encodes to exactly the input (the format is canonical), and that
//     decodes again, to a command that re-encodes to the same bytes once more.
// test/unit/command_codec_test.cpp (GarbageAndFlippedBytesAreErrorsOrCanonical) runs the same
// checks over seeded random and bit-flipped inputs in every CI pass.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "cadre/reorg/command_codec.hpp"

using namespace cadre;
using namespace cadre::reorg;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes{reinterpret_cast<const char*>(data), size};
  auto c = decode_command_binary(bytes);
  if (!c) {
    check(c.error().code == ErrorCode::kInvalidInput || c.error().code == ErrorCode::kTooLarge);
    check(!c.error().message.empty());
    return 0;
  }
  const std::string again = encode_command_binary(*c);
  check(again == bytes);
  auto d = decode_command_binary(again);
  check(d.has_value());
  check(d->inputs.size() == c->inputs.size() && d->term == c->term && d->time_ms == c->time_ms);
  check(encode_command_binary(*d) == again);
  return 0;
}
