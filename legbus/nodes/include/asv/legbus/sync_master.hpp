// The SYNC producer of one leg bus (docs/legbus.md "SYNC"): the leg-bus arbiter's node in the engine. In lockstep
// it sends SYNC once every setpoint awaited in the tick is on its bus (the setpoints of the legs on that bus, tagged
// with the tick's counter k mod 16), or when the engine ends the wait (flush(): a frozen or killed controller sends
// none). Frames in, frames out.
#pragma once

#include <cstdint>
#include <vector>

#include "asv/legbus/bus.hpp"

namespace asv::legbus {

class SyncMaster {
 public:
  SyncMaster(Bus* bus, std::vector<int> legs);  // `bus` not owned; the legs whose setpoints it awaits
  void begin_tick(int64_t tick);                // the tick whose setpoints come next
  void service();                               // frames that arrived; SYNC when the last awaited setpoint came
  void flush();                                 // the wait ended: SYNC now if not sent in this tick
  bool sent() const { return sent_; }
  uint64_t syncs() const { return syncs_; }
  uint64_t flushed() const { return flushed_; }  // SYNCs sent by flush() (a setpoint was missing)

 private:
  void send_sync();
  Bus* bus_;
  std::vector<int> legs_;
  int64_t tick_ = 0;
  uint8_t tag_ = 0;
  unsigned seen_ = 0;  // bit leg-1: the setpoint of this tick came
  bool sent_ = true;
  uint64_t syncs_ = 0, flushed_ = 0;
  std::vector<Delivery> arrived_;
};

}  // namespace asv::legbus
