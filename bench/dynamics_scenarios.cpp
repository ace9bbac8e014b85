// The dynamics estimate over whole runs (docs/dynamics.md "What it says about the gaits"): each scenario file's
// commands through the core's walking loop (WalkSupervisor and six LegControllers, the same library code as asv_sim,
// without the nodes: no faults, each command active from the tick after its time, clamped to the driver ranges as
// the supervisor does) with the DynamicsModel on every tick. Per run: the smallest static and ZMP margins, the ticks
// where the static margin says stable and the ZMP does not, infeasible ticks, peak foot force, peak actuator loads,
// power three ways, the largest friction needed; on stderr each tick where the static margin is positive and the ZMP's
// is not.
// With --decel-law zmp, --stability zmp, --zmp-margin-min M (before the files; the scenario keys decel_law, stability,
// zmp_margin_min are read too, the options win) the walking loop runs the ZMP-aware law (asv/zmp_limit.hpp); the last
// columns count the ticks it limited, the ticks outside the working volume, and the largest gap between the model's
// ZMP margin and the law's point-mass one.
// usage: asv_bench_dynamics_scenarios [--decel-law factors|zmp] [--stability static|zmp] [--zmp-margin-min M]
//        SCENARIO.json...  (plain JSON scenarios: gait, dt, duration, commands)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "asv/driver_input.hpp"
#include "asv/dynamics.hpp"
#include "asv/walk_cycle.hpp"

