"""Containment on a touchdown fault (docs/terrain.md "Touchdown by contact"): ditches 0.8 m deep, deeper than the
placement's search, in the wave gait. The leg whose foot finds no ground reports itself faulty (MODE_FAULTY) and the
supervisor contains on it as on any leg fault: zero rates, phases frozen, every leg holds, the safe stop with the
static margin above 0 over the remaining support. Without containment the walk goes on over the ditches with feet
hanging in them."""

import json
import subprocess
from pathlib import Path

import lcm
import pytest
from asv import event_t
from asvctl.lcm_tools.asvtypes import text
from conftest import SIM

DEEP = Path(__file__).resolve().parent / "terrain" / "deep_ditches_wave.json"


def run(tmp, *extra):
    trace, log = tmp / "deep.csv", tmp / "deep.lcmlog"
    r = subprocess.run(
        [str(SIM), str(DEEP), "--trace", str(trace), "--log", str(log), "--quiet", *extra],
        capture_output=True,
        text=True,
        timeout=300,
    )
    meta = json.loads(Path(f"{trace}.json").read_text())
    events = [event_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == "EVENT"]
    rows = trace.read_text().splitlines()
    head = rows[0].split(",")
    body = [dict(zip(head, row.split(","), strict=True)) for row in rows[1:]]
    return r, meta, events, body


@pytest.fixture(scope="module")
def contained(sim_built, tmp_path_factory):
    return run(tmp_path_factory.mktemp("deep"))


def test_a_touchdown_fault_is_contained_like_a_leg_fault(contained):
    r, meta, events, body = contained
    # the run ends with the leg still faulty (nothing clears a foot over a hole but the ground or a reset): exit 1
    assert r.returncode == 1 and "leg 1 still faulty at the end of the run" in r.stderr
    texts = [(e.tick, e.kind, e.leg, text(e.text)) for e in events]
    fault = [t for t in texts if t[1] == event_t.KIND_LEG_FAULT and "touchdown fault" in t[3]]
    assert len(fault) == 1 and fault[0][2] == 1, texts
    tick = fault[0][0]
    # measured: the first step of leg 1 over the first ditch, at tick 314 (3.14 s)
    assert 250 <= tick <= 400
    contain = [t for t in texts if t[1] == event_t.KIND_LEG_FAULT and "reports itself faulty" in t[3]]
    assert contain and contain[0][0] == tick and contain[0][2] == 1 and "every leg holds" in contain[0][3]
    stop = [t for t in texts if t[1] == event_t.KIND_SAFE_STOP]
    assert stop and "NEGATIVE" not in stop[0][3], texts
    # one fault only: the walk stopped there (measured 1.57 m walked, the vehicle standing from 4.7 s)
    f = meta["vehicle"]["footholds"]
    assert f["touchdown_faults"] == [1, 0, 0, 0, 0, 0]
    assert meta["summary"]["distance_m"] < 2.0
    xs = [float(b["x"]) for b in body]
    assert max(xs[1000:]) - min(xs[1000:]) < 1e-9  # standing
    # the static margin over the remaining support stays above 0 from the tick after the fault (the fault's own
    # tick has the other tripod's feet in lift-off: they are put down by the hold) (measured: at least 0.086 m)
    after = [float(b["margin"]) for b in body if int(b["tick"]) > tick]
    assert min(after) > 0.05


def test_without_containment_the_walk_goes_on_with_feet_over_the_ditches(sim_built, tmp_path):
    r, meta, events, _ = run(tmp_path, "--no-containment")
    f = meta["vehicle"]["footholds"]
    assert sum(f["touchdown_faults"]) >= 4  # measured 6
    assert meta["summary"]["distance_m"] > 8.0
    assert meta["summary"]["min_stability_margin_m"] < 0.0  # the faulty legs do not support


def test_a_reset_clears_the_touchdown_fault_and_walking_resumes(sim_built, tmp_path):
    sc = json.loads(DEEP.read_text())
    sc["duration"] = 12.0
    sc["commands"] += [{"t": 6, "reset": True, "gait": "wave"}, {"t": 8, "vx": 0.2, "vy": 0, "wz": 0}]
    path = tmp_path / "reset.json"
    path.write_text(json.dumps(sc))
    log = tmp_path / "reset.lcmlog"
    r = subprocess.run([str(SIM), str(path), "--log", str(log), "--quiet"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    texts = [
        (m.tick, m.kind, text(m.text))
        for m in (event_t.decode(e.data) for e in lcm.EventLog(str(log), "r") if e.channel == "EVENT")
    ]
    kinds = [k for _, k, _ in texts]
    cleared = [t for t in texts if "touchdown fault cleared by the reset" in t[2]]
    assert cleared and cleared[0][0] == 601, texts  # the reset's tick (t = 6 s)
    assert event_t.KIND_SAFE_STOP in kinds and kinds.index(event_t.KIND_SAFE_STOP) < kinds.index(event_t.KIND_RESET)
    resumed = [t for t in texts if t[1] == event_t.KIND_WALKING_RESUMED]
    assert resumed and resumed[0][0] == 800, texts  # the next motion command (t = 8 s) resumes the walk
