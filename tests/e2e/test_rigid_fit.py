"""The kinematic plant's rigid-fit pose (docs/vehicle.md "The rigid-fit pose") through asv_sim: on every
shipped scenario without faults the pose that the supporting feet and the measured joints imply equals the
supervisor's to < 1 um, with < 1 um of strain; VEHICLE_FIT is in the log every tick; a killed supporting leg
(the body drags its locked foot) makes the fit deviate."""

import os
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
SIM = BIN / "asv_sim"
SHIPPED = sorted((REPO / "scenarios").glob("*.json"))
FIT_LINE = re.compile(
    r"vehicle rigid fit: max pose difference (\S+) m, (\S+) rad, max strain (\S+) m, unfitted ticks (\d+)"
)


def sim(scenario, *args):
    r = subprocess.run(
        [str(SIM), str(scenario), "--quiet", *map(str, args)], capture_output=True, text=True, timeout=300
    )
    assert r.returncode == 0, r.stderr
    m = FIT_LINE.search(r.stdout)
    assert m, r.stdout
    return float(m[1]), float(m[2]), float(m[3]), int(m[4])


@pytest.mark.parametrize("scenario", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scenarios_fit_the_supervisors_pose_to_a_micrometre(scenario):
    pos, rot, strain, unfitted = sim(scenario)
    assert pos < 1e-6, pos
    assert rot < 1e-6, rot
    assert strain < 1e-6, strain
    assert unfitted == 0  # a tripod is always in support


def test_vehicle_fit_is_logged_every_tick(tmp_path):
    from asvctl import read_log  # noqa: PLC0415

    log = tmp_path / "run.lcmlog"
    sim(REPO / "scenarios" / "ftl_gentle_turn.json", "--log", log)
    ch = read_log(log, channels={"BODY_STATE", "VEHICLE_FIT"})
    body, fit = ch["BODY_STATE"], ch["VEHICLE_FIT"]
    assert list(fit["tick"]) == list(body["tick"])
    assert fit["fitted"].all()
    assert (fit["feet"] >= 3).all()
    assert fit["max_strain"].max() < 1e-6
    # the fit pose is the body's pose, not a copy of it: it moved with the body over the whole run
    assert abs(fit["position_0"].iloc[-1] - body["position_0"].iloc[-1]) < 1e-6
    assert fit["position_0"].iloc[-1] - fit["position_0"].iloc[0] > 1.0
    assert fit["position_error_norm"].max() < 1e-6


def test_a_dragged_locked_leg_makes_the_fit_deviate():
    # leg 3 killed while supporting, no containment: its locked foot is dragged by the body
    pos, rot, strain, _ = sim(REPO / "scenarios" / "faults" / "wave_kill_leg3.json", "--no-containment")
    assert pos > 1e-3, pos
    assert strain > 1e-3, strain
