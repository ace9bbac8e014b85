// asv_display: the ASV rendered off-screen (OSMesa) with the thesis's panels (docs/display.md).
// Live over LCM (realtime: the newest state, skipped frames counted; --lockstep: every frame due at a
// tick is rendered before TICK_ACK), or offline from an LCM log (--from-log). Frames show simulation
// instants: frame i (1 .. round(D*fps)) shows the tick nearest to i/fps s.
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "asv/input_checks.hpp"
#include "asv/cli.hpp"
#include "asv/render/image_io.hpp"
#include "asv/render/renderer.hpp"
#include "asv/render/terrain_scene.hpp"
#include "asv/scenario.hpp"
#include "asv/dynamics_t.hpp"
#include "asv/plant_state_t.hpp"
#include "asv/messages.hpp"

using namespace asv;
using namespace asv::render;

namespace {

struct Options {
  std::string size = "1280x720", view = "chase";
  std::string png_dir, mp4, latest, from_log, frame_info;
  std::string free_eye, free_target;
  double fps = 30.0;
  bool lockstep = false, footholds = false, support = false, volumes = false;
  bool no_panels = false, no_shadows = false, quiet = false, keep_running = false;
  bool commanded_pose = false;  // ignore PLANT_STATE: the vehicle at the supervisor's pose, as without the plant
  bool forces = false;          // with DYNAMICS: the ZMP, the feet's forces, the actuator-load panel
  std::string scenario;         // the run's scenario: its "terrain" drawn as the ground (docs/display.md "Terrain")
  std::string map = "off";      // the elevation map overlay: off, height or sigma
  bool scan = false, support_plane = false, probes = false;
  std::string preset = "veryfast";
  int crf = 20, png_level = 3;
};

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

bool parse_size(const std::string& s, int& w, int& h) {
  char x = 0;
  std::istringstream in(s);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || !in.eof()) return false;
  return w >= 16 && h >= 16 && w <= 8192 && h <= 8192;
}

bool parse_vec3(const std::string& s, Vec3& v) {
  double a, b, c;
  char k1, k2;
  std::istringstream in(s);
  if (!(in >> a >> k1 >> b >> k2 >> c) || k1 != ',' || k2 != ',') return false;
  v = Vec3(a, b, c);
  return true;
}

// Where the frames go.
class Outputs {
 public:
  Outputs(const Options& o, int w, int h, const std::string& me) : o_(o), w_(w), h_(h), me_(me) {
    if (!o.mp4.empty()) mp4_ = std::make_unique<FfmpegWriter>(o.mp4, w, h, o.fps, o.preset, o.crf);
    if (!o.frame_info.empty()) {
      info_.open(o.frame_info);
      if (!info_) throw std::runtime_error(o.frame_info + ": cannot write");
    }
  }
  // Frame `i` showing `s`, rendered as `img`. `copies` > 1: realtime skipped frames, repeated in the
  // MP4 so that it keeps true speed.
  void emit(int64_t i, const uint8_t* img, const SceneState& s, const Renderer& r, int copies = 1) {
    if (!o_.png_dir.empty()) {
      char name[64];
      std::snprintf(name, sizeof name, "/frame_%06lld.png", static_cast<long long>(i));
      write_png(o_.png_dir + name, img, w_, h_, o_.png_level);
    }
    if (mp4_)
      for (int c = 0; c < copies; ++c) mp4_->write(img);
    if (!o_.latest.empty()) write_png_atomic(o_.latest, img, w_, h_, 1);
    if (info_.is_open()) {
      const Camera cam = r.camera(s);
      const Mat4 vp = cam.view_projection();
      nlohmann::json j;
      j["frame"] = i;
      j["tick"] = s.body.tick;
      j["t"] = s.body.t;
      j["warnings"] = s.body.warnings;
      j["width"] = w_;
      j["height"] = h_;
      std::vector<double> m(vp.data(), vp.data() + 16);  // column-major
      j["view_projection"] = m;
      j["eye"] = {cam.eye.x(), cam.eye.y(), cam.eye.z()};
      j["foot_pad_radius"] = kFootPadRadius;
      const Layout& l = r.layout();
      auto rj = [](const Rect& x) { return std::vector<int>{x.x, x.y, x.w, x.h}; };
      j["warn_cwv"] = rj(l.warn_cwv);
      j["warn_decel"] = rj(l.warn_decel);
      if (s.plant && r.options().true_pose) {  // the drawn pose (PLANT_STATE) and the ghost's (BODY_STATE)
        const plant_state_t& p = *s.plant;
        j["plant_tick"] = p.tick;
        j["plant_position"] = {p.position[0], p.position[1], p.position[2]};
        j["plant_euler"] = {p.euler[0], p.euler[1], p.euler[2]};
        j["body_position"] = {s.body.position[0], s.body.position[1], s.body.position[2]};
        j["body_euler"] = {s.body.euler[0], s.body.euler[1], s.body.euler[2]};
      }
      info_ << j.dump() << "\n";
    }
    ++written_;
  }
  // Returns false on an encoder failure.
  bool close() {
    bool ok = true;
    if (mp4_) {
      const int rc = mp4_->close();
      if (rc != 0) {
        log_line(me_, o_.mp4 + ": ffmpeg exited with status " + std::to_string(rc));
        ok = false;
      }
    }
    if (info_.is_open()) info_.close();
    return ok;
  }
  int64_t written() const { return written_; }

