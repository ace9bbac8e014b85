// MetricsSink (asv_sim --metrics) over the in-process dispatcher with hand-made BODY_STATE / LEG_STATE_n: the
// failure rules, the foot they name, the radius of a circular path and the deceleration figures
// (docs/reproduction.md, "What a run measures").
#include "asv/metrics_sink.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "asv/lcm_glue.hpp"
#include "asv/messages.hpp"
#include "asv/transport.hpp"

namespace {

using namespace asv;
using nlohmann::json;

constexpr double kDt = 0.01;

// Every foot in support at the centre of its constrained volume, standing on its foothold.
leg_state_t leg(int n, int64_t k) {
  leg_state_t l{};
  l.tick = k;
  l.leg = static_cast<int8_t>(n);
  l.sub_phase = leg_state_t::SUB_SUPPORT;
  const WorkingVolume v = constrained_working_volume(n);
  l.foot_body[0] = v.x.center, l.foot_body[1] = v.y.center, l.foot_body[2] = v.z.center;
  l.linkage_closed = true;
  return l;
}

struct Sink {
  InprocTransport bus;
  MetricsSink sink{bus, MetricsOptions{}};
  int64_t k = 0;
  double x = 0, y = 0, yaw = 0;
  double command = -1;  // >= 0: the commanded speed, when it differs from the body's
  std::array<leg_state_t, 6> legs{};
  Sink() {
    for (int n = 1; n <= 6; ++n) legs[n - 1] = leg(n, 0);
  }

