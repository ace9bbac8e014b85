// The metrics sink of asv_sim (--metrics FILE.json): the figures of one run of an experiment, computed
// inside the engine from the messages the nodes already publish, so that a sweep writes no per-tick trace
// (docs/reproduction.md, "What a run measures"). It subscribes on the transport like the recorder and
// publishes nothing; without --metrics it does not exist.
//
// The turn starts at the first tick whose active FTL input has a non-zero heading and ends when the body
// has turned 2*pi or after max_turn_s. Three kinds of failure are watched, each for its first occurrence:
//   cwv         a supporting foot outside the working volume in force (BODY_STATE WARN_OUTSIDE_CWV, the
//               con_work_vol.c rule); the foot is named from the leg states the supervisor judged;
//   decel_lock  deceleration (WARN_DECELERATION) active for >= 1 s without a break during the turn, or the
//               mean steering-point speed over the turn below half the command (judged at its end);
//   planning    a skipped sub-phase, the IK out of its domain (WARN_IK_DOMAIN), an FTL touchdown more than
//               1 cm from its foothold, a negative static margin, a non-finite value.
// cwv and planning count from the first tick, decel_lock only during the turn. The strict outcome is the
// first of the three ("fail"), else "decel" if deceleration fired during the turn, else "clean"; the
// thesis's outcome counts planning faults only (the thesis, ch. V: commands outside the envelope "result in
// faults within the foot trajectory planning algorithms"). The run is decided (asv_sim --metrics-stop ends
// it) at the first planning fault or at the end of the turn.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "asv/body_state_t.hpp"
#include "asv/law_state_t.hpp"
#include "asv/lcm_glue.hpp"
#include "asv/leg_state_t.hpp"
#include "asv/scenario.hpp"
#include "asv/types.hpp"
#include "asv/working_volume.hpp"

namespace asv {

struct MetricsOptions {
  WorkingVolumeMode working_volume = WorkingVolumeMode::Constrained;  // the volume in force (warn_cwv's)
  double dt = 0.01;                                                   // the tick [s]
  double max_turn_s = 600.0;                       // the turn ends after this long [s] even short of 2*pi
  double turn_rad = 2.0 * 3.14159265358979323846;  // ... or once the body has turned this much [rad]
  double radius_after_s = 20.0;                    // the radius is taken from this long into the turn [s]
  double circle_min_rad = 0.5;                     // a circle fit needs this yaw change in the window [rad]
  double decel_lock_s = 1.0;                       // continuous deceleration this long fails the run [s]
  double touchdown_tolerance = 0.01;               // FTL touchdown farther than this from its foothold [m]
  double body_length = 3.10;                       // the radius unit: the fore/aft hip distance [m]
};

class MetricsSink {
 public:
  MetricsSink(TransportRef transport, MetricsOptions options);

  // A planning fault, or the end of the turn: nothing later changes the figures.
  bool decided() const { return decided_; }
  // The end of the run (a turn still under way is judged as far as it went). Call before json().
  void close();
  // The figures as one JSON object (docs/reproduction.md lists every key).
  std::string json() const;

  struct Failure {
    bool happened = false;
    std::string kind, detail, phase;  // phase: "straight" or "turn"
    int leg = 0;                      // 0: no single leg
    int64_t tick = 0;
    double t = 0.0, deg = 0.0;     // when, and how far the body had turned by then [deg]
    std::string face;              // cwv: the face of the volume crossed (x_min .. z_max)
    double by = 0.0;               // cwv: how far beyond it [m]
    std::array<double, 3> foot{};  // cwv: the foot in the body frame [m]
  };
  const Failure& strict() const { return strict_; }
  const Failure& planning() const { return planning_; }

 private:
  void on_leg(const leg_state_t& l);
  void on_body(const body_state_t& b);
  void on_run(const body_state_t& b);  // the whole run's figures (kept after the run is decided)
  void on_law(const law_state_t& l);
  Failure make(const char* kind, int leg, const std::string& detail) const;
  void record(Failure& slot, const Failure& f);  // first occurrence into slot, and into strict_
  void end_turn();

  TransportRef lcm_;
  MetricsOptions opt_;
  PerLeg<WorkingVolume> volume_;
  MessageCounters counters_;
  Subscriptions subs_;

  std::array<leg_state_t, 6> leg_{};
  std::array<bool, 6> have_leg_{};
  // a supporting foot outside its volume, by the parity of the leg state's tick (BODY_STATE k carries the
  // judgement of the leg states of tick k-1): that tick (-1: none), how far out [m], the face, the foot
  struct Outside {
    int64_t tick = -1;
    double by = 0.0;
    std::string face;
    double x = 0.0, y = 0.0, z = 0.0;
  };
  std::array<std::array<Outside, 6>, 2> outside_{};
  bool pending_planning_ = false;  // a planning fault seen in a leg state, reported with the next BODY_STATE
  int pending_leg_ = 0;
  std::string pending_detail_;

  int64_t ticks_ = 0, last_tick_ = 0;
  double t_ = 0.0;
  bool ftl_ = false, have_yaw_ = false, nonfinite_ = false;
  double yaw_ = 0.0, yaw_unwrapped_ = 0.0;

  // the turn; its figures (speed, deceleration, radius window) stop at the strict failure
  bool turning_ = false, turn_done_ = false, ended_ = false;
  int64_t turn_ticks_ = 0;
  double turn_t0_ = 0.0, turn_yaw0_ = 0.0, speed_cmd_ = 0.0, heading_cmd_ = 0.0;
  double sp_speed_sum_ = 0.0;  // steering-point speed summed over the turn's ticks [m/s]
  int64_t decel_ticks_ = 0, decel_run_ = 0, decel_run_max_ = 0;
  double min_margin_ = 1e300;
  bool window_ = false;
  double wyaw0_ = 0.0, wx0_ = 0.0, wy0_ = 0.0, px_ = 0.0, py_ = 0.0, path_ = 0.0, wyaw_end_ = 0.0;
  // sums of the algebraic (Kasa) circle fit over the window, about its first point: u, v, z = u^2 + v^2
  double s_n_ = 0, s_x_ = 0, s_y_ = 0, s_xx_ = 0, s_yy_ = 0, s_xy_ = 0, s_z_ = 0, s_xz_ = 0, s_yz_ = 0;
  double radius_m_ = 0.0;
  std::string radius_method_ = "none";

  // the whole run, and since the last change of the driver input (the wave-grid experiment)
  struct Run {
    double min_margin = 1e300, min_margin_after = 1e300, change_t = 0.0;
    int64_t decel_ticks = 0, cwv_ticks = 0, cwv_ticks_after = 0, changes = 0;
    double vx = 0, vy = 0, wz = 0, speed = 0, heading = 0;
    bool stop = true, have = false;
  } run_;
  // the laws (LAW_STATE, only while a law other than the listing's is on): over the turn
  int64_t law_ticks_ = 0, law_turn_ticks_ = 0;
  double law_max_excursion_ = 0.0, law_sum_excursion_ = 0.0, law_min_predicted_ = 1e300;
  bool decided_ = false, closed_ = false;
  Failure strict_, cwv_, decel_, planning_;
};

// The options for a scenario: its working volume and tick; the rest as above.
MetricsOptions metrics_options(const Scenario& sc);

// Closes the sink and writes its JSON to `path`; false (with a message on stderr naming the path) when
// the file cannot be written.
bool write_metrics(MetricsSink& sink, const std::string& path);

}  // namespace asv
