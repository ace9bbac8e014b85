#include "asv/driver_input.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace asv {
namespace {

DriverInput wave(double vx, double vy, double wz) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = Gait::Wave;
  in.vx = vx;
  in.vy = vy;
  in.wz = wz;
  return in;
}

DriverInput ftl(double speed, double heading) {
  DriverInput in;
  in.kind = DriverInput::Kind::Motion;
  in.gait = Gait::Ftl;
  in.speed = speed;
  in.heading = heading;
  return in;
}

TEST(DriverInput, DefaultsAreWaveMotionAtRest) {
  DriverInput in;
  EXPECT_EQ(in.kind, DriverInput::Kind::Motion);
  EXPECT_EQ(in.gait, Gait::Wave);
  EXPECT_EQ(in.vx, 0.0);
  EXPECT_EQ(in.speed, 0.0);
  EXPECT_TRUE(is_finite(in));
  EXPECT_STREQ(to_string(DriverInput::Kind::Stop), "stop");
  EXPECT_STREQ(to_string(DriverInput::Kind::Reset), "reset");
  EXPECT_STREQ(to_string(DriverInput::Kind::Motion), "motion");
}

TEST(DriverInput, IsFiniteChecksEveryNumber) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  double DriverInput::*fields[] = {&DriverInput::vx, &DriverInput::vy, &DriverInput::wz, &DriverInput::speed,
                                   &DriverInput::heading};
  for (auto f : fields) {
    for (double bad : {nan, inf, -inf}) {
      DriverInput in;
      in.*f = bad;
      EXPECT_FALSE(is_finite(in));
      in.kind = DriverInput::Kind::Stop;  // whatever the kind
      EXPECT_FALSE(is_finite(in));
    }
  }
  EXPECT_TRUE(is_finite(wave(1e300, -1e300, 5)));
}

TEST(DriverInput, WaveWithinRangesIsUnchanged) {
  for (double s : {-1.0, 1.0}) {
    DriverInput in = wave(2.0 * s, 1.0 * s, 1.0 * s);  // exactly at the bounds
    ClampResult r = clamp_to_driver_ranges(in);
    EXPECT_FALSE(r.clamped);
    EXPECT_TRUE(r.reason.empty());
    EXPECT_EQ(r.input.vx, 2.0 * s);
    EXPECT_EQ(r.input.vy, 1.0 * s);
    EXPECT_EQ(r.input.wz, 1.0 * s);
  }
  ClampResult r = clamp_to_driver_ranges(wave(0.5, -0.3, 0.1));
  EXPECT_FALSE(r.clamped);
  EXPECT_EQ(r.input.vx, 0.5);
}

TEST(DriverInput, ClampsVx) {
  ClampResult r = clamp_to_driver_ranges(wave(2.5, 0, 0));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.vx, 2.0);
  EXPECT_EQ(r.reason, "vx 2.5 m/s clamped to 2 (range -2..2 m/s)");
  r = clamp_to_driver_ranges(wave(-3, 0, 0));
  EXPECT_EQ(r.input.vx, -2.0);
  EXPECT_EQ(r.reason, "vx -3 m/s clamped to -2 (range -2..2 m/s)");
  r = clamp_to_driver_ranges(wave(std::nextafter(2.0, 3.0), 0, 0));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.vx, 2.0);
  EXPECT_EQ(r.reason, "vx 2.0000000000000004 m/s clamped to 2 (range -2..2 m/s)");
}

TEST(DriverInput, ClampsVy) {
  ClampResult r = clamp_to_driver_ranges(wave(0, 1.25, 0));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.vy, 1.0);
  EXPECT_EQ(r.reason, "vy 1.25 m/s clamped to 1 (range -1..1 m/s)");
  r = clamp_to_driver_ranges(wave(0, -1.5, 0));
  EXPECT_EQ(r.input.vy, -1.0);
  EXPECT_EQ(r.reason, "vy -1.5 m/s clamped to -1 (range -1..1 m/s)");
}

TEST(DriverInput, ClampsWz) {
  ClampResult r = clamp_to_driver_ranges(wave(0, 0, 1.1));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.wz, 1.0);
  EXPECT_EQ(r.reason, "wz 1.1 rad/s clamped to 1 (range -1..1 rad/s)");
  r = clamp_to_driver_ranges(wave(0, 0, -7));
  EXPECT_EQ(r.input.wz, -1.0);
}

