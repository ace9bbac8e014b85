"""The process set equals the simulator: `./asv up --lockstep` (separate processes over LCM udpm://
in a private network namespace) writes the same trace, byte for byte, and the same run summary as
`asv_sim`, for every shipped scenario over its whole duration (the mission's reset and gait switch
included), for the mission with the legs on a second board (`--boards 2`) and for a stop with the
ZMP laws and the dynamics estimate on (tests/e2e/zmp/wave_stop_zmp.json), and for an FTL turn with the smooth swing
and the feet's steering centroid (tests/e2e/options/ftl_turn_smooth.json). asv_sim runs with
both of its engines, the in-process dispatcher (the default) and LCM's memq://, which must agree
with each other to the message: the same trace and the same messages per channel (`--stats`).

Cases with more than 3,000 ticks are marked slow (./asv test --fast skips them).
"""

import json
import os
import re
import secrets
import subprocess
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
BIN = BUILD / "bin"
SIM = BIN / "asv_sim"
ASV = REPO / "asv"
RUNS_DIR = REPO / ".asv-state" / "runs"
SCENARIOS = sorted((REPO / "scenarios").glob("*.json"))

# the binaries ./asv test (or ./asv build) has just built: no rebuild per ./asv call
os.environ["ASV_UP_NO_BUILD"] = "1"

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")


def ticks_of(scenario):
    d = json.loads(scenario.read_text())
    return round(d["duration"] / d["dt"])


def alive(pid):
    """Running and not a zombie."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def assert_clean(run_id, pids):
    """Nothing the set started is left: no process, no namespace, no run file."""
    deadline = time.monotonic() + 5
    while True:
        left = [p for p in pids if alive(p)]
        r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
        ns = [ln.split()[0] for ln in r.stdout.splitlines() if ln.startswith(f"asv-{run_id}")]
        if not left and not ns:
            break
        if time.monotonic() > deadline:
            raise AssertionError(f"left behind by set {run_id}: pids {left}, namespaces {ns}")
        time.sleep(0.1)
    assert not (RUNS_DIR / f"{run_id}.json").exists(), "run file left behind"


def sim(scenario, trace, engine):
    r = subprocess.run(
        [str(SIM), str(scenario), "--trace", str(trace), "--quiet", "--stats", "--engine", engine],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert r.returncode == 0, f"asv_sim --engine {engine}: exit {r.returncode}\n{r.stderr}"
    stats = r.stdout[r.stdout.index("messages per channel:") :]
    return stats, json.loads(Path(f"{trace}.json").read_text())


def up_lockstep(scenario, trace, boards):
    run_id = "t" + secrets.token_hex(3)
    cmd = [str(ASV), "up", "--lockstep", "--scenario", str(scenario), "--trace", str(trace)]
    cmd += ["--boards", str(boards), "--run-id", run_id]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL)
    m = re.search(r"processes are up[^:]*: (.*)", r.stderr)
    pids = [int(v) for v in re.findall(r"\w+=(\d+)", m.group(1))] if m else []
    assert_clean(run_id, pids)
    assert r.returncode == 0, f"./asv up: exit {r.returncode}\n{r.stderr[-4000:]}"
    assert "summary:" in r.stdout
    return json.loads(Path(f"{trace}.json").read_text())


CASES = [(sc, 1) for sc in SCENARIOS] + [(REPO / "scenarios" / "mission.json", 2)]
CASES += [(REPO / "tests" / "e2e" / "zmp" / "wave_stop_zmp.json", 1)]  # the ZMP laws (docs/dynamics.md)
# the smooth swing (the legs' --swing-profile) and the feet's steering centroid (the supervisor's key)
CASES += [(REPO / "tests" / "e2e" / "options" / "ftl_turn_smooth.json", 1)]


@pytest.fixture(scope="module")
def built():
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle", "asv_sim"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")


@pytest.mark.parametrize(
    "scenario,boards",
    [pytest.param(sc, b, marks=[pytest.mark.slow] if ticks_of(sc) > 3000 else []) for sc, b in CASES],
    ids=[f"{sc.stem}-boards{b}" for sc, b in CASES],
)
def test_process_set_trace_equals_both_sim_engines(built, tmp_path, scenario, boards):
    inproc, memq, upt = tmp_path / "inproc.csv", tmp_path / "memq.csv", tmp_path / "up.csv"
    stats_inproc, meta_inproc = sim(scenario, inproc, "inproc")
    stats_memq, meta_memq = sim(scenario, memq, "memq")
    # the two engines: the same messages on every channel, the same trace and summary
    assert stats_inproc == stats_memq
    commands = re.search(r"LEG_COMMAND\s+(\d+) messages", stats_inproc)
    assert commands and int(commands.group(1)) == ticks_of(scenario), stats_inproc
    assert inproc.read_bytes() == memq.read_bytes(), "asv_sim's engines disagree"
    assert meta_inproc["summary"] == meta_memq["summary"]
    assert meta_inproc["summary"]["ticks"] == ticks_of(scenario)

    meta_up = up_lockstep(scenario, upt, boards)
    rows = len(upt.read_bytes().splitlines()) - 1
    assert rows == ticks_of(scenario), f"the process set wrote {rows} rows of {ticks_of(scenario)}"
    assert upt.read_bytes() == inproc.read_bytes(), "the process set's trace differs from asv_sim's"
    for k in ("version", "program", "transport", "clock", "scenario", "options", "complete", "summary"):
        assert k in meta_up and k in meta_inproc, k
    assert meta_up["complete"] is True and meta_up["clock"] == "lockstep"
    assert ("ttl=1" if boards == 2 else "ttl=0") in meta_up["transport"], meta_up["transport"]
    assert meta_up["summary"] == meta_inproc["summary"]
