// One tick from the messages that make it: a head (BODY_STATE k), one part per slot (LEG_STATE_n k,
// n = 1..N) and, for who needs one, a side record per tick (the vehicle's LEG_COMMAND reset flag).
// The recorder (trace rows), the display (frames) and the vehicle (model steps) all assemble their
// ticks with it; the tick order is in docs/architecture.md ("One tick"). Pure: no LCM, no clock.
//
// Rules, the same for every user:
// - Ticks start at 1. A message for tick k is refused when k < 1 or k is more than `max_ahead` ticks
//   past the last released tick (before the first release any tick >= 1 is taken: a node may join a
//   running set), and at most `max_pending` ticks wait at once (when full, the farthest tick gives way
//   to a nearer one): a hostile sender cannot make the node grow without bound.
// - A part for a tick already released is late: it no longer joins its tick, but it is still the
//   slot's newest part (when its tick is the highest seen) and the slot's late part.
// - Release kComplete (lockstep): tick k is released once its head and all N parts are in; a head
//   that says its tick went on without some part (`without_some_part`: a faulty leg, a missed state)
//   releases its tick at once with the parts that are in. Release kAtHead (realtime, the vehicle):
//   every head releases its tick with the parts that are in. Releasing tick k drops every older
//   tick still waiting (they can no longer be released in order).
// - A lockstep tick without some leg is drawn/recorded with that leg's last state: the released
//   tick carries, per slot, its own part, the newest part so far and the late part, and the user
//   picks (the recorder: own, else newest; the display: own, else what it drew last; the vehicle:
//   own, else late, else none: the actuators hold).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <iterator>
#include <map>
#include <optional>
#include <stdexcept>
#include <utility>
#include <variant>

namespace asv {

enum class TickRelease {
  kComplete,  // head and every part (or the head, when it went on without some part)
  kAtHead,    // the head, with the parts that are in
};

// What became of a message given to the assembler.
enum class TickAdmit {
  kTaken,          // joins its tick (or released it)
  kTakenEvicting,  // joins its tick; the farthest waiting tick was dropped to make room
  kLate,           // its tick was released already (a part: kept as the slot's late/newest part)
  kRefused,        // out of the accepted ticks, an old head, or a tick that cannot be assembled
};

template <class Head, class Part, std::size_t N, class Side = std::monostate>
class TickAssembler {
 public:
  struct Config {
    TickRelease release = TickRelease::kComplete;
    // kComplete: whether the tick of this head went on without some part (then released at the head).
    std::function<bool(const Head&)> without_some_part;
    // A tick released at its head needs, for every slot, its own part or a newest one; without, the
    // head is refused and nothing changes (the recorder writes no row before every leg has reported).
    bool need_every_slot = false;
    // A head of tick 1 after tick 1 was released starts a new run (a fresh supervisor): everything
    // waiting is dropped except what came for tick 1 since the last release.
    bool fresh_run_at_tick_one = false;
    int64_t max_ahead = 1000;
    std::size_t max_pending = 256;
  };

  // A released tick. Pointers are valid during the callback only.
  struct Tick {
    int64_t tick = 0;
    const Head* head = nullptr;
    std::array<const Part*, N> part{};    // the tick's own part of each slot (nullptr: not in)
    std::array<const Part*, N> newest{};  // the part of the highest tick seen per slot (nullptr: none yet)
    std::array<const Part*, N> late{};    // the newest late part since the last release (nullptr: none)
    const Side* side = nullptr;           // the tick's side record (default-constructed when none came)
    bool fresh_run = false;               // the first tick of a new run (fresh_run_at_tick_one)
    bool complete() const {
      for (const Part* p : part)
        if (!p) return false;
      return true;
    }
  };
  using Callback = std::function<void(const Tick&)>;

  TickAssembler(Config config, Callback on_tick) : cfg_(std::move(config)), cb_(std::move(on_tick)) {
    if (cfg_.max_ahead < 1) throw std::invalid_argument("TickAssembler: max_ahead must be >= 1");
    if (cfg_.max_pending < 1) throw std::invalid_argument("TickAssembler: max_pending must be >= 1");
  }

  // The head of `tick`.
  TickAdmit head(int64_t tick, const Head& h) {
    bool fresh = false;
    if (tick <= last_) {
      if (!(cfg_.fresh_run_at_tick_one && tick == 1)) return TickAdmit::kRefused;
      fresh = true;
    } else if (!in_window(tick)) {
      return TickAdmit::kRefused;
    }
    const bool at_head =
        fresh || cfg_.release == TickRelease::kAtHead || (cfg_.without_some_part && cfg_.without_some_part(h));
    if (at_head) {
      if (cfg_.need_every_slot) {
        const Pending* p = fresh ? &restart_ : find(tick);
        for (std::size_t i = 0; i < N; ++i)
          if (!(p && p->parts[i]) && !newest_[i]) return TickAdmit::kRefused;
      }
      if (fresh) new_run();
      Pending rec = take(tick);
      rec.head = h;
      release(tick, rec, fresh);
      return TickAdmit::kTaken;
    }
    TickAdmit a = TickAdmit::kTaken;
    Pending* p = slot_for(tick, a);
    if (!p) return a;
    p->head = h;
    try_complete(tick);
    return a;
  }

