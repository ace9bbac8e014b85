// The ZMP-aware deceleration and stability check (asv/zmp_limit.hpp; docs/dynamics.md "A ZMP-aware deceleration").
#include "asv/zmp_limit.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "asv/dynamics.hpp"
#include "asv/foot_trajectory.hpp"
#include "asv/rigid_tree.hpp"
#include "asv/stability.hpp"

namespace asv {

const char* to_string(DecelLaw d) { return d == DecelLaw::Zmp ? "zmp" : "factors"; }
const char* to_string(StabilityCheck s) { return s == StabilityCheck::Zmp ? "zmp" : "static"; }

double model_cg_offset_z() {
  static const double z = [] {
    // the model standing on init.c's feet, the body at its initial pose: its links placed by the inverse dynamics
    DynamicsModel m;
    DynamicsInput in;
    for (int leg = 1; leg <= kNumLegs; ++leg) {
      in.foot_earth[leg - 1] = initial_foot_state(leg).foot_earth;
      in.support[leg - 1] = true;
    }
    m.step(in);
    const RigidTree& t = m.tree();
    double mz = 0.0;
    for (int k = 0; k < t.link_count(); ++k)
      mz += t.link(k).mass * (t.link_origin(k) + t.link_rotation(k) * t.link(k).com).z();
    return mz / t.total_mass() - in.pose.position.z();
  }();
  return z;
}

Eigen::Vector2d point_mass_zmp(const Eigen::Vector2d& cg, const Eigen::Vector2d& accel, double h, double g) {
  return cg - (h / g) * accel;
}

ZmpLimitResult zmp_limit(const ZmpLaw& law, const ZmpLimitInput& in) {
  if (!(in.dt > 0.0)) throw std::invalid_argument("zmp_limit: dt " + std::to_string(in.dt) + " is not > 0");
  if (!(in.cg_height > 0.0))
    throw std::invalid_argument("zmp_limit: the centre of mass's height " + std::to_string(in.cg_height) +
                                " m is not > 0");
  if (!(law.margin_min >= 0.0))
    throw std::invalid_argument("zmp_limit: zmp_margin_min " + std::to_string(law.margin_min) + " m is not >= 0");
  ZmpLimitResult r;
  r.rates = in.rates;
  r.static_margin = stability_margin(in.cg, in.feet);
  r.spare = std::max(0.0, r.static_margin - law.margin_min);
  r.accel_limit = law.gravity * r.spare / in.cg_height;

  // the planned horizontal acceleration of the body centre (earth frame): the change of its earth velocity
  const Vec3 v_new = in.rotation * in.rates.trans;
  const Eigen::Vector2d dv = (v_new - in.prev_earth_velocity).head<2>();
  const Eigen::Vector2d a = dv / in.dt;
  r.accel = a.norm();
  r.planned_margin = stability_margin(point_mass_zmp(in.cg, a, in.cg_height, law.gravity), in.feet);
  r.margin = r.planned_margin;
  r.unstable = law.stability == StabilityCheck::Zmp && r.planned_margin < law.margin_min;

  const bool engage = (law.decel_law == DecelLaw::Zmp && in.slowed) || r.unstable;
  if (!engage || r.accel <= r.accel_limit) return r;
  // scale the tick's change of the horizontal earth velocity down to the limit; the vertical rate stays
  const Eigen::Vector2d dv_lim = dv * (r.accel_limit / r.accel);
  Vec3 v = v_new;
  v.head<2>() = in.prev_earth_velocity.head<2>() + dv_lim;
  const Vec3 body = in.rotation.transpose() * v;
  r.rates.trans.x() = body.x();
  r.rates.trans.y() = body.y();
  r.limited = true;
  r.margin = stability_margin(point_mass_zmp(in.cg, dv_lim / in.dt, in.cg_height, law.gravity), in.feet);
  return r;
}

}  // namespace asv