namespace {

asv::Gait gait_of(const std::string& g) {
  return g == "ftl" ? asv::Gait::Ftl : g == "creep" ? asv::Gait::Creep : asv::Gait::Wave;
}

struct Command {
  double t;
  asv::DriverInput in;
};

struct LawArgs {
  std::string decel_law, stability;
  double margin_min = -1.0;
};

int run(const std::string& path, const LawArgs& args) {
  std::ifstream f(path);
  if (!f) {
    std::fprintf(stderr, "%s: cannot read\n", path.c_str());
    return 2;
  }
  const nlohmann::json j = nlohmann::json::parse(f);
  asv::WalkConfig cfg;
  cfg.dt = j.value("dt", asv::thesis::kDeltaTime);
  const std::string decel_law = args.decel_law.empty() ? j.value("decel_law", std::string("factors")) : args.decel_law;
  const std::string stability = args.stability.empty() ? j.value("stability", std::string("static")) : args.stability;
  cfg.zmp.decel_law = decel_law == "zmp" ? asv::DecelLaw::Zmp : asv::DecelLaw::Factors;
  cfg.zmp.stability = stability == "zmp" ? asv::StabilityCheck::Zmp : asv::StabilityCheck::Static;
  cfg.zmp.margin_min = args.margin_min >= 0.0 ? args.margin_min : j.value("zmp_margin_min", cfg.zmp.margin_min);
  asv::Gait gait = gait_of(j.value("gait", std::string("wave")));
  std::vector<Command> cmds;
  for (const auto& c : j.at("commands")) {
    Command k{c.at("t").get<double>(), {}};
    k.in.gait = gait;
    if (c.value("reset", false)) {
      k.in.kind = asv::DriverInput::Kind::Reset;
      gait = gait_of(c.value("gait", std::string("wave")));
      k.in.gait = gait;
    } else if (c.value("stop", false)) {
      k.in.kind = asv::DriverInput::Kind::Stop;
    } else {
      k.in.kind = asv::DriverInput::Kind::Motion;
      k.in.vx = c.value("vx", 0.0), k.in.vy = c.value("vy", 0.0), k.in.wz = c.value("wz", 0.0);
      k.in.speed = c.value("speed", 0.0), k.in.heading = c.value("heading", 0.0);
    }
    cmds.push_back(k);
  }
  asv::WalkSupervisor sup(cfg, gait_of(j.value("gait", std::string("wave"))));
  std::vector<asv::LegController> legs;
  for (int leg = 1; leg <= asv::kNumLegs; ++leg) legs.emplace_back(leg);
  asv::DynamicsModel model;
  const long n = std::lround(j.at("duration").get<double>() / cfg.dt);
  std::size_t next = 0;
  asv::DriverInput active;
  active.kind = asv::DriverInput::Kind::Stop;
  double min_static = 1e300, min_zmp = 1e300, peak_foot = 0, f_d1 = 0, f_d2 = 0, tau = 0, friction = 0;
  double p_signed = 0, p_pos = 0, p_abs = 0, peak_pos = 0;
  long static_not_zmp = 0, infeasible = 0, decel = 0, limited = 0, cwv = 0;
  int prev_mask = -1;
  double fr_t = 0.0, fr_fn = 0.0, fr_ft = 0.0, fr_zmp = 0.0;  // where the largest friction is needed
  double fr_acc = 0.0, fr_yaw = 0.0;
  int fr_leg = 0;
  double model_vs_point = 0.0;  // the largest |model ZMP margin - point-mass margin| with the law on
  double t_static = 0, t_zmp = 0;
  for (long k = 1; k <= n; ++k) {
    asv::DriverInput in = active;
    bool reset = false;
    while (next < cmds.size() && cmds[next].t <= (k - 1) * cfg.dt + 1e-9) {
      const asv::DriverInput& c = cmds[next++].in;
      reset = c.kind == asv::DriverInput::Kind::Reset;
      active = asv::clamp_to_driver_ranges(c).input;
      if (reset) active.kind = asv::DriverInput::Kind::Stop;
      in = reset ? c : active;
    }
    const asv::SupervisorTick tk = sup.step(in);
    asv::DynamicsInput d;
    d.dt = cfg.dt;
    d.reset = tk.reset;
    d.pose = tk.pose;
    d.rates = tk.rates;
    for (int leg = 1; leg <= asv::kNumLegs; ++leg) {
      const asv::LegTickResult r = legs[leg - 1].step(asv::leg_tick_command(tk, sup, leg));
      sup.update_leg(leg, r.state, tk.tick);
      d.foot_earth[leg - 1] = r.state.foot_earth;
      d.support[leg - 1] = r.state.sub == asv::SubPhase::Support;
    }
    decel += tk.warn_decel;
    limited += tk.zmp.limited;
    cwv += tk.warn_cwv;
    const double sm = sup.stability_margin();
    const asv::DynamicsEstimate& e = model.step(d);
    const double zm = e.ground.zmp_margin;
    // the law's point-mass margin against the model's, in ticks whose support did not change (the law sees the
    // support of the legs' last reports, the model the one after the tick)
    int mask = 0;
    for (int i = 0; i < asv::kNumLegs; ++i) mask |= d.support[i] ? 1 << i : 0;
    if (cfg.zmp.active() && std::isfinite(zm) && mask == prev_mask && k > 1)
      model_vs_point = std::max(model_vs_point, std::abs(zm - tk.zmp.margin));
    prev_mask = mask;
    if (sm < min_static) min_static = sm, t_static = k * cfg.dt;
    if (zm < min_zmp) min_zmp = zm, t_zmp = k * cfg.dt;
    if (sm > 0.0 && !(zm > 0.0)) {
      ++static_not_zmp;
      std::fprintf(stderr, "%s: t %.2f s: static margin %.3f m, ZMP margin %.3f m, body accel (%.2f, %.2f) m/s^2%s\n",
                   path.c_str(), k * cfg.dt, sm, zm, e.body_accel.x(), e.body_accel.y(),
                   tk.warn_decel ? ", decelerated" : "");
    }
    if (!e.ground.feasible) ++infeasible;
    for (int i = 0; i < asv::kNumLegs; ++i) {
      peak_foot = std::max(peak_foot, e.ground.force[i].norm());
      f_d1 = std::max(f_d1, std::abs(e.legs[i].actuator.x()));
      f_d2 = std::max(f_d2, std::abs(e.legs[i].actuator.y()));
      tau = std::max(tau, std::abs(e.legs[i].actuator.z()));
    }
    for (int i = 0; i < asv::kNumLegs; ++i)
      if (std::isfinite(e.ground.friction[i]) && e.ground.friction[i] > friction) {
        friction = e.ground.friction[i];
        fr_t = k * cfg.dt, fr_leg = i + 1, fr_fn = e.ground.force[i].z(), fr_zmp = zm;
        fr_ft = e.ground.force[i].head<2>().norm();
        fr_acc = e.body_accel.head<2>().norm(), fr_yaw = e.body_ang_accel.z();
      }
    p_signed += e.power_signed, p_pos += e.power_positive, p_abs += e.power_absolute;
    peak_pos = std::max(peak_pos, e.power_positive);
  }
  std::fprintf(stderr,
               "%s: the largest friction needed, %.3f, at t %.2f s by leg %d: normal force %.0f N, tangential %.0f N, "
               "ZMP margin %.3f m, body acceleration %.2f m/s^2, yaw acceleration %.2f rad/s^2\n",
               path.c_str(), friction, fr_t, fr_leg, fr_fn, fr_ft, fr_zmp, fr_acc, fr_yaw);
  std::string name = path.substr(path.find_last_of('/') + 1);
  std::printf(
      "| `%s` | %.1f | %.1f | %.1f | %.2f | %.0f / %.0f / %.0f | %.0f | %.3f | %.3f (%.2f s) | %.3f (%.2f s) | %ld | "
      "%ld | %ld | %ld | %ld | %.3f |\n",
      name.c_str(), peak_foot / 1000.0, f_d1 / 1000.0, f_d2 / 1000.0, tau / 1000.0, p_signed / n, p_pos / n, p_abs / n,
      peak_pos, friction, min_static, t_static, min_zmp, t_zmp, static_not_zmp, infeasible, decel, limited, cwv,
      model_vs_point);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  LawArgs args;
  int first = 1;
  for (; first + 1 < argc && std::string(argv[first]).rfind("--", 0) == 0; first += 2) {
    const std::string o = argv[first], v = argv[first + 1];
    if (o == "--decel-law" && (v == "factors" || v == "zmp")) {
      args.decel_law = v;
    } else if (o == "--stability" && (v == "static" || v == "zmp")) {
      args.stability = v;
    } else if (o == "--zmp-margin-min") {
      args.margin_min = std::stod(v);
    } else {
      std::fprintf(stderr,
                   "asv_bench_dynamics_scenarios: %s %s: not an option (--decel-law factors|zmp, "
                   "--stability static|zmp, --zmp-margin-min M)\n",
                   o.c_str(), v.c_str());
      return 2;
    }
  }
  if (first >= argc) {
    std::fprintf(stderr,
                 "usage: asv_bench_dynamics_scenarios [--decel-law factors|zmp] [--stability static|zmp] "
                 "[--zmp-margin-min M] SCENARIO.json...\n");
    return 2;
  }
  std::printf(
      "| scenario | peak foot force [kN] | peak F_d1 [kN] | peak F_d2 [kN] | peak tau_theta [kN m] | mean power signed "
      "/ "
      "positive / absolute [W] | peak positive power [W] | friction needed | min static margin [m] | min ZMP margin "
      "[m] | ticks statically stable, ZMP not | infeasible ticks | decelerated ticks | ZMP-limited ticks | ticks "
      "outside the working volume | model vs point-mass margin [m] |\n|---|---|---|---|---|---|---|"
      "---|---|---|---|---|---|---|---|---|\n");
  int rc = 0;
  for (int i = first; i < argc; ++i) {
    try {
      rc |= run(argv[i], args);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s\n", argv[i], e.what());
      rc = 2;
    }
  }
  return rc;
}