  // The part of slot `slot` (0 .. N-1) for `tick`. An invalid part (`valid` false: what a garbled
  // sender sends) never replaces a valid one of the same tick, and a valid one replaces an invalid
  // one: an extra, foreign invalid copy cannot displace the real part (docs/security.md).
  TickAdmit part(std::size_t slot, int64_t tick, const Part& x, bool valid = true) {
    if (slot >= N) return TickAdmit::kRefused;
    if (!accepted(tick)) return TickAdmit::kRefused;
    auto better = [&](const std::optional<Part>& have, int64_t have_tick, bool have_valid) {
      return !have || tick > have_tick || (tick == have_tick && valid && !have_valid);
    };
    if (better(newest_[slot], newest_tick_[slot], newest_valid_[slot]))
      newest_[slot] = x, newest_tick_[slot] = tick, newest_valid_[slot] = valid;
    TickAdmit a = TickAdmit::kTaken;
    Pending* p = slot_for(tick, a);
    if (a == TickAdmit::kLate && (tick > late_tick_[slot] || (tick == late_tick_[slot] && valid && !late_valid_[slot])))
      late_[slot] = x, late_tick_[slot] = tick, late_valid_[slot] = valid;
    if (!p) return a;
    if (p->parts[slot] && p->valid[slot] && !valid) return a;
    p->parts[slot] = x;
    p->valid[slot] = valid;
    try_complete(tick);
    return a;
  }

  // The side record of `tick`, to be filled in by the caller; nullptr (with `admit` saying why) when
  // the tick cannot take it.
  Side* side(int64_t tick, TickAdmit* admit = nullptr) {
    TickAdmit a = TickAdmit::kTaken;
    Pending* p = accepted(tick) ? slot_for(tick, a) : (a = TickAdmit::kRefused, nullptr);
    if (admit) *admit = a;
    return p ? &p->side : nullptr;
  }

  int64_t last_tick() const { return last_; }  // the last released tick (0: none yet)
  std::size_t waiting() const { return pending_.size(); }
  const std::optional<Part>& newest(std::size_t slot) const { return newest_.at(slot); }

 private:
  struct Pending {
    std::optional<Head> head;
    std::array<std::optional<Part>, N> parts{};
    std::array<bool, N> valid{};
    Side side{};
  };

  bool in_window(int64_t tick) const { return tick >= 1 && (last_ == 0 || tick <= last_ + cfg_.max_ahead); }
  // A tick a part or side record may be for (released ticks are late, not refused).
  bool accepted(int64_t tick) const { return tick >= 1 && (tick <= last_ || in_window(tick)); }

  const Pending* find(int64_t tick) const {
    auto it = pending_.find(tick);
    return it == pending_.end() ? nullptr : &it->second;
  }

  // Where a message for `tick` goes (nullptr: late or refused, said in `a`).
  Pending* slot_for(int64_t tick, TickAdmit& a) {
    if (tick <= last_) {
      if (cfg_.fresh_run_at_tick_one && tick == 1) return &restart_;
      a = TickAdmit::kLate;
      return nullptr;
    }
    auto it = pending_.find(tick);
    if (it != pending_.end()) return &it->second;
    if (pending_.size() >= cfg_.max_pending) {
      auto farthest = std::prev(pending_.end());
      if (farthest->first < tick) {
        a = TickAdmit::kRefused;
        return nullptr;
      }
      pending_.erase(farthest);
      a = TickAdmit::kTakenEvicting;
    }
    return &pending_[tick];
  }

  // What came for `tick`, removed with every older tick.
  Pending take(int64_t tick) {
    Pending rec;
    auto it = pending_.find(tick);
    if (it != pending_.end()) rec = std::move(it->second);
    pending_.erase(pending_.begin(), pending_.upper_bound(tick));
    return rec;
  }

  void new_run() {
    pending_.clear();
    pending_[1] = std::move(restart_);
    restart_ = Pending{};
    last_ = 0;
    late_tick_.fill(0);
  }

  void try_complete(int64_t tick) {
    auto it = pending_.find(tick);
    if (it == pending_.end() || !it->second.head) return;
    for (const auto& x : it->second.parts)
      if (!x) return;
    Pending rec = take(tick);
    release(tick, rec, false);
  }

  void release(int64_t tick, const Pending& rec, bool fresh) {
    last_ = tick;
    restart_ = Pending{};
    std::array<std::optional<Part>, N> late = std::move(late_);
    late_ = {};
    Tick t;
    t.tick = tick;
    t.head = &*rec.head;
    for (std::size_t i = 0; i < N; ++i) {
      t.part[i] = rec.parts[i] ? &*rec.parts[i] : nullptr;
      t.newest[i] = newest_[i] ? &*newest_[i] : nullptr;
      t.late[i] = late[i] ? &*late[i] : nullptr;
    }
    t.side = &rec.side;
    t.fresh_run = fresh;
    cb_(t);
  }

  Config cfg_;
  Callback cb_;
  std::map<int64_t, Pending> pending_;
  Pending restart_;  // fresh_run_at_tick_one: what came for tick 1 after tick 1 was released
  int64_t last_ = 0;
  std::array<std::optional<Part>, N> newest_{}, late_{};
  std::array<int64_t, N> newest_tick_{}, late_tick_{};
  std::array<bool, N> newest_valid_{}, late_valid_{};
};

}  // namespace asv
