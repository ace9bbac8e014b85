// The content checks of hostile but well-formed input (common/include/asv/input_checks.hpp,
// docs/security.md): each refusal with its reason, and what must still pass.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>

#include "asv/input_checks.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/tick_assembler.hpp"

namespace asv {
namespace {

using R = input_rejections_t;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
const InputContext kCtx{0.01, 5'000'000};

body_state_t body(int64_t tick) {
  body_state_t b{};
  b.utime = 4'000'000;
  b.tick = tick;
  b.dt = 0.01;
  b.t = tick * 0.01;
  b.gait = 1;
  b.mode = 1;
  b.wave_direction = 1;
  b.period = 1.2;
  b.body_phase = 0.3;
  b.stability_margin = -std::numeric_limits<double>::infinity();  // no supporting foot: allowed
  return b;
}

leg_state_t leg(int n, int64_t tick) {
  leg_state_t l{};
  l.utime = 4'000'000;
  l.leg = static_cast<int8_t>(n);
  l.tick = tick;
  l.t = tick * 0.01;
  l.foot_earth[0] = 1.2, l.foot_body[2] = -1.5, l.d1 = 0.5, l.d2 = 0.3;
  l.alpha = kNaN;  // the linkage does not close: NaN by definition
  return l;
}

event_t event(const char* process, int16_t kind, int8_t n = 0) {
  event_t e{};
  e.utime = 4'000'000;
  e.tick = 3;
  e.t = kNaN;  // the launcher's events have no simulated time
  e.severity = event_t::SEV_WARNING;
  e.kind = kind;
  e.leg = n;
  set_text(e.process, process);
  set_text(e.text, "something");
  return e;
}

TEST(InputChecks, BodyState) {
  EXPECT_TRUE(check_body_state(body(7), kCtx).ok());
  body_state_t b = body(7);
  b.position[0] = kNaN;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_NON_FINITE);
  b = body(7);
  b.rates[3] = -kInf;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_NON_FINITE);
  b = body(7);
  b.position[1] = 1e300;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_OUT_OF_RANGE);
  b = body(7);
  b.mode = 9;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_OUT_OF_RANGE);
  b = body(7);
  b.dt = 5e-324;  // denormal: not the run's dt
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_BAD_TIME);
  b = body(7);
  b.t += 0.37;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_BAD_TIME);
  EXPECT_NE(check_body_state(b, kCtx).why.find("is not tick 7 x dt"), std::string::npos);
  b = body(7);
  b.utime = -1;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_BAD_TIME);
  b.utime = kCtx.now_us + kMaxFutureUs + 1;
  EXPECT_EQ(check_body_state(b, kCtx).reason, R::REASON_BAD_TIME);
  EXPECT_EQ(check_body_state(body(-4), kCtx).reason, R::REASON_OUT_OF_RANGE);
}

TEST(InputChecks, LegState) {
  EXPECT_TRUE(check_leg_state_message(leg(3, 9), 3, kCtx).ok());
  leg_state_t l = leg(3, 9);
  l.d1 = kNaN;  // a garbled leg's: left to the supervisor's detector, kept as invalid elsewhere
  EXPECT_TRUE(check_leg_state_message(l, 3, kCtx).ok());
  EXPECT_FALSE(leg_state_finite(l));
  EXPECT_TRUE(leg_state_finite(leg(3, 9)));
  l = leg(5, 9);  // LEG_STATE_3 claiming to be leg 5
  EXPECT_EQ(check_leg_state_message(l, 3, kCtx).reason, R::REASON_WRONG_LEG);
  EXPECT_EQ(check_leg_state_message(leg(9, 9), 3, kCtx).reason, R::REASON_OUT_OF_RANGE);
  l = leg(3, 9);
  l.foot_body[0] = kInf;
  EXPECT_EQ(check_leg_state_message(l, 3, kCtx).reason, R::REASON_OUT_OF_RANGE);
  l = leg(3, 9);
  l.foothold[1] = -1e12;
  EXPECT_EQ(check_leg_state_message(l, 3, kCtx).reason, R::REASON_OUT_OF_RANGE);
  l = leg(3, 9);
  l.sub_phase = 4;
  EXPECT_EQ(check_leg_state_message(l, 3, kCtx).reason, R::REASON_OUT_OF_RANGE);
  l = leg(3, 9);
  l.t = 5e-324;
  EXPECT_EQ(check_leg_state_message(l, 3, kCtx).reason, R::REASON_BAD_TIME);
  EXPECT_TRUE(check_leg_state_message(l, 3, InputContext{}).ok());  // dt not known yet: t unchecked
  EXPECT_EQ(check_leg_state_message(leg(3, -2), 3, kCtx).reason, R::REASON_OUT_OF_RANGE);
}