 private:
  const Options& o_;
  int w_, h_;
  std::string me_;
  std::unique_ptr<FfmpegWriter> mp4_;
  std::ofstream info_;
  int64_t written_ = 0;
};

struct Stats {
  int64_t frames = 0, skipped = 0, renders = 0;
  double render_s = 0.0;
};

const uint8_t* timed_render(Renderer& r, const SceneState& s, Stats& st) {
  const double t0 = now_s();
  const uint8_t* img = r.render(s);
  st.render_s += now_s() - t0;
  ++st.renders;
  return img;
}

// The per-tick messages of a log on one channel, by (run, tick): a run starts over where a BODY_STATE's tick is not
// after the one before (a reset). PLANT_STATE k (asv_sim --plant mujoco) follows BODY_STATE k in a log, after the
// tick's LEG_STATEs; DYNAMICS k (--dynamics; docs/dynamics.md) comes before it, so one of those whose tick is not
// after the last BODY_STATE's belongs to the next run. The offline display reads them first and draws tick k with
// its own messages.
template <class T>
using TickMessages = std::map<std::pair<int, int64_t>, T>;

template <class T>
TickMessages<T> read_tick_messages(const std::string& path, const std::string& channel, bool before_body_state) {
  TickMessages<T> out;
  lcm::LogFile log(path, "r");
  int run = 0;
  int64_t last = -1;
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (ev->channel == "BODY_STATE") {
      body_state_t b;
      if (b.decode(ev->data, 0, ev->datalen) != ev->datalen) continue;
      if (last >= 0 && b.tick <= last) ++run;
      last = b.tick;
    } else if (ev->channel == channel) {
      T m;
      if (m.decode(ev->data, 0, ev->datalen) != ev->datalen) continue;
      const bool next_run = before_body_state && last >= 0 && m.tick <= last;
      out[{next_run ? run + 1 : run, m.tick}] = m;
    }
  }
  return out;
}
using PlantStates = TickMessages<plant_state_t>;
using DynamicsStates = TickMessages<dynamics_t>;

