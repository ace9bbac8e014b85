"""The ZMP-aware deceleration and stability check through asv_sim (docs/dynamics.md "A ZMP-aware deceleration"): the
keys decel_law, stability, zmp_margin_min and the options --decel-law, --stability, --zmp-margin-min; with the
defaults spelled out the trace is the same byte for byte; through the nodes, stability "zmp" keeps the dynamics
estimate's ZMP inside the support where the listing's rate filters and factors take it out, and flags its ticks with
WARN_UNSTABLE; bad values are refused before anything runs."""

import csv
import json
import subprocess

import pytest
from conftest import SIM

WARN_UNSTABLE = 16

# wave 1 m/s, then a stop: the rate filter's step at the stop (-1 m/s / tau2) takes the ZMP out of the support
SCENARIO = {
    "name": "zmp_law",
    "gait": "wave",
    "dt": 0.01,
    "duration": 14,
    "dynamics": True,
    "commands": [{"t": 0, "vx": 1.0, "vy": 0, "wz": 0}, {"t": 12, "stop": True}],
}


def run(tmp_path, scenario, *args, name="t", check=True):
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(scenario))
    trace = tmp_path / f"{name}.csv"
    r = subprocess.run([str(SIM), str(path), "--quiet", "--trace", str(trace), *args], capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    if not check:
        return r
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / f"{name}.csv.json").read_text())
    return trace.read_bytes(), meta


def rows(trace):
    return list(csv.DictReader(trace.decode().splitlines()))


def test_defaults_spelled_out_change_nothing(sim_built, tmp_path):
    base, meta = run(tmp_path, SCENARIO, name="base")
    spelled, meta2 = run(tmp_path, {**SCENARIO, "decel_law": "factors", "stability": "static"}, name="spelled")
    assert spelled == base
    for m in (meta, meta2):  # the metadata of a run with the defaults stay as they were
        assert not {"decel_law", "stability", "zmp_margin_min"} & set(m["scenario"])


def test_zmp_stability_keeps_the_zmp_inside(sim_built, tmp_path):
    listing, _ = run(tmp_path, SCENARIO, name="listing")
    zmp, meta = run(tmp_path, {**SCENARIO, "stability": "zmp"}, name="zmp")
    by_option, _ = run(tmp_path, SCENARIO, "--stability", "zmp", name="option")
    assert by_option == zmp, "--stability zmp is the key"
    assert meta["scenario"]["stability"] == "zmp" and meta["scenario"]["decel_law"] == "factors"
    assert meta["scenario"]["zmp_margin_min"] == 0.05
    lr, zr = rows(listing), rows(zmp)
    lmin = min(float(r["dyn_zmp_margin"]) for r in lr)
    zmin = min(float(r["dyn_zmp_margin"]) for r in zr)
    print(f"smallest ZMP margin of the dynamics estimate: listing {lmin:.4f} m, stability zmp {zmin:.4f} m")
    assert lmin < -0.1  # measured -0.135 m at the stop
    assert zmin > 0.05  # measured 0.065 m (at the start)
    assert all(r["dyn_feasible"] == "1" for r in zr)
    # the static margin never flags the listing's run; the zmp check flags the ticks it limited
    assert not any(int(r["warnings"]) & WARN_UNSTABLE for r in lr)
    flagged = [r for r in zr if int(r["warnings"]) & WARN_UNSTABLE]
    assert 0 < len(flagged) < 50
    assert all(float(r["margin"]) > 0 for r in flagged), "flagged by the ZMP, not by the static margin"
    # the body still stops: standing at the end
    assert abs(float(zr[-1]["vx"])) < 1e-3


def test_zmp_margin_min_moves_the_limit(sim_built, tmp_path):
    a, _ = run(tmp_path, {**SCENARIO, "stability": "zmp"}, name="a")
    b, meta = run(tmp_path, {**SCENARIO, "stability": "zmp"}, "--zmp-margin-min", "0.15", name="b")
    assert meta["scenario"]["zmp_margin_min"] == 0.15
    assert min(float(r["dyn_zmp_margin"]) for r in rows(b)) > min(float(r["dyn_zmp_margin"]) for r in rows(a))


@pytest.mark.parametrize(
    "key,value,says",
    [
        ("decel_law", "fast", 'accepted: "factors", "zmp"'),
        ("stability", "dynamic", 'accepted: "static", "zmp"'),
        ("zmp_margin_min", -0.1, "not >= 0 and < 1"),
        ("zmp_margin_min", "0.1", "zmp_margin_min"),
    ],
)
def test_bad_values_are_refused(sim_built, tmp_path, key, value, says):
    r = run(tmp_path, {**SCENARIO, key: value}, name="bad", check=False)
    assert r.returncode == 2
    assert key in r.stderr and says in r.stderr, r.stderr
    assert not (tmp_path / "bad.csv").exists()
