"""./asv up: the process set over LCM udpm:// in private network namespaces (docs/processes.md).

Every set runs in a namespace made by ./asv up (root: `ip netns add asv-ID`), with ttl=0 (ttl=1
only between the two namespaces of --boards 2). Every test checks afterwards, by PID and with
`ip netns list`, that nothing it started is left: no process, no namespace, no run file.
"""

import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import time
from pathlib import Path

import psutil
import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
BIN = BUILD / "bin"
SIM = BIN / "asv_sim"
VENV_PY = REPO / ".venv" / "bin" / "python"
PROGRAMS = Path(__file__).resolve().parent / "programs"  # the children the tests start (modules)
ASV = REPO / "asv"
RUNS_DIR = REPO / ".asv-state" / "runs"
SCEN = REPO / "scenarios"

# the tests run the binaries ./asv test (or ./asv build) has just built: no rebuild per ./asv call
os.environ["ASV_UP_NO_BUILD"] = "1"

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")


# ------------------------------------------------------------------------------------------ helpers


def new_id():
    return "t" + secrets.token_hex(3)


def netns_list():
    r = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True)
    return [ln.split()[0] for ln in r.stdout.splitlines() if ln.strip()]


from asvctl.procstat import alive  # noqa: E402,F401  (the one liveness check)


def pids_from_output(text):
    """name -> pid from ./asv up's 'all 9 processes are up' line."""
    m = re.search(r"processes are up[^:]*: (.*)", text)
    if not m:
        return {}
    return {k: int(v) for k, v in re.findall(r"(\w+)=(\d+)", m.group(1))}


def procs_mentioning(text):
    """PIDs (alive, not zombies) whose command line contains text (e.g. out/up-ID/)."""
    out = []
    for p in psutil.process_iter(["pid", "cmdline"]):
        cmd = " ".join(p.info["cmdline"] or ())
        if text in cmd and p.info["pid"] != os.getpid():
            out.append(p.info["pid"])
    return [p for p in out if alive(p)]


def assert_clean(run_id, pids=()):
    deadline = time.monotonic() + 5
    while True:
        left = [p for p in pids if alive(p)]
        stray = procs_mentioning(f"out/up-{run_id}/")
        ns = [n for n in netns_list() if n.startswith(f"asv-{run_id}")]
        if not left and not stray and not ns:
            break
        if time.monotonic() > deadline:
            raise AssertionError(f"left behind by set {run_id}: pids {left + stray}, namespaces {ns}")
        time.sleep(0.1)
    assert not (RUNS_DIR / f"{run_id}.json").exists(), "run file left behind"


def up(*args, run_id=None, timeout=240, env=None):
    """./asv up ... --run-id ID to completion; returns (CompletedProcess, run_id). Checks cleanliness."""
    run_id = run_id or new_id()
    cmd = [str(ASV), "up", *map(str, args), "--run-id", run_id]
    r = subprocess.run(
        cmd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=dict(os.environ, **(env or {})),
        stdin=subprocess.DEVNULL,
    )
    assert_clean(run_id, pids_from_output(r.stderr).values())
    return r, run_id


def shortened(scenario, duration, tmp):
    """A copy of a shipped scenario with a shorter duration (for asv_sim; ./asv up gets --duration)."""
    d = json.loads((SCEN / f"{scenario}.json").read_text())
    if duration is not None:
        d["duration"] = duration
    p = Path(tmp) / f"{scenario}_{duration}.json"
    p.write_text(json.dumps(d))
    return p


class Background:
    """./asv up in the background (standing, realtime), for tests that talk to a running set."""

    def __init__(self, tmp, *args):
        self.id = new_id()
        self.out = open(Path(tmp) / f"up-{self.id}.out", "w")
        self.err_path = Path(tmp) / f"up-{self.id}.err"
        self.err = open(self.err_path, "w")
        self.p = subprocess.Popen(
            [str(ASV), "up", *map(str, args), "--run-id", self.id],
            stdin=subprocess.DEVNULL,
            stdout=self.out,
            stderr=self.err,
            process_group=0,
        )
        self.pids = {}

    def stderr(self):
        return self.err_path.read_text()

    def wait_up(self, timeout=60):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            self.pids = pids_from_output(self.stderr())
            if self.pids:
                return self.pids
            if self.p.poll() is not None:
                break
            time.sleep(0.1)
        raise AssertionError(f"set {self.id} did not come up:\n{self.stderr()}")

    def interrupt(self, timeout=30):
        """SIGINT to the launcher only (it forwards); returns its exit status."""
        if self.p.poll() is None:
            os.kill(self.p.pid, signal.SIGINT)
        try:
            return self.p.wait(timeout)
        finally:
            self.close()

    def close(self):
        if self.p.poll() is None:
            os.kill(self.p.pid, signal.SIGINT)
            try:
                self.p.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.p.pid, signal.SIGKILL)
                self.p.wait(5)
        self.out.close()
        self.err.close()
        assert_clean(self.id, list(self.pids.values()) + [self.p.pid])


