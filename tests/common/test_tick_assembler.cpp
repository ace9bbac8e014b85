// TickAssembler (asv/tick_assembler.hpp): ticks of a head and three parts, driven message by message.
#include "asv/tick_assembler.hpp"

#include <gtest/gtest.h>

#include <string>
#include <type_traits>
#include <vector>

namespace {

using asv::TickAdmit;
using asv::TickRelease;

struct Head {
  int64_t tick = 0;
  bool without = false;  // the tick went on without some part
};
struct Part {
  int64_t tick = 0;
  int value = 0;
};

// What one released tick held: per slot the tick of its own / newest / late part (0: none).
struct Released {
  int64_t tick;
  std::vector<int64_t> own, newest, late;
  int side;
  bool fresh;
};

template <class Side = std::monostate>
struct Fixture {
  using Ticks = asv::TickAssembler<Head, Part, 3, Side>;
  std::vector<Released> out;
  Ticks a;
  explicit Fixture(typename Ticks::Config c)
      : a(std::move(c), [this](const typename Ticks::Tick& t) {
          Released r{t.tick, {}, {}, {}, 0, t.fresh_run};
          for (std::size_t i = 0; i < 3; ++i) {
            r.own.push_back(t.part[i] ? t.part[i]->tick : 0);
            r.newest.push_back(t.newest[i] ? t.newest[i]->tick : 0);
            r.late.push_back(t.late[i] ? t.late[i]->tick : 0);
          }
          if constexpr (std::is_same_v<Side, int>) r.side = *t.side;
          EXPECT_EQ(t.head->tick, t.tick);
          out.push_back(r);
        }) {}
  TickAdmit head(int64_t k, bool without = false) { return a.head(k, Head{k, without}); }
  TickAdmit part(std::size_t slot, int64_t k) { return a.part(slot, k, Part{k, int(slot)}); }
  void parts(int64_t k) {
    for (std::size_t i = 0; i < 3; ++i) part(i, k);
  }
};

asv::TickAssembler<Head, Part, 3>::Config lockstep() {
  asv::TickAssembler<Head, Part, 3>::Config c;
  c.release = TickRelease::kComplete;
  c.without_some_part = [](const Head& h) { return h.without; };
  return c;
}

TEST(TickAssembler, LockstepReleasesATickOnceTheHeadAndEveryPartAreIn) {
  Fixture<> f(lockstep());
  f.part(0, 1);
  f.part(2, 1);
  EXPECT_EQ(f.head(1), TickAdmit::kTaken);
  EXPECT_TRUE(f.out.empty());  // part 1 of tick 1 is missing
  f.part(1, 1);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].tick, 1);
  EXPECT_EQ(f.out[0].own, (std::vector<int64_t>{1, 1, 1}));
  EXPECT_EQ(f.a.last_tick(), 1);
  EXPECT_EQ(f.a.waiting(), 0u);
  // the head may come last as well
  f.parts(2);
  EXPECT_EQ(f.out.size(), 1u);
  f.head(2);
  ASSERT_EQ(f.out.size(), 2u);
  EXPECT_EQ(f.out[1].tick, 2);
}

TEST(TickAssembler, ALockstepTickWithoutSomePartIsReleasedAtItsHeadWithTheNewestOfThatSlot) {
  Fixture<> f(lockstep());
  f.parts(1);
  f.head(1);
  f.part(0, 2);
  f.part(2, 2);
  // slot 1 is faulty: the head says so, the tick goes on without it
  EXPECT_EQ(f.head(2, true), TickAdmit::kTaken);
  ASSERT_EQ(f.out.size(), 2u);
  EXPECT_EQ(f.out[1].own, (std::vector<int64_t>{2, 0, 2}));
  EXPECT_EQ(f.out[1].newest, (std::vector<int64_t>{2, 1, 2}));  // slot 1's last state: tick 1
  // slot 1's state of tick 2 comes after its tick: late, but the newest of the slot from now on
  EXPECT_EQ(f.part(1, 2), TickAdmit::kLate);
  f.part(0, 3);
  f.part(2, 3);
  f.head(3, true);
  ASSERT_EQ(f.out.size(), 3u);
  EXPECT_EQ(f.out[2].own, (std::vector<int64_t>{3, 0, 3}));
  EXPECT_EQ(f.out[2].newest, (std::vector<int64_t>{3, 2, 3}));
  EXPECT_EQ(f.out[2].late, (std::vector<int64_t>{0, 2, 0}));
  // the late part is consumed by the release that follows it
  f.parts(4);
  f.head(4);
  ASSERT_EQ(f.out.size(), 4u);
  EXPECT_EQ(f.out[3].late, (std::vector<int64_t>{0, 0, 0}));
}

