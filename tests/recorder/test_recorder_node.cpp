// RecorderNode over memq:// with hand-made BODY_STATE / LEG_STATE_n: which leg state each trace row
// takes (the tick assembly of asv/tick_assembler.hpp as the recorder uses it).
#include "asv/recorder_node.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <lcm/lcm-cpp.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "asv/held_state_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/rebuild_request_t.hpp"

namespace {

using namespace asv;

// foot_earth x of leg n's state of tick k: 100 k + n, so a row tells which state it took
leg_state_t leg(int n, int64_t k) {
  leg_state_t l{};
  l.tick = k;
  l.t = 0.01 * static_cast<double>(k);  // t = k dt, as every leg sends it (docs/security.md)
  l.leg = static_cast<int8_t>(n);
  l.foot_earth[0] = 100.0 * static_cast<double>(k) + n;
  return l;
}
body_state_t body(int64_t k, int faulty_legs = 0) {
  body_state_t b{};
  b.tick = k;
  b.t = 0.01 * static_cast<double>(k);
  b.dt = 0.01;
  b.gait = 1;
  b.faulty_legs = static_cast<int8_t>(faulty_legs);
  return b;
}

struct Rec {
  std::string path =
      (std::filesystem::temp_directory_path() / ("asv_recorder_node_test_" + std::to_string(::getpid()) + ".csv"))
          .string();
  lcm::LCM lcm{"memq://"};
  std::unique_ptr<RecorderNode> node;
  explicit Rec(bool lockstep = true, bool leg_bus = false) {
    RecorderOptions o;
    o.trace_path = path;
    o.acknowledge = false;
    o.lockstep = lockstep;
    o.leg_bus = leg_bus;
    node = std::make_unique<RecorderNode>(lcm, o);
  }
  ~Rec() { std::remove(path.c_str()); }
  void send(const body_state_t& b) { deliver("BODY_STATE", b); }
  void send(const leg_state_t& l) { deliver(leg_state_channel(l.leg), l); }
  void send_legs(int64_t k, std::vector<int> legs = {1, 2, 3, 4, 5, 6}) {
    for (int n : legs) send(leg(n, k));
  }
  template <class M>
  void deliver(const std::string& ch, const M& m) {
    ASSERT_TRUE(publish(lcm, ch, m));
    while (lcm.handleTimeout(0) > 0) {
    }
  }
  // per row: the tick and leg n's foot_earth x for n = 1..6
  std::vector<std::vector<double>> rows() {
    node->close();
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);  // header
    std::vector<std::vector<double>> out;
    while (std::getline(f, line)) {
      std::vector<std::string> c;
      std::stringstream s(line);
      std::string x;
      while (std::getline(s, x, ',')) c.push_back(x);
      std::vector<double> r{std::stod(c[77])};  // tick: after t, gait, 15 body columns and 6 x 10 leg columns
      for (int n = 0; n < 6; ++n) r.push_back(std::stod(c[17 + 10 * n + 1]));
      out.push_back(r);
    }
    return out;
  }
};

TEST(RecorderNode, ARowPerCompleteTickInLockstep) {
  Rec r;
  r.send(body(1));
  r.send_legs(1, {1, 2, 3, 4, 5});
  EXPECT_EQ(r.node->rows(), 0);
  r.send_legs(1, {6});
  r.send_legs(2);
  r.send(body(2));
  EXPECT_EQ(r.node->rows(), 2);
  EXPECT_EQ(r.node->rows_with_late_legs(), 0);
  const auto rows = r.rows();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1], (std::vector<double>{2, 201, 202, 203, 204, 205, 206}));
}

TEST(RecorderNode, ATickWithoutAFaultyLegTakesThatLegsNewestState) {
  Rec r;
  r.send_legs(1);
  r.send(body(1));
  r.send_legs(2, {1, 2, 4, 5, 6});
  r.send(body(2, 1 << 2));  // leg 3 faulty: the row goes out at BODY_STATE 2
  r.send(leg(3, 2));        // leg 3's state of tick 2, late: the newest of leg 3 from now on
  r.send_legs(3, {1, 2, 4, 5, 6});
  r.send(body(3, 1 << 2));
  const auto rows = r.rows();
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[1], (std::vector<double>{2, 201, 202, 103, 204, 205, 206}));
  EXPECT_EQ(rows[2], (std::vector<double>{3, 301, 302, 203, 304, 305, 306}));
}

TEST(RecorderNode, NoRowBeforeEveryLegHasReportedOnce) {
  Rec r(false);  // realtime: a row per BODY_STATE
  r.send_legs(1, {1, 2, 3, 4, 5});
  r.send(body(1));
  EXPECT_EQ(r.node->rows(), 0);
  r.send_legs(2);
  r.send(body(2));
  r.send_legs(3, {1, 2, 3, 4, 6});
  r.send(body(3));
  EXPECT_EQ(r.node->rows(), 2);
  EXPECT_EQ(r.node->rows_with_late_legs(), 1);
  const auto rows = r.rows();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1], (std::vector<double>{3, 301, 302, 303, 304, 205, 306}));
}

