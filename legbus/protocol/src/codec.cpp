// Codec wrappers around the C code cantools generates from legbus/asv_legbus.dbc (docs/legbus.md, "Codec").
#include "asv/legbus/codec.hpp"

#include <cmath>
#include <cstdio>

#include "asv/legbus/e2e.hpp"
#include "asv_legbus.h"
#include "asv_legbus_signals.hpp"

namespace asv::legbus {

ClampCounts& ClampCounts::operator+=(const ClampCounts& o) {
  d1 += o.d1;
  d2 += o.d2;
  theta += o.theta;
  f_d1 += o.f_d1;
  f_d2 += o.f_d2;
  torque_theta += o.torque_theta;
  return *this;
}

namespace {

// cantools' encoder: clamp (our part: cantools would refuse), then round((value - offset) / scale), half to even.
template <class Raw>
Raw to_raw(double value, const dbc::SignalSpec& s, uint64_t& count, int& clamped) {
  double x = value;
  if (!(x >= s.minimum)) {  // also NaN
    x = s.minimum;
    ++count;
    ++clamped;
  } else if (x > s.maximum) {
    x = s.maximum;
    ++count;
    ++clamped;
  }
  return static_cast<Raw>(std::nearbyint((x - s.offset) / s.scale));
}

FieldRange range_of(const dbc::SignalSpec& s) { return {s.scale, s.offset, s.minimum, s.maximum}; }

// One generated message per leg and kind; these adaptors give the six of a kind one shape.
#define ASV_LEGBUS_JOINT_MSG(Name, UPPER, lower, N)                                                                \
  struct Name##N {                                                                                                 \
    using T = asv_legbus_##lower##_##N##_t;                                                                        \
    static constexpr uint32_t kId = ASV_LEGBUS_##UPPER##_##N##_FRAME_ID;                                           \
    static int pack(uint8_t* d, const T* s) { return asv_legbus_##lower##_##N##_pack(d, s, 8); }                   \
    static int unpack(T* d, const uint8_t* s) { return asv_legbus_##lower##_##N##_unpack(d, s, 8); }               \
    static double d1(const T& m) { return asv_legbus_##lower##_##N##_d1_decode(m.d1); }                            \
    static double d2(const T& m) { return asv_legbus_##lower##_##N##_d2_decode(m.d2); }                            \
    static double theta(const T& m) { return asv_legbus_##lower##_##N##_theta_decode(m.theta); }                   \
    static bool in_range(const T& m) {                                                                             \
      return asv_legbus_##lower##_##N##_d1_is_in_range(m.d1) && asv_legbus_##lower##_##N##_d2_is_in_range(m.d2) && \
             asv_legbus_##lower##_##N##_theta_is_in_range(m.theta);                                                \
    }                                                                                                              \
    static const dbc::SignalSpec& spec_d1() { return dbc::k##Name##_##N##_D1; }                                    \
    static const dbc::SignalSpec& spec_d2() { return dbc::k##Name##_##N##_D2; }                                    \
    static const dbc::SignalSpec& spec_theta() { return dbc::k##Name##_##N##_Theta; }                              \
  };
#define ASV_LEGBUS_LOAD_MSG(N)                                                                                   \
  struct Load##N {                                                                                               \
    using T = asv_legbus_load_##N##_t;                                                                           \
    static constexpr uint32_t kId = ASV_LEGBUS_LOAD_##N##_FRAME_ID;                                              \
    static int pack(uint8_t* d, const T* s) { return asv_legbus_load_##N##_pack(d, s, 8); }                      \
    static int unpack(T* d, const uint8_t* s) { return asv_legbus_load_##N##_unpack(d, s, 8); }                  \
    static double f_d1(const T& m) { return asv_legbus_load_##N##_f_d1_decode(m.f_d1); }                         \
    static double f_d2(const T& m) { return asv_legbus_load_##N##_f_d2_decode(m.f_d2); }                         \
    static double torque(const T& m) { return asv_legbus_load_##N##_torque_theta_decode(m.torque_theta); }       \
    static bool in_range(const T& m) {                                                                           \
      return asv_legbus_load_##N##_f_d1_is_in_range(m.f_d1) && asv_legbus_load_##N##_f_d2_is_in_range(m.f_d2) && \
             asv_legbus_load_##N##_torque_theta_is_in_range(m.torque_theta);                                     \
    }                                                                                                            \
    static const dbc::SignalSpec& spec_f_d1() { return dbc::kLoad_##N##_F_D1; }                                  \
    static const dbc::SignalSpec& spec_f_d2() { return dbc::kLoad_##N##_F_D2; }                                  \
    static const dbc::SignalSpec& spec_torque() { return dbc::kLoad_##N##_Torque_Theta; }                        \
  };
#define ASV_LEGBUS_LEG_MSGS(N)                          \
  ASV_LEGBUS_JOINT_MSG(Setpoint, SETPOINT, setpoint, N) \
  ASV_LEGBUS_JOINT_MSG(Feedback, FEEDBACK, feedback, N) \
  ASV_LEGBUS_LOAD_MSG(N)
ASV_LEGBUS_LEG_MSGS(1)
ASV_LEGBUS_LEG_MSGS(2)
ASV_LEGBUS_LEG_MSGS(3)
ASV_LEGBUS_LEG_MSGS(4)
ASV_LEGBUS_LEG_MSGS(5)
ASV_LEGBUS_LEG_MSGS(6)

// Calls f.template operator()<Msg>() with the leg's message type (C++17: a generic lambda taking a tag).
template <class M>
struct Tag {
  using type = M;
};
#define ASV_LEGBUS_DISPATCH(Name, leg, f) \
  switch (leg) {                          \
    case 1:                               \
      return f(Tag<Name##1>{});           \
    case 2:                               \
      return f(Tag<Name##2>{});           \
    case 3:                               \
      return f(Tag<Name##3>{});           \
    case 4:                               \
      return f(Tag<Name##4>{});           \
    case 5:                               \
      return f(Tag<Name##5>{});           \
    case 6:                               \
      return f(Tag<Name##6>{});           \
    default:                              \
      break;                              \
  }

template <class M, class Bits>
int encode_joints(const double d1, const double d2, const double theta, Bits&& set_bits, bool given_clamped,
                  uint8_t counter, CanFrame& out, ClampCounts& clamps) {
  typename M::T m{};
  int clamped = 0;
  m.d1 = to_raw<decltype(m.d1)>(d1, M::spec_d1(), clamps.d1, clamped);
  m.d2 = to_raw<decltype(m.d2)>(d2, M::spec_d2(), clamps.d2, clamped);
  m.theta = to_raw<decltype(m.theta)>(theta, M::spec_theta(), clamps.theta, clamped);
  set_bits(m);
  m.clamped = (given_clamped || clamped > 0) ? 1 : 0;
  m.counter = static_cast<uint8_t>(counter % e2e::kCounterModulo);
  m.crc = 0;
  CanFrame f;
  f.id = M::kId;
  f.dlc = 8;
  M::pack(f.data.data(), &m);
  e2e::protect(f, m.counter);
  out = f;
  return clamped;
}

template <class T>
bool check_pdo(const CanFrame& f, FrameKind want, const char* name, Parsed<T>& p, int& leg) {
  const FrameInfo info = classify(f);
  char buf[160];
  if (info.kind != want) {
    std::snprintf(buf, sizeof buf, "not a %s frame (expected an 11-bit identifier 0x%03X..0x%03X)", name,
                  static_cast<unsigned>(want == FrameKind::kFeedback   ? feedback_id(1)
                                        : want == FrameKind::kSetpoint ? setpoint_id(1)
                                                                       : load_id(1)),
                  static_cast<unsigned>(want == FrameKind::kFeedback   ? feedback_id(kLegs)
                                        : want == FrameKind::kSetpoint ? setpoint_id(kLegs)
                                                                       : load_id(kLegs)));
    p.reject = Reject::kWrongId;
    p.why = describe(f) + ": " + buf;
    return false;
  }
  if (f.remote || f.dlc != 8) {
    std::snprintf(buf, sizeof buf, "%s: DLC %u%s, expected a data frame with DLC 8", name, static_cast<unsigned>(f.dlc),
                  f.remote ? " (remote frame)" : "");
    p.reject = Reject::kWrongDlc;
    p.why = describe(f) + ": " + buf;
    return false;
  }
  leg = info.leg;
  return true;
}

}  // namespace

int encode_setpoint(int leg, const Setpoint& sp, uint8_t counter, CanFrame& out, ClampCounts& clamps) {
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    auto bits = [&](typename M::T& m) {
      m.hold = sp.hold ? 1 : 0;
      m.support = sp.support ? 1 : 0;
    };
    return encode_joints<M>(sp.d1, sp.d2, sp.theta, bits, sp.clamped, counter, out, clamps);
  };
  ASV_LEGBUS_DISPATCH(Setpoint, leg, f)
  return -1;
}

int encode_feedback(int leg, const Feedback& fb, uint8_t counter, CanFrame& out, ClampCounts& clamps) {
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    auto bits = [&](typename M::T& m) {
      m.holding = fb.holding ? 1 : 0;
      m.watchdog = fb.watchdog ? 1 : 0;
      m.fault = fb.fault ? 1 : 0;
    };
    return encode_joints<M>(fb.d1, fb.d2, fb.theta, bits, fb.clamped, counter, out, clamps);
  };
  ASV_LEGBUS_DISPATCH(Feedback, leg, f)
  return -1;
}

int encode_load(int leg, const Load& load, CanFrame& out, ClampCounts& clamps) {
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    typename M::T m{};
    int clamped = 0;
    m.f_d1 = to_raw<decltype(m.f_d1)>(load.f_d1, M::spec_f_d1(), clamps.f_d1, clamped);
    m.f_d2 = to_raw<decltype(m.f_d2)>(load.f_d2, M::spec_f_d2(), clamps.f_d2, clamped);
    m.torque_theta =
        to_raw<decltype(m.torque_theta)>(load.torque_theta, M::spec_torque(), clamps.torque_theta, clamped);
    m.counter = static_cast<uint8_t>(load.counter % e2e::kCounterModulo);
    CanFrame fr;
    fr.id = M::kId;
    fr.dlc = 8;
    M::pack(fr.data.data(), &m);
    out = fr;
    return clamped;
  };
  ASV_LEGBUS_DISPATCH(Load, leg, f)
  return -1;
}

Parsed<DecodedSetpoint> decode_setpoint(const CanFrame& fr) {
  Parsed<DecodedSetpoint> p;
  int leg = 0;
  if (!check_pdo(fr, FrameKind::kSetpoint, "setpoint", p, leg)) return p;
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    typename M::T m{};
    M::unpack(&m, fr.data.data());
    p.value.leg = leg;
    p.value.counter = m.counter;
    p.value.crc = m.crc;
    p.value.in_range = M::in_range(m);
    p.value.value = Setpoint{M::d1(m), M::d2(m), M::theta(m), m.hold != 0, m.support != 0, m.clamped != 0};
    return p;
  };
  ASV_LEGBUS_DISPATCH(Setpoint, leg, f)
  return p;
}

Parsed<DecodedFeedback> decode_feedback(const CanFrame& fr) {
  Parsed<DecodedFeedback> p;
  int leg = 0;
  if (!check_pdo(fr, FrameKind::kFeedback, "feedback", p, leg)) return p;
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    typename M::T m{};
    M::unpack(&m, fr.data.data());
    p.value.leg = leg;
    p.value.counter = m.counter;
    p.value.crc = m.crc;
    p.value.in_range = M::in_range(m);
    p.value.value =
        Feedback{M::d1(m), M::d2(m), M::theta(m), m.holding != 0, m.watchdog != 0, m.fault != 0, m.clamped != 0};
    return p;
  };
  ASV_LEGBUS_DISPATCH(Feedback, leg, f)
  return p;
}

Parsed<DecodedLoad> decode_load(const CanFrame& fr) {
  Parsed<DecodedLoad> p;
  int leg = 0;
  if (!check_pdo(fr, FrameKind::kLoad, "load", p, leg)) return p;
  auto f = [&](auto tag) {
    using M = typename decltype(tag)::type;
    typename M::T m{};
    M::unpack(&m, fr.data.data());
    p.value.leg = leg;
    p.value.in_range = M::in_range(m);
    p.value.value = Load{M::f_d1(m), M::f_d2(m), M::torque(m), m.counter};
    return p;
  };
  ASV_LEGBUS_DISPATCH(Load, leg, f)
  return p;
}

FieldRange field_range(FrameKind kind, int leg, Field field) {
  auto joints = [&](auto tag) {
    using M = typename decltype(tag)::type;
    switch (field) {
      case Field::kD1:
        return range_of(M::spec_d1());
      case Field::kD2:
        return range_of(M::spec_d2());
      case Field::kTheta:
        return range_of(M::spec_theta());
      default:
        return FieldRange{0, 0, 0, 0};
    }
  };
  auto loads = [&](auto tag) {
    using M = typename decltype(tag)::type;
    switch (field) {
      case Field::kForceD1:
        return range_of(M::spec_f_d1());
      case Field::kForceD2:
        return range_of(M::spec_f_d2());
      case Field::kTorqueTheta:
        return range_of(M::spec_torque());
      default:
        return FieldRange{0, 0, 0, 0};
    }
  };
  if (kind == FrameKind::kSetpoint) {
    ASV_LEGBUS_DISPATCH(Setpoint, leg, joints)
  } else if (kind == FrameKind::kFeedback) {
    ASV_LEGBUS_DISPATCH(Feedback, leg, joints)
  } else if (kind == FrameKind::kLoad) {
    ASV_LEGBUS_DISPATCH(Load, leg, loads)
  }
  return FieldRange{0, 0, 0, 0};
}

}  // namespace asv::legbus
