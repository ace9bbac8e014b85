#include "asv/leg_bus_engine.hpp"

#include <cmath>
#include <cstdio>

namespace asv {

SimLegBus::SimLegBus(const SimLegBusOptions& options, InprocTransport& dispatcher) : opt_(options) {
  const bool shared = opt_.topology == legbus::timing::Topology::kShared;
  const int n = shared ? 1 : kNumLegs;
  for (int b = 0; b < n; ++b) {
    legbus::InprocBusOptions bo;
    bo.bitrate = opt_.bitrate;
    buses_.push_back(std::make_unique<legbus::InprocBus>(bo, &dispatcher));
    sync_ends_.push_back(buses_.back()->attach(shared ? "arbiter" : "arbiter" + std::to_string(b + 1)));
    std::vector<int> legs;
    if (shared)
      for (int l = 1; l <= kNumLegs; ++l) legs.push_back(l);
    else
      legs.push_back(b + 1);
    syncs_.push_back(std::make_unique<legbus::SyncMaster>(sync_ends_.back().get(), legs));
    legbus::SyncMaster* s = syncs_.back().get();
    sync_ends_.back()->set_on_arrival([s] { s->service(); });
  }
}

SimLegBus::~SimLegBus() = default;

void SimLegBus::attach_vehicle(VehicleNode& vehicle) {
  vehicle_ = &vehicle;
  for (int leg = 1; leg <= kNumLegs; ++leg) {
    board_ends_[leg - 1] = buses_[bus_of(leg)]->attach("actuator" + std::to_string(leg));
    legbus::ActuatorBoardConfig c;
    c.tick = opt_.dt;
    c.bitrate = opt_.bitrate;
    vehicle.attach_bus(leg, board_ends_[leg - 1].get(), c);
    board_ends_[leg - 1]->set_on_arrival([&vehicle, leg] { vehicle.service_bus(leg); });
  }
}

void SimLegBus::attach_leg(LegNode& leg) {
  const int n = leg.leg();
  leg_ends_[n - 1] = buses_[bus_of(n)]->attach("leg" + std::to_string(n));
  legbus::LegBusPortConfig c;
  c.reject_ticks = legbus::reject_ticks_for(1.0 / opt_.dt);  // docs/legbus.md "Faults": 8 at 100 Hz
  leg.attach_bus(leg_ends_[n - 1].get(), c);
  LegNode* p = &leg;
  leg_ends_[n - 1]->set_on_arrival([p] { p->service_bus(); });
}

void SimLegBus::detach_leg(int leg) { leg_ends_[leg - 1].reset(); }

void SimLegBus::attach_supervisor(SupervisorNode& supervisor) {
  std::vector<legbus::Bus*> ends;
  std::vector<std::string> names;
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    supervisor_ends_.push_back(buses_[b]->attach("supervisor"));
    supervisor_ends_.back()->set_on_arrival([&supervisor] { supervisor.service_buses(); });
    ends.push_back(supervisor_ends_.back().get());
    names.push_back(bus_name(b));
  }
  supervisor.attach_leg_buses(ends, names);
}

void SimLegBus::attach_recorder(RecorderNode& recorder) {
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    recorder_ends_.push_back(buses_[b]->attach("recorder"));
    legbus::InprocEndpoint* end = recorder_ends_.back().get();
    end->set_on_arrival([this, end, &recorder, name = bus_name(b)] {
      logged_.clear();
      end->receive(logged_);
      for (const auto& d : logged_)
        recorder.log_frame(make_can_frame_record(name, std::llround(d.time * 1e6), d.frame.id, d.frame.extended,
                                                 d.frame.remote, d.frame.dlc, d.frame.data.data()));
    });
  }
}

void SimLegBus::power_up(const std::function<int()>& drain) {
  if (vehicle_) vehicle_->bus_advance(0);
  do {
    drain();
  } while (run_buses(std::numeric_limits<double>::infinity()));
}