def inside(tmp, run_id, job):
    env = dict(os.environ)
    r = subprocess.run(
        [str(VENV_PY), str(PROGRAMS / "join_inside.py"), run_id, job],
        capture_output=True,
        text=True,
        timeout=60,
        env=env,
        process_group=0,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


# --------------------------------------------------------------------------------------------- tests


@pytest.fixture(scope="module")
def built():
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle", "asv_sim"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")


@pytest.mark.slow
def test_realtime_wave_straight_distance(built, tmp_path):
    trace = tmp_path / "rt.csv"
    # this test measures walking, not detection: on this VM a leg process is sometimes descheduled
    # for two ticks, which the default miss limit (2) takes for a fault (docs/reliability.md)
    r, _ = up(
        "--realtime",
        "--rate",
        100,
        "--scenario",
        SCEN / "wave_straight.json",
        "--duration",
        10,
        "--trace",
        trace,
        "--miss-limit",
        6,
    )
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "rt.csv.json").read_text())
    assert meta["clock"] == "realtime" and meta["complete"]
    dist = meta["summary"]["distance_m"]
    expect = 0.5 * (10 - 0.25)
    assert abs(dist - expect) <= 0.03 * expect, f"distance {dist} m, expected {expect} m +- 3 %"


def test_leg_7_is_refused(built):
    # inside a throwaway private namespace, like every LCM process here
    r = subprocess.run(
        ["unshare", "-n", str(BIN / "asv_leg_controller"), "--leg", "7"], capture_output=True, text=True, timeout=20
    )
    assert r.returncode == 2, r.stderr


def test_bad_flags_exit_2(built, tmp_path):
    r, _ = up("--lockstep", "--rate", 100)
    assert r.returncode == 2
    r, _ = up("--scenario", tmp_path / "nope.json")
    assert r.returncode == 2 and "not found" in r.stderr
    bad = tmp_path / "bad.json"
    bad.write_text('{"gait": "wave", "dt": 0.01}')
    r, _ = up("--scenario", bad)
    assert r.returncode == 2, r.stderr


