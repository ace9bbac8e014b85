#include "asv/legbus/sync_master.hpp"

#include "asv/legbus/canopen.hpp"
#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

namespace asv::legbus {

SyncMaster::SyncMaster(Bus* bus, std::vector<int> legs) : bus_(bus), legs_(std::move(legs)) {}

void SyncMaster::begin_tick(int64_t tick) {
  tick_ = tick;
  tag_ = e2e::tick_tag(tick);
  seen_ = 0;
  sent_ = false;
}

void SyncMaster::send_sync() {
  sent_ = true;
  ++syncs_;
  bus_->send(make_sync());
}

void SyncMaster::service() {
  arrived_.clear();
  bus_->receive(arrived_);
  if (sent_) return;
  for (const auto& d : arrived_) {
    const FrameInfo info = classify(d.frame);
    if (info.kind != FrameKind::kSetpoint) continue;
    const auto sp = decode_setpoint(d.frame);
    if (sp.ok() && sp.value.counter == tag_) seen_ |= 1u << (info.leg - 1);
  }
  for (int leg : legs_)
    if (!(seen_ & (1u << (leg - 1)))) return;
  send_sync();
}

void SyncMaster::flush() {
  if (sent_) return;
  ++flushed_;
  send_sync();
}

}  // namespace asv::legbus
