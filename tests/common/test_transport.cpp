// The transports (asv/transport.hpp): the in-process dispatcher delivers in memq://'s order (one
// FIFO; a message goes to the subscriptions of its channel when it is taken, in the order they
// were made), drops what nobody subscribes to, decodes a message once per type for all its
// subscriptions, and counts malformed messages per subscription like the LCM transport.
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>
#include <memory>
#include <string>
#include <vector>

#include "asv/event_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/tick_ack_t.hpp"
#include "asv/transport.hpp"

namespace asv {
namespace {

tick_ack_t ack(int64_t tick, const std::string& node) {
  tick_ack_t a{};
  a.utime = 1;
  a.tick = tick;
  set_text(a.node, node);
  return a;
}

// A script of subscriptions that publish in their handlers (a small tick: a command fans out to
// three "legs", each answers, the "supervisor" counts the answers and starts the next tick),
// run on a transport; returns what every subscription saw, in the order it saw it.
std::vector<std::string> run_script(Transport& t, int ticks) {
  std::vector<std::string> seen;
  MessageCounters c1, c2, c3, c4;
  Subscriptions sup(t, c1), legs(t, c2), logger(t, c3), late(t, c4);
  int answers = 0;
  int64_t tick = 1;
  logger.on_raw(".*", [&](const lcm::ReceiveBuffer* rb, const std::string& ch) {
    seen.push_back("log " + ch + " " + std::to_string(rb->data_size));
  });
  for (int leg = 1; leg <= 3; ++leg)
    legs.on<tick_ack_t>("CMD", [&, leg](const tick_ack_t& m, const std::string&) {
      seen.push_back("leg" + std::to_string(leg) + " cmd " + std::to_string(m.tick));
      publish(t, "STATE_" + std::to_string(leg), ack(m.tick, "leg" + std::to_string(leg)));
    });
  sup.on<tick_ack_t>("STATE_[1-3]", [&](const tick_ack_t& m, const std::string& ch) {
    seen.push_back("sup " + ch + " " + get_text(m.node) + " " + std::to_string(m.tick));
    if (++answers == 3 && tick < ticks) {
      answers = 0;
      publish(t, "CMD", ack(++tick, "sup"));
      publish(t, "NOBODY", ack(tick, "sup"));  // only the logger hears it
    }
  });
  publish(t, "CMD", ack(1, "sup"));
  // a subscription made after the publication but before the delivery receives it
  late.on<tick_ack_t>(
      "CMD", [&](const tick_ack_t& m, const std::string&) { seen.push_back("late cmd " + std::to_string(m.tick)); });
  EXPECT_GT(t.dispatch_all(), 0);
  EXPECT_EQ(t.dispatch_one(), 0);
  EXPECT_EQ(c1.malformed + c2.malformed + c3.malformed + c4.malformed, 0);
  return seen;
}

TEST(InprocTransport, DeliversInTheOrderOfMemq) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  LcmTransport memq(lcm);
  InprocTransport inproc;
  const auto a = run_script(memq, 5);
  const auto b = run_script(inproc, 5);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "delivery " << i;
  // 5 ticks: CMD to the logger, 3 legs and the late one; 3 states to the logger and the
  // supervisor; 4 NOBODY to the logger
  EXPECT_EQ(b.size(), 5u * (1 + 4 + 3 * 2) + 4u);
  EXPECT_EQ(b.front(), "log CMD " + std::to_string(ack(1, "sup").getEncodedSize()));
  EXPECT_EQ(b[1], "leg1 cmd 1");
  EXPECT_EQ(b[4], "late cmd 1");
}

TEST(InprocTransport, DropsWhatNobodySubscribesToButCountsIt) {
  InprocTransport t;
  MessageCounters c;
  Subscriptions s(t, c);
  int got = 0;
  publish(t, "A", ack(1, "x"));  // nobody yet: dropped at once, as memq:// does
  s.on<tick_ack_t>("A", [&](const tick_ack_t&, const std::string&) { ++got; });
  EXPECT_TRUE(t.idle());
  publish(t, "A", ack(2, "x"));
  EXPECT_FALSE(t.idle());
  EXPECT_EQ(t.dispatch_all(), 1);
  EXPECT_EQ(got, 1);
  EXPECT_EQ(c.received, 1);
  const auto st = t.stats();
  ASSERT_EQ(st.count("A"), 1u);
  EXPECT_EQ(st.at("A").messages, 2);
  EXPECT_EQ(st.at("A").bytes, 2 * ack(1, "x").getEncodedSize());
}

TEST(InprocTransport, DecodesOncePerMessageAndSharesTheValue) {
  InprocTransport t;
  MessageCounters c;
  Subscriptions s(t, c);
  std::vector<const tick_ack_t*> where;
  std::vector<int64_t> ticks;
  for (int i = 0; i < 4; ++i)
    s.on<tick_ack_t>("A", [&](const tick_ack_t& m, const std::string&) {
      where.push_back(&m);
      ticks.push_back(m.tick);
    });
  publish(t, "A", ack(7, "x"));
  publish(t, "A", ack(8, "x"));
  EXPECT_EQ(t.dispatch_all(), 2);
  ASSERT_EQ(ticks, (std::vector<int64_t>{7, 7, 7, 7, 8, 8, 8, 8}));
  for (int i = 1; i < 4; ++i) EXPECT_EQ(where[i], where[0]);  // one decoded value, shared
  EXPECT_EQ(c.received, 8);
}

TEST(InprocTransport, CountsMalformedMessagesPerSubscriptionLikeLcm) {
  lcm::LCM lcm("memq://");
  ASSERT_TRUE(lcm.good());
  LcmTransport memq(lcm);
  InprocTransport inproc;
  for (Transport* t : {static_cast<Transport*>(&memq), static_cast<Transport*>(&inproc)}) {
    MessageCounters c;
    Subscriptions s(*t, c);
    int good = 0, events = 0;
    s.on<tick_ack_t>("A", [&](const tick_ack_t&, const std::string&) { ++good; });
    s.on<tick_ack_t>("A", [&](const tick_ack_t&, const std::string&) { ++good; });
    s.on<event_t>("A", [&](const event_t&, const std::string&) { ++events; });  // the wrong type
    std::vector<uint8_t> bytes(static_cast<std::size_t>(ack(3, "x").getEncodedSize()));
    ack(3, "x").encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    t->publish("A", bytes.data(), static_cast<uint32_t>(bytes.size()));
    t->publish("A", bytes.data(), static_cast<uint32_t>(bytes.size() - 1));  // truncated
    const std::vector<uint8_t> junk(40, 0xab);
    t->publish("A", junk.data(), static_cast<uint32_t>(junk.size()));
    EXPECT_EQ(t->dispatch_all(), 3);
    EXPECT_EQ(good, 2);
    EXPECT_EQ(events, 0);
    EXPECT_EQ(c.received, 9);
    EXPECT_EQ(c.malformed, 7);  // 1 wrong type + 2 x 3 for the truncated and the junk
  }
}

TEST(InprocTransport, SubscriptionsMadeOrRemovedDuringADeliveryAreNotCalledForIt) {
  InprocTransport t;
  MessageCounters c;
  auto first = std::make_unique<Subscriptions>(t, c);
  auto second = std::make_unique<Subscriptions>(t, c);
  std::unique_ptr<Subscriptions> added;
  std::vector<std::string> seen;
  first->on<tick_ack_t>("A", [&](const tick_ack_t& m, const std::string&) {
    seen.push_back("first " + std::to_string(m.tick));
    if (m.tick == 1) {
      second.reset();  // removed while the message is delivered: not called
      added = std::make_unique<Subscriptions>(t, c);
      added->on<tick_ack_t>(
          "A", [&](const tick_ack_t& a, const std::string&) { seen.push_back("added " + std::to_string(a.tick)); });
    }
  });
  second->on<tick_ack_t>(
      "A", [&](const tick_ack_t& m, const std::string&) { seen.push_back("second " + std::to_string(m.tick)); });
  publish(t, "A", ack(1, "x"));
  publish(t, "A", ack(2, "x"));
  t.dispatch_all();
  EXPECT_EQ(seen, (std::vector<std::string>{"first 1", "first 2", "added 2"}));
}

TEST(InprocTransport, TasksRunInTheirPlaceInTheFifo) {
  InprocTransport t;
  MessageCounters c;
  Subscriptions s(t, c);
  std::vector<std::string> seen;
  s.on<tick_ack_t>("A", [&](const tick_ack_t& m, const std::string&) {
    seen.push_back("A " + std::to_string(m.tick));
    if (m.tick == 1) t.post([&] { seen.push_back("task from A 1"); });
  });
  publish(t, "A", ack(1, "x"));
  t.post([&] { seen.push_back("task"); });
  publish(t, "A", ack(2, "x"));
  EXPECT_EQ(t.dispatch_all(), 4);
  EXPECT_EQ(seen, (std::vector<std::string>{"A 1", "task", "A 2", "task from A 1"}));
}

TEST(InprocTransport, ReusesItsQueueWithoutLosingMessagesUnderLoad) {
  InprocTransport t;
  MessageCounters c;
  Subscriptions s(t, c);
  std::vector<int64_t> ticks;
  // each message publishes two more until 5000: the queue never empties on the way
  s.on<tick_ack_t>("A", [&](const tick_ack_t& m, const std::string&) {
    ticks.push_back(m.tick);
    if (m.tick < 2500) {
      publish(t, "A", ack(2 * m.tick, "x"));
      publish(t, "A", ack(2 * m.tick + 1, "x"));
    }
  });
  publish(t, "A", ack(1, "x"));
  t.dispatch_all();
  ASSERT_EQ(ticks.size(), 4999u);
  for (std::size_t i = 0; i < ticks.size(); ++i) ASSERT_EQ(ticks[i], static_cast<int64_t>(i + 1));
}

}  // namespace
}  // namespace asv