TEST(InputChecks, EventsFromWhoReportsThem) {
  EXPECT_TRUE(check_event_message(event("supervisor", event_t::KIND_LEG_FAULT, 3), kCtx).ok());
  EXPECT_TRUE(check_event_message(event("launcher", event_t::KIND_PROCESS_DIED, 3), kCtx).ok());
  EXPECT_TRUE(check_event_message(event("leg4", event_t::KIND_LEG_HOLDING, 4), kCtx).ok());
  EXPECT_TRUE(check_event_message(event("leg4", event_t::KIND_FAULT_INJECTED, 4), kCtx).ok());
  EXPECT_EQ(check_event_message(event("leg3", event_t::KIND_LEG_FAULT, 3), kCtx).reason, R::REASON_IMPERSONATION);
  EXPECT_EQ(check_event_message(event("leg3", event_t::KIND_RUN_FINISHED), kCtx).reason, R::REASON_IMPERSONATION);
  EXPECT_EQ(check_event_message(event("vehicle", event_t::KIND_PROCESS_RESTARTED, 2), kCtx).reason,
            R::REASON_IMPERSONATION);
  EXPECT_EQ(check_event_message(event("leg3", event_t::KIND_LEG_HOLDING, 4), kCtx).reason, R::REASON_IMPERSONATION);
  EXPECT_EQ(check_event_message(event("intruder", event_t::KIND_STOP), kCtx).reason, R::REASON_FOREIGN);
  EXPECT_EQ(check_event_message(event("supervisor", event_t::KIND_LEG_FAULT, 9), kCtx).reason,
            R::REASON_OUT_OF_RANGE);  // "leg 9"
  EXPECT_EQ(check_event_message(event("supervisor", 999), kCtx).reason, R::REASON_OUT_OF_RANGE);
  event_t e = event("supervisor", event_t::KIND_LEG_FAULT, 2);
  for (auto& c : e.text) c = 'x';  // no terminating NUL
  EXPECT_EQ(check_event_message(e, kCtx).reason, R::REASON_BAD_TEXT);
  e = event("supervisor", event_t::KIND_LEG_FAULT, 2);
  e.utime = -5;
  EXPECT_EQ(check_event_message(e, kCtx).reason, R::REASON_BAD_TIME);
}

TEST(InputChecks, HeartbeatsAndWhosePid) {
  heartbeat_t h{};
  h.utime = 1;
  h.pid = 4242;
  h.seq = 1;
  set_text(h.name, "leg3");
  EXPECT_TRUE(check_heartbeat_message(h, kCtx).ok());
  set_text(h.name, "leg9");
  EXPECT_EQ(check_heartbeat_message(h, kCtx).reason, R::REASON_FOREIGN);
  set_text(h.name, "leg3");
  h.pid = -1;
  EXPECT_EQ(check_heartbeat_message(h, kCtx).reason, R::REASON_OUT_OF_RANGE);

  PidBinding pids(300000);
  EXPECT_EQ(pids.heard("leg3", 100, 1, 0), -1);
  EXPECT_EQ(pids.heard("leg3", 100, 2, 100000), -1);
  EXPECT_EQ(pids.heard("leg3", 777, 9, 150000), R::REASON_IMPERSONATION);  // the real one is alive
  EXPECT_EQ(pids.heard("leg3", 100, 2, 200000), R::REASON_TICK_OLD);       // its seq again: a replay
  EXPECT_EQ(pids.heard("leg3", 100, 3, 300000), -1);
  // the bound pid silent for more than 300 ms: a restarted process takes the name
  EXPECT_EQ(pids.heard("leg3", 555, 1, 700000), -1);
  EXPECT_EQ(pids.heard("leg3", 100, 4, 750000), R::REASON_IMPERSONATION);
}

