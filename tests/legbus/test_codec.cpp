// The leg bus's PDO codec (docs/legbus.md, "Fields" and "Codec"): generated from legbus/asv_legbus.dbc, wrapped
// with clamp-then-round-half-to-even.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "asv/legbus/codec.hpp"
#include "asv/legbus/e2e.hpp"

using namespace asv::legbus;

namespace {

TEST(Fields, RangesAreTheJointLimitsPlusAQuarterOfTheirSpan) {
  for (int leg = 1; leg <= kLegs; ++leg) {
    for (FrameKind k : {FrameKind::kSetpoint, FrameKind::kFeedback}) {
      const FieldRange d1 = field_range(k, leg, Field::kD1), d2 = field_range(k, leg, Field::kD2),
                       th = field_range(k, leg, Field::kTheta);
      EXPECT_DOUBLE_EQ(d1.minimum, -0.24);
      EXPECT_DOUBLE_EQ(d1.maximum, 0.58);
      EXPECT_DOUBLE_EQ(d2.minimum, -0.24);
      EXPECT_DOUBLE_EQ(d2.maximum, 0.24);
      EXPECT_DOUBLE_EQ(th.minimum, -0.92);
      EXPECT_DOUBLE_EQ(th.maximum, 0.92);
      EXPECT_LE(d1.scale, 1e-5);  // resolution at least 10 um and 1e-4 rad
      EXPECT_LE(d2.scale, 1e-5);
      EXPECT_LE(th.scale, 1e-4);
      // the mechanical limits (docs/leg_kinematics.md) lie inside with a margin of at least 1/4 of the span
      EXPECT_LE(d1.minimum, -0.101785 - 0.25 * 0.540697);
      EXPECT_GE(d1.maximum, 0.438912 + 0.25 * 0.540697);
      EXPECT_LE(d2.minimum, -0.155 - 0.25 * 0.31);
      EXPECT_GE(th.maximum, 0.608064 + 0.25 * 1.216128);
    }
    EXPECT_DOUBLE_EQ(field_range(FrameKind::kLoad, leg, Field::kForceD1).maximum, 160000);
    EXPECT_DOUBLE_EQ(field_range(FrameKind::kLoad, leg, Field::kForceD2).maximum, 200000);
    EXPECT_DOUBLE_EQ(field_range(FrameKind::kLoad, leg, Field::kTorqueTheta).minimum, -120000);
  }
  EXPECT_EQ(field_range(FrameKind::kLoad, 1, Field::kD1).scale, 0);
  EXPECT_EQ(field_range(FrameKind::kSetpoint, 7, Field::kD1).scale, 0);
}

TEST(Setpoint, RoundTripWithinHalfAResolutionStepAndProtected) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u1(-0.24, 0.58), u2(-0.24, 0.24), ut(-0.92, 0.92);
  ClampCounts clamps;
  for (int i = 0; i < 2000; ++i) {
    const int leg = 1 + i % kLegs;
    const Setpoint sp{u1(rng), u2(rng), ut(rng), i % 2 == 0, i % 3 == 0, false};
    CanFrame f;
    ASSERT_EQ(encode_setpoint(leg, sp, static_cast<uint8_t>(i), f, clamps), 0);
    EXPECT_EQ(f.id, setpoint_id(leg));
    EXPECT_EQ(f.dlc, 8);
    EXPECT_EQ(e2e::counter_of(f), i % 16);
    EXPECT_EQ(f.data[0], e2e::profile2_crc(f, e2e::data_id(f.id, static_cast<uint8_t>(i % 16))));
    const auto p = decode_setpoint(f);
    ASSERT_TRUE(p.ok()) << p.why;
    EXPECT_EQ(p.value.leg, leg);
    EXPECT_EQ(p.value.counter, i % 16);
    EXPECT_NEAR(p.value.value.d1, sp.d1, 0.5e-5 + 1e-12);
    EXPECT_NEAR(p.value.value.d2, sp.d2, 0.5e-5 + 1e-12);
    EXPECT_NEAR(p.value.value.theta, sp.theta, 0.5e-4 + 1e-12);
    EXPECT_EQ(p.value.value.hold, sp.hold);
    EXPECT_EQ(p.value.value.support, sp.support);
    EXPECT_FALSE(p.value.value.clamped);
  }
  EXPECT_EQ(clamps.total(), 0u);
}

TEST(Setpoint, ValuesBeyondTheFieldAreClampedCountedAndFlagged) {
  ClampCounts clamps;
  CanFrame f;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(encode_setpoint(2, Setpoint{0.9, -1.0, 0.1}, 0, f, clamps), 2);
  auto p = decode_setpoint(f);
  ASSERT_TRUE(p.ok());
  EXPECT_DOUBLE_EQ(p.value.value.d1, 0.58);
  EXPECT_DOUBLE_EQ(p.value.value.d2, -0.24);
  EXPECT_NEAR(p.value.value.theta, 0.1, 1e-12);
  EXPECT_TRUE(p.value.value.clamped);
  EXPECT_EQ(encode_setpoint(2, Setpoint{nan, 0, std::numeric_limits<double>::infinity()}, 1, f, clamps), 2);
  p = decode_setpoint(f);
  EXPECT_DOUBLE_EQ(p.value.value.d1, -0.24);  // NaN -> the minimum
  EXPECT_DOUBLE_EQ(p.value.value.theta, 0.92);
  EXPECT_EQ(clamps.d1, 2u);
  EXPECT_EQ(clamps.d2, 1u);
  EXPECT_EQ(clamps.theta, 1u);
  EXPECT_EQ(clamps.total(), 4u);
  // the bit can also be set by the caller
  encode_setpoint(2, Setpoint{0, 0, 0, false, false, true}, 2, f, clamps);
  EXPECT_TRUE(decode_setpoint(f).value.value.clamped);
}

