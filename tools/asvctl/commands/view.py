"""./asv view LOG.lcmlog [--out F.rrd]: a run as a Rerun recording (docs/dynamics.md "The Rerun view")."""

import math
import os

from .. import paths, runs, ui
from ..errors import Failure, UsageError

NAME = "view"
ORDER = 36
HELP = "a recorded LCM log as a Rerun recording (.rrd): the model animated, feet, support polygon, forces, series"
DESCRIPTION = """\
Read the LCM log LOG (./asv sim --log, ./asv up --log) and write a Rerun recording (rerun-sdk) to --out
(default: LOG with the suffix .rrd), on the timeline sim_time (the ticks' simulation time): the model file
models/asv.urdf animated from the log, placed at the supervisor's pose with the legs' commanded joints
(entity commanded) and, with the physical plant (PLANT_STATE in the log: --plant mujoco), a second copy at the
true pose with the measured joints (entity true); each foot's track and its footholds, the support polygon, the
ground's force on each foot when the plant ran; time series of the body rates, the stability margin, the slip and
the pose difference. A run on a terrain (docs/terrain.md): the elevation map as the legs held it (each TERRAIN_TILE's
known cells as points coloured by height, at the tile's time: a tile replaces its entity), each leg's foothold probes
(the nominal and the chosen point, joined) and, with --scenario S.json, the true terrain as a mesh (its heights from
core's Terrain through build/bin/asv_terrain_heights). Open it with `rerun F.rrd` (the viewer of rerun-sdk). Exit
status: 0 ok, 2 bad input (no such log, not an LCM log, no BODY_STATE in it, an unwritable output, a scenario the
loader refuses). See docs/dynamics.md and docs/display.md "Terrain"."""

FORCE_SCALE = 1.0 / 10000.0  # m of arrow per N: 1 m for 10 kN


def add_arguments(p):
    p.add_argument("log", metavar="LOG", help="an LCM log of a run")
    p.add_argument("--out", metavar="F.rrd", help="the recording (default: LOG with the suffix .rrd)")
    p.add_argument(
        "--model", metavar="F.urdf", default=os.path.join(paths.ROOT, "models", "asv.urdf"), help="the model file"
    )
    p.add_argument("--every", type=int, default=1, metavar="N", help="every N-th tick only (default 1: every tick)")
    p.add_argument("--scenario", metavar="S.json", help="the run's scenario: its terrain as a mesh (docs/terrain.md)")