TEST(TickAssembler, ReleasingATickDropsTheOlderTicksStillWaiting) {
  Fixture<> f(lockstep());
  f.part(0, 1);  // tick 1 never completes
  f.head(1);
  f.part(0, 2);
  EXPECT_EQ(f.a.waiting(), 2u);
  f.part(1, 2);
  f.part(2, 2);
  f.head(2);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].tick, 2);
  EXPECT_EQ(f.a.waiting(), 0u);
  // tick 1's missing part comes now: late, and tick 1 is not released any more
  EXPECT_EQ(f.part(1, 1), TickAdmit::kLate);
  EXPECT_EQ(f.head(1), TickAdmit::kRefused);
  EXPECT_EQ(f.out.size(), 1u);
}

TEST(TickAssembler, OldAndDuplicateHeadsAreRefused) {
  Fixture<> f(lockstep());
  f.parts(1);
  f.head(1);
  f.parts(2);
  f.head(2);
  EXPECT_EQ(f.head(2), TickAdmit::kRefused);
  EXPECT_EQ(f.head(1), TickAdmit::kRefused);  // without fresh_run_at_tick_one, tick 1 is just old
  EXPECT_EQ(f.head(0), TickAdmit::kRefused);
  EXPECT_EQ(f.head(-3), TickAdmit::kRefused);
  EXPECT_EQ(f.out.size(), 2u);
}

TEST(TickAssembler, TicksBeforeOneAndFarAheadAreRefused) {
  auto c = lockstep();
  c.max_ahead = 10;
  Fixture<> f(c);
  EXPECT_EQ(f.part(0, 0), TickAdmit::kRefused);
  EXPECT_EQ(f.part(0, -1), TickAdmit::kRefused);
  EXPECT_FALSE(f.a.newest(0).has_value());  // a refused part is nobody's newest
  // before the first release any tick >= 1 is taken (a node joins a running set)
  EXPECT_EQ(f.part(0, 5000), TickAdmit::kTaken);
  f.parts(5000);
  f.head(5000);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.part(0, 5010), TickAdmit::kTaken);
  EXPECT_EQ(f.part(0, 5011), TickAdmit::kRefused);
  EXPECT_EQ(f.head(5011), TickAdmit::kRefused);
  EXPECT_EQ(f.a.newest(0)->tick, 5010);
  EXPECT_EQ(f.part(7, 5001), TickAdmit::kRefused);  // no such slot
}

TEST(TickAssembler, AFullQueueKeepsTheNearestTicks) {
  auto c = lockstep();
  c.max_pending = 3;
  Fixture<> f(c);
  f.parts(1);
  f.head(1);
  EXPECT_EQ(f.part(0, 4), TickAdmit::kTaken);
  EXPECT_EQ(f.part(0, 3), TickAdmit::kTaken);
  EXPECT_EQ(f.part(0, 5), TickAdmit::kTaken);
  EXPECT_EQ(f.a.waiting(), 3u);
  EXPECT_EQ(f.part(0, 6), TickAdmit::kRefused);        // farther than every waiting tick
  EXPECT_EQ(f.part(0, 2), TickAdmit::kTakenEvicting);  // nearer: tick 5 gives way
  EXPECT_EQ(f.a.waiting(), 3u);
  EXPECT_EQ(f.part(1, 4), TickAdmit::kTaken);  // a tick already waiting needs no room
  for (int64_t k : {2, 3, 4, 5}) {
    f.parts(k);
    f.head(k);
  }
  ASSERT_EQ(f.out.size(), 5u);
  EXPECT_EQ(f.out[4].tick, 5);  // tick 5's part 0 was dropped, but came again with parts(5)
}

