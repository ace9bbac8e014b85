// Counters, reasons and open_bus() (bus.hpp).
#include "asv/legbus/bus.hpp"

#include <numeric>

#include "asv/legbus/socketcan_bus.hpp"
#include "asv/legbus/udp_bus.hpp"

namespace asv::legbus {

const char* wire_reject_name(WireReject r) {
  static constexpr const char* kNames[kWireRejectKinds] = {"oversize",    "malformed", "not_a_map", "bad_key",
                                                           "missing_key", "bad_type",  "bad_value", "unsupported"};
  const auto i = static_cast<std::size_t>(r);
  return i < kWireRejectKinds ? kNames[i] : "?";
}

const char* refuse_name(Refuse r) {
  static constexpr const char* kNames[kRefuseKinds] = {"invalid", "queue_full", "io"};
  const auto i = static_cast<std::size_t>(r);
  return i < kRefuseKinds ? kNames[i] : "?";
}

uint64_t BusCounters::rejected_total() const { return std::accumulate(rejected.begin(), rejected.end(), uint64_t{0}); }
uint64_t BusCounters::refused_total() const { return std::accumulate(refused.begin(), refused.end(), uint64_t{0}); }

std::string BusCounters::to_json() const {
  std::string s = "{\"sent\":" + std::to_string(sent) + ",\"received\":" + std::to_string(received) +
                  ",\"own\":" + std::to_string(own) + ",\"kernel_drops\":" + std::to_string(kernel_drops) +
                  ",\"rejected\":{";
  for (std::size_t i = 0; i < kWireRejectKinds; ++i)
    s += std::string(i ? "," : "") + "\"" + wire_reject_name(static_cast<WireReject>(i)) +
         "\":" + std::to_string(rejected[i]);
  s += "},\"refused\":{";
  for (std::size_t i = 0; i < kRefuseKinds; ++i)
    s += std::string(i ? "," : "") + "\"" + refuse_name(static_cast<Refuse>(i)) + "\":" + std::to_string(refused[i]);
  return s + "}}";
}

bool valid_frame(const CanFrame& f) {
  return f.dlc <= kMaxDataBytes && f.id <= (f.extended ? kExtendedIdMask : kStandardIdMask);
}

uint64_t arbitration_key(const CanFrame& f) {
  if (!f.extended) return (uint64_t{f.id & kStandardIdMask} << 21) | (uint64_t{f.remote} << 20);
  const uint64_t base = (f.id >> 18) & kStandardIdMask, low = f.id & 0x3FFFF;
  return (base << 21) | (1ull << 20) | (1ull << 19) | (low << 1) | uint64_t{f.remote};
}

std::unique_ptr<Bus> open_bus(const BusSpec& spec, const BusOptions& options) {
  switch (spec.kind) {
    case BusSpec::Kind::Udp:
      return std::make_unique<UdpBus>(spec, options);
    case BusSpec::Kind::SocketCan:
      return open_socketcan(spec, options);
    case BusSpec::Kind::Inproc:
      break;
  }
  throw BusSpecError(
      "bus spec \"inproc\": an in-process bus is made by the engine (asv::legbus::InprocBus) and "
      "its endpoints by InprocBus::attach(); open_bus() opens udp and socketcan buses");
}

}  // namespace asv::legbus
