// The metrics sink (metrics_sink.hpp; the rules and every key: docs/reproduction.md).
#include "asv/metrics_sink.hpp"

#include <Eigen/Dense>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "asv/constants.hpp"
#include "asv/steering.hpp"

namespace asv {
namespace {

constexpr double kPi = 3.14159265358979323846;

const char* sub_name(int s) {
  switch (s) {
    case leg_state_t::SUB_SUPPORT:
      return "support";
    case leg_state_t::SUB_LIFTOFF:
      return "lift-off";
    case leg_state_t::SUB_TRANSFER:
      return "transfer";
    case leg_state_t::SUB_PLACEMENT:
      return "placement";
  }
  return "?";
}

template <std::size_t N>
bool all_finite(const double (&v)[N]) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

std::string fmt(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// How far p lies outside [r.min, r.max] along one axis (0 inside), and which face.
void excursion(const Range& r, double p, const char* axis, double& by, std::string& face) {
  if (p < r.min && r.min - p > by) by = r.min - p, face = std::string(axis) + "_min";
  if (p > r.max && p - r.max > by) by = p - r.max, face = std::string(axis) + "_max";
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace

MetricsSink::MetricsSink(TransportRef transport, MetricsOptions options)
    : lcm_(std::move(transport)),
      opt_(options),
      volume_(working_volumes(options.working_volume)),
      subs_(lcm_, counters_) {
  subs_.on<leg_state_t>("LEG_STATE_[1-6]", [this](const leg_state_t& l, const std::string&) { on_leg(l); });
  subs_.on<body_state_t>("BODY_STATE", [this](const body_state_t& b, const std::string&) {
    on_run(b);
    on_body(b);
  });
  subs_.on<law_state_t>("LAW_STATE", [this](const law_state_t& l, const std::string&) { on_law(l); });
}

void MetricsSink::on_run(const body_state_t& b) {
  Run& r = run_;
  const bool changed = !r.have || b.input_stop != r.stop || b.input_vx != r.vx || b.input_vy != r.vy ||
                       b.input_wz != r.wz || b.input_speed != r.speed || b.input_heading != r.heading;
  if (changed && r.have) {
    ++r.changes;
    r.change_t = b.t - b.dt;
    r.min_margin_after = 1e300;
    r.cwv_ticks_after = 0;
  }
  r.have = true;
  r.stop = b.input_stop, r.vx = b.input_vx, r.vy = b.input_vy, r.wz = b.input_wz;
  r.speed = b.input_speed, r.heading = b.input_heading;
  r.min_margin = std::min(r.min_margin, b.stability_margin);
  r.min_margin_after = std::min(r.min_margin_after, b.stability_margin);
  if (b.warnings & body_state_t::WARN_DECELERATION) ++r.decel_ticks;
  if (b.warnings & body_state_t::WARN_OUTSIDE_CWV) ++r.cwv_ticks, ++r.cwv_ticks_after;
}

void MetricsSink::on_law(const law_state_t& l) {
  ++law_ticks_;
  if (std::isfinite(l.predicted_margin)) law_min_predicted_ = std::min(law_min_predicted_, l.predicted_margin);
  // the excursion over the turn, until its strict failure (the LAW_STATE of a tick comes before its BODY_STATE)
  if (turning_ && !strict_.happened && std::isfinite(l.max_excursion)) {
    ++law_turn_ticks_;
    law_sum_excursion_ += l.max_excursion;
    law_max_excursion_ = std::max(law_max_excursion_, l.max_excursion);
  }
}

void MetricsSink::on_leg(const leg_state_t& l) {
  if (l.leg < 1 || l.leg > kNumLegs) return;
  const int i = l.leg - 1;
  const bool had = have_leg_[i];
  const leg_state_t prev = leg_[i];
  leg_[i] = l;
  have_leg_[i] = true;
  if (decided_) return;
  auto planning = [&](const std::string& what) {
    if (pending_planning_) return;
    pending_planning_ = true;
    pending_leg_ = l.leg;
    pending_detail_ = "leg " + std::to_string(l.leg) + ": " + what;
  };
  if (!all_finite(l.foot_earth) || !all_finite(l.foot_body) || !std::isfinite(l.d1) || !std::isfinite(l.d2) ||
      !std::isfinite(l.theta)) {
    nonfinite_ = true;
    planning("a non-finite foot position or joint");
  } else if ((l.warnings & leg_state_t::WARN_IK_DOMAIN) || !l.linkage_closed) {
    planning("the inverse kinematics is out of its domain (the linkage cannot close)");
  } else if (had && l.sub_phase != prev.sub_phase && l.sub_phase != (prev.sub_phase + 1) % 4) {
    planning(std::string("skipped a sub-phase: ") + sub_name(prev.sub_phase) + " -> " + sub_name(l.sub_phase));
  } else if (ftl_ && had && prev.sub_phase != leg_state_t::SUB_SUPPORT && l.sub_phase == leg_state_t::SUB_SUPPORT) {
    const double d = std::hypot(l.foot_earth[0] - l.foothold[0], l.foot_earth[1] - l.foothold[1]);
    if (!(d <= opt_.touchdown_tolerance))
      planning("FTL touchdown " + fmt(d) + " m from its foothold (tolerance " + fmt(opt_.touchdown_tolerance) + " m)");
  }
  // con_work_vol.c's rule per leg, so that the WARN_OUTSIDE_CWV of the next BODY_STATE can name the foot
  Outside& o = outside_[l.tick & 1][i];
  o = Outside{};
  if (l.sub_phase == leg_state_t::SUB_SUPPORT) {
    const WorkingVolume& v = volume_[i];
    double by = 0.0;
    std::string face;
    excursion(v.x, l.foot_body[0], "x", by, face);
    excursion(v.y, l.foot_body[1], "y", by, face);
    excursion(v.z, l.foot_body[2], "z", by, face);
    if (by > 0.0) o = Outside{l.tick, by, face, l.foot_body[0], l.foot_body[1], l.foot_body[2]};
  }
}

MetricsSink::Failure MetricsSink::make(const char* kind, int leg, const std::string& detail) const {
  Failure f;
  f.happened = true;
  f.kind = kind;
  f.leg = leg;
  f.detail = detail;
  f.tick = last_tick_;
  f.t = t_;
  const bool in_turn = turning_ || turn_done_;
  f.phase = in_turn ? "turn" : "straight";
  f.deg = in_turn ? std::abs(yaw_unwrapped_ - turn_yaw0_) * 180.0 / kPi : 0.0;
  return f;
}

void MetricsSink::record(Failure& slot, const Failure& f) {
  if (!slot.happened) slot = f;
  if (!strict_.happened) strict_ = f;
}

void MetricsSink::on_body(const body_state_t& b) {
  if (decided_) return;
  ++ticks_;
  last_tick_ = b.tick;
  t_ = b.t;
  ftl_ = b.gait == 2 || b.gait == body_state_t::GAIT_CREEP;  // GAIT_FTL, or creep: the FTL chain (docs/creep.md)
  if (have_yaw_) {
    yaw_unwrapped_ += wrap_angle(b.euler[2] - yaw_);
  } else {
    yaw_unwrapped_ = b.euler[2];
    have_yaw_ = true;
  }
  yaw_ = b.euler[2];

  const bool heading_input = ftl_ && !b.input_stop && b.input_heading != 0.0 && b.input_speed > 0.0;
  if (!turning_ && !turn_done_ && heading_input) {
    turning_ = true;
    turn_t0_ = b.t - b.dt;  // the turn starts at the beginning of this tick
    turn_yaw0_ = yaw_unwrapped_;
    speed_cmd_ = b.input_speed;
    heading_cmd_ = b.input_heading;
  }

  // planning faults: the leg states of this tick, the body's own values
  std::string planning;
  int planning_leg = 0;
  if (!all_finite(b.position) || !all_finite(b.euler) || !all_finite(b.rates) || std::isnan(b.stability_margin)) {
    nonfinite_ = true;
    planning = "a non-finite body position, attitude, rate or margin";
  } else if (pending_planning_) {
    planning = pending_detail_, planning_leg = pending_leg_;
  } else if (b.warnings & body_state_t::WARN_IK_DOMAIN) {
    planning = "the inverse kinematics is out of its domain (WARN_IK_DOMAIN)";
  } else if (b.stability_margin < 0.0) {
    planning = "negative static stability margin " + fmt(b.stability_margin) + " m";
  }

  if (!cwv_.happened && (b.warnings & body_state_t::WARN_OUTSIDE_CWV)) {
    const auto& judged = outside_[(b.tick - 1) & 1];  // the supervisor judged the previous tick's leg states
    int leg = 0;
    for (int i = 0; i < kNumLegs; ++i)
      if (judged[i].tick == b.tick - 1 && (!leg || judged[i].by > judged[leg - 1].by)) leg = i + 1;
    std::string detail = "a supporting foot outside the working volume";
    Failure f;
    if (leg) {
      const Outside& o = judged[leg - 1];
      detail = "leg " + std::to_string(leg) + " in support at body (" + fmt(o.x) + ", " + fmt(o.y) + ", " + fmt(o.z) +
               ") m, " + fmt(o.by) + " m beyond its " + o.face + " face";
      f = make("cwv", leg, detail);
      f.face = o.face, f.by = o.by, f.foot = {o.x, o.y, o.z};
    } else {
      f = make("cwv", 0, detail);
    }
    record(cwv_, f);
  }

  if (turning_ && !strict_.happened) {
    ++turn_ticks_;
    const double turn_time = b.t - turn_t0_;
    // the steering point: HALFLENGTH ahead of the centre on the body's x axis (steering.c)
    const double vx = b.rates[0], vy = b.rates[1] + b.rates[5] * thesis::kHalfLength;
    sp_speed_sum_ += std::hypot(vx, vy);
    min_margin_ = std::min(min_margin_, b.stability_margin);
    if (b.warnings & body_state_t::WARN_DECELERATION) {
      ++decel_ticks_;
      decel_run_max_ = std::max(decel_run_max_, ++decel_run_);
      if (decel_run_ * b.dt >= opt_.decel_lock_s - 1e-9)
        record(decel_, make("decel_lock", 0,
                            "deceleration active for " + fmt(decel_run_ * b.dt, 2) + " s without a break (limit " +
                                fmt(opt_.decel_lock_s, 2) + " s)"));
    } else {
      decel_run_ = 0;
    }
    if (turn_time >= opt_.radius_after_s - 1e-9) {
      const double x = b.position[0], y = b.position[1];
      if (!window_) {
        window_ = true;
        wx0_ = x, wy0_ = y, wyaw0_ = yaw_unwrapped_, px_ = x, py_ = y;
      }
      path_ += std::hypot(x - px_, y - py_);
      px_ = x, py_ = y;
      wyaw_end_ = yaw_unwrapped_;
      const double u = x - wx0_, v = y - wy0_, z = u * u + v * v;
      s_n_ += 1, s_x_ += u, s_y_ += v, s_xx_ += u * u, s_yy_ += v * v, s_xy_ += u * v;
      s_z_ += z, s_xz_ += u * z, s_yz_ += v * z;
    }
  }

  if (!planning.empty()) {
    record(planning_, make("planning", planning_leg, planning));
    decided_ = true;
  }
  if (turning_ &&
      (std::abs(yaw_unwrapped_ - turn_yaw0_) >= opt_.turn_rad || b.t - turn_t0_ >= opt_.max_turn_s - 1e-9)) {
    turning_ = false;
    turn_done_ = true;
    decided_ = true;
  }
  if (decided_) end_turn();
}

void MetricsSink::end_turn() {
  if (ended_) return;
  ended_ = true;
  // the speed rule, for a turn that went on without another failure
  if (!strict_.happened && turn_ticks_ > 0) {
    const double mean = sp_speed_sum_ / static_cast<double>(turn_ticks_);
    if (mean < 0.5 * speed_cmd_)
      record(decel_, make("decel_lock", 0,
                          "mean steering-point speed over the turn " + fmt(mean) + " m/s, below half the command " +
                              fmt(speed_cmd_) + " m/s"));
  }
  // the radius: the body-centre path from radius_after_s into the turn to its end (or the strict failure);
  // a circle fit when the yaw changed >= circle_min_rad over it, else path length / yaw change
  radius_m_ = std::nan("");
  radius_method_ = "none";
  if (window_ && s_n_ >= 3) {
    const double dyaw = std::abs(wyaw_end_ - wyaw0_);
    if (dyaw >= opt_.circle_min_rad) {
      Eigen::Matrix3d a;
      a << s_xx_, s_xy_, s_x_, s_xy_, s_yy_, s_y_, s_x_, s_y_, s_n_;
      const Eigen::Vector3d d = a.colPivHouseholderQr().solve(Eigen::Vector3d(-s_xz_, -s_yz_, -s_z_));
      const double r2 = 0.25 * (d[0] * d[0] + d[1] * d[1]) - d[2];
      radius_m_ = r2 > 0.0 ? std::sqrt(r2) : std::nan("");
      radius_method_ = "circle";
    } else {
      radius_m_ = dyaw > 0.0 ? path_ / dyaw : std::numeric_limits<double>::infinity();
      radius_method_ = "arc";
    }
  }
}

void MetricsSink::close() {
  if (closed_) return;
  closed_ = true;
  end_turn();
}

namespace {
nlohmann::json failure_json(const MetricsSink::Failure& f) {
  if (!f.happened) return nullptr;
  nlohmann::json j = {{"kind", f.kind},    {"leg", f.leg ? nlohmann::json(f.leg) : nlohmann::json(nullptr)},
                      {"deg", f.deg},      {"t", f.t},
                      {"tick", f.tick},    {"phase", f.phase},
                      {"detail", f.detail}};
  if (!f.face.empty()) j["face"] = f.face, j["by_m"] = f.by, j["foot_body"] = f.foot;
  return j;
}
}  // namespace

std::string MetricsSink::json() const {
  nlohmann::json j;
  const bool turned = turn_ticks_ > 0 || turning_ || turn_done_;
  std::string outcome = strict_.happened ? "fail" : (decel_ticks_ > 0 ? "decel" : "clean");
  if (!strict_.happened && !turn_done_) outcome = turned ? "incomplete" : "no_turn";
  const nlohmann::json null;
  j["outcome"] = outcome;
  j["fail_kind"] = strict_.happened ? nlohmann::json(strict_.kind) : null;
  j["fail_leg"] = strict_.happened && strict_.leg ? nlohmann::json(strict_.leg) : null;
  j["fail_deg"] = strict_.happened ? nlohmann::json(strict_.deg) : null;
  j["fail_phase"] = strict_.happened ? nlohmann::json(strict_.phase) : null;
  j["fail_t"] = strict_.happened ? nlohmann::json(strict_.t) : null;
  j["fail_detail"] = strict_.happened ? nlohmann::json(strict_.detail) : null;
  // the thesis's definition: planning faults only
  std::string thesis = planning_.happened ? "fail" : (turn_done_ ? "stable" : (turned ? "incomplete" : "no_turn"));
  j["thesis_outcome"] = thesis;
  j["failures"] = {
      {"cwv", failure_json(cwv_)}, {"decel_lock", failure_json(decel_)}, {"planning", failure_json(planning_)}};
  j["radius_m"] = number_or_null(radius_m_);
  j["radius_L"] = number_or_null(radius_m_ / opt_.body_length);
  j["radius_infinite"] = std::isinf(radius_m_);
  j["radius_method"] = radius_method_;
  j["decel_duty"] = turn_ticks_ ? nlohmann::json(static_cast<double>(decel_ticks_) / turn_ticks_) : null;
  j["decel_max_run_s"] = decel_run_max_ * opt_.dt;
  j["mean_sp_speed"] = turn_ticks_ ? nlohmann::json(sp_speed_sum_ / turn_ticks_) : null;
  j["min_margin_turn"] = turn_ticks_ ? number_or_null(min_margin_) : null;
  j["turn_start_t"] = turned ? nlohmann::json(turn_t0_) : null;
  j["turn_complete"] = turn_done_;
  j["turned_deg"] = turned ? nlohmann::json(std::abs(yaw_unwrapped_ - turn_yaw0_) * 180.0 / kPi) : null;
  j["speed_cmd"] = speed_cmd_;
  j["heading_cmd"] = heading_cmd_;
  j["ticks"] = ticks_;
  j["t_end"] = t_;
  j["nonfinite"] = nonfinite_;
  // the whole run, and since the last change of the driver input (the wave-grid experiment)
  j["run_min_margin"] = run_.have ? number_or_null(run_.min_margin) : null;
  j["run_decel_ticks"] = run_.decel_ticks;
  j["run_cwv_ticks"] = run_.cwv_ticks;
  j["input_changes"] = run_.changes;
  j["last_change_t"] = run_.changes ? nlohmann::json(run_.change_t) : null;
  j["min_margin_after_change"] = run_.changes ? number_or_null(run_.min_margin_after) : null;
  j["cwv_ticks_after_change"] = run_.changes ? nlohmann::json(run_.cwv_ticks_after) : null;
  // the laws (docs/reproduction.md "The laws"): null without LAW_STATE
  j["law_ticks"] = law_ticks_;
  j["law_max_excursion_turn"] = law_turn_ticks_ ? nlohmann::json(law_max_excursion_) : null;
  j["law_mean_excursion_turn"] = law_turn_ticks_ ? nlohmann::json(law_sum_excursion_ / law_turn_ticks_) : null;
  j["law_min_predicted_margin"] = law_min_predicted_ < 1e299 ? nlohmann::json(law_min_predicted_) : null;
  return j.dump(2);
}

MetricsOptions metrics_options(const Scenario& sc) {
  MetricsOptions o;
  o.working_volume = sc.working_volume;
  o.dt = sc.dt;
  return o;
}

bool write_metrics(MetricsSink& sink, const std::string& path) {
  sink.close();
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (f) f << sink.json() << "\n";
  if (!f) {
    std::fprintf(stderr, "asv_sim: %s: cannot write the metrics: %s\n", path.c_str(), std::strerror(errno));
    return false;
  }
  return true;
}

}  // namespace asv
