// The feet on a terrain (docs/terrain.md "The controller on terrain"): working volumes on a slope, the foothold
// search on the elevation map, and the foot trajectory that touches down by contact.
#include "asv/terrain_footing.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "asv/body_motion.hpp"
#include "asv/foothold_selection.hpp"
#include "asv/leg_phase.hpp"
#include "asv/support_plane.hpp"

namespace asv {

// ------------------------------------------------------------------------------ working volumes on a slope

Vec3 slope_volume_shift(const Mat4& h, double center_z) {
  // gravity's direction in the body frame: R^T (0, 0, -1) = -(third row of R)
  const Vec3 g(-h(2, 0), -h(2, 1), -h(2, 2));
  if (!(g.z() < -1e-6)) return Vec3::Zero();  // the body on its side: no meaningful shift
  const double sx = std::clamp(center_z * g.x() / g.z(), -kMaxVolumeShift, kMaxVolumeShift);
  const double sy = std::clamp(center_z * g.y() / g.z(), -kMaxVolumeShift, kMaxVolumeShift);
  return Vec3(sx, sy, 0.0);
}

WorkingVolume shifted_volume(const WorkingVolume& v, const Vec3& d) {
  auto move = [](const Range& r, double by) { return Range{r.min + by, r.max + by, r.center + by}; };
  return WorkingVolume{move(v.x, d.x()), move(v.y, d.y()), move(v.z, d.z())};
}

PerLeg<WorkingVolume> slope_volumes(const PerLeg<WorkingVolume>& v, const Mat4& h) {
  const Vec3 d = slope_volume_shift(h);
  PerLeg<WorkingVolume> out;
  for (int i = 0; i < kNumLegs; ++i) out[i] = shifted_volume(v[i], d);
  return out;
}

// ------------------------------------------------------------------------------ the foothold search

FootholdQuality foothold_quality(const ElevationMap& map, double x, double y, const FootholdSearchConfig& c) {
  FootholdQuality q;
  const double cell = map.config().cell;
  const int64_t i0 = static_cast<int64_t>(std::floor(x / cell)), j0 = static_cast<int64_t>(std::floor(y / cell));
  const int w = std::max(0, c.window);
  std::vector<Vec3> pts;
  pts.reserve(static_cast<std::size_t>((2 * w + 1) * (2 * w + 1)));
  for (int dj = -w; dj <= w; ++dj)
    for (int di = -w; di <= w; ++di) {
      const double cx = (static_cast<double>(i0 + di) + 0.5) * cell, cy = (static_cast<double>(j0 + dj) + 0.5) * cell;
      if (auto m = map.cell_at(cx, cy)) pts.emplace_back(cx, cy, m->height);
    }
  q.cells = static_cast<int>(pts.size());
  q.known = q.cells == (2 * w + 1) * (2 * w + 1);
  if (!q.known) return q;
  if (pts.size() == 1) {  // window 0: the cell alone
    q.height = pts[0].z();
    q.acceptable = true;
    return q;
  }
  const std::optional<SupportPlane> p = fit_support_plane(pts);
  if (!p) return q;
  auto plane_z = [&](double px, double py) { return -(p->a * px + p->b * py + p->d) / p->c; };
  for (const Vec3& v : pts) q.residual = std::max(q.residual, std::abs(v.z() - plane_z(v.x(), v.y())));
  q.slope = std::acos(std::clamp(p->c, -1.0, 1.0));
  q.height = plane_z(x, y);
  q.acceptable = q.residual <= c.max_residual && q.slope <= c.max_slope;
  return q;
}

FootholdProbe search_foothold(const ElevationMap& map, const Vec3& nominal, double fallback_z,
                              const FootholdSearchConfig& c, const std::function<bool(const Vec3&)>& admissible) {
  FootholdProbe r;
  const auto here = map.cell_at(nominal.x(), nominal.y());
  r.nominal = Vec3(nominal.x(), nominal.y(), here ? here->height : fallback_z);
  r.chosen = r.nominal;
  // the nominal point itself
  FootholdQuality q = foothold_quality(map, nominal.x(), nominal.y(), c);
  ++r.candidates;
  if (q.acceptable) {
    r.found = true;
    r.quality = q;
    r.chosen.z() = q.height;
    return r;
  }
  r.quality = q;
  // the cells within the radius, nearest first
  const double cell = map.config().cell;
  const int64_t i0 = static_cast<int64_t>(std::floor(nominal.x() / cell));
  const int64_t j0 = static_cast<int64_t>(std::floor(nominal.y() / cell));
  const int n = static_cast<int>(std::ceil(c.radius / cell)) + 1;
  struct Cand {
    double d;
    int dj, di;
    Vec3 p;
  };
  std::vector<Cand> cands;
  for (int dj = -n; dj <= n; ++dj)
    for (int di = -n; di <= n; ++di) {
      const Vec3 p((static_cast<double>(i0 + di) + 0.5) * cell, (static_cast<double>(j0 + dj) + 0.5) * cell, 0.0);
      const double d = std::hypot(p.x() - nominal.x(), p.y() - nominal.y());
      if (d <= c.radius) cands.push_back({d, dj, di, p});
    }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
    if (a.d != b.d) return a.d < b.d;
    if (a.dj != b.dj) return a.dj < b.dj;
    return a.di < b.di;
  });
  // the least bad known point so far (none acceptable: the smallest residual of a fully known window)
  std::optional<std::pair<Vec3, FootholdQuality>> best;
  if (q.known) best.emplace(Vec3(nominal.x(), nominal.y(), q.height), q);
  for (const Cand& k : cands) {
    const FootholdQuality kq = foothold_quality(map, k.p.x(), k.p.y(), c);
    // the reach at the point's own height (on a slope the body frame's x, y depend on it)
    if (admissible && !admissible(Vec3(k.p.x(), k.p.y(), kq.known ? kq.height : r.nominal.z()))) continue;
    ++r.candidates;
    if (!kq.acceptable) {
      if (kq.known && (!best || kq.residual < best->second.residual))
        best.emplace(Vec3(k.p.x(), k.p.y(), kq.height), kq);
      continue;
    }
    r.found = true;
    r.quality = kq;
    r.chosen = Vec3(k.p.x(), k.p.y(), kq.height);
    return r;
  }
  if (best) r.chosen = best->first, r.quality = best->second;
  return r;
}