// Offline: every frame of the log's run, in order.
int from_log(const Options& o, Renderer& r, Outputs& out, Stats& st, const std::string& me, TerrainScene& terrain) {
  const PlantStates plant =
      o.commanded_pose ? PlantStates{} : read_tick_messages<plant_state_t>(o.from_log, "PLANT_STATE", false);
  const DynamicsStates dynamics =
      o.forces ? read_tick_messages<dynamics_t>(o.from_log, "DYNAMICS", true) : DynamicsStates{};
  if (o.forces && dynamics.empty()) {
    log_line(me, "--forces: " + o.from_log +
                     " has no DYNAMICS; record the run with --dynamics (or the scenario key "
                     "\"dynamics\": true)");
    return 2;
  }
  int run = 0;
  int64_t last_body = -1;
  lcm::LogFile log(o.from_log, "r");
  FILE* fp = log.getFilePtr();
  long size = 0;
  if (fp && std::fseek(fp, 0, SEEK_END) == 0) size = std::ftell(fp), std::fseek(fp, 0, SEEK_SET);
  int64_t next_frame = 1, total = -1;
  double dt = 0.0;
  const bool tty = ::isatty(2);
  double last_bar = 0.0;
  auto bar = [&](bool final) {
    if (o.quiet) return;
    const double t = now_s();
    if (!final && t - last_bar < (tty ? 0.2 : 5.0)) return;
    last_bar = t;
    const long pos = fp ? std::ftell(fp) : 0;
    const double f = final ? 1.0 : (size > 0 ? std::min(1.0, double(pos) / double(size)) : 0.0);
    const int n = int(f * 30);
    std::string b(size_t(n), '#');
    b.resize(30, '.');
    std::fprintf(stderr, "%s[%s] rendering [%s] %3d%%  frame %lld%s", tty ? "\r" : "", me.c_str(), b.c_str(),
                 int(f * 100), static_cast<long long>(next_frame - 1), (tty && !final) ? "" : "\n");
    std::fflush(stderr);
  };
  std::string error;
  SceneAssembler asmb([&](const SceneState& tick_state) {
    const SceneState* sp = &tick_state;
    SceneState with_plant;
    if (const auto it = plant.find({run, tick_state.body.tick}); it != plant.end()) {
      with_plant = tick_state;
      with_plant.plant = it->second;
      sp = &with_plant;
    }
    if (const auto it = dynamics.find({run, tick_state.body.tick}); it != dynamics.end()) {
      if (sp != &with_plant) with_plant = tick_state;
      with_plant.dynamics = it->second;
      sp = &with_plant;
    }
    if (sp != &with_plant) {
      with_plant = tick_state;
      sp = &with_plant;
    }
    with_plant.terrain = &terrain;  // the ground as the display knows it at this tick
    const SceneState& s = *sp;
    if (dt <= 0.0) {
      dt = s.body.dt > 0 ? s.body.dt : 0.01;
      if (s.body.run_ticks > 0) total = frame_count(s.body.run_ticks * dt, o.fps);
    }
    const uint8_t* img = nullptr;
    while ((total < 0 || next_frame <= total) && frame_tick(next_frame, o.fps, dt) <= s.body.tick) {
      if (!img) img = timed_render(r, s, st);
      out.emit(next_frame, img, s, r);
      ++next_frame;
      ++st.frames;
    }
    bar(false);
  });
  int64_t events = 0, bodies = 0;
  while (!stop_requested()) {
    const lcm::LogEvent* ev = log.readNextEvent();
    if (!ev) break;
    ++events;
    const std::string& ch = ev->channel;
    auto decode = [&](auto& msg) { return msg.decode(ev->data, 0, ev->datalen) == ev->datalen; };
    try {
      if (ch == "BODY_STATE") {
        body_state_t b;
        if (decode(b)) {
          terrain.body(b);         // (a scan tick's pose, before its frame)
          ++bodies, asmb.body(b);  // (may finish the tick before: still of the run before a reset)
          if (last_body >= 0 && b.tick <= last_body) ++run;
          last_body = b.tick;
        }
      } else if (ch.rfind("LEG_STATE_", 0) == 0) {
        leg_state_t l;
        if (decode(l)) asmb.leg(l);
      } else if (ch == "EVENT") {
        event_t e;
        if (decode(e)) asmb.event(e);
      } else if (ch == "DRIVER_COMMAND") {
        driver_command_t d;
        if (decode(d)) asmb.driver(d);
      } else if (ch == "TERRAIN_TILE") {
        terrain_tile_t t;
        if (decode(t)) terrain.tile(t);
      } else if (ch == "FOOTHOLD_PROBE") {
        foothold_probe_t p;
        if (decode(p)) terrain.probe(p);
      }
    } catch (const std::runtime_error& e) {
      error = e.what();
      break;
    } catch (...) {
      // a malformed message: skipped
    }
  }
  bar(true);
  if (!error.empty()) {
    log_line(me, error);
    return 1;
  }
  if (stop_requested()) log_line(me, "interrupted: the video holds the frames rendered so far");
  if (bodies == 0) {
    log_line(me, o.from_log + ": the log has no BODY_STATE messages (" + std::to_string(events) +
                     " events): nothing to render");
    return 2;
  }
  if (total > 0 && next_frame <= total)
    log_line(me, "the log ends at tick " + std::to_string(asmb.last_tick()) + " before the run's end: " +
                     std::to_string(next_frame - 1) + " of " + std::to_string(total) + " frames");
  return 0;
}