TEST(InputChecks, CountersPerReason) {
  MessageCounters c;
  EXPECT_FALSE(admit(c, check_body_state(body(-1), kCtx)));
  EXPECT_TRUE(admit(c, check_body_state(body(1), kCtx)));
  c.reject(R::REASON_FOREIGN);
  c.reject(77);  // unknown: counted as other
  EXPECT_EQ(c.rejected, 3);
  EXPECT_EQ(c.reason[R::REASON_OUT_OF_RANGE], 1);
  EXPECT_EQ(c.reason[R::REASON_FOREIGN], 1);
  EXPECT_EQ(c.reason[R::REASON_OTHER], 1);
}

TEST(InputChecks, EventBudgetBoundsAFloodOfRefusalEvents) {
  EventBudget b(5, 1000000);
  int allowed = 0;
  for (int i = 0; i < 10000; ++i) allowed += b.allow(i * 100);  // 10,000 in 1 s
  EXPECT_EQ(allowed, 5 + 0);                                    // the burst; the next token comes after 1 s
  EXPECT_EQ(b.take_suppressed(), 9995);
  EXPECT_TRUE(b.allow(2000000));
  EXPECT_EQ(b.take_suppressed(), 0);
}

TEST(InputChecks, TickStreamGuardTakesTheChannelsLegAndTheRunsDt) {
  MessageCounters c;
  TickStreamGuard g(c);
  EXPECT_TRUE(g.body(body(3), 5'000'000));
  body_state_t other = body(4);
  other.dt = 0.02;
  other.t = 0.08;
  EXPECT_FALSE(g.body(other, 5'000'000));  // not the run's dt
  bool valid = false;
  EXPECT_EQ(g.leg(leg(2, 4), "LEG_STATE_2", 5'000'000, &valid), 1);
  EXPECT_TRUE(valid);
  EXPECT_EQ(g.leg(leg(5, 4), "LEG_STATE_3", 5'000'000, &valid), -1);
  leg_state_t nan = leg(2, 4);
  nan.foot_earth[1] = kNaN;
  EXPECT_EQ(g.leg(nan, "LEG_STATE_2", 5'000'000, &valid), 1);
  EXPECT_FALSE(valid);
  EXPECT_EQ(c.reason[R::REASON_BAD_TIME], 1);
  EXPECT_EQ(c.reason[R::REASON_WRONG_LEG], 1);
  EXPECT_TRUE(g.event_from(event("supervisor", event_t::KIND_RUN_FINISHED), "supervisor", 5'000'000));
  EXPECT_FALSE(g.event_from(event("recorder", event_t::KIND_STOP), "supervisor", 5'000'000));
}

TEST(InputChecks, AnInvalidPartNeverDisplacesAValidOne) {
  struct Head {
    int v = 0;
  };
  std::vector<std::array<int, 2>> out;
  TickAssembler<Head, int, 2> a({TickRelease::kComplete, nullptr}, [&](const auto& t) {
    out.push_back({*t.part[0], *t.part[1]});
  });
  a.part(0, 1, 10);
  a.part(0, 1, -1, false);  // an invalid copy after the real part
  a.part(1, 1, -2, false);  // an invalid copy before it
  a.part(1, 1, 11);
  a.head(1, Head{});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], (std::array<int, 2>{10, 11}));
  a.part(0, 2, -3, false);  // only invalid parts (a garbled sender): kept
  a.part(1, 2, 21);
  a.head(2, Head{});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[1], (std::array<int, 2>{-3, 21}));
}

}  // namespace
}  // namespace asv