// ------------------------------------------------------------------------------ the trajectory

namespace {

// a foot that came down by contact: its target is where it stands and fh has its height (the state says so, so that
// a leg rebuilt from its echo knows it)
bool landed(const FootState& s) { return s.target == s.foot_earth && s.foothold.z() == s.foot_earth.z(); }

// The body transform after `tau` more seconds at the current rates: the body-frame translation v·tau and the turn
// wz·tau about its z axis (the regulated rates are left out).
Mat4 predicted_h(const Mat4& h, const BodyRates& r, double tau) {
  Mat4 m = Mat4::Identity();
  const double yaw = r.rot.z() * tau;
  m(0, 0) = std::cos(yaw), m(0, 1) = -std::sin(yaw), m(1, 0) = std::sin(yaw), m(1, 1) = std::cos(yaw);
  m(0, 3) = r.trans.x() * tau, m(1, 3) = r.trans.y() * tau;
  return h * m;
}

}  // namespace

FootState terrain_foot_trajectory(int leg, const FootState& prev, const FootTickInput& in, const TerrainFootInput& tf,
                                  TerrainFootReport* report) {
  using thesis::kBeginPlacePhase;
  using thesis::kFootLiftHeight;
  TerrainFootReport local;
  TerrainFootReport& rep = report ? *report : local;
  rep = TerrainFootReport{};
  FootState s = prev;
  const double trans_time = (1.0 - in.beta) * std::abs(in.period);
  const SubPhaseOf sp = sub_phase_of(in.phase, in.period, in.beta);
  const bool first = sp.sub != prev.sub;
  const double tp = sp.transfer_phase;
  s.sub = sp.sub;

  // the plant's contact of the previous tick stops a foot that was coming down where the ground stopped it
  if (prev.sub == SubPhase::Placement && tf.contact && !landed(prev)) {
    rep.expected_z = prev.foothold.z();
    s.foot_earth.z() = prev.foot_earth.z() - tf.clearance;
    s.foothold.z() = s.foot_earth.z();
    s.target = s.foot_earth;
    rep.touched_down = true;
    rep.foot = s.foot_earth;
  }

  auto probe = [&](const Vec3& nominal, const std::function<bool(const Vec3&)>& admissible) {
    // where the map is unknown the nominal point's own height: on the body's ground plane (the body is kept parallel
    // to the support plane at H0, so that is the support plane extended)
    const ElevationMap none;  // no map yet: every cell unknown
    const FootholdProbe p = search_foothold(tf.map ? *tf.map : none, nominal, nominal.z(), tf.search, admissible);
    rep.probe = p;
    return p.chosen;
  };

  switch (sp.sub) {
    case SubPhase::Support:
      if (first && prev.sub == SubPhase::Placement && !landed(s)) {  // no ground down to the search depth
        rep.fault = true;
        rep.expected_z = s.foothold.z();
        rep.foot = s.foot_earth;
      }
      break;
    case SubPhase::Liftoff:
      liftoff_step(s, first, trans_time, tp, in.dt);
      break;
    case SubPhase::Transfer: {
      const double fwd_time = trans_time * (kBeginPlacePhase - tp);
      if (in.gait == Gait::Ftl) {
        if (first && !stands_on_foothold(s)) {
          s.target = s.foothold;  // the step a containment interrupted goes on to the same fh
        } else if (first) {
          s.old_foothold = s.foothold;
          if (is_front(leg)) {
            // the listing's point, moved with the volumes on a slope; searched along the track (at most
            // kFtlLateralSearch across it: a foothold moved sideways turns the body through the steering law's
            // centroid, steering.c)
            const Vec3 nominal =
                transform_point(in.h, ftl_front_foothold_body(leg, in.rates) + slope_volume_shift(in.h));
            const Vec3 across = in.h.block<3, 1>(0, 1);
            s.foothold = probe(nominal, [&nominal, &across](const Vec3& p) {
              return std::abs((p - nominal).head<2>().dot(across.head<2>())) <= kFtlLateralSearch;
            });
          } else {
            s.foothold = in.follow_target;  // oldfh of the leg ahead, at the height it stood
          }
          s.target = s.foothold;
        }
      } else {
        const Mat4 hp = predicted_h(in.h, in.rates, std::max(0.0, fwd_time));
        // the listing's touchdown point at the volume's centre height, from the body's motion over the ground
        // alone: its x, y rates and yaw rate. The regulated rates (vertical, roll and pitch: the attitude and altitude
        // regulation settling onto a new support plane) say nothing of where the ground is, and through the
        // listing's rule (the nearest face along the centre point's velocity, z included) they would pull the
        // touchdown towards the volume's centre, leaving the foot a short stroke (on steps: the body's pitch rate
        // as a tripod changes tread)
        BodyRates over_ground;
        over_ground.trans = Vec3(in.rates.trans.x(), in.rates.trans.y(), 0.0);
        over_ground.rot = Vec3(0.0, 0.0, in.rates.rot.z());
        Vec3 touchdown = wave_touchdown_body(in.cwv, over_ground);
        touchdown.z() = in.cwv.z.center;
        const Vec3 nominal = transform_point(hp, touchdown);
        if (first) s.old_foothold = s.foothold;
        const Mat4 inv = inverse_transform(hp);
        const WorkingVolume& v = in.cwv;
        auto reachable = [&inv, &v](const Vec3& p) {  // inside the volume at the predicted touchdown pose
          const Vec3 b = transform_point(inv, p);
          return v.x.contains(b.x()) && v.y.contains(b.y());
        };
        if (first || !reachable(s.foothold)) s.foothold = probe(nominal, reachable);
        s.target = s.foothold;
      }
      // up to FOOTLIFTHEIGHT above fh if that is higher than the foot (a step up), else at the lift-off height
      s.target.z() = std::max(s.foot_earth.z(), s.foothold.z() + kFootLiftHeight);
      s.foot_earth.x() = approach(s.foot_earth.x(), s.target.x(), in.dt, fwd_time);
      s.foot_earth.y() = approach(s.foot_earth.y(), s.target.y(), in.dt, fwd_time);
      s.foot_earth.z() = approach(s.foot_earth.z(), s.target.z(), in.dt, fwd_time);
      break;
    }
    case SubPhase::Placement: {
      if (first) {
        // where the map does not know fh's window the expected height is a guess (the support plane extended): the
        // foot looks deeper for the ground
        const bool known = tf.map && foothold_quality(*tf.map, s.foothold.x(), s.foothold.y(), tf.search).known;
        const double depth = known ? tf.search_depth : std::max(tf.search_depth, tf.unknown_search_depth);
        s.target = Vec3(s.foot_earth.x(), s.foot_earth.y(), s.foothold.z() - depth);
      }
      if (!landed(s)) {
        const double place_time = trans_time * (1.0 - tp);
        const double expected = s.foothold.z();
        double z = approach(s.foot_earth.z(), s.target.z(), in.dt, place_time);
        if (s.foot_earth.z() > expected + 1e-9 && z < expected) z = expected;  // one tick at the expected height
        s.foot_earth.z() = z;
      }
      break;
    }
  }
  s.foot_body = transform_point(in.invh, s.foot_earth);
  return s;
}

FootState terrain_hold_trajectory(const FootState& prev, const FootTickInput& in, double speed,
                                  const TerrainFootInput& tf) {
  FootTickInput h = in;
  if (prev.sub != SubPhase::Support && tf.contact)
    h.ground_z = prev.foot_earth.z() - tf.clearance;  // on the ground: it stands where the ground is
  else
    h.ground_z = prev.foothold.z() - tf.search_depth;
  return hold_trajectory(prev, h, speed);
}

}  // namespace asv