TEST(DriverInput, ReasonNamesEveryClampedField) {
  ClampResult r = clamp_to_driver_ranges(wave(2.5, 0.5, -1.5));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.vx, 2.0);
  EXPECT_EQ(r.input.vy, 0.5);
  EXPECT_EQ(r.input.wz, -1.0);
  EXPECT_EQ(r.reason, "vx 2.5 m/s clamped to 2 (range -2..2 m/s); wz -1.5 rad/s clamped to -1 (range -1..1 rad/s)");
}

TEST(DriverInput, FtlWithinRangesIsUnchanged) {
  for (double speed : {0.0, 1.0}) {
    for (double heading : {-0.375, 0.0, 0.375}) {
      ClampResult r = clamp_to_driver_ranges(ftl(speed, heading));
      EXPECT_FALSE(r.clamped);
      EXPECT_TRUE(r.reason.empty());
      EXPECT_EQ(r.input.speed, speed);
      EXPECT_EQ(r.input.heading, heading);
    }
  }
}

TEST(DriverInput, ClampsFtlSpeed) {
  ClampResult r = clamp_to_driver_ranges(ftl(1.5, 0));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.speed, 1.0);
  EXPECT_EQ(r.reason, "speed 1.5 m/s clamped to 1 (range 0..1 m/s)");
  r = clamp_to_driver_ranges(ftl(-0.2, 0));  // the joystick has no reverse
  EXPECT_EQ(r.input.speed, 0.0);
  EXPECT_EQ(r.reason, "speed -0.2 m/s clamped to 0 (range 0..1 m/s)");
}

TEST(DriverInput, ClampsFtlHeading) {
  ClampResult r = clamp_to_driver_ranges(ftl(0.5, 0.5));
  EXPECT_TRUE(r.clamped);
  EXPECT_EQ(r.input.heading, 0.375);
  EXPECT_EQ(r.reason, "heading 0.5 rad clamped to 0.375 (range -0.375..0.375 rad)");
  r = clamp_to_driver_ranges(ftl(0.5, -1.0));
  EXPECT_EQ(r.input.heading, -0.375);
  EXPECT_EQ(r.reason, "heading -1 rad clamped to -0.375 (range -0.375..0.375 rad)");
}

TEST(DriverInput, OnlyTheFieldsOfTheGaitAreClamped) {
  DriverInput in = wave(0.5, 0, 0);
  in.speed = 5.0;  // not used by a wave-gait motion
  ClampResult r = clamp_to_driver_ranges(in);
  EXPECT_FALSE(r.clamped);
  EXPECT_EQ(r.input.speed, 5.0);

  DriverInput f = ftl(0.5, 0.1);
  f.vx = 9.0;
  r = clamp_to_driver_ranges(f);
  EXPECT_FALSE(r.clamped);
  EXPECT_EQ(r.input.vx, 9.0);
}

TEST(DriverInput, StopAndResetAreNotClamped) {
  for (auto kind : {DriverInput::Kind::Stop, DriverInput::Kind::Reset}) {
    DriverInput in = wave(5, 5, 5);
    in.kind = kind;
    ClampResult r = clamp_to_driver_ranges(in);
    EXPECT_FALSE(r.clamped);
    EXPECT_EQ(r.input.kind, kind);
    EXPECT_EQ(r.input.vx, 5.0);
  }
}

TEST(DriverInput, ClampKeepsKindAndGait) {
  ClampResult r = clamp_to_driver_ranges(ftl(3, 3));
  EXPECT_EQ(r.input.kind, DriverInput::Kind::Motion);
  EXPECT_EQ(r.input.gait, Gait::Ftl);
}

TEST(DriverInput, NonFiniteValuesPassThroughUnreported) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ClampResult r = clamp_to_driver_ranges(wave(nan, 3.0, 0));
  EXPECT_TRUE(std::isnan(r.input.vx));
  EXPECT_EQ(r.input.vy, 1.0);
  EXPECT_EQ(r.reason, "vy 3 m/s clamped to 1 (range -1..1 m/s)");
  r = clamp_to_driver_ranges(wave(std::numeric_limits<double>::infinity(), 0, 0));
  EXPECT_FALSE(r.clamped);
  EXPECT_FALSE(is_finite(r.input));
}

}  // namespace
}  // namespace asv
