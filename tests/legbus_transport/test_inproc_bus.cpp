// The inproc bus's timing (legbus/transport/include/asv/legbus/inproc_bus.hpp) against numbers
// computed by hand and against the response-time analysis of Davis, Burns, Bril and Lukkien (2007).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "asv/legbus/inproc_bus.hpp"
#include "asv/transport.hpp"

using namespace asv::legbus;

namespace {
CanFrame frame(uint32_t id, uint8_t dlc, bool extended = false) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  f.extended = extended;
  for (int i = 0; i < dlc; ++i) f.data[i] = static_cast<uint8_t>(id + i);
  return f;
}
constexpr double kUs = 1e-6;
}  // namespace

// Five nodes release one frame each at t = 0 on an idle 1 Mbit/s bus (a critical instant for all).
// Worst-case lengths: 8 data bytes 135 bits, 1 byte 65 bits, 0 bytes 55 bits (1 bit = 1 us). The
// bus serialises them by identifier: 0x080 ends at 55 us, 0x181 at 190, 0x182 at 325, 0x201 at
// 460, 0x701 at 525; each frame's latency is its end.
TEST(InprocBus, CriticalInstantByHand) {
  InprocBus::Options o;
  o.keep_records = true;
  InprocBus bus(o);
  auto sync = bus.attach("sync"), fb1 = bus.attach("fb1"), fb2 = bus.attach("fb2"), sp = bus.attach("sp"),
       hb = bus.attach("hb"), listener = bus.attach("listener");
  // released in the reverse of the priority order: the order of send() must not matter
  ASSERT_TRUE(hb->send(frame(0x701, 1)));
  ASSERT_TRUE(sp->send(frame(0x201, 8)));
  ASSERT_TRUE(fb2->send(frame(0x182, 8)));
  ASSERT_TRUE(fb1->send(frame(0x181, 8)));
  ASSERT_TRUE(sync->send(frame(0x080, 0)));
  EXPECT_DOUBLE_EQ(bus.next_delivery(), 55 * kUs);
  bus.run_until_idle();
  const uint32_t ids[] = {0x080, 0x181, 0x182, 0x201, 0x701};
  const double ends[] = {55, 190, 325, 460, 525};
  ASSERT_EQ(bus.records().size(), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(bus.records()[i].id, ids[i]);
    EXPECT_NEAR(bus.records()[i].release, 0, 1e-12);
    EXPECT_NEAR(bus.records()[i].end, ends[i] * kUs, 1e-12) << std::hex << ids[i];
    EXPECT_NEAR(bus.records()[i].latency(), ends[i] * kUs, 1e-12);
  }
  EXPECT_NEAR(bus.now(), 525 * kUs, 1e-12);
  EXPECT_NEAR(bus.busy_time(), 525 * kUs, 1e-12);
  // the listener hears all five, in order, at their ends; a sender never hears itself
  std::vector<Delivery> got;
  ASSERT_EQ(listener->receive(got), 5u);
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(got[i].frame, frame(ids[i], got[i].frame.dlc));
    EXPECT_NEAR(got[i].time, ends[i] * kUs, 1e-12);
    EXPECT_NEAR(got[i].sent_time, 0, 1e-12);
  }
  got.clear();
  EXPECT_EQ(sync->receive(got), 4u);
  for (const Delivery& d : got) EXPECT_NE(d.frame.id, 0x080u);
  EXPECT_EQ(sync->counters().sent, 1u);
  EXPECT_EQ(listener->counters().received, 5u);
}

