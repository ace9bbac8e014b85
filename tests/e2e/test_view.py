"""./asv view (docs/dynamics.md "The Rerun view"): a log of a run with the physical plant as a Rerun recording,
read back with the SDK."""

import json
import subprocess

import asv
import lcm
import numpy as np
import pytest
from asv import plant_state_t
from conftest import REPO, SIM
from rerun.chunk import RrdReader

ASV = REPO / "asv"


def chunks_by_entity(path):
    out = {}
    for c in RrdReader(path).stream():
        out.setdefault(c.entity_path, []).append(c)
    return out


def column(chunks, suffix):
    vals = []
    for c in chunks:
        rb = c.to_record_batch()
        for name in rb.schema.names:
            if name.endswith(suffix):
                vals += [v[0] if isinstance(v, list) else v for v in rb.column(name).to_pylist()]
    return vals


@pytest.fixture(scope="module")
def run_log(sim_built, tmp_path_factory):
    d = tmp_path_factory.mktemp("view")
    sc = d / "short.json"
    sc.write_text(
        json.dumps({"gait": "wave", "dt": 0.01, "duration": 3.0, "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]})
    )
    log = d / "run.lcmlog"
    r = subprocess.run([str(SIM), str(sc), "--plant", "mujoco", "--log", str(log), "--quiet"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    return log


def test_view_writes_a_recording_of_the_run(run_log, tmp_path):
    out = tmp_path / "run.rrd"
    r = subprocess.run([str(ASV), "view", str(run_log), "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr + r.stdout
    ents = chunks_by_entity(out)
    for e in ("/commanded/root", "/true/root", "/world/support_polygon", "/world/contact_forces", "/world/footholds",
              "/series/slip/plant", "/series/margin", "/series/rates/vx", "/commanded/joints/leg1_v"):  # fmt: skip
        assert e in ents, f"{e} missing: {sorted(ents)[:40]}"
    # the plant's slip series is the log's PLANT_STATE max_slip, tick by tick
    want = []
    for ev in lcm.EventLog(str(run_log), "r"):
        if ev.channel == "PLANT_STATE":
            want.append(plant_state_t.decode(ev.data).max_slip)
    got = column(ents["/series/slip/plant"], "Scalars:scalars")
    assert len(got) == len(want) == 300
    assert np.allclose(got, want, rtol=0, atol=1e-12)
    # the true body's translation: the plant's position
    tr = column(ents["/true/root"], "Transform3D:translation")
    assert len(tr) == 300
    assert abs(tr[-1][0] - 1.5) < 0.2  # about 1.5 m walked at 0.5 m/s in 3 s (float32 in the recording)


def test_view_rejects_a_file_that_is_not_a_log(tmp_path):
    from asvctl.commands import view
    from asvctl.errors import UsageError

    bad = tmp_path / "bad.lcmlog"
    bad.write_text("not a log")
    with pytest.raises(UsageError, match="bad.lcmlog"):
        view.write_recording(str(bad), str(tmp_path / "x.rrd"), str(REPO / "models" / "asv.urdf"))


def test_view_shows_the_dynamics_estimate(sim_built, tmp_path):
    sc = tmp_path / "dyn.json"
    sc.write_text(
        json.dumps({"gait": "wave", "dt": 0.01, "duration": 2.0, "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]})
    )
    log, out = tmp_path / "dyn.lcmlog", tmp_path / "dyn.rrd"
    r = subprocess.run([str(SIM), str(sc), "--dynamics", "--log", str(log), "--quiet"], capture_output=True,
                       text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(ASV), "view", str(log), "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr + r.stdout
    ents = chunks_by_entity(out)
    for e in ("/world/zmp", "/world/model_forces", "/series/dyn/zmp_margin", "/series/dyn/power/positive"):
        assert e in ents, f"{e} missing: {sorted(ents)[:40]}"
    assert "/world/contact_forces" not in ents  # no plant in this run
    want = [asv.dynamics_t.decode(ev.data).zmp_margin for ev in lcm.EventLog(str(log), "r") if ev.channel == "DYNAMICS"]
    got = column(ents["/series/dyn/zmp_margin"], "Scalars:scalars")
    assert len(got) == len(want) == 200
    assert np.allclose(got, want, rtol=0, atol=1e-12)


def test_view_shows_the_terrain_the_map_and_the_probes(sim_built, tmp_path):
    """A run on rough ground: the true terrain as a mesh (with --scenario), each map tile, each leg's probes."""
    sc = tmp_path / "rough.json"
    terrain = {"kind": "rough", "amplitude": 0.08, "correlation_length": 1.5, "seed": 4}
    scenario = {"gait": "wave", "dt": 0.01, "duration": 2.0, "commands": [{"t": 0, "vx": 0.5, "vy": 0, "wz": 0}]}
    sc.write_text(json.dumps({**scenario, "terrain": terrain}))
    log, out, plain = tmp_path / "rough.lcmlog", tmp_path / "rough.rrd", tmp_path / "plain.rrd"
    r = subprocess.run([str(SIM), str(sc), "--log", str(log), "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(ASV), "view", str(log), "--out", str(out), "--scenario", str(sc)], capture_output=True,
                       text=True, timeout=300)  # fmt: skip
    assert r.returncode == 0, r.stderr + r.stdout
    ents = chunks_by_entity(out)
    tiles = {(m.tile_x, m.tile_y) for m in
             (asv.terrain_tile_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == "TERRAIN_TILE")}  # fmt: skip
    assert tiles
    assert {e for e in ents if e.startswith("/world/terrain/map/")} == {
        f"/world/terrain/map/tile_{x}_{y}" for x, y in tiles
    }
    assert all(f"/world/probes/leg{i}" in ents for i in range(1, 7))
    verts = []
    for c in ents["/world/terrain/true"]:
        rb = c.to_record_batch()
        for name in rb.schema.names:
            if name.endswith("Mesh3D:vertex_positions"):
                for v in rb.column(name).to_pylist():
                    verts += v
    z = np.array(verts, dtype=float).reshape(-1, 3)[:, 2]
    assert z.size > 1000 and np.all(np.abs(z) <= 0.08 + 1e-9) and z.max() - z.min() > 0.05
    r = subprocess.run([str(ASV), "view", str(log), "--out", str(plain)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "/world/terrain/true" not in chunks_by_entity(plain)
