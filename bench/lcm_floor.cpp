// asv_bench_lcm_floor: the raw LCM floor of the process set's lockstep pattern, without walking logic.
//
// One tick (docs/architecture.md "One tick"), with real message types so sizes and decoding match:
//   supervisor: LEG_COMMAND k (asv::leg_command_t)  ->  legs 1..6: LEG_STATE_n k (asv::leg_state_t)
//   supervisor, once the six are in: BODY_STATE k (asv::body_state_t)
//   recorder (BODY_STATE + LEG_STATE_[1-6]), once body + 6 legs of k are in: TICK_ACK k  ->  tick k+1.
// --rate HZ instead runs the supervisor in realtime like asv_supervisor --realtime (late ticks,
// tick-to-sixth-reply latency; use the recorder with --no-ack).
// --variant fanout drops the BODY_STATE / TICK_ACK round (1 publisher -> 6 subscribers -> 6 replies).
// Every role publishes HEARTBEAT at 10 Hz like the real executables; the supervisor waits for the
// heartbeats of its peers before tick 1 and ends the run with EVENT KIND_RUN_FINISHED.
// --role terrain stands in for asv_terrain_model (TERRAIN at 1 Hz; with --listen it polls the LCM
// file descriptor like run_loop does, so it receives every datagram of the group).
//
// Candidate fixes (bench only): --url2 puts LEG_COMMAND (and the final EVENT) on --lcm-url and every
// other channel on --url2 (use another port: Linux delivers a group's datagrams to every socket bound
// to the port); a process only joins the groups it subscribes to. --small sends tick_ack_t-sized
// messages on every channel instead of the real types.
//
// The supervisor prints one JSON object on stdout: ticks/s from its first LEG_COMMAND to the end of
// its last tick, the round trip per tick (LEG_COMMAND k -> tick complete) and the tick-to-sixth-reply
// latency p50/p99/max [us]. Exit status 0, 1 on a timeout or LCM error, 2 on bad usage.
//
// Run every role inside one private network namespace with a ttl=0 URL (docs/benchmarks.md).
#include <poll.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "asv/body_state_t.hpp"
#include "asv/cli.hpp"
#include "asv/event_t.hpp"
#include "asv/heartbeat_t.hpp"
#include "asv/leg_command_t.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/process.hpp"
#include "asv/terrain_t.hpp"
#include "asv/tick_ack_t.hpp"