// Non-preemptive: a low-priority frame that started keeps the bus; a higher one released 10 us
// later waits for its end (135 us), then takes 135 us itself. At 500 kbit/s every time doubles.
TEST(InprocBus, NonPreemptiveAndBitrate) {
  for (double bitrate : {1e6, 5e5}) {
    InprocBus::Options o;
    o.bitrate = bitrate;
    o.keep_records = true;
    InprocBus bus(o);
    auto a = bus.attach("a"), b = bus.attach("b"), c = bus.attach("c");
    ASSERT_TRUE(a->send(frame(0x600, 8)));
    bus.advance_to(10e-6 * (1e6 / bitrate));
    ASSERT_TRUE(b->send(frame(0x100, 8)));
    ASSERT_TRUE(c->send(frame(0x101, 8)));
    bus.run_until_idle();
    const double bit = 1 / bitrate;
    ASSERT_EQ(bus.records().size(), 3u);
    EXPECT_EQ(bus.records()[0].id, 0x600u);
    EXPECT_NEAR(bus.records()[0].end, 135 * bit, 1e-12);
    EXPECT_EQ(bus.records()[1].id, 0x100u);
    EXPECT_NEAR(bus.records()[1].start, 135 * bit, 1e-12);
    EXPECT_NEAR(bus.records()[1].latency(), 270 * bit - 10 * bit, 1e-12);
    EXPECT_EQ(bus.records()[2].id, 0x101u);
    EXPECT_NEAR(bus.records()[2].end, 405 * bit, 1e-12);
  }
}

// A standard frame beats an extended one with the same base identifier; a data frame beats a
// remote one with its identifier; an extended frame's 29-bit length is 160 bits at 8 bytes.
TEST(InprocBus, ArbitrationOfExtendedAndRemoteFrames) {
  InprocBus::Options o;
  o.keep_records = true;
  InprocBus bus(o);
  auto a = bus.attach("a"), b = bus.attach("b"), c = bus.attach("c"), d = bus.attach("d");
  CanFrame remote = frame(0x123, 0);
  remote.remote = true;
  remote.dlc = 8;  // requested length: carries no data bytes on the bus
  ASSERT_TRUE(a->send(frame(0x123u << 18 | 5, 8, true)));
  ASSERT_TRUE(b->send(remote));
  ASSERT_TRUE(c->send(frame(0x123, 8)));
  ASSERT_TRUE(d->send(frame(0x122u << 18 | 0x3FFFF, 8, true)));
  bus.run_until_idle();
  ASSERT_EQ(bus.records().size(), 4u);
  EXPECT_EQ(bus.records()[0].id, 0x122u << 18 | 0x3FFFF);  // lower base identifier
  EXPECT_EQ(bus.records()[1].id, 0x123u);
  EXPECT_FALSE(bus.records()[1].extended);
  EXPECT_EQ(bus.records()[2].id, 0x123u);  // the remote frame
  EXPECT_EQ(bus.records()[3].id, 0x123u << 18 | 5);
  EXPECT_EQ(worst_case_frame_bits(8, true), 160);
  EXPECT_NEAR(bus.records()[0].end, 160e-6, 1e-12);
  EXPECT_NEAR(bus.records()[1].end, 295e-6, 1e-12);
  EXPECT_NEAR(bus.records()[2].end, 350e-6, 1e-12);  // 55 bits
  EXPECT_NEAR(bus.records()[3].end, 510e-6, 1e-12);
}

