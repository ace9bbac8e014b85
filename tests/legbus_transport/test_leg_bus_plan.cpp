// The leg buses of a process set from --leg-bus, --leg-bus-topology, --leg-bus-bitrate (leg_bus_plan.hpp).
#include <gtest/gtest.h>

#include "asv/legbus/leg_bus_plan.hpp"

using namespace asv::legbus;

TEST(LegBusPlan, SharedIsTheOneBusForEveryLeg) {
  LegBusOptions o;
  o.spec = "udp:239.255.65.90:47400?arbiter";
  const LegBusPlan p = plan_leg_buses(o);
  ASSERT_EQ(p.buses.size(), 1u);
  EXPECT_EQ(p.bitrate, 1e6);
  for (int leg = 1; leg <= 6; ++leg) EXPECT_EQ(p.bus_of(leg), 0u);
  EXPECT_EQ(p.name(0), "shared");
  EXPECT_EQ(p.buses[0].port, 47400);
  EXPECT_EQ(*p.buses[0].arbiter_port, 47400 + kArbiterPortOffset);
}

TEST(LegBusPlan, PerLegIsSixConsecutivePortsAndArbiters) {
  LegBusOptions o;
  o.spec = "udp:239.255.65.90:47400?arbiter";
  o.topology = "per-leg";
  o.bitrate = "500k";
  const LegBusPlan p = plan_leg_buses(o);
  ASSERT_EQ(p.buses.size(), 6u);
  EXPECT_EQ(p.bitrate, 5e5);
  for (int leg = 1; leg <= 6; ++leg) {
    const BusSpec& s = p.buses[p.bus_of(leg)];
    EXPECT_EQ(s.port, 47400 + leg - 1);
    EXPECT_EQ(*s.arbiter_port, 47400 + kArbiterPortOffset + leg - 1);
    EXPECT_EQ(s.group, "239.255.65.90");
    EXPECT_EQ(p.name(p.bus_of(leg)), "leg" + std::to_string(leg));
  }
  // the arbiters' ports never fall on a bus port
  EXPECT_GT(*p.buses[0].arbiter_port, p.buses[5].port);
}

TEST(LegBusPlan, PerLegSocketCanCountsTheInterfaces) {
  LegBusOptions o;
  o.spec = "socketcan:vcan0";
  o.topology = "per-leg";
  const LegBusPlan p = plan_leg_buses(o);
  ASSERT_EQ(p.buses.size(), 6u);
  EXPECT_EQ(p.buses[0].iface, "vcan0");
  EXPECT_EQ(p.buses[5].iface, "vcan5");
}

TEST(LegBusPlan, BadOptionsNameTheOptionAndValue) {
  LegBusOptions o;
  o.spec = "udp:239.255.65.90:65533";
  o.topology = "per-leg";
  try {
    plan_leg_buses(o);
    FAIL() << "six ports from 65533 accepted";
  } catch (const BusSpecError& e) {
    EXPECT_NE(std::string(e.what()).find("65535"), std::string::npos) << e.what();
  }
  o.topology = "ring";
  try {
    plan_leg_buses(o);
    FAIL() << "topology ring accepted";
  } catch (const BusSpecError& e) {
    EXPECT_NE(std::string(e.what()).find("--leg-bus-topology"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("ring"), std::string::npos) << e.what();
  }
  o.topology = "shared";
  o.bitrate = "2M";
  EXPECT_THROW(plan_leg_buses(o), BusSpecError);
}