namespace {

using namespace asv;

struct Options {
  std::string role, url = kDefaultLcmUrl, url2, variant = "full", name;
  int leg = 0;
  int64_t ticks = 10000;
  bool small = false, listen = true, no_ack = false;
  double rate = 0.0;
  double start_timeout = 10.0, reply_timeout = 1.0, max_seconds = 120.0;
};

// The LCM handles of one process: `cmd` carries LEG_COMMAND, `rep` everything else (the same handle
// without --url2). Subscriptions are made per handle; only subscribed handles are polled.
struct Buses {
  explicit Buses(const Options& o) {
    cmd = std::make_unique<lcm::LCM>(o.url);
    if (!o.url2.empty()) rep_own = std::make_unique<lcm::LCM>(o.url2);
    rep = rep_own ? rep_own.get() : cmd.get();
  }
  bool good() const { return cmd->good() && rep->good(); }
  bool split() const { return rep != cmd.get(); }
  std::unique_ptr<lcm::LCM> cmd, rep_own;
  lcm::LCM* rep;
  MessageCounters counters;
};

// Waits for and handles LCM messages on `fds` until `done()` or `deadline_us` (monotonic);
// calls `tick(now)` after every wake-up. Returns false on timeout, LCM error or a stop signal.
bool pump(const std::vector<lcm::LCM*>& ls, const std::function<bool()>& done, int64_t deadline_us,
          const std::function<void(int64_t)>& tick) {
  std::vector<pollfd> p;
  for (lcm::LCM* l : ls) p.push_back(pollfd{l->getFileno(), POLLIN, 0});
  while (!done()) {
    if (stop_requested()) return false;
    const int64_t now = monotonic_us();
    if (now >= deadline_us) return false;
    const int64_t wait = std::min<int64_t>(deadline_us - now, 10000);
    timespec ts{static_cast<time_t>(wait / 1000000), static_cast<long>((wait % 1000000) * 1000)};
    for (auto& q : p) q.revents = 0;
    const int r = ::ppoll(p.data(), p.size(), &ts, nullptr);
    if (r < 0 && errno != EINTR) return false;
    for (std::size_t i = 0; r > 0 && i < p.size(); ++i)
      if (p[i].revents & POLLIN)
        if (ls[i]->handle() != 0) return false;
    tick(monotonic_us());
  }
  return true;
}

// Handles messages until the monotonic deadline; false on LCM error or a stop signal.
bool pump_until(const std::vector<lcm::LCM*>& ls, int64_t deadline_us, const std::function<bool()>& stop_early,
                const std::function<void(int64_t)>& tick) {
  pump(ls, stop_early, deadline_us, tick);  // false at the deadline: expected here
  return !stop_requested();
}

tick_ack_t small_msg(int64_t tick, const std::string& who) {
  tick_ack_t a{};
  a.utime = wall_clock_us();
  a.tick = tick;
  set_text(a.node, who);
  return a;
}

leg_command_t make_command(int64_t k) {
  leg_command_t c{};
  c.utime = wall_clock_us();
  c.tick = k;
  c.dt = 0.01;
  c.t = k * c.dt;
  c.gait = 1;
  for (int i = 0; i < 4; ++i) c.h[i][i] = c.invh[i][i] = 1.0;
  c.period = 1.2;
  for (int i = 0; i < 6; ++i) {
    c.phase[i] = std::fmod(k * 0.01 + i / 6.0, 1.0);
    c.echo_valid[i] = k > 1;
    c.echo_tick[i] = k - 1;
    for (int j = 0; j < 3; ++j) {
      c.follow_target[i][j] = NAN;
      c.echo_foot_earth[i][j] = c.echo_foot_target[i][j] = c.echo_foothold[i][j] = c.echo_old_foothold[i][j] = 0.1 * j;
    }
  }
  return c;
}

body_state_t make_body(int64_t k) {
  body_state_t b{};
  b.utime = wall_clock_us();
  b.tick = k;
  b.dt = 0.01;
  b.t = k * b.dt;
  b.gait = 1;
  b.mode = body_state_t::MODE_WALKING;
  b.period = 1.2;
  b.stability_margin = 0.3;
  b.supporting_legs = 0x3f;
  return b;
}

struct Quantiles {
  int64_t p50 = 0, p99 = 0, max = 0;
};
Quantiles quantiles(std::vector<int64_t> v) {
  Quantiles q;
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  auto at = [&](double p) { return v[std::min(v.size() - 1, static_cast<std::size_t>(p * v.size()))]; };
  q.p50 = at(0.5), q.p99 = at(0.99), q.max = v.back();
  return q;
}

void finish_event(lcm::LCM& l, const std::string& me, int64_t tick) {
  event_t e{};
  e.utime = wall_clock_us();
  e.tick = tick;
  e.kind = event_t::KIND_RUN_FINISHED;
  set_text(e.process, me);
  set_text(e.text, "lcm_floor: run finished");
  publish(l, "EVENT", e);
}

int run_supervisor(const Options& o, Buses& b) {
  const bool full = o.variant == "full";
  std::array<bool, 6> leg_in{};
  bool ack_in = false;
  int64_t k = 0;
  std::set<std::string> heard;
  Subscriptions subs(*b.rep, b.counters);
  auto on_leg = [&](int64_t tick, int leg) {
    ++b.counters.received;
    if (tick == k && leg >= 1 && leg <= 6) leg_in[leg - 1] = true;
  };
  auto on_ack = [&](int64_t tick) {
    ++b.counters.received;
    if (tick == k) ack_in = true;
  };
  for (int leg = 1; leg <= 6; ++leg) {
    if (o.small)
      subs.on<tick_ack_t>(leg_state_channel(leg),
                          [&, leg](const tick_ack_t& m, const std::string&) { on_leg(m.tick, leg); });
    else
      subs.on<leg_state_t>(leg_state_channel(leg),
                           [&](const leg_state_t& m, const std::string&) { on_leg(m.tick, m.leg); });
  }
  subs.on<tick_ack_t>("TICK_ACK", [&](const tick_ack_t& m, const std::string&) { on_ack(m.tick); });
  subs.on<heartbeat_t>("HEARTBEAT", [&](const heartbeat_t& h, const std::string&) { heard.insert(get_text(h.name)); });
  HeartbeatPublisher hb(*b.rep, o.name, &b.counters);
  std::vector<lcm::LCM*> polled{b.rep};
  auto hbtick = [&](int64_t now) { hb.poll(now); };

  std::vector<std::string> need;
  for (int leg = 1; leg <= 6; ++leg) need.push_back("leg" + std::to_string(leg));
  if (full) need.push_back("recorder");
  auto all_heard = [&] {
    for (const auto& n : need)
      if (!heard.count(n)) return false;
    return true;
  };
  if (!pump(polled, all_heard, monotonic_us() + static_cast<int64_t>(o.start_timeout * 1e6), hbtick)) {
    std::string missing;
    for (const auto& n : need)
      if (!heard.count(n)) missing += " " + n;
    log_line(o.name, "no heartbeat from:" + missing);
    return 1;
  }

  std::vector<int64_t> rtt, sixth;
  rtt.reserve(o.ticks), sixth.reserve(o.ticks);
  const int64_t reply_us = static_cast<int64_t>(o.reply_timeout * 1e6);
  const int64_t t_start = monotonic_us();
  auto six = [&] { return std::all_of(leg_in.begin(), leg_in.end(), [](bool x) { return x; }); };
  auto send_command = [&] {
    if (o.small)
      publish(*b.cmd, "LEG_COMMAND", small_msg(k, o.name));
    else
      publish(*b.cmd, "LEG_COMMAND", make_command(k));
  };
  auto send_body = [&](int64_t tick) {
    if (o.small)
      publish(*b.rep, "BODY_STATE", small_msg(tick, o.name));
    else
      publish(*b.rep, "BODY_STATE", make_body(tick));
  };
  bool ok = true;
  int64_t late_ticks = 0, late_legs = 0, overruns = 0;
  if (o.rate > 0) {
    // realtime, like asv_supervisor --realtime: at each boundary the tick ends (late legs counted),
    // BODY_STATE of the tick goes out (full variant; no ack) and LEG_COMMAND of the next one
    const int64_t period = std::max<int64_t>(1, std::llround(1e6 / o.rate));
    int64_t boundary = t_start;
    for (k = 1; k <= o.ticks && ok; ++k) {
      leg_in.fill(false);
      hb.set_tick(k);
      const int64_t t0 = monotonic_us();
      send_command();
      boundary += period;
      ok = pump_until(polled, boundary, six, hbtick);
      if (six()) sixth.push_back(monotonic_us() - t0);
      ok = ok && pump_until(
                     polled, boundary, [] { return false; }, hbtick);
      const int late = static_cast<int>(std::count(leg_in.begin(), leg_in.end(), false));
      late_legs += late;
      late_ticks += late > 0;
      if (full) send_body(k);
      rtt.push_back(monotonic_us() - t0);
      const int64_t now = monotonic_us();
      if (boundary + period <= now) {
        overruns += 1 + (now - boundary - period) / period;
        boundary = now;
      }
    }
  } else {
    for (k = 1; k <= o.ticks && ok; ++k) {
      leg_in.fill(false);
      ack_in = false;
      hb.set_tick(k);
      const int64_t t0 = monotonic_us();
      send_command();
      ok = pump(polled, six, t0 + reply_us, hbtick);
      const int64_t t6 = monotonic_us();
      if (ok && full) {
        send_body(k);
        ok = pump(
            polled, [&] { return ack_in; }, t0 + reply_us, hbtick);
      }
      if (!ok) {
        log_line(o.name, "tick " + std::to_string(k) + ": reply timeout (or LCM error / signal)");
        break;
      }
      const int64_t t1 = monotonic_us();
      sixth.push_back(t6 - t0);
      rtt.push_back(t1 - t0);
    }
  }
  const int64_t t_end = monotonic_us();
  for (int i = 0; i < 3; ++i) {
    finish_event(*b.cmd, o.name, k - 1);
    if (b.split()) finish_event(*b.rep, o.name, k - 1);
  }
  const int64_t done = static_cast<int64_t>(rtt.size());
  const double secs = (t_end - t_start) / 1e6;
  const Quantiles r = quantiles(rtt), s = quantiles(sixth);
  const int cmd_bytes = o.small ? small_msg(0, o.name).getEncodedSize() : make_command(0).getEncodedSize();
  const int state_bytes = o.small ? cmd_bytes : leg_state_t{}.getEncodedSize();
  const int body_bytes = o.small ? cmd_bytes : make_body(0).getEncodedSize();
  std::printf(
      "{\"variant\": \"%s\", \"split\": %s, \"small\": %s, \"ticks\": %lld, \"seconds\": %.6f, \"ticks_per_s\": %.1f, "
      "\"round_trip_us\": {\"p50\": %lld, \"p99\": %lld, \"max\": %lld}, "
      "\"sixth_reply_us\": {\"p50\": %lld, \"p99\": %lld, \"max\": %lld}, "
      "\"bytes\": {\"LEG_COMMAND\": %d, \"LEG_STATE\": %d, \"BODY_STATE\": %d}, \"malformed\": %lld, \"ok\": %s, "
      "\"rate_hz\": %.1f, \"late_ticks\": %lld, \"late_leg_states\": %lld, \"late_tick_share\": %.6f, \"overruns\": "
      "%lld}\n",
      o.variant.c_str(), b.split() ? "true" : "false", o.small ? "true" : "false", static_cast<long long>(done), secs,
      secs > 0 ? done / secs : 0.0, static_cast<long long>(r.p50), static_cast<long long>(r.p99),
      static_cast<long long>(r.max), static_cast<long long>(s.p50), static_cast<long long>(s.p99),
      static_cast<long long>(s.max), cmd_bytes, state_bytes, body_bytes, static_cast<long long>(b.counters.malformed),
      ok ? "true" : "false", o.rate, static_cast<long long>(late_ticks), static_cast<long long>(late_legs),
      done ? static_cast<double>(late_ticks) / done : 0.0, static_cast<long long>(overruns));
  std::fflush(stdout);
  return ok ? 0 : 1;
}

// Legs, recorder and terrain run until EVENT KIND_RUN_FINISHED, a stop signal or --max-seconds.
int run_peer(const Options& o, Buses& b) {
  bool finished = false;
  HeartbeatPublisher hb(*b.rep, o.name, &b.counters);
  std::vector<std::unique_ptr<Subscriptions>> subs;
  std::vector<lcm::LCM*> polled;
  auto on_event = [&](const event_t& e, const std::string&) {
    if (e.kind == event_t::KIND_RUN_FINISHED) finished = true;
  };
  std::function<void(int64_t)> timer = [&](int64_t now) { hb.poll(now); };

  // leg
  const std::string my_state = o.role == "leg" ? leg_state_channel(o.leg) : "";
  int64_t last_tick = 0;
  auto reply = [&](int64_t tick, const leg_command_t* c) {
    ++b.counters.received;
    if (tick <= last_tick) return;
    last_tick = tick;
    hb.set_tick(tick);
    if (o.small) {
      publish(*b.rep, my_state, small_msg(tick, o.name));
      return;
    }
    leg_state_t s{};
    s.utime = wall_clock_us();
    s.tick = tick;
    s.t = c->t;
    s.leg = static_cast<int8_t>(o.leg);
    s.mode = leg_state_t::MODE_WALKING;
    const int i = o.leg - 1;
    for (int j = 0; j < 3; ++j) {
      s.foot_earth[j] = c->echo_foot_earth[i][j];
      s.foot_body[j] = c->echo_foot_earth[i][j] - c->h[j][3];
      s.foot_target[j] = c->echo_foot_target[i][j];
      s.knee[j] = 0.5 * s.foot_body[j];
      s.foothold[j] = c->echo_foothold[i][j];
      s.old_foothold[j] = c->echo_old_foothold[i][j];
    }
    s.d1 = 0.3, s.d2 = 0.4, s.theta = c->phase[i];
    s.linkage_closed = true;
    s.foothold_held = true;
    publish(*b.rep, my_state, s);
  };

  // recorder
  struct Pending {
    bool body = false;
    int legs = 0;
  };
  std::map<int64_t, Pending> pending;
  int64_t acked = 0;
  auto rec_try = [&](int64_t tick) {
    auto it = pending.find(tick);
    if (it == pending.end() || !it->second.body || it->second.legs != 0x3f) return;
    pending.erase(pending.begin(), std::next(it));
    acked = tick;
    hb.set_tick(tick);
    if (!o.no_ack) publish(*b.rep, "TICK_ACK", small_msg(tick, o.name));
  };
  auto rec_body = [&](int64_t tick) {
    ++b.counters.received;
    if (tick <= acked) return;
    pending[tick].body = true;
    rec_try(tick);
  };
  auto rec_leg = [&](int64_t tick, int leg) {
    ++b.counters.received;
    if (tick <= acked || leg < 1 || leg > 6) return;
    pending[tick].legs |= 1 << (leg - 1);
    rec_try(tick);
  };

  if (o.role == "leg") {
    auto s = std::make_unique<Subscriptions>(*b.cmd, b.counters);
    if (o.small)
      s->on<tick_ack_t>("LEG_COMMAND", [&](const tick_ack_t& m, const std::string&) { reply(m.tick, nullptr); });
    else
      s->on<leg_command_t>("LEG_COMMAND", [&](const leg_command_t& m, const std::string&) { reply(m.tick, &m); });
    s->on<event_t>("EVENT", on_event);
    subs.push_back(std::move(s));
    polled.push_back(b.cmd.get());
  } else if (o.role == "recorder") {
    auto s = std::make_unique<Subscriptions>(*b.rep, b.counters);
    if (o.small) {
      s->on<tick_ack_t>("BODY_STATE", [&](const tick_ack_t& m, const std::string&) { rec_body(m.tick); });
      s->on<tick_ack_t>("LEG_STATE_[1-6]",
                        [&](const tick_ack_t& m, const std::string& ch) { rec_leg(m.tick, ch.back() - '0'); });
    } else {
      s->on<body_state_t>("BODY_STATE", [&](const body_state_t& m, const std::string&) { rec_body(m.tick); });
      s->on<leg_state_t>("LEG_STATE_[1-6]", [&](const leg_state_t& m, const std::string&) { rec_leg(m.tick, m.leg); });
    }
    s->on<event_t>("EVENT", on_event);
    subs.push_back(std::move(s));
    polled.push_back(b.rep);
  } else {  // terrain
    terrain_t t{};
    int64_t last_terrain = -1;
    t.plane[2] = 1.0;
    t.square_size = 0.5;
    timer = [&, t, last_terrain](int64_t now) mutable {
      hb.poll(now);
      if (last_terrain < 0 || now - last_terrain >= 1000000) {
        last_terrain = now;
        t.utime = wall_clock_us();
        ++t.seq;
        publish(*b.rep, "TERRAIN", t);
      }
    };
    if (o.listen) {
      auto s = std::make_unique<Subscriptions>(*b.rep, b.counters);
      s->on<event_t>("EVENT", on_event);
      subs.push_back(std::move(s));
      polled.push_back(b.rep);
    }
  }
  const int64_t deadline = monotonic_us() + static_cast<int64_t>(o.max_seconds * 1e6);
  if (polled.empty()) {  // terrain without --listen: publish only, never join the group
    while (!stop_requested() && monotonic_us() < deadline) {
      timer(monotonic_us());
      timespec ts{0, 10 * 1000 * 1000};
      ::nanosleep(&ts, nullptr);
    }
    return 0;
  }
  timer(monotonic_us());
  pump(
      polled, [&] { return finished; }, deadline, timer);
  if (!finished && !stop_requested()) {
    log_line(o.name, "no EVENT KIND_RUN_FINISHED within --max-seconds");
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"raw LCM floor of the lockstep tick pattern (no walking logic)", "asv_bench_lcm_floor"};
  Options o;
  app.add_option("--role", o.role, "supervisor | leg | recorder | terrain")
      ->required()
      ->check(CLI::IsMember({"supervisor", "leg", "recorder", "terrain"}));
  app.add_option("--leg", o.leg, "leg number (role leg)")->check(CLI::Range(1, 6));
  app.add_option("--ticks", o.ticks, "ticks to run (role supervisor)")
      ->check(CLI::Range(int64_t{1}, int64_t{100000000}));
  app.add_option("--variant", o.variant, "full: with BODY_STATE and TICK_ACK; fanout: 6 replies only")
      ->check(CLI::IsMember({"full", "fanout"}))
      ->capture_default_str();
  app.add_option("--lcm-url", o.url, "LCM URL (ttl=0, inside a private network namespace)")->capture_default_str();
  app.add_option("--url2", o.url2, "second LCM URL for every channel but LEG_COMMAND (another port)");
  app.add_option("--rate", o.rate, "role supervisor: realtime at this rate [Hz] (no TICK_ACK wait) instead of lockstep")
      ->check(CLI::Range(1.0, 10000.0));
  app.add_flag("--no-ack", o.no_ack, "role recorder: no TICK_ACK (for --rate)");
  app.add_flag("--small", o.small, "tick_ack_t-sized messages on every channel");
  app.add_option("--listen", o.listen,
                 "role terrain: poll the LCM socket like asv_terrain_model (1) or publish only (0)")
      ->capture_default_str();
  app.add_option("--name", o.name, "heartbeat name (default: supervisor, legN, recorder, terrain)");
  app.add_option("--start-timeout", o.start_timeout, "seconds to wait for the peers' heartbeats")
      ->capture_default_str();
  app.add_option("--reply-timeout", o.reply_timeout, "seconds a tick may take before the run fails")
      ->capture_default_str();
  app.add_option("--max-seconds", o.max_seconds, "peers: exit after this long at the latest")->capture_default_str();
  asv::add_version_flag(app);
  if (int rc = asv::parse_command_line(app, argc, argv); rc >= 0) return rc;
  if (o.role == "leg" && o.leg == 0) {
    std::fprintf(stderr, "asv_bench_lcm_floor: --role leg needs --leg N\n");
    return 2;
  }
  if (o.name.empty()) o.name = o.role == "leg" ? "leg" + std::to_string(o.leg) : o.role;
  asv::install_stop_signals();
  Buses b(o);
  if (!b.good()) {
    asv::log_line(o.name, "cannot open LCM (inside a network namespace with a 224.0.0.0/4 route?)");
    return 1;
  }
  return o.role == "supervisor" ? run_supervisor(o, b) : run_peer(o, b);
}