// Periodic frames with arbitrary offsets: every measured latency stays within the worst-case
// response time R_m = w_m + C_m, w_m = B_m + sum_{k in hp(m)} ceil((w_m + tau_bit) / T_k) C_k
// (Davis et al. 2007, eqs. 2-4, no jitter), and the critical instant -- the longest lower-priority
// frame has just started (its start-of-frame bit is over) when m and every higher-priority frame
// are released, and those again each period -- reaches R_m within one bit time.
TEST(InprocBus, LatencyWithinResponseTimeAndReachesItAtTheCriticalInstant) {
  struct F {
    uint32_t id;
    uint8_t dlc;
    double period;
  };
  // a shared leg bus at 1 kHz-like rates, lightly loaded: SYNC, six feedback, six setpoints, a heartbeat
  std::vector<F> set = {{0x080, 0, 1e-3}};
  for (uint32_t leg = 1; leg <= 6; ++leg) set.push_back({0x180 + leg, 8, 2e-3});
  for (uint32_t leg = 1; leg <= 6; ++leg) set.push_back({0x200 + leg, 8, 2e-3});
  set.push_back({0x701, 1, 10e-3});
  const double bit = 1e-6;
  auto C = [&](const F& f) { return worst_case_frame_bits(f.dlc) * bit; };
  // w = B + sum_{k < m} ceil((w + tau_bit) / T_k) C_k, iterated from w = B
  auto rta = [&](std::size_t m, double B) {
    double w = B, prev = -1;
    while (std::fabs(w - prev) > 1e-12) {
      prev = w;
      w = B;
      for (std::size_t k = 0; k < m; ++k) w += std::ceil((prev + bit) / set[k].period - 1e-12) * C(set[k]);
    }
    return w + C(set[m]);
  };
  std::vector<double> R(set.size()), B(set.size());
  for (std::size_t m = 0; m < set.size(); ++m) {
    for (std::size_t k = m + 1; k < set.size(); ++k) B[m] = std::max(B[m], C(set[k]));
    R[m] = rta(m, B[m]);
  }
  // 1. random offsets, 200 ms: measured <= R
  InprocBus bus;
  std::vector<std::unique_ptr<InprocEndpoint>> nodes;
  for (const F& f : set) nodes.push_back(bus.attach("n" + std::to_string(f.id)));
  std::mt19937 rng(7);
  std::vector<double> next(set.size());
  for (std::size_t i = 0; i < set.size(); ++i)
    next[i] = std::uniform_int_distribution<int>(0, static_cast<int>(set[i].period / bit) - 1)(rng) * bit;
  const double horizon = 0.2;
  while (true) {
    std::size_t i = std::min_element(next.begin(), next.end()) - next.begin();
    if (next[i] > horizon) break;
    bus.advance_to(next[i]);
    ASSERT_TRUE(nodes[i]->send(frame(set[i].id, set[i].dlc)));
    next[i] += set[i].period;
  }
  bus.run_until_idle();
  for (std::size_t m = 0; m < set.size(); ++m) {
    const auto& s = bus.stats().at({false, set[m].id});
    EXPECT_GE(s.frames, static_cast<uint64_t>(horizon / set[m].period) - 1);
    EXPECT_LE(s.max_latency, R[m] + 1e-12) << std::hex << set[m].id;
  }
  // 2. the critical instant of each frame m
  std::size_t exact = 0;
  for (std::size_t m = 0; m < set.size(); ++m) {
    InprocBus::Options o;
    o.keep_records = true;
    InprocBus b(o);
    std::vector<std::unique_ptr<InprocEndpoint>> n;
    for (const F& f : set) n.push_back(b.attach("n" + std::to_string(f.id)));
    auto low = b.attach("low");
    std::size_t blocker = m;
    for (std::size_t k = m + 1; k < set.size(); ++k)
      if (blocker == m || C(set[k]) > C(set[blocker])) blocker = k;
    if (blocker != m) {
      ASSERT_TRUE(low->send(frame(set[blocker].id, set[blocker].dlc)));
    }
    // just after the blocker's start-of-frame bit (a frame released during it would still join)
    const double t0 = blocker != m ? bit + 1e-9 : 0;
    b.advance_to(t0);
    std::vector<double> due(m + 1, t0);
    // m and every higher-priority frame at t0, the higher ones again each period while m waits
    for (std::size_t k = 0; k <= m; ++k) ASSERT_TRUE(n[k]->send(frame(set[k].id, set[k].dlc)));
    for (std::size_t k = 0; k < m; ++k) due[k] += set[k].period;
    double measured = -1;
    while (measured < 0) {
      double t = b.next_delivery();
      std::size_t k_next = m;
      for (std::size_t k = 0; k < m; ++k)
        if (due[k] <= t) t = due[k], k_next = k;
      if (k_next < m) {
        b.advance_to(t);
        ASSERT_TRUE(n[k_next]->send(frame(set[k_next].id, set[k_next].dlc)));
        due[k_next] += set[k_next].period;
      } else {
        ASSERT_TRUE(b.step());
      }
      for (const auto& r : b.records())
        if (r.id == set[m].id) measured = r.latency();
    }
    EXPECT_LE(measured, R[m] + 1e-12) << std::hex << set[m].id;
    // the analysis with the blocking this release pattern has (B_m less one bit and 1 ns) gives it
    // exactly; it is R_m less one bit, except where that bit moves w_m across a higher-priority
    // period (one instance fewer: the analysis's one bit of pessimism)
    const double R_exact = rta(m, B[m] > 0 ? B[m] - bit - 1e-9 : 0);
    EXPECT_NEAR(measured, R_exact, 1e-11) << std::hex << set[m].id;
    if (measured >= R[m] - bit - 2e-9) ++exact;
  }
  EXPECT_GE(exact, set.size() - 2);
}