def quat_xyzw(roll, pitch, yaw):
    """H = Rz(yaw) Ry(pitch) Rx(roll) (docs/conventions.md) as a quaternion x, y, z, w."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def read_run(path):
    """The ticks of a log: {tick: {"body": body_state_t, "legs": {leg: leg_state_t}, "plant": plant_state_t,
    "vehicle": vehicle_state_t}} (the last message of each kind per tick; a reset's tick 1 starts over)."""
    import asv  # noqa: PLC0415  (the generated types, build/lcmgen)
    import lcm  # noqa: PLC0415

    decoders = {"BODY_STATE": asv.body_state_t, "PLANT_STATE": asv.plant_state_t, "VEHICLE_STATE": asv.vehicle_state_t}
    decoders["DYNAMICS"] = asv.dynamics_t  # --dynamics: the controller's estimate (docs/dynamics.md)
    decoders.update({f"LEG_STATE_{i}": asv.leg_state_t for i in range(1, 7)})
    try:
        log = lcm.EventLog(os.fspath(path), "r")
    except (OSError, ValueError) as e:
        raise UsageError(f"{path}: not an LCM event log: {e}") from None
    ticks = {}
    try:
        for ev in log:
            t = decoders.get(ev.channel)
            if t is None:
                continue
            try:
                m = t.decode(ev.data)
            except ValueError:
                continue  # not this type (a foreign message on our channel)
            slot = ticks.setdefault(m.tick, {"legs": {}})
            if ev.channel.startswith("LEG_STATE_"):
                slot["legs"][m.leg] = m
            else:
                kinds = {
                    "BODY_STATE": "body",
                    "PLANT_STATE": "plant",
                    "VEHICLE_STATE": "vehicle",
                    "DYNAMICS": "dynamics",
                }
                slot[kinds[ev.channel]] = m
    except OSError as e:
        raise UsageError(f"{path}: not a readable LCM event log: {e}") from None
    finally:
        log.close()
    return {k: v for k, v in sorted(ticks.items()) if "body" in v and len(v["legs"]) == 6}


def read_terrain(path):
    """The log's TERRAIN_TILE and FOOTHOLD_PROBE messages, in order."""
    import asv  # noqa: PLC0415
    import lcm  # noqa: PLC0415

    tiles, probes = [], []
    log = lcm.EventLog(os.fspath(path), "r")
    try:
        for ev in log:
            kind = {"TERRAIN_TILE": asv.terrain_tile_t, "FOOTHOLD_PROBE": asv.foothold_probe_t}.get(ev.channel)
            if kind is None:
                continue
            try:
                m = kind.decode(ev.data)
            except ValueError:
                continue
            (tiles if ev.channel == "TERRAIN_TILE" else probes).append(m)
    finally:
        log.close()
    return tiles, probes


def height_colours(z, lo, hi):
    """Blue (low) .. red (high) as 8-bit RGB."""
    import numpy as np  # noqa: PLC0415

    u = np.clip((np.asarray(z, dtype=float) - lo) / max(hi - lo, 1e-6), 0.0, 1.0)
    return np.stack([255 * u, 80 + 100 * (1 - np.abs(2 * u - 1)), 255 * (1 - u)], axis=-1).astype(np.uint8)


def terrain_mesh(scenario, x0, x1, y0, y1, step):
    """(vertices, triangles, heights) of the scenario's true terrain from asv_terrain_heights (None: no terrain)."""
    import subprocess  # noqa: PLC0415

    import numpy as np  # noqa: PLC0415

    exe = paths.binary("asv_terrain_heights")
    if not os.access(exe, os.X_OK):
        raise Failure(f"{paths.rel(exe)} was not built: run ./asv build")
    cmd = [exe, "--scenario", scenario, "--step", repr(float(step))]
    cmd += ["--x0", repr(float(x0)), "--x1", repr(float(x1)), "--y0", repr(float(y0)), "--y1", repr(float(y1))]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode == 2:
        raise UsageError(r.stderr.strip())
    if r.returncode != 0:
        raise Failure(r.stderr.strip() or f"asv_terrain_heights: exit {r.returncode}")
    lines = r.stdout.splitlines()
    if lines[0] == "kind none":
        return None
    _, nx, ny, gx, gy, gs = lines[1].split()
    nx, ny, gx, gy, gs = int(nx), int(ny), float(gx), float(gy), float(gs)
    z = np.array([[float(v) for v in line.split()] for line in lines[2 : 2 + ny]])
    xs, ys = gx + gs * np.arange(nx), gy + gs * np.arange(ny)
    X, Y = np.meshgrid(xs, ys)
    verts = np.stack([X.ravel(), Y.ravel(), z.ravel()], axis=1)
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return verts, tris, z.ravel()


def log_terrain(rec, rr, log_path, scenario, feet):
    """The true terrain's mesh (with a scenario), the map's tiles and the probes; returns what went in."""
    import numpy as np  # noqa: PLC0415

    out = {"tiles": 0, "probes": 0, "terrain_mesh": False}
    if scenario:
        pts = feet.reshape(-1, 2)
        x0, y0 = np.floor(pts.min(axis=0) - 5.0)
        x1, y1 = np.ceil(pts.max(axis=0) + 5.0)
        step = max(0.1, max(x1 - x0, y1 - y0) / 300.0)
        mesh = terrain_mesh(scenario, x0, x1, y0, y1, step)
        if mesh is not None:
            verts, tris, z = mesh
            rec.log(
                "world/terrain/true",
                rr.Mesh3D(
                    vertex_positions=verts,
                    triangle_indices=tris,
                    vertex_colors=height_colours(z, z.min(), z.max()),
                ),
                static=True,
            )
            out["terrain_mesh"] = True
    tiles, probes = read_terrain(log_path)
    if tiles:
        known = [h for m in tiles for row in m.height for h in row if math.isfinite(h)]
        lo, hi = (min(known), max(known)) if known else (0.0, 1.0)
        for m in tiles:
            pts = []
            for iy in range(len(m.height)):
                for ix in range(len(m.height[iy])):
                    if m.hits[iy][ix] > 0:
                        c = m.cell_size
                        pts.append((m.origin[0] + (ix + 0.5) * c, m.origin[1] + (iy + 0.5) * c, m.height[iy][ix]))
            rec.set_time("sim_time", duration=m.t)
            pts = np.array(pts, dtype=float).reshape(-1, 3)
            rec.log(
                f"world/terrain/map/tile_{m.tile_x}_{m.tile_y}",
                rr.Points3D(pts, radii=0.03, colors=height_colours(pts[:, 2], lo, hi)),
            )
        out["tiles"] = len(tiles)
    for p in probes:  # each leg's probes: the nominal point and the chosen one, joined (cyan: found; pink: fallback)
        rec.set_time("sim_time", duration=p.t)
        colour = [0, 220, 220] if p.found else [255, 120, 200]
        rec.log(
            f"world/probes/leg{p.leg}",
            rr.Points3D([p.nominal, p.chosen], radii=[0.05, 0.08], colors=[[20, 20, 160], colour]),
        )
        rec.log(f"world/probes/leg{p.leg}/shift", rr.LineStrips3D([[p.nominal, p.chosen]], radii=0.015, colors=colour))
    out["probes"] = len(probes)
    return out


def convex_hull(points):
    """The convex hull of 2-D points, counter-clockwise (monotone chain)."""
    pts = sorted(set(points))
    if len(pts) <= 2:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def write_recording(log_path, out_path, model_path, every=1, scenario=None):
    """Writes the recording; returns a dict of what went in (ticks, plant, footholds)."""
    import numpy as np  # noqa: PLC0415
    import rerun as rr  # noqa: PLC0415

    ticks = read_run(log_path)
    if not ticks:
        raise UsageError(f"{log_path}: no complete tick (BODY_STATE and six LEG_STATE_n) in the log")
    keys = list(ticks)[:: max(1, every)]
    rows = [ticks[k] for k in keys]
    n = len(rows)
    t = np.array([r["body"].t for r in rows])
    has_plant = all("plant" in r for r in rows)
    times = [rr.TimeColumn("sim_time", duration=t)]

    rec = rr.RecordingStream("asv_walker", recording_id=os.path.basename(log_path))
    rec.save(out_path)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)

    def animate(prefix, frame_prefix, pose, joints):
        """The URDF at `pose` (n x 6: x y z roll pitch yaw) with `joints` (n x 6 x 3: d1 d2 theta)."""
        tree = rr.urdf.UrdfTree.from_file_path(model_path, prefix, frame_prefix=frame_prefix)
        tree.log_to_recording(rec)
        q = np.array([quat_xyzw(*p[3:]) for p in pose])
        rec.send_columns(
            f"{prefix}/root",
            indexes=times,
            columns=rr.Transform3D.columns(
                translation=pose[:, :3],
                quaternion=q,
                parent_frame=["tf#/"] * n,
                child_frame=[frame_prefix + "body"] * n,
            ),
        )
        for leg in range(1, 7):
            for name, col, scale in (("v", 0, 4.0), ("u", 1, 5.0), ("theta", 2, 1.0)):  # models/generate.py
                j = tree.get_joint_by_name(f"leg{leg}_{name}")
                rec.send_columns(
                    f"{prefix}/joints/leg{leg}_{name}",
                    indexes=times,
                    columns=j.compute_transform_columns(scale * joints[:, leg - 1, col], clamp=False),
                )

    body = np.array([[*r["body"].position, *r["body"].euler] for r in rows])
    cmd_joints = np.array([[[r["legs"][i].d1, r["legs"][i].d2, r["legs"][i].theta] for i in range(1, 7)] for r in rows])
    animate("commanded", "cmd/", body, cmd_joints)
    if has_plant:
        true_pose = np.array([[*r["plant"].position, *r["plant"].euler] for r in rows])
        animate("true", "true/", true_pose, np.array([r["plant"].joints for r in rows]))

    # feet: tracks, footholds (the first tick of each run of support), the support polygon
    feet = np.array([[r["legs"][i].foot_earth for i in range(1, 7)] for r in rows])  # n x 6 x 3
    support = np.array([[r["legs"][i].sub_phase == 0 for i in range(1, 7)] for r in rows])
    holds = []
    for leg in range(6):
        rec.log(f"world/feet/leg{leg + 1}/track", rr.LineStrips3D([feet[:, leg, :]], radii=0.01), static=True)
        start = support[:, leg] & ~np.concatenate([[False], support[:-1, leg]])
        holds += [feet[k, leg] for k in np.flatnonzero(start)]
    if holds:
        rec.log("world/footholds", rr.Points3D(np.array(holds), radii=0.04, colors=[40, 40, 40]), static=True)
    rec.send_columns(
        "world/feet/now",
        indexes=times,
        columns=rr.Points3D.columns(positions=feet.reshape(-1, 3)).partition([6] * n),
    )
    strips = []
    for k in range(n):
        hull = convex_hull([(float(x), float(y)) for (x, y, _), s in zip(feet[k], support[k]) if s])
        strips.append([(x, y, 0.0) for x, y in hull + hull[:1]])
    rec.send_columns(
        "world/support_polygon", indexes=times, columns=rr.LineStrips3D.columns(strips=strips).partition([1] * n)
    )

    def foot_arrows(path, origins, forces):  # one arrow per foot and tick (n x 6 x 3 each), FORCE_SCALE m per N
        columns = rr.Arrows3D.columns(origins=origins.reshape(-1, 3), vectors=(FORCE_SCALE * forces).reshape(-1, 3))
        rec.send_columns(path, indexes=times, columns=columns.partition([6] * n))

    if has_plant:
        force = np.array([r["plant"].foot_force for r in rows])  # n x 6 x 3
        foot_true = np.array([r["plant"].foot_earth for r in rows])
        foot_arrows("world/contact_forces", foot_true, force)

    has_dynamics = all("dynamics" in r for r in rows)
    if has_dynamics:  # the controller's estimate: its ZMP and the supporting feet's forces at the commanded feet
        dyn = [r["dynamics"] for r in rows]
        zmp = np.array([[d.zmp[0], d.zmp[1], 0.0] for d in dyn])
        rec.send_columns(
            "world/zmp", indexes=times, columns=rr.Points3D.columns(positions=zmp, radii=[0.06] * n).partition([1] * n)
        )
        model_force = np.array([d.foot_force for d in dyn])  # n x 6 x 3, 0 in the air
        foot_arrows("world/model_forces", feet, model_force)

    # time series
    def series(path, values):
        rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))

    rates = np.array([r["body"].rates for r in rows])
    for j, name in enumerate(("vx", "vy", "vz", "wx", "wy", "wz")):
        series(f"series/rates/{name}", rates[:, j])
    series("series/margin", [r["body"].stability_margin for r in rows])
    if all("vehicle" in r for r in rows):
        series("series/slip/kinematic", [r["vehicle"].max_slip for r in rows])
    if has_plant:
        series("series/slip/plant", [r["plant"].max_slip for r in rows])
        series("series/pose_error/position", [r["plant"].position_error for r in rows])
        series("series/pose_error/attitude", [r["plant"].attitude_error for r in rows])
        series("series/plant/tipped", [1.0 if r["plant"].tipped else 0.0 for r in rows])
        series("series/plant/vertical_force", [sum(f[2] for f in r["plant"].foot_force) for r in rows])
    if has_dynamics:
        series("series/dyn/zmp_margin", [d.zmp_margin for d in dyn])
        series("series/dyn/max_friction", [d.max_friction for d in dyn])
        series("series/dyn/vertical_force", [d.ground_force[2] for d in dyn])
        for name in ("signed", "positive", "absolute"):
            series(f"series/dyn/power/{name}", [getattr(d, f"power_{name}") for d in dyn])
    terrain = log_terrain(rec, rr, log_path, scenario, feet[:, :, :2])
    rec.flush()
    rec.disconnect()  # closes the file sink: the recording is complete on return
    return {"ticks": n, "plant": has_plant, "dynamics": has_dynamics, "footholds": len(holds), **terrain}


