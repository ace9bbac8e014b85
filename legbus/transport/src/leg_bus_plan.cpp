// The leg buses of a process set from its three options (leg_bus_plan.hpp, docs/legbus-transports.md).
#include "asv/legbus/leg_bus_plan.hpp"

#include <cctype>
#include <exception>

#include "asv/process.hpp"

namespace asv::legbus {

void add_leg_bus_options(CLI::App& app, LegBusOptions& o) {
  app.add_option("--leg-bus", o.spec,
                 "the CAN leg bus between the leg controllers and the actuator boards (docs/legbus.md): a bus spec "
                 "(udp:GROUP:PORT[?ttl=0|1&arbiter[=PORT]], socketcan:IFACE); without it, no bus")
      ->type_name("SPEC");
  app.add_option("--leg-bus-topology", o.topology,
                 "shared: one bus for the six legs; per-leg: six buses, leg n's on the spec's PORT + n - 1")
      ->capture_default_str();
  app.add_option("--leg-bus-bitrate", o.bitrate, "the bus's bitrate: 500k or 1M")->capture_default_str();
}

LegBusPlan plan_leg_buses(const LegBusOptions& o) {
  LegBusPlan plan;
  std::string err;
  if (!timing::parse_topology(o.topology, plan.topology, err)) throw BusSpecError("--leg-bus-topology: " + err);
  if (!timing::parse_bitrate(o.bitrate, plan.bitrate, err)) throw BusSpecError("--leg-bus-bitrate: " + err);
  const BusSpec first = parse_bus_spec(o.spec);
  if (plan.topology == timing::Topology::kShared) {
    plan.buses.push_back(first);
    return plan;
  }
  for (int leg = 1; leg <= 6; ++leg) {
    BusSpec s = first;
    if (s.kind == BusSpec::Kind::Udp) {
      const unsigned port = unsigned{first.port} + unsigned(leg - 1);
      const unsigned arb = first.arbiter_port ? unsigned{*first.arbiter_port} + unsigned(leg - 1) : 0;
      if (port > 65535 || arb > 65535)
        throw BusSpecError("--leg-bus " + o.spec +
                           ": per-leg needs six consecutive ports (and arbiter ports) up to 65535; give a lower PORT");
      s.port = static_cast<uint16_t>(port);
      if (first.arbiter_port) s.arbiter_port = static_cast<uint16_t>(arb);
    } else if (s.kind == BusSpec::Kind::SocketCan) {
      // vcan0 -> vcan0 .. vcan5; an interface name without a trailing number gets 1 .. 6
      std::size_t d = first.iface.size();
      while (d > 0 && std::isdigit(static_cast<unsigned char>(first.iface[d - 1]))) --d;
      const int base = d < first.iface.size() ? std::stoi(first.iface.substr(d)) : 1;
      s.iface = first.iface.substr(0, d) + std::to_string(base + leg - 1);
    }
    plan.buses.push_back(s);
  }
  return plan;
}

int open_leg_buses(const LegBusOptions& o, Endpoints which, int leg, const std::string& name, const std::string& label,
                   OpenedLegBuses& out) {
  try {
    out.plan = plan_leg_buses(o);
    std::vector<std::size_t> want;
    if (which == Endpoints::kEachBus)
      for (std::size_t i = 0; i < out.plan.buses.size(); ++i) want.push_back(i);
    else if (which == Endpoints::kEachLeg)
      for (int l = 1; l <= 6; ++l) want.push_back(out.plan.bus_of(l));
    else
      want.push_back(out.plan.bus_of(leg));
    for (std::size_t i : want)
      if (out.plan.buses[i].kind == BusSpec::Kind::Inproc)
        throw BusSpecError("--leg-bus " + o.spec +
                           ": inproc is the simulator's bus (asv_sim --leg-bus); a process takes udp or socketcan");
    std::vector<bool> logged(out.plan.buses.size(), false);
    for (std::size_t i : want) {
      out.endpoints.push_back(open_bus(out.plan.buses[i]));
      out.bus.push_back(i);
      if (!logged[i]) log_line(name, label + " " + out.plan.name(i) + ": " + out.plan.buses[i].canonical());
      logged[i] = true;
    }
  } catch (const BusSpecError& e) {
    log_line(name, e.what());
    return 2;
  } catch (const std::exception& e) {
    log_line(name, std::string("cannot open the leg bus: ") + e.what());
    return 1;
  }
  return 0;
}

}  // namespace asv::legbus