TEST(RecorderNode, AStateFarAheadIsNobodysNewest) {
  Rec r;
  r.send_legs(1);
  r.send(body(1));
  r.send(leg(3, 1'000'000));  // hostile: a million ticks ahead
  r.send(leg(3, 0));          // and before the first tick
  r.send_legs(2, {1, 2, 4, 5, 6});
  r.send(body(2, 1 << 2));
  const auto rows = r.rows();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1][3], 103);  // leg 3's last real state
}

// The trace's bus group (docs/trace_format.md): 18 columns per leg after the 81 base columns, from LEG_ACTUATORS_n
// of the row's tick; a leg whose actuators of that tick are missing repeats its newest.
leg_actuators_t actuators(int n, int64_t k) {
  leg_actuators_t a{};
  a.tick = k;
  a.leg = static_cast<int8_t>(n);
  a.measured[0] = static_cast<double>(k) + 0.125 * n;  // exact in binary
  a.e2e_accepted = k;
  a.feedback_valid = true;
  return a;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> c;
  std::stringstream s(line);
  std::string x;
  while (std::getline(s, x, ',')) c.push_back(x);
  return c;
}

TEST(RecorderNode, TheBusGroupTakesEachLegsActuatorsOfTheRowsTick) {
  Rec r(true, true);
  for (int64_t k = 1; k <= 2; ++k) {
    for (int n = 1; n <= 6; ++n)
      if (!(k == 2 && n == 4))
        r.deliver("LEG_ACTUATORS_" + std::to_string(n), actuators(n, k));  // leg 4's of tick 2 is lost
    r.send_legs(k);
    r.send(body(k));
  }
  ASSERT_EQ(r.node->rows(), 2);
  r.node->close();
  std::ifstream f(r.path);
  std::string line;
  std::getline(f, line);
  const auto header = split(line);
  ASSERT_EQ(header.size(), 81u + 6u * 18u);
  EXPECT_EQ(header[81], "leg1_bus_d1");
  EXPECT_EQ(header[81 + 3 * 18 + 10], "leg4_bus_e2e_accepted");
  EXPECT_EQ(header.back(), "leg6_bus_missing");
  std::vector<std::vector<std::string>> rows;
  while (std::getline(f, line)) rows.push_back(split(line));
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& row : rows) ASSERT_EQ(row.size(), header.size());
  EXPECT_EQ(rows[1][81], "2.125");         // leg 1, tick 2
  EXPECT_EQ(rows[1][81 + 6], "1");         // valid
  EXPECT_EQ(rows[1][81 + 10], "2");        // accepted
  EXPECT_EQ(rows[1][81 + 3 * 18], "1.5");  // leg 4: its newest, tick 1's
  EXPECT_EQ(rows[1][81 + 3 * 18 + 10], "1");
}

TEST(RecorderNode, WithoutTheBusTheTraceIsTheBaseGroup) {
  Rec r;
  r.send_legs(1);
  r.send(body(1));
  r.node->close();
  std::ifstream f(r.path);
  std::string line;
  std::getline(f, line);
  EXPECT_EQ(split(line).size(), 81u);
  EXPECT_EQ(line, trace_header().substr(0, trace_header().size() - 1));
}

// The state held for a restarted supervisor (held_state.cpp) is only what continues the run: a forged
// command far ahead, one with NaN, a replay and a BODY_STATE far ahead are not held.
TEST(RecorderNode, HoldsForARestartOnlyWhatContinuesTheRun) {
  Rec r;
  auto command = [](int64_t k) {
    leg_command_t c{};
    c.tick = k;
    c.dt = 0.01;
    c.t = 0.01 * static_cast<double>(k);
    c.utime = 1000 + k;
    return c;
  };
  r.deliver("LEG_COMMAND", command(1));
  r.send_legs(1);
  r.send(body(1));
  r.deliver("LEG_COMMAND", command(2));
  r.deliver("LEG_COMMAND", command(2 + 200000));  // far ahead
  leg_command_t nan = command(3);
  nan.h[0][3] = std::nan("");
  r.deliver("LEG_COMMAND", nan);
  r.deliver("LEG_COMMAND", command(1));  // a replay
  r.send(body(300000));                  // far ahead
  std::optional<held_state_t> got;
  std::function<void(const lcm::ReceiveBuffer*, const std::string&, const held_state_t*)> on_held =
      [&](const lcm::ReceiveBuffer*, const std::string&, const held_state_t* h) { got = *h; };
  r.lcm.subscribe<held_state_t>("REBUILD_HELD", on_held);
  rebuild_request_t q{};
  set_text(q.process, "supervisor");
  q.seq = 1;
  r.deliver("REBUILD_REQUEST", q);
  ASSERT_TRUE(got.has_value());
  ASSERT_TRUE(got->have_body_state && got->have_leg_command);
  EXPECT_EQ(got->body_state.tick, 1);
  EXPECT_EQ(got->leg_command.tick, 2);
  EXPECT_GE(r.node->counters().rejected, 3);  // the three commands (the assembler refuses the head)
}

}  // namespace