// Deliveries ride on the engine's FIFO: they are posted after what was published before, a
// handler's reply is released at the delivery's time, and advance_to() runs the dispatcher.
TEST(InprocBus, DeliversThroughTheEnginesDispatcher) {
  asv::InprocTransport engine;
  InprocBus::Options o;
  o.keep_records = true;
  InprocBus bus(o, &engine);
  auto master = bus.attach("master"), node = bus.attach("node");
  std::vector<std::string> order;
  engine.subscribe("LCM_A",
                   [&](const lcm::ReceiveBuffer*, const std::string& ch, asv::DecodeCache*) { order.push_back(ch); });
  node->set_on_arrival([&] {
    std::vector<Delivery> got;
    node->receive(got);
    for (const Delivery& d : got) {
      order.push_back("can " + std::to_string(d.frame.id));
      if (d.frame.id == 0x080) {
        ASSERT_TRUE(node->send(frame(0x181, 8)));  // feedback on SYNC
      }
    }
  });
  ASSERT_TRUE(master->send(frame(0x080, 0)));
  const uint8_t byte = 1;
  engine.publish("LCM_A", &byte, 1);  // already in the FIFO when the SYNC is delivered
  bus.advance_to(1e-3);
  ASSERT_EQ(order.size(), 2u);
  EXPECT_EQ(order[0], "LCM_A");
  EXPECT_EQ(order[1], "can 128");
  ASSERT_EQ(bus.records().size(), 2u);
  EXPECT_NEAR(bus.records()[1].release, 55e-6, 1e-12);  // released when the SYNC arrived
  EXPECT_NEAR(bus.records()[1].end, 190e-6, 1e-12);
  std::vector<Delivery> at_master;
  ASSERT_EQ(master->receive(at_master), 1u);  // no on_arrival: the inbox
  EXPECT_NEAR(at_master[0].time, 190e-6, 1e-12);
  EXPECT_NEAR(bus.now(), 1e-3, 1e-12);
}

// A delivery still in the engine's FIFO when the bus (or its receiver) is gone is dropped.
TEST(InprocBus, DeliveriesOutliveNeitherTheBusNorTheEndpoint) {
  asv::InprocTransport engine;
  int arrived = 0;
  {
    InprocBus bus({}, &engine);
    auto a = bus.attach("a"), b = bus.attach("b");
    b->set_on_arrival([&] { ++arrived; });
    ASSERT_TRUE(a->send(frame(0x100, 1)));
    ASSERT_TRUE(bus.step());  // posted, not dispatched
  }
  EXPECT_GE(engine.dispatch_all(), 1);
  EXPECT_EQ(arrived, 0);
}

TEST(InprocBus, RefusesInvalidFramesAndAFullQueue) {
  InprocBus::Options o;
  o.queue_capacity = 3;
  InprocBus bus(o);
  auto a = bus.attach("a");
  CanFrame bad = frame(0x800, 1);  // beyond 11 bits
  EXPECT_FALSE(a->send(bad));
  bad = frame(0x100, 1);
  bad.dlc = 9;
  EXPECT_FALSE(a->send(bad));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(a->send(frame(0x100 + i, 8)));
  EXPECT_FALSE(a->send(frame(0x100, 8)));
  EXPECT_EQ(a->counters().refused[static_cast<int>(Refuse::Invalid)], 2u);
  EXPECT_EQ(a->counters().refused[static_cast<int>(Refuse::QueueFull)], 1u);
  EXPECT_EQ(a->counters().sent, 3u);
  // the endpoint outlives nothing it should not: a detached receiver is skipped
  { auto gone = bus.attach("gone"); }
  bus.run_until_idle();
  EXPECT_EQ(bus.delivered(), 3u);
}