// Live over LCM.
int live(const Options& o, const CommonOptions& common, Renderer& r, Outputs& out, Stats& st, TerrainScene& terrain) {
  const std::string& me = common.name;
  lcm::LCM lcm(common.lcm_url);
  if (!lcm.good()) {
    log_line(me, "cannot open LCM at " + common.lcm_url);
    return 1;
  }
  MessageCounters counters;
  Subscriptions subs(lcm, counters);
  HeartbeatPublisher hb(lcm, me, &counters);
  bool finished = false;
  int64_t next_frame = 1, total = -1;
  double dt = 0.0;
  std::optional<SceneState> newest;  // realtime: the newest complete tick, not rendered yet
  std::string error;
  // DYNAMICS k comes before BODY_STATE k (docs/dynamics.md): the last few by tick, tick k drawn with its own
  std::map<int64_t, dynamics_t> dynamics;
  int64_t dynamics_heard = 0;
  auto with_terrain = [&](const SceneState& in) {
    SceneState s = in;
    s.terrain = &terrain;
    if (o.forces)
      if (const auto it = dynamics.find(s.body.tick); it != dynamics.end()) s.dynamics = it->second;
    return s;
  };
  auto setup = [&](const SceneState& s) {
    if (dt <= 0.0) {
      dt = s.body.dt > 0 ? s.body.dt : 0.01;
      if (s.body.run_ticks > 0) total = frame_count(s.body.run_ticks * dt, o.fps);
    }
  };
  SceneAssembler asmb(
      [&](const SceneState& tick_state) {
        const SceneState s = with_terrain(tick_state);
        setup(s);
        if (!o.lockstep) {
          newest = s;
          return;
        }
        try {
          const uint8_t* img = nullptr;
          while ((total < 0 || next_frame <= total) && frame_tick(next_frame, o.fps, dt) <= s.body.tick) {
            if (!img) img = timed_render(r, s, st);
            out.emit(next_frame, img, s, r);
            ++next_frame;
            ++st.frames;
          }
        } catch (const std::exception& e) {
          error = e.what();
        }
        hb.set_tick(s.body.tick);
        publish(lcm, "TICK_ACK", make_tick_ack(s.body.tick, me, wall_clock_us()));
      },
      !o.lockstep);
  // hostile input is refused by content (input_checks.hpp; docs/security.md): a forged EVENT is
  // neither shown nor ends the display
  TickStreamGuard guard(counters);
  subs.on<body_state_t>("BODY_STATE", [&](const body_state_t& b, const std::string&) {
    if (guard.body(b, wall_clock_us())) {
      terrain.body(b);  // (a scan tick's pose, before its frame)
      asmb.body(b);
    }
  });
  // the terrain (docs/display.md "Terrain"): the map's tiles and the probes, refused by content when malformed
  subs.on<terrain_tile_t>("TERRAIN_TILE", [&](const terrain_tile_t& t, const std::string&) {
    if (!terrain.tile(t)) ++counters.rejected;
  });
  subs.on<foothold_probe_t>("FOOTHOLD_PROBE", [&](const foothold_probe_t& p, const std::string&) {
    if (!terrain.probe(p)) ++counters.rejected;
  });
  if (o.forces)
    subs.on<dynamics_t>("DYNAMICS", [&](const dynamics_t& d, const std::string&) {
      ++dynamics_heard;
      dynamics[d.tick] = d;
      while (dynamics.size() > 64) dynamics.erase(dynamics.begin());
    });
  subs.on<leg_state_t>("LEG_STATE_[1-6]", [&](const leg_state_t& l, const std::string& ch) {
    bool valid = true;
    if (guard.leg(l, ch, wall_clock_us(), &valid) >= 0) asmb.leg(l, valid);
  });
  subs.on<driver_command_t>("DRIVER_COMMAND", [&](const driver_command_t& d, const std::string&) { asmb.driver(d); });
  subs.on<event_t>("EVENT", [&](const event_t& e, const std::string&) {
    // shown when well formed and from the set (by content); the run's end only from the supervisor
    if (!admit(counters, check_event_message(e, InputContext{0.0, wall_clock_us()}))) return;
    asmb.event(e);
    if (e.kind == event_t::KIND_RUN_FINISHED && get_text(e.process) == "supervisor" && !o.keep_running) finished = true;
  });
  auto render_newest = [&] {
    if (!newest || dt <= 0.0) return;
    const int64_t due = last_frame_at_or_before(newest->body.tick, o.fps, dt);
    const int64_t last = total > 0 ? std::min(due, total) : due;
    if (last < next_frame) return;
    const int copies = int(last - next_frame + 1);
    st.skipped += copies - 1;
    try {
      const uint8_t* img = timed_render(r, *newest, st);
      out.emit(last, img, *newest, r, copies);
    } catch (const std::exception& e) {
      error = e.what();
    }
    st.frames += copies;
    hb.set_tick(newest->body.tick);
    next_frame = last + 1;
    newest.reset();
  };
  log_line(me, std::string("listening on ") + common.lcm_url + (o.lockstep ? " (lockstep)" : " (realtime)"));
  const bool ok = run_loop(
      lcm,
      [&](int64_t now) {
        hb.poll(now);
        if (!o.lockstep) {
          while (lcm.handleTimeout(0) > 0) {  // take every queued message: draw the newest state
          }
          render_newest();
        }
      },
      [] { return int64_t{0}; }, [&] { return finished || !error.empty(); });
  if (!o.lockstep) render_newest();
  hb.set_state(heartbeat_t::STATE_STOPPING);
  hb.publish_now();
  if (o.forces && dynamics_heard == 0)
    log_line(me,
             "--forces: no DYNAMICS heard (the supervisor publishes it with --dynamics, or the scenario key "
             "\"dynamics\": true)");
  if (!error.empty()) {
    log_line(me, error);
    return 1;
  }
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ASV display: the vehicle rendered off-screen with the thesis's panels; live, from logs, to video",
               "asv_display"};
  CommonOptions common{kDefaultLcmUrl, "display"};
  add_common_options(app, common);
  Options o;
  app.add_option("--size", o.size, "image size WxH")->capture_default_str();
  app.add_option("--view", o.view, "camera: chase (the thesis's), side, top or free")->capture_default_str();
  app.add_option("--fps", o.fps, "frames per second of simulation time")->capture_default_str();
  app.add_option("--png-dir", o.png_dir, "write every frame as D/frame_NNNNNN.png");
  app.add_option("--mp4", o.mp4, "encode the frames into this MP4 (ffmpeg, H.264, yuv420p)");
  app.add_option("--latest", o.latest, "keep overwriting this PNG with the newest frame (atomic rename)");
  app.add_option("--from-log", o.from_log, "render an LCM log offline instead of listening");
  app.add_flag("--lockstep", o.lockstep, "acknowledge every tick with TICK_ACK after rendering its frames");
  app.add_flag("--footholds", o.footholds, "overlay: foothold marks (reuse by following legs in dark red)");
  app.add_flag("--support", o.support, "overlay: support polygon and the CG's projection");
  app.add_flag("--volumes", o.volumes, "overlay: constrained working volumes");
  app.add_flag("--no-panels", o.no_panels, "the 3D view only");
  app.add_flag("--no-shadows", o.no_shadows, "no shadows on the ground");
  app.add_flag("--commanded-pose", o.commanded_pose,
               "--from-log with PLANT_STATE (--plant mujoco): draw the supervisor's pose as without the plant, not "
               "the true pose with the supervisor's as a ghost");
  app.add_flag("--forces", o.forces,
               "with DYNAMICS (--dynamics; live or --from-log): the ZMP beside the CG's projection, each supporting "
               "foot's ground force as an arrow and the actuator-load panel (docs/display.md \"Forces\")");
  app.add_option("--scenario", o.scenario,
                 "the run's scenario file: its \"terrain\" is drawn as the ground (a shaded heightfield), the "
                 "rangefinder's scans are cast again from it (docs/display.md \"Terrain\")");
  app.add_option("--map", o.map, "overlay: the elevation map of TERRAIN_TILE coloured by height or sigma (off)")
      ->capture_default_str();
  app.add_flag("--scan", o.scan, "overlay: the rangefinder's latest scan (hit points, corner rays; needs --scenario)");
  app.add_flag("--support-plane", o.support_plane, "overlay: the support plane fitted through the supporting feet");
  app.add_flag("--probes", o.probes, "overlay: each leg's latest foothold search (FOOTHOLD_PROBE): nominal, chosen");
  app.add_option("--free-eye", o.free_eye, "--view free: eye X,Y,Z in the earth frame [m]");
  app.add_option("--free-target", o.free_target, "--view free: target X,Y,Z [m]");
  app.add_option("--frame-info", o.frame_info, "write one JSON line per frame (tick, camera, panel places)");
  app.add_option("--mp4-preset", o.preset, "x264 preset")->capture_default_str();
  app.add_option("--crf", o.crf, "x264 quality (lower is better)")->capture_default_str();
  app.add_option("--png-compression", o.png_level, "zlib level of --png-dir frames (0..9)")->capture_default_str();
  app.add_flag("--quiet", o.quiet, "no progress bar");
  app.add_flag("--keep-running", o.keep_running, "live: keep going after the run's KIND_RUN_FINISHED event");
  if (int rc = parse_command_line(app, argc, argv); rc >= 0) return rc;
  const std::string& me = common.name;
  auto usage = [&](const std::string& m) {
    log_line(me, m);
    return 2;
  };

  RenderOptions ro;
  if (!parse_size(o.size, ro.width, ro.height))
    return usage("--size " + o.size + ": expected WxH, e.g. 1280x720 (16..8192)");
  const auto view = parse_view(o.view);
  if (!view) return usage("--view " + o.view + ": unknown view (chase, side, top, free)");
  ro.view = *view;
  if (!(o.fps > 0.0 && o.fps <= 1000.0)) return usage("--fps must be in (0, 1000]");
  if (o.png_level < 0 || o.png_level > 9) return usage("--png-compression must be 0..9");
  if (!o.free_eye.empty() && !parse_vec3(o.free_eye, ro.free.eye))
    return usage("--free-eye " + o.free_eye + ": expected X,Y,Z");
  if (!o.free_target.empty() && !parse_vec3(o.free_target, ro.free.target))
    return usage("--free-target " + o.free_target + ": expected X,Y,Z");
  ro.footholds = o.footholds;
  ro.support = o.support;
  ro.volumes = o.volumes;
  ro.panels = !o.no_panels;
  ro.shadows = !o.no_shadows;
  ro.true_pose = !o.commanded_pose;
  ro.forces = o.forces;
  if (o.map == "off")
    ro.map = MapMode::Off;
  else if (o.map == "height")
    ro.map = MapMode::Height;
  else if (o.map == "sigma")
    ro.map = MapMode::Sigma;
  else
    return usage("--map " + o.map + ": expected off, height or sigma");
  ro.scan = o.scan;
  ro.support_plane = o.support_plane;
  ro.probes = o.probes;
  TerrainScene terrain;
  if (!o.scenario.empty()) {
    try {
      terrain = terrain_scene_from_scenario(o.scenario);
    } catch (const ScenarioError& e) {
      return usage(std::string("--scenario: ") + e.what());
    }
  }
  if (o.scan && !terrain.truth())
    return usage("--scan needs --scenario with a \"terrain\" (the scan is cast again from the true terrain)");
  if (o.lockstep && !o.from_log.empty()) return usage("--lockstep is for live runs, not --from-log");
  // outputs: checked before anything starts
  if (!o.png_dir.empty())
    if (auto e = ensure_writable_dir(o.png_dir); !e.empty()) return usage("--png-dir " + o.png_dir + ": " + e);
  if (!o.mp4.empty())
    if (auto e = check_writable_file(o.mp4); !e.empty()) return usage("--mp4 " + o.mp4 + ": cannot write: " + e);
  if (!o.latest.empty())
    if (auto e = check_writable_file(o.latest); !e.empty())
      return usage("--latest " + o.latest + ": cannot write: " + e);
  if (!o.frame_info.empty())
    if (auto e = check_writable_file(o.frame_info); !e.empty())
      return usage("--frame-info " + o.frame_info + ": cannot write: " + e);
  if (!o.from_log.empty()) {
    struct stat st {};
    if (::stat(o.from_log.c_str(), &st) != 0) return usage("--from-log " + o.from_log + ": " + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) return usage("--from-log " + o.from_log + ": not a regular file");
    if (::access(o.from_log.c_str(), R_OK) != 0) return usage("--from-log " + o.from_log + ": not readable");
    lcm::LogFile probe(o.from_log, "r");
    if (!probe.good() || probe.readNextEvent() == nullptr)
      return usage("--from-log " + o.from_log + ": not an LCM log (no LCM event at its start)");
  }

  install_stop_signals();
  std::unique_ptr<Renderer> r;
  std::unique_ptr<Outputs> out;
  try {
    r = std::make_unique<Renderer>(ro);
    out = std::make_unique<Outputs>(o, ro.width, ro.height, me);
  } catch (const std::exception& e) {
    log_line(me, e.what());
    return 1;
  }
  Stats st;
  const double t0 = now_s();
  int status = o.from_log.empty() ? live(o, common, *r, *out, st, terrain) : from_log(o, *r, *out, st, me, terrain);
  if (!out->close() && status == 0) status = 1;
  const double wall = now_s() - t0;
  char line[256];
  std::snprintf(
      line, sizeof line, "%lld frames (%lld renders, %lld skipped) in %.2f s: render %.1f fps, overall %.1f fps",
      static_cast<long long>(st.frames), static_cast<long long>(st.renders), static_cast<long long>(st.skipped), wall,
      st.render_s > 0 ? st.renders / st.render_s : 0.0, wall > 0 ? st.frames / wall : 0.0);
  if (!o.quiet || status != 0) log_line(me, line);
  if (!o.mp4.empty() && status == 0 && !o.quiet) log_line(me, "video: " + o.mp4);
  return status;
}