def test_missing_binary(built, tmp_path):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for b in ("asv_supervisor", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        shutil.copy2(BIN / b, bindir / b)
    before = set(netns_list())
    r, _ = up("--lockstep", "--scenario", SCEN / "wave_straight.json", env={"ASV_UP_BIN_DIR": str(bindir)})
    assert r.returncode == 1, r.stderr
    assert "asv_leg_controller" in r.stderr
    assert not ({n for n in netns_list() if n.startswith("asv-t")} - before)


@pytest.mark.slow
def test_process_dies_mid_run(built, tmp_path):
    """leg 3 killed after 3 s: named with its status, the set is stopped, exit 1."""
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for b in ("asv_supervisor", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        shutil.copy2(BIN / b, bindir / b)
    wrapper = bindir / "asv_leg_controller"
    wrapper.write_text(f"""#!/bin/sh
case " $* " in
  *" --leg 3 "*) exec timeout -s KILL 3 {BIN / 'asv_leg_controller'} "$@" ;;
esac
exec {BIN / 'asv_leg_controller'} "$@"
""")
    wrapper.chmod(0o755)
    r, _ = up("--realtime", "--scenario", SCEN / "wave_straight.json", env={"ASV_UP_BIN_DIR": str(bindir)})
    assert r.returncode == 1, r.stderr
    assert re.search(r"leg3 \(pid \d+\).*(exit status 137|SIGKILL)", r.stderr), r.stderr


def test_ctrl_c_stops_everything(built, tmp_path):
    bg = Background(tmp_path, "--realtime")
    pids = bg.wait_up()
    assert set(pids) >= {"supervisor", "terrain", "recorder", *[f"leg{i}" for i in range(1, 7)]}
    time.sleep(1.0)
    status = bg.interrupt()
    assert status == 130, bg.stderr()
    assert not [p for p in pids.values() if alive(p)]


@pytest.fixture(scope="module")
def standing_set(built, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("standing")
    bg = Background(tmp, "--realtime", "--duration", 120)
    try:
        bg.wait_up()
        yield bg, tmp
    finally:
        bg.close()


def test_heartbeats_from_every_process(standing_set):
    bg, tmp = standing_set
    res = inside(tmp, bg.id, "heartbeats")
    names = res["names"]
    expected = {"supervisor", "terrain", "recorder", "vehicle", *[f"leg{i}" for i in range(1, 7)]}
    assert expected <= set(names), names
    for n in expected:
        assert names[n] == bg.pids[n], f"{n}: heartbeat pid {names[n]}, started as {bg.pids[n]}"


def test_channels_lists_every_channel(standing_set):
    bg, tmp = standing_set
    r = subprocess.run(
        [str(ASV), "channels", "--run", bg.id, "--seconds", "2", "--json"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0, r.stderr
    rows = {c["channel"]: c for c in json.loads(r.stdout)["channels"]}
    expected = {
        "BODY_STATE": "body_state_t",
        "LEG_COMMAND": "leg_command_t",
        "HEARTBEAT": "heartbeat_t",
        "TERRAIN": "terrain_t",
        "VEHICLE_STATE": "vehicle_state_t",
        "VEHICLE_FIT": "vehicle_fit_t",
        **{f"LEG_STATE_{i}": "leg_state_t" for i in range(1, 7)},
    }
    for ch, ty in expected.items():
        assert ch in rows, f"{ch} missing: {sorted(rows)}"
        assert rows[ch]["type"] == ty
        assert rows[ch]["count"] > 0 and rows[ch]["mean_bytes"] > 0
    assert list(rows) == sorted(rows)
    # the table form
    r = subprocess.run(
        [str(ASV), "channels", "--run", bg.id, "--seconds", "1"], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 0 and "BODY_STATE" in r.stdout and "rate Hz" in r.stdout


def test_outside_driver_command_takes_over(standing_set):
    bg, tmp = standing_set
    res = inside(tmp, bg.id, "drive")
    st = res["result"]
    assert st is not None, f"no takeover; last BODY_STATE {res['state']}"
    assert st["input_source"] == 2
    assert abs(st["input_vx"] - 0.3) < 1e-9 and abs(st["input_wz"] - 0.05) < 1e-9
    assert abs(st["ordered_vx"] - 0.3) < 1e-9


def test_two_sets_need_run(standing_set, tmp_path):
    """With two sets running, a command without --run names both and exits 2."""
    bg, _ = standing_set
    other = Background(tmp_path, "--realtime", "--duration", 60)
    try:
        other.wait_up()
        r = subprocess.run([str(ASV), "channels", "--seconds", "0.5"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2
        assert re.search(r"\d+ sets running", r.stderr) and bg.id in r.stderr and other.id in r.stderr
    finally:
        other.close()


def test_lockstep_reply_timeout_makes_the_leg_faulty(built, tmp_path):
    """lockstep: a leg frozen (SIGSTOP) mid-run: 250 ms later the supervisor declares it faulty
    (EVENT naming the missing state), the set goes on without it in containment to the end of the
    scenario, and because the leg never recovered the run exits 1; nothing is left running."""
    bg = Background(tmp_path, "--lockstep", "--scenario", SCEN / "wave_straight.json")
    pids = bg.wait_up()
    try:
        time.sleep(0.5)
        os.kill(pids["leg3"], signal.SIGSTOP)
        status = bg.p.wait(timeout=60)
    finally:
        if alive(pids["leg3"]):
            os.kill(pids["leg3"], signal.SIGCONT)
        bg.close()
    err = bg.stderr()
    assert status == 1, err
    assert re.search(r"leg 3 faulty: no state within 250 ms \(lockstep\)", err), err
    assert re.search(r"leg 3 still faulty at the end of the run", err), err
    assert not [p for p in pids.values() if alive(p)]