void SimLegBus::begin_tick(int64_t k, int64_t t0_us, const std::vector<LegNode*>& legs) {
  const double t0 = 1e-6 * static_cast<double>(t0_us);
  for (auto& b : buses_) b->advance_to(t0);
  tick_end_ = t0 + opt_.dt;
  for (Window& w : windows_) {
    if (!w.started && t0 >= w.from - 1e-9) {
      w.started = true;
      for (auto& b : buses_) w.before.push_back(b->stats());
    }
    if (w.started && !w.done && t0 >= w.to - 1e-9) {
      w.done = true;
      for (auto& b : buses_) w.after.push_back(b->stats());
    }
  }
  for (auto& s : syncs_) s->begin_tick(k);
  if (vehicle_) vehicle_->bus_advance(t0_us);
  for (LegNode* l : legs)
    if (l) l->bus_advance(t0_us);
}

bool SimLegBus::run_buses(double limit) {
  bool moved = false;
  for (auto& b : buses_) {
    if (b->idle()) continue;
    const uint64_t before = b->delivered();
    b->run_until_idle(limit);
    moved = moved || b->delivered() != before;
  }
  return moved;
}

void SimLegBus::watch(double from, double to, const std::string& label) {
  Window w;
  w.label = label;
  w.from = from;
  w.to = to;
  windows_.push_back(std::move(w));
}

void SimLegBus::settle(const std::function<int()>& drain, const std::vector<LegNode*>& legs) {
  auto quiet = [&] {
    do {
      drain();
    } while (run_buses(tick_end_));
  };
  quiet();
  for (auto& s : syncs_) s->flush();  // the awaited setpoints that did not come will not come now
  quiet();
  for (LegNode* l : legs)
    if (l) l->bus_deadline();  // the wait for feedback ends
  quiet();
}

uint64_t SimLegBus::flushed_syncs() const {
  uint64_t n = 0;
  for (const auto& s : syncs_) n += s->flushed();
  return n;
}

std::string SimLegBus::summary(double seconds) const {
  std::string out;
  char line[256];
  for (std::size_t i = 0; i < buses_.size(); ++i) {
    const auto& b = *buses_[i];
    const double load = seconds > 0 ? b.busy_time() / seconds : 0.0;
    double worst = 0.0;
    for (const auto& [key, st] : b.stats()) worst = std::max(worst, st.max_latency);
    std::snprintf(line, sizeof line, "    %-7s %10llu frames, load %5.1f %%, worst latency %.0f us\n",
                  bus_name(i).c_str(), static_cast<unsigned long long>(b.delivered()), 100.0 * load, worst * 1e6);
    out += line;
  }
  for (const Window& w : windows_) {
    if (!w.done) continue;
    std::snprintf(line, sizeof line,
                  "    %s, %.3f .. %.3f s: frames delivered then, mean latency then / in the rest of the run\n",
                  w.label.c_str(), w.from, w.to);
    out += line;
    for (std::size_t i = 0; i < buses_.size(); ++i) {
      for (const auto& [key, end] : w.after[i]) {
        const auto b0 = w.before[i].find(key);
        const uint64_t n0 = b0 == w.before[i].end() ? 0 : b0->second.frames;
        const double s0 = b0 == w.before[i].end() ? 0.0 : b0->second.sum_latency;
        const auto& total = buses_[i]->stats().at(key);
        const uint64_t n = end.frames - n0, rest = total.frames - n;
        if (n == 0) continue;
        const double mean = (end.sum_latency - s0) / static_cast<double>(n);
        const double mean_rest = rest ? (total.sum_latency - (end.sum_latency - s0)) / static_cast<double>(rest) : 0.0;
        std::snprintf(line, sizeof line, "      %-7s 0x%03x %8llu frames, mean latency %9.0f us / %6.0f us\n",
                      bus_name(i).c_str(), key.second, static_cast<unsigned long long>(n), mean * 1e6, mean_rest * 1e6);
        out += line;
      }
    }
  }
  return out;
}

}  // namespace asv