TEST(TickAssembler, ReleasedAtTheHeadWithTheNewestPartsAndTheLateOnes) {
  auto c = lockstep();
  c.release = TickRelease::kAtHead;
  Fixture<> f(c);
  f.head(1);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].own, (std::vector<int64_t>{0, 0, 0}));
  EXPECT_EQ(f.out[0].newest, (std::vector<int64_t>{0, 0, 0}));
  f.parts(2);
  f.part(0, 3);  // ahead of its head
  f.head(2);
  ASSERT_EQ(f.out.size(), 2u);
  EXPECT_EQ(f.out[1].own, (std::vector<int64_t>{2, 2, 2}));
  EXPECT_EQ(f.out[1].newest, (std::vector<int64_t>{3, 2, 2}));
  f.part(2, 2);  // a duplicate of slot 2 for a done tick, and slot 1 a tick late: both late parts
  f.part(1, 2);
  f.head(3);
  ASSERT_EQ(f.out.size(), 3u);
  EXPECT_EQ(f.out[2].own, (std::vector<int64_t>{3, 0, 0}));
  EXPECT_EQ(f.out[2].late, (std::vector<int64_t>{0, 2, 2}));
  f.part(1, 2);  // the same late tick again: never an older (or equal) late part twice
  f.head(4);
  EXPECT_EQ(f.out[3].late, (std::vector<int64_t>{0, 0, 0}));
}

TEST(TickAssembler, NeedEverySlotHoldsBackATickUntilEverySlotHasReported) {
  auto c = lockstep();
  c.release = TickRelease::kAtHead;
  c.need_every_slot = true;
  Fixture<> f(c);
  f.part(0, 1);
  f.part(1, 1);
  EXPECT_EQ(f.head(1), TickAdmit::kRefused);  // slot 2 has never reported: nothing changes
  EXPECT_EQ(f.a.last_tick(), 0);
  EXPECT_EQ(f.a.waiting(), 1u);
  f.part(2, 1);  // tick 1 is still open
  f.part(0, 2);
  EXPECT_EQ(f.head(2), TickAdmit::kTaken);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].own, (std::vector<int64_t>{2, 0, 0}));
  EXPECT_EQ(f.out[0].newest, (std::vector<int64_t>{2, 1, 1}));
}

TEST(TickAssembler, SideRecordsTravelWithTheirTick) {
  asv::TickAssembler<Head, Part, 3, int>::Config c;
  c.release = TickRelease::kAtHead;
  Fixture<int> f(c);
  TickAdmit a = TickAdmit::kRefused;
  int* s = f.a.side(1, &a);
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(a, TickAdmit::kTaken);
  *s = 7;
  f.head(1);
  ASSERT_EQ(f.out.size(), 1u);
  EXPECT_EQ(f.out[0].side, 7);
  EXPECT_EQ(f.a.side(1, &a), nullptr);
  EXPECT_EQ(a, TickAdmit::kLate);
  EXPECT_EQ(f.a.side(0, &a), nullptr);
  EXPECT_EQ(a, TickAdmit::kRefused);
  f.head(2);
  EXPECT_EQ(f.out[1].side, 0);  // none came: default
}

TEST(TickAssembler, TickOneAgainStartsAFreshRunWithWhatCameForIt) {
  asv::TickAssembler<Head, Part, 3, int>::Config c;
  c.release = TickRelease::kAtHead;
  c.fresh_run_at_tick_one = true;
  Fixture<int> f(c);
  for (int64_t k = 1; k <= 5; ++k) {
    f.parts(k);
    f.head(k);
  }
  f.part(0, 7);  // the old run's future: dropped by the new run
  // a fresh supervisor: its tick 1 parts are neither late nor refused
  EXPECT_EQ(f.part(1, 1), TickAdmit::kTaken);
  *f.a.side(1) = 3;
  EXPECT_EQ(f.part(2, 4), TickAdmit::kLate);
  EXPECT_EQ(f.head(1), TickAdmit::kTaken);
  ASSERT_EQ(f.out.size(), 6u);
  EXPECT_TRUE(f.out[5].fresh);
  EXPECT_EQ(f.out[5].own, (std::vector<int64_t>{0, 1, 0}));
  EXPECT_EQ(f.out[5].late, (std::vector<int64_t>{0, 0, 4}));
  EXPECT_EQ(f.out[5].side, 3);
  EXPECT_EQ(f.a.last_tick(), 1);
  EXPECT_EQ(f.a.waiting(), 0u);
  // the new run goes on; its late parts are counted from scratch
  f.head(2);
  EXPECT_FALSE(f.out[6].fresh);
  EXPECT_EQ(f.part(2, 2), TickAdmit::kLate);
  f.head(3);
  EXPECT_EQ(f.out[7].late, (std::vector<int64_t>{0, 0, 2}));
}

TEST(TickAssembler, ConfigurationIsChecked) {
  auto c = lockstep();
  c.max_ahead = 0;
  EXPECT_THROW(Fixture<> f(c), std::invalid_argument);
  c = lockstep();
  c.max_pending = 0;
  EXPECT_THROW(Fixture<> f(c), std::invalid_argument);
}

}  // namespace
