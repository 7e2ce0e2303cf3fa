#include "cadre/can/frame.hpp"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "cadre/common/error.hpp"

namespace cadre::can {

can_frame make_frame(canid_t id, std::span<const std::uint8_t> data) {
  CADRE_EXPECTS(data.size() <= kMaxDataLen);
  can_frame f{};
  f.can_id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), std::begin(f.data));
  return f;
}

can_frame make_frame(canid_t id, std::initializer_list<std::uint8_t> data) {
  return make_frame(id, std::span<const std::uint8_t>(data.begin(), data.size()));
}

can_frame make_remote_frame(canid_t id, std::uint8_t len) {
  CADRE_EXPECTS(len <= kMaxDataLen);
  can_frame f{};
  f.can_id = id | CAN_RTR_FLAG;
  f.len = len;
  return f;
}

std::span<const std::uint8_t> payload(const can_frame& f) {
  const std::size_t n = std::min<std::size_t>(f.len, kMaxDataLen);
  // An RTR frame carries no data whatever its len says.
  return {f.data, is_remote(f) ? 0 : n};
}

bool same_frame(const can_frame& a, const can_frame& b) {
  if (a.can_id != b.can_id || a.len != b.len || a.len8_dlc != b.len8_dlc) return false;
  const auto pa = payload(a);
  const auto pb = payload(b);
  return std::equal(pa.begin(), pa.end(), pb.begin(), pb.end());
}

bool passes_filters(std::span<const can_filter> filters, const can_frame& f) {
  if (is_error_frame(f)) return false;
  // The kernel's can_rcv_list_find() normalisation, then its match rule.
  return std::any_of(filters.begin(), filters.end(), [&](const can_filter& filter) {
    canid_t mask = filter.can_mask;
    if ((mask & CAN_ERR_FLAG) != 0) return false;  // an error-frame filter, not a data filter
    const bool inverted = (filter.can_id & CAN_INV_FILTER) != 0;
    if ((mask & CAN_EFF_FLAG) != 0 && (filter.can_id & CAN_EFF_FLAG) == 0) {
      mask &= (CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
    }
    const bool match = (f.can_id & mask) == (filter.can_id & mask);
    return inverted ? !match : match;
  });
}

bool passes_error_mask(can_err_mask_t mask, const can_frame& f) {
  return is_error_frame(f) && (f.can_id & CAN_ERR_MASK & mask) != 0;
}

std::vector<can_filter> receive_all_filter() { return {{0, 0}}; }

namespace {

void append(std::string& out, std::string_view word) {
  if (!out.empty()) out += "; ";
  out += word;
}

std::string bits(std::uint8_t value, std::initializer_list<std::pair<std::uint8_t, std::string_view>> names) {
  std::string out;
  for (const auto& [bit, name] : names) {
    if ((value & bit) != 0) {
      if (!out.empty()) out += ", ";
      out += name;
    }
  }
  return out;
}

}  // namespace

BusError decode_error_frame(const can_frame& f) {
  BusError e;
  e.classes = f.can_id & CAN_ERR_MASK;
  const auto data = std::span<const std::uint8_t>(f.data, std::min<std::size_t>(f.len, kMaxDataLen));
  auto at = [&](std::size_t i) -> std::uint8_t { return i < data.size() ? data[i] : std::uint8_t{0}; };
  e.controller = at(1);
  e.protocol = at(2);
  e.tx_errors = at(6);
  e.rx_errors = at(7);

  std::string text;
  if ((e.classes & CAN_ERR_TX_TIMEOUT) != 0) append(text, "tx timeout");
  if ((e.classes & CAN_ERR_LOSTARB) != 0) append(text, fmt::format("lost arbitration at bit {}", at(0)));
  if ((e.classes & CAN_ERR_CRTL) != 0) {
    const std::string c = bits(e.controller, {{CAN_ERR_CRTL_RX_OVERFLOW, "rx overflow"},
                                              {CAN_ERR_CRTL_TX_OVERFLOW, "tx overflow"},
                                              {CAN_ERR_CRTL_RX_WARNING, "rx-warning"},
                                              {CAN_ERR_CRTL_TX_WARNING, "tx-warning"},
                                              {CAN_ERR_CRTL_RX_PASSIVE, "rx-passive"},
                                              {CAN_ERR_CRTL_TX_PASSIVE, "tx-passive"},
                                              {CAN_ERR_CRTL_ACTIVE, "error-active again"}});
    append(text, "controller: " + (c.empty() ? std::string("unspecified") : c));
  }
  if ((e.classes & CAN_ERR_PROT) != 0) {
    const std::string p = bits(e.protocol, {{CAN_ERR_PROT_BIT, "single bit"},
                                            {CAN_ERR_PROT_FORM, "frame format"},
                                            {CAN_ERR_PROT_STUFF, "bit stuffing"},
                                            {CAN_ERR_PROT_BIT0, "dominant bit"},
                                            {CAN_ERR_PROT_BIT1, "recessive bit"},
                                            {CAN_ERR_PROT_OVERLOAD, "overload"},
                                            {CAN_ERR_PROT_ACTIVE, "active error announcement"},
                                            {CAN_ERR_PROT_TX, "during transmission"}});
    append(text, "protocol violation: " + (p.empty() ? std::string("unspecified") : p));
  }
  if ((e.classes & CAN_ERR_TRX) != 0) append(text, fmt::format("transceiver status 0x{:02X}", at(4)));
  if ((e.classes & CAN_ERR_ACK) != 0) append(text, "no ack (is anyone else on the bus?)");
  if ((e.classes & CAN_ERR_BUSOFF) != 0) append(text, "bus-off");
  if ((e.classes & CAN_ERR_BUSERROR) != 0) append(text, "bus error");
  if ((e.classes & CAN_ERR_RESTARTED) != 0) append(text, "controller restarted");
  if ((e.classes & CAN_ERR_CNT) != 0) {
    append(text, fmt::format("tx errors {}, rx errors {}", e.tx_errors, e.rx_errors));
  }
  constexpr canid_t kKnown = CAN_ERR_TX_TIMEOUT | CAN_ERR_LOSTARB | CAN_ERR_CRTL | CAN_ERR_PROT |
                             CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR |
                             CAN_ERR_RESTARTED | CAN_ERR_CNT;
  if ((e.classes & ~kKnown) != 0) append(text, fmt::format("unknown class bits 0x{:X}", e.classes & ~kKnown));
  if (text.empty()) text = "error frame with no class bits";
  e.text = std::move(text);
  return e;
}

}  // namespace cadre::can