TEST(Setpoint, RoundsHalfToEven) {
  // d2 = 2.5 steps and 3.5 steps of 1e-5 m (computed as cantools does: value / scale): raw 2 and 4
  ClampCounts clamps;
  CanFrame f;
  for (const auto& [value, raw] : std::vector<std::pair<double, int>>{{2.5, 2}, {3.5, 4}, {-2.5, -2}, {-3.5, -4}}) {
    const double v = value * 1e-5;
    ASSERT_EQ(std::nearbyint(v / 1e-5), raw) << "test value not a half step in double";
    encode_setpoint(1, Setpoint{0, v, 0}, 0, f, clamps);
    EXPECT_DOUBLE_EQ(decode_setpoint(f).value.value.d2, raw * 1e-5) << value;
  }
}

TEST(Feedback, RoundTripAndStatusBits) {
  ClampCounts clamps;
  CanFrame f;
  ASSERT_EQ(encode_feedback(5, Feedback{0.1, -0.05, -0.3, true, false, true, false}, 9, f, clamps), 0);
  EXPECT_EQ(f.id, feedback_id(5));
  const auto p = decode_feedback(f);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p.value.leg, 5);
  EXPECT_EQ(p.value.counter, 9);
  EXPECT_NEAR(p.value.value.d1, 0.1, 5e-6);
  EXPECT_NEAR(p.value.value.d2, -0.05, 5e-6);
  EXPECT_NEAR(p.value.value.theta, -0.3, 5e-5);
  EXPECT_TRUE(p.value.value.holding);
  EXPECT_FALSE(p.value.value.watchdog);
  EXPECT_TRUE(p.value.value.fault);
  e2e::Receiver rx(feedback_id(5));
  EXPECT_EQ(rx.check(f), e2e::Status::kInitial);
}

TEST(Load, RoundTripClampAndNoCrc) {
  ClampCounts clamps;
  CanFrame f;
  ASSERT_EQ(encode_load(3, Load{-52345.5, 1234.25, 77777.75, 11}, f, clamps), 0);
  EXPECT_EQ(f.id, load_id(3));
  auto p = decode_load(f);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ(p.value.leg, 3);
  EXPECT_DOUBLE_EQ(p.value.value.f_d1, -52345.5);
  EXPECT_DOUBLE_EQ(p.value.value.f_d2, 1234.0);  // 2468.5 steps of 0.5 N -> 2468 (half to even)
  EXPECT_DOUBLE_EQ(p.value.value.torque_theta, 77777.75);
  EXPECT_EQ(p.value.value.counter, 11);
  EXPECT_EQ(encode_load(3, Load{1e6, -1e6, 0}, f, clamps), 2);
  p = decode_load(f);
  EXPECT_DOUBLE_EQ(p.value.value.f_d1, 160000);
  EXPECT_DOUBLE_EQ(p.value.value.f_d2, -200000);
  EXPECT_EQ(clamps.f_d1, 1u);
  EXPECT_EQ(clamps.f_d2, 1u);
}

TEST(Codec, RawValuesBeyondTheDbcRangeDecodeButAreFlagged) {
  ClampCounts clamps;
  CanFrame f;
  encode_feedback(1, Feedback{0.1, 0, 0}, 0, f, clamps);
  EXPECT_TRUE(decode_feedback(f).value.in_range);
  f.data[2] = f.data[3] = 0xFF;  // D1 (bits 16..32) raw 131071: the field holds it, the DBC range ends at 82000
  f.data[4] |= 0x01;
  const auto p = decode_feedback(f);
  ASSERT_TRUE(p.ok());
  EXPECT_FALSE(p.value.in_range);
  EXPECT_DOUBLE_EQ(p.value.value.d1, 131071 * 1e-5 - 0.24);
  encode_load(2, Load{}, f, clamps);
  EXPECT_TRUE(decode_load(f).value.in_range);
  f.data[0] = f.data[1] = 0xFF;  // F_D1 (bits 0..19, signed) raw 0x0FFFF = 65535 -> 32767.5 N: in range
  EXPECT_TRUE(decode_load(f).value.in_range);
  f.data[2] = 0x07;  // raw 0x7FFFF = 524287 -> 262143.5 N > 160 kN
  EXPECT_FALSE(decode_load(f).value.in_range);
}

TEST(Codec, RefusesLegsOutside1To6AndWrongFrames) {
  ClampCounts clamps;
  CanFrame f, before;
  EXPECT_EQ(encode_setpoint(0, Setpoint{}, 0, f, clamps), -1);
  EXPECT_EQ(encode_feedback(7, Feedback{}, 0, f, clamps), -1);
  EXPECT_EQ(encode_load(-1, Load{}, f, clamps), -1);
  EXPECT_EQ(f, before);
  encode_setpoint(1, Setpoint{}, 0, f, clamps);
  CanFrame g = f;
  g.id = 0x207;
  auto p = decode_setpoint(g);
  EXPECT_EQ(p.reject, Reject::kWrongId);
  EXPECT_NE(p.why.find("0x201..0x206"), std::string::npos) << p.why;
  g = f;
  g.dlc = 6;
  p = decode_setpoint(g);
  EXPECT_EQ(p.reject, Reject::kWrongDlc);
  EXPECT_NE(p.why.find("DLC 6"), std::string::npos) << p.why;
  EXPECT_EQ(decode_feedback(f).reject, Reject::kWrongId);
  EXPECT_EQ(decode_load(f).reject, Reject::kWrongId);
}

}  // namespace