def run(args):
    runs.quick_env()  # the venv and the generated types
    if not os.path.isfile(args.log):
        raise UsageError(f"log not found: {args.log}")
    if not os.path.isfile(args.model):
        raise UsageError(f"--model {args.model}: no such file (models/generate.py writes it)")
    if args.every < 1:
        raise UsageError("--every must be >= 1")
    if args.scenario and not os.path.isfile(args.scenario):
        raise UsageError(f"--scenario {args.scenario}: no such file")
    out = args.out or os.path.splitext(args.log)[0] + ".rrd"
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK):
        raise UsageError(f"--out {out}: cannot write in {parent}")
    try:
        info = write_recording(args.log, out, args.model, args.every, args.scenario)
    except (OSError, RuntimeError) as e:
        raise Failure(f"{out}: {e}") from None
    ui.info(
        f"{paths.rel(out)}: {info['ticks']} ticks, {info['footholds']} footholds"
        + (", with the physical plant" if info["plant"] else "")
        + (f", {info['tiles']} map tiles, {info['probes']} probes" if info["tiles"] or info["probes"] else "")
        + (", the true terrain" if info["terrain_mesh"] else "")
        + f" (open it with: {paths.rel(os.path.join(paths.VENV, 'bin', 'rerun'))} {out})"
    )
    return 0