  // one tick: the six leg states, then BODY_STATE (the supervisor's order); heading != 0 is the turn
  void tick(double heading, double wz = 0.0, double speed = 0.5, int32_t warnings = 0, double margin = 0.3) {
    ++k;
    for (auto& l : legs) {
      l.tick = k;
      publish(bus, leg_state_channel(l.leg), l);
    }
    yaw += wz * kDt;
    x += speed * std::cos(yaw) * kDt, y += speed * std::sin(yaw) * kDt;
    body_state_t b{};
    b.tick = k;
    b.t = k * kDt;
    b.dt = kDt;
    b.gait = 2;
    b.position[0] = x, b.position[1] = y, b.position[2] = 1.6;
    b.euler[2] = std::remainder(yaw, 2 * M_PI);
    b.rates[0] = speed, b.rates[5] = wz;
    b.input_speed = command >= 0 ? command : speed, b.input_heading = heading;
    b.warnings = warnings;
    b.stability_margin = margin;
    publish(bus, "BODY_STATE", b);
    bus.dispatch_all();
  }
  json result() {
    sink.close();
    return json::parse(sink.json());
  }
};

TEST(MetricsSink, CircularTurnIsCleanWithItsRadius) {
  Sink s;
  for (int i = 0; i < 2000; ++i) s.tick(0.0);  // 20 s straight
  // 0.5 m/s at 0.05 rad/s: a 10 m circle; 2*pi takes 125.7 s
  while (!s.sink.decided()) s.tick(0.05, 0.05);
  const json j = s.result();
  EXPECT_EQ(j["outcome"], "clean");
  EXPECT_EQ(j["thesis_outcome"], "stable");
  EXPECT_EQ(j["radius_method"], "circle");
  EXPECT_NEAR(j["radius_m"].get<double>(), 10.0, 1e-3);
  EXPECT_NEAR(j["radius_L"].get<double>(), 10.0 / 3.10, 1e-3);
  EXPECT_NEAR(j["turned_deg"].get<double>(), 360.0, 0.5);
  EXPECT_EQ(j["turn_complete"], true);
  EXPECT_NEAR(j["turn_start_t"].get<double>(), 20.0, 1e-9);
  EXPECT_NEAR(j["mean_sp_speed"].get<double>(), std::hypot(0.5, 0.05 * 1.55), 1e-9);
  EXPECT_EQ(j["decel_duty"].get<double>(), 0.0);
}

TEST(MetricsSink, SupportingFootOutsideNamesTheLegAndFace) {
  Sink s;
  for (int i = 0; i < 100; ++i) s.tick(0.0);
  for (int i = 0; i < 100; ++i) s.tick(0.1, 0.02);
  // leg 3's foot 5 cm inside its y_min face (0.60 m) in the tick the supervisor judges next
  s.legs[2].foot_body[1] = 0.55;
  s.tick(0.1, 0.02);
  s.tick(0.1, 0.02, 0.5, body_state_t::WARN_OUTSIDE_CWV);
  const json j = s.result();
  EXPECT_EQ(j["outcome"], "fail");
  EXPECT_EQ(j["fail_kind"], "cwv");
  EXPECT_EQ(j["fail_leg"], 3);
  EXPECT_EQ(j["failures"]["cwv"]["face"], "y_min");
  EXPECT_NEAR(j["failures"]["cwv"]["by_m"].get<double>(), 0.05, 1e-12);
  // the turn began in tick 101; the failure is judged in tick 202: 101 ticks of 0.02 rad/s later
  EXPECT_NEAR(j["fail_deg"].get<double>(), 101 * 0.02 * kDt * 180 / M_PI, 1e-9);
  EXPECT_TRUE(j["radius_m"].is_null());          // failed before 20 s of turning
  EXPECT_EQ(j["thesis_outcome"], "incomplete");  // no planning fault (the run ended before the turn did)
}

TEST(MetricsSink, OneSecondOfDecelerationLocks) {
  Sink s;
  for (int i = 0; i < 100; ++i) s.tick(0.0, 0.0, 0.5, body_state_t::WARN_DECELERATION);  // straight: not counted
  for (int i = 0; i < 99; ++i) s.tick(0.1, 0.02, 0.5, body_state_t::WARN_DECELERATION);
  s.tick(0.1, 0.02);  // a break
  for (int i = 0; i < 99; ++i) s.tick(0.1, 0.02, 0.5, body_state_t::WARN_DECELERATION);
  EXPECT_FALSE(s.sink.strict().happened);
  s.tick(0.1, 0.02, 0.5, body_state_t::WARN_DECELERATION);  // the 100th tick in a row: 1 s
  const json j = s.result();
  EXPECT_EQ(j["fail_kind"], "decel_lock");
  EXPECT_NEAR(j["decel_duty"].get<double>(), 199.0 / 200.0, 1e-12);
  EXPECT_NEAR(j["decel_max_run_s"].get<double>(), 1.0, 1e-12);
}

TEST(MetricsSink, SlowTurnFailsByTheSpeedRule) {
  Sink s;
  for (int i = 0; i < 100; ++i) s.tick(0.0);
  s.command = 0.5;
  for (int i = 0; i < 500; ++i) s.tick(0.1, 0.0, 0.2);  // 0.5 m/s ordered, the body makes 0.2
  EXPECT_FALSE(s.sink.strict().happened);
  const json j = s.result();  // the end of the run judges the turn so far
  EXPECT_EQ(j["fail_kind"], "decel_lock");
  EXPECT_NE(j["fail_detail"].get<std::string>().find("mean steering-point speed"), std::string::npos);
}

TEST(MetricsSink, PlanningFaultsEndTheRun) {
  {
    Sink s;
    for (int i = 0; i < 10; ++i) s.tick(0.0);
    s.legs[4].sub_phase = leg_state_t::SUB_TRANSFER;  // leg 5: support -> transfer, lift-off skipped
    s.tick(0.0);
    EXPECT_TRUE(s.sink.decided());
    const json j = s.result();
    EXPECT_EQ(j["fail_kind"], "planning");
    EXPECT_EQ(j["fail_leg"], 5);
    EXPECT_EQ(j["fail_phase"], "straight");
    EXPECT_EQ(j["thesis_outcome"], "fail");
    EXPECT_NE(j["fail_detail"].get<std::string>().find("skipped a sub-phase"), std::string::npos);
  }
  {
    Sink s;  // an FTL touchdown 2 cm from its foothold
    s.legs[3].sub_phase = leg_state_t::SUB_PLACEMENT;
    s.tick(0.0);
    s.legs[3].sub_phase = leg_state_t::SUB_SUPPORT;
    s.legs[3].foot_earth[0] = 1.0, s.legs[3].foothold[0] = 1.02;
    s.tick(0.0);
    const json j = s.result();
    EXPECT_EQ(j["fail_leg"], 4);
    EXPECT_NE(j["fail_detail"].get<std::string>().find("0.020 m from its foothold"), std::string::npos);
  }
  {
    Sink s;  // a negative static margin
    s.tick(0.0);
    s.tick(0.0, 0.0, 0.5, 0, -0.001);
    const json j = s.result();
    EXPECT_EQ(j["fail_kind"], "planning");
    EXPECT_NE(j["fail_detail"].get<std::string>().find("negative static stability margin"), std::string::npos);
  }
  {
    Sink s;  // the IK out of its domain
    s.legs[1].linkage_closed = false;
    s.tick(0.0);
    EXPECT_EQ(s.result()["fail_leg"], 2);
  }
}

TEST(MetricsSink, CwvDoesNotEndTheRunButPlanningDoes) {
  Sink s;
  for (int i = 0; i < 10; ++i) s.tick(0.0);
  s.legs[5].foot_body[0] = -2.5;  // leg 6 beyond x_min
  s.tick(0.1, 0.02);
  s.tick(0.1, 0.02, 0.5, body_state_t::WARN_OUTSIDE_CWV);
  EXPECT_TRUE(s.sink.strict().happened);
  EXPECT_FALSE(s.sink.decided());  // the thesis's outcome still open
  s.tick(0.1, 0.02, 0.5, 0, -0.2);
  EXPECT_TRUE(s.sink.decided());
  const json j = s.result();
  EXPECT_EQ(j["fail_kind"], "cwv");
  EXPECT_EQ(j["fail_leg"], 6);
  EXPECT_EQ(j["thesis_outcome"], "fail");
  EXPECT_EQ(j["failures"]["planning"]["kind"], "planning");
}

}  // namespace
