// libFuzzer target for robot_bridge/drivers/can. The first byte picks what the rest feeds:
//   0: parse_frame      1: parse_log_line      2: the CANopen and PDO decoders
//   3: a PayloadBus fed raw 16-byte can_frame records (any id, len, flags), stepped in time
// Properties checked (abort on violation): whatever parses formats back to text that parses to
// the same frame, and formatting is then a fixed point; whatever decodes re-encodes to bytes that
// decode to the same value; PayloadBus never crashes and its capabilities stay 0 or 1.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <string>
#include <string_view>

#include "cadre/can/canopen.hpp"
#include "cadre/can/frame.hpp"
#include "cadre/can/payload_bus.hpp"
#include "cadre/can/payload_objects.hpp"
#include "cadre/can/text_format.hpp"

namespace {

using namespace cadre::can;

[[noreturn]] void violated(const char* what) {
  std::fprintf(stderr, "can_fuzz: property violated: %s\n", what);
  std::abort();
}
#define CHECK(cond) ((cond) ? static_cast<void>(0) : violated(#cond))

void fuzz_text(std::string_view text) {
  auto f = parse_frame(text);
  if (!f) {
    CHECK(!f.error().message.empty());
    return;
  }
  const std::string printed = format_frame(*f);
  auto again = parse_frame(printed);
  CHECK(again.has_value());
  CHECK(same_frame(*again, *f));
  CHECK(format_frame(*again) == printed);
  if (is_error_frame(*f)) (void)decode_error_frame(*f);
}

void fuzz_log(std::string_view line) {
  auto r = parse_log_line(line);
  if (!r) return;
  const std::string printed = format_log_line(*r);
  auto again = parse_log_line(printed);
  CHECK(again.has_value());
  CHECK(again->timestamp_us == r->timestamp_us && again->interface == r->interface);
  CHECK(same_frame(again->frame, r->frame));
}

void fuzz_decoders(std::span<const std::uint8_t> d) {
  if (auto c = decode_trace_command(d)) {
    auto again = decode_trace_command(encode(*c));
    CHECK(again && again->kind == c->kind && again->sequence == c->sequence && again->x_dm == c->x_dm &&
          again->y_dm == c->y_dm);
  }
  if (auto r = decode_trace_reading(d)) {
    const auto bytes = encode(*r);
    CHECK(std::memcmp(bytes.data(), d.data(), bytes.size()) == 0);  // every byte is meaningful
    CHECK(decode_trace_reading(bytes).value() == *r);
  }
  if (auto c = decode_gripper_command(d)) {
    const auto bytes = encode(*c);
    CHECK(std::memcmp(bytes.data(), d.data(), bytes.size()) == 0);
  }
  if (auto s = decode_gripper_status(d)) {
    const auto bytes = encode(*s);
    CHECK(std::memcmp(bytes.data(), d.data(), bytes.size()) == 0);
    CHECK(decode_gripper_status(bytes).value() == *s);
  }
  if (auto h = decode_heartbeat(d)) {
    CHECK(payload(encode_heartbeat(NodeId{1}, *h))[0] == (d[0] & 0x7F));
  }
  if (auto n = decode_nmt(d)) {
    const can_frame f = encode_nmt(n->command, n->target);
    CHECK(std::memcmp(f.data, d.data(), 2) == 0);
  }
  if (auto e = decode_emcy(d)) {
    const can_frame f = encode_emcy(NodeId{1}, *e);
    CHECK(std::memcmp(f.data, d.data(), 8) == 0);
  }
  if (d.size() >= 4) {
    std::uint32_t id = 0;
    std::memcpy(&id, d.data(), 4);
    if (auto cob = split_cob_id(id); cob && cob->function != FunctionCode::kNmt) {
      CHECK(cob_id(cob->function, cob->node) == id);
    }
  }
}

// Frames straight from the fuzzer, no kernel and no socket.
class FuzzStream final : public FrameStream {
 public:
  std::deque<can_frame> incoming;
  cadre::Result<void> send(const can_frame& /*frame*/) override { return {}; }
  cadre::Result<std::optional<can_frame>> receive(std::chrono::milliseconds /*timeout*/) override {
    if (incoming.empty()) return std::optional<can_frame>{};
    can_frame f = incoming.front();
    incoming.pop_front();
    return std::optional<can_frame>{f};
  }
  const std::string& name() const override { return name_; }

 private:
  std::string name_ = "fuzz";
};

void fuzz_bus(std::span<const std::uint8_t> d) {
  FuzzStream stream;
  auto bus = PayloadBus::create(stream, default_payload_config());
  CHECK(bus.has_value());
  TimePoint now{};
  (void)bus->start(now);
  // Records of 17 bytes: one can_frame and a time step (0..255 ms) before it is delivered.
  while (d.size() >= sizeof(can_frame) + 1) {
    can_frame f{};
    std::memcpy(&f, d.data(), sizeof f);
    now += std::chrono::milliseconds{d[sizeof f]};
    d = d.subspan(sizeof f + 1);
    stream.incoming.push_back(f);
    const BusUpdate u = bus->step(now);
    for (const auto& c : u.capability_changes) CHECK(c.value == 0.0 || c.value == 1.0);
    (void)bus->request_sample(now);
    (void)bus->command_gripper(GripperCommandKind::kClose, 50, now);
  }
  const double det = bus->capability(kExplosiveDeviceDetection);
  CHECK(det == 0.0 || det == 1.0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  const std::string_view text(reinterpret_cast<const char*>(rest.data()), rest.size());
  switch (data[0] % 4) {
    case 0: fuzz_text(text); break;
    case 1: fuzz_log(text); break;
    case 2: fuzz_decoders(rest); break;
    default: fuzz_bus(rest); break;
  }
  return 0;
}
