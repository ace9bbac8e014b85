// AUTOSAR E2E profile 2 (docs/legbus.md, "E2E protection").
#include "asv/legbus/e2e.hpp"

#include <array>

namespace asv::legbus::e2e {

namespace {

constexpr std::array<uint8_t, 256> make_table() {
  std::array<uint8_t, 256> t{};
  for (int i = 0; i < 256; ++i) {
    uint8_t c = static_cast<uint8_t>(i);
    for (int b = 0; b < 8; ++b) c = static_cast<uint8_t>((c & 0x80) ? (c << 1) ^ 0x2F : (c << 1));
    t[i] = c;
  }
  return t;
}
constexpr std::array<uint8_t, 256> kTable = make_table();

}  // namespace

uint8_t crc8h2f(const uint8_t* data, size_t n, std::optional<uint8_t> start) {
  uint8_t crc = start ? static_cast<uint8_t>(*start ^ 0xFF) : 0xFF;
  for (size_t i = 0; i < n; ++i) crc = kTable[crc ^ data[i]];
  return static_cast<uint8_t>(crc ^ 0xFF);
}

int slot(uint32_t frame_id) {
  for (int leg = 1; leg <= kLegs; ++leg) {
    if (frame_id == feedback_id(leg)) return leg - 1;
    if (frame_id == setpoint_id(leg)) return kLegs + leg - 1;
  }
  return -1;
}

bool is_protected(uint32_t frame_id) { return slot(frame_id) >= 0; }

uint8_t data_id(uint32_t frame_id, uint8_t counter) {
  const int s = slot(frame_id);
  return static_cast<uint8_t>(kCounterModulo * (s < 0 ? 0 : s) + (counter % kCounterModulo));
}

uint8_t profile2_crc(const CanFrame& f, uint8_t id) {
  const size_t dlc = f.dlc < kMaxDataBytes ? f.dlc : kMaxDataBytes;  // a malformed DLC never reads past the data
  const size_t n = dlc > 1 ? dlc - 1u : 0u;
  const uint8_t over_data = crc8h2f(f.data.data() + 1, n);
  return crc8h2f(&id, 1, over_data);
}

bool protect(CanFrame& f, uint8_t counter) {
  if (f.extended || f.remote || f.dlc != kProtectedDlc || !is_protected(f.id)) return false;
  const uint8_t c = counter % kCounterModulo;
  f.data[1] = static_cast<uint8_t>((f.data[1] & 0xF0) | c);
  f.data[0] = profile2_crc(f, data_id(f.id, c));
  return true;
}

const char* status_name(Status s) {
  switch (s) {
    case Status::kInitial:
      return "initial";
    case Status::kOk:
      return "ok";
    case Status::kOkSomeLost:
      return "ok_some_lost";
    case Status::kRepeated:
      return "repeated";
    case Status::kWrongSequence:
      return "wrong_sequence";
    case Status::kResync:
      return "resync";
    case Status::kBadCrc:
      return "bad_crc";
    case Status::kWrongDlc:
      return "wrong_dlc";
    case Status::kWrongId:
      return "wrong_id";
  }
  return "?";
}

Reject reject_of(Status s) {
  switch (s) {
    case Status::kInitial:
    case Status::kOk:
    case Status::kOkSomeLost:
      return Reject::kNone;
    case Status::kRepeated:
      return Reject::kRepeated;
    case Status::kWrongSequence:
      return Reject::kWrongSequence;
    case Status::kResync:
      return Reject::kResync;
    case Status::kBadCrc:
      return Reject::kBadCrc;
    case Status::kWrongDlc:
      return Reject::kWrongDlc;
    case Status::kWrongId:
      return Reject::kWrongId;
  }
  return Reject::kNone;
}

Counters& Counters::operator+=(const Counters& o) {
  accepted += o.accepted;
  lost += o.lost;
  repeated += o.repeated;
  wrong_sequence += o.wrong_sequence;
  resync += o.resync;
  bad_crc += o.bad_crc;
  wrong_dlc += o.wrong_dlc;
  wrong_id += o.wrong_id;
  return *this;
}

Receiver::Receiver(uint32_t frame_id) : frame_id_(frame_id) {}

void Receiver::reset() {
  have_reference_ = false;
  resync_left_ = 0;
}

Status Receiver::reject(Status s) {
  switch (s) {
    case Status::kRepeated:
      ++counters_.repeated;
      break;
    case Status::kWrongSequence:
      ++counters_.wrong_sequence;
      break;
    case Status::kResync:
      ++counters_.resync;
      break;
    case Status::kBadCrc:
      ++counters_.bad_crc;
      break;
    case Status::kWrongDlc:
      ++counters_.wrong_dlc;
      break;
    default:
      break;
  }
  ++consecutive_rejections_;
  return last_ = s;
}

Status Receiver::check(const CanFrame& f) {
  if (f.extended || f.id != frame_id_) {
    ++counters_.wrong_id;  // not this stream's frame: no effect on its state
    return last_ = Status::kWrongId;
  }
  if (f.remote || f.dlc != kProtectedDlc) return reject(Status::kWrongDlc);
  const uint8_t c = counter_of(f);
  if (!crc_ok(f)) {                                      // f.id == frame_id_ here
    if (resync_left_ > 0) resync_left_ = kResyncFrames;  // "consecutive": a bad frame restarts the resync
    return reject(Status::kBadCrc);
  }
  if (!have_reference_) {
    have_reference_ = true;
    reference_ = c;
    ++counters_.accepted;
    consecutive_rejections_ = 0;
    return last_ = Status::kInitial;
  }
  const int delta = (c - reference_ + kCounterModulo) % kCounterModulo;
  if (delta == 0) {
    if (resync_left_ > 0) resync_left_ = kResyncFrames;
    return reject(Status::kRepeated);
  }
  reference_ = c;
  if (delta > kMaxDeltaCounter) {
    resync_left_ = kResyncFrames;
    return reject(Status::kWrongSequence);
  }
  if (resync_left_ > 0) {
    --resync_left_;
    return reject(Status::kResync);
  }
  ++counters_.accepted;
  consecutive_rejections_ = 0;
  if (delta == 2) {
    ++counters_.lost;
    return last_ = Status::kOkSomeLost;
  }
  return last_ = Status::kOk;
}

}  // namespace asv::legbus::e2e
