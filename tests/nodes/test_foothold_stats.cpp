// The footholds summary (leg_controller/include/asv/foothold_stats.hpp, docs/terrain.md "What a run reports"): the
// FTL followers' touchdowns against the foothold their leader abandoned (a search failure beyond 1 cm), the first
// steps into init.c's preset footholds, the map cells of the probes' quality windows, the distance walked. Fed by
// hand-made messages over the in-process transport.
#include <gtest/gtest.h>

#include "asv/body_state_t.hpp"
#include "asv/driver_command_t.hpp"
#include "asv/foothold_probe_t.hpp"
#include "asv/foothold_stats.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/messages.hpp"
#include "asv/touchdown_t.hpp"
#include "asv/transport.hpp"

namespace asv {
namespace {

struct Feed {
  InprocTransport lcm;
  FootholdStats stats{lcm};
  int64_t tick = 0;

  void body(double x, int8_t gait = driver_command_t::GAIT_FTL) {
    body_state_t b{};
    b.tick = tick, b.t = tick * 0.01, b.gait = gait;
    b.position[0] = x;
    publish(lcm, "BODY_STATE", b);
    lcm.dispatch_all();
  }
  void leg(int n, SubPhase sub, double x, double y, double z) {
    leg_state_t s{};
    s.tick = tick, s.leg = static_cast<int8_t>(n), s.sub_phase = static_cast<int8_t>(sub);
    s.foot_earth[0] = x, s.foot_earth[1] = y, s.foot_earth[2] = z;
    publish(lcm, leg_state_channel(n), s);
    lcm.dispatch_all();
  }
  void touchdown(int n, double x, double y, double z, bool contact = true) {
    touchdown_t m{};
    m.tick = tick, m.leg = static_cast<int8_t>(n), m.contact = contact;
    m.foot[0] = x, m.foot[1] = y, m.foot[2] = z;
    publish(lcm, "TOUCHDOWN", m);
    lcm.dispatch_all();
  }
  void next() { ++tick; }
};

TEST(FootholdStats, AFollowerIsCheckedAgainstTheFootholdItsLeaderAbandoned) {
  Feed f;
  f.body(0.0);
  f.leg(1, SubPhase::Support, 2.0, 1.0, 0.1);
  f.leg(3, SubPhase::Support, 0.5, 1.0, 0.0);
  f.next();
  f.body(0.05);
  // leg 3 lifts before leg 1 ever did: its first step goes to init.c's preset oldfh, not checked
  f.leg(3, SubPhase::Liftoff, 0.5, 1.0, 0.1);
  f.next();
  f.leg(3, SubPhase::Transfer, 0.6, 1.0, 0.4);
  f.touchdown(3, 1.0, 1.0, 0.0);
  EXPECT_EQ(f.stats.legs()[2].preset_steps, 1);
  EXPECT_EQ(f.stats.legs()[2].follower_touchdowns, 0);
  f.leg(3, SubPhase::Support, 1.0, 1.0, 0.0);
  // leg 1 lifts from (2, 1, 0.1): that foothold is abandoned
  f.next();
  f.leg(1, SubPhase::Liftoff, 2.0, 1.0, 0.2);
  f.next();
  f.leg(3, SubPhase::Liftoff, 1.0, 1.0, 0.1);
  f.next();
  f.leg(3, SubPhase::Transfer, 1.2, 1.0, 0.4);  // it takes the target now
  f.leg(1, SubPhase::Support, 3.0, 1.0, 0.1);   // the leader lands elsewhere: the target stays the abandoned one
  f.next();
  f.touchdown(3, 2.0, 1.0, 0.105);  // 5 mm off: found
  EXPECT_EQ(f.stats.legs()[2].follower_touchdowns, 1);
  EXPECT_EQ(f.stats.legs()[2].search_failures, 0);
  EXPECT_NEAR(f.stats.legs()[2].max_follower_offset, 0.005, 1e-12);
  f.leg(3, SubPhase::Support, 2.0, 1.0, 0.105);
  // the next cycle: leg 1 abandons (3, 1, 0.1); leg 3 lands 2 cm beside it: a search failure
  f.next();
  f.leg(1, SubPhase::Liftoff, 3.0, 1.0, 0.2);
  f.leg(3, SubPhase::Liftoff, 2.0, 1.0, 0.2);
  f.next();
  f.leg(3, SubPhase::Transfer, 2.2, 1.0, 0.4);
  f.next();
  f.touchdown(3, 3.0, 1.02, 0.1);
  EXPECT_EQ(f.stats.legs()[2].follower_touchdowns, 2);
  EXPECT_EQ(f.stats.legs()[2].search_failures, 1);
  EXPECT_EQ(f.stats.search_failures(), 1);
  EXPECT_NEAR(f.stats.legs()[2].max_follower_offset, 0.02, 1e-12);
  // a touchdown without a transfer before it is not a follower's step
  f.touchdown(3, 9.0, 9.0, 9.0);
  EXPECT_EQ(f.stats.legs()[2].follower_touchdowns, 2);
  const std::string text = f.stats.text();
  EXPECT_NE(text.find("search failures (> 0.01 m) 0 0 1 0 0 0"), std::string::npos) << text;
  EXPECT_NE(f.stats.json().find("\"search_failures\": [0, 0, 1, 0, 0, 0]"), std::string::npos);
}

TEST(FootholdStats, TheWaveGaitHasNoFollowers) {
  Feed f;
  f.body(0.0, driver_command_t::GAIT_WAVE);
  f.leg(1, SubPhase::Support, 2.0, 1.0, 0.0);
  f.leg(3, SubPhase::Support, 0.5, 1.0, 0.0);
  f.next();
  f.body(0.0, driver_command_t::GAIT_WAVE);
  f.leg(1, SubPhase::Liftoff, 2.0, 1.0, 0.1);
  f.leg(3, SubPhase::Liftoff, 0.5, 1.0, 0.1);
  f.next();
  f.leg(3, SubPhase::Transfer, 0.7, 1.0, 0.4);
  f.touchdown(3, 1.2, 1.0, 0.0);
  EXPECT_EQ(f.stats.legs()[2].follower_touchdowns, 0);
  EXPECT_EQ(f.stats.legs()[2].preset_steps, 0);
  EXPECT_EQ(f.stats.text().find("followers"), std::string::npos);
}

TEST(FootholdStats, MapCellsAreTheProbesWindowsAndTheDistanceThePath) {
  Feed f;
  foothold_probe_t p{};
  p.leg = 1, p.found = true;
  p.nominal[0] = 1.05, p.nominal[1] = 0.95;  // cell (10, 9)
  p.chosen[0] = 1.05, p.chosen[1] = 0.95;
  publish(f.lcm, "FOOTHOLD_PROBE", p);
  f.lcm.dispatch_all();
  EXPECT_EQ(f.stats.map_cells(), 25);  // the 5 x 5 window
  p.chosen[0] = 1.25;                  // two cells along x: the windows overlap in 3 of 5 columns
  publish(f.lcm, "FOOTHOLD_PROBE", p);
  f.lcm.dispatch_all();
  EXPECT_EQ(f.stats.map_cells(), 35);
  EXPECT_EQ(f.stats.probes(), 2);
  for (int k = 0; k <= 10; ++k) {  // 3-4-5 steps: 0.05 m each
    body_state_t b{};
    b.tick = k, b.t = 0.01 * k;
    b.position[0] = 0.03 * k, b.position[1] = 0.04 * k, b.position[2] = 1.6 + 0.1 * k;  // z is not distance
    publish(f.lcm, "BODY_STATE", b);
    f.lcm.dispatch_all();
  }
  EXPECT_NEAR(f.stats.distance(), 0.5, 1e-12);
  EXPECT_NEAR(f.stats.duration(), 0.1, 1e-12);
}

}  // namespace
}  // namespace asv
