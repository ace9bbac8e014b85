"""./asv drive: the key rules of the console (no network), and the console on a real set under tmux.

The end-to-end test starts a set with `./asv up --realtime --duration 300 --run-id ID` (standing,
waiting for DRIVER_COMMAND), runs `./asv drive --run ID` in a detached tmux session (own tmux server
socket), sends keys and checks BODY_STATE from inside the set's namespace (a listener child that
joins it with asvctl.runs.enter). Everything it starts is stopped by PID / process group at the end.
"""

import json
import os
import selectors
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
VENV_PY = REPO / ".venv" / "bin" / "python"
ASV = REPO / "asv"
RUNS_DIR = REPO / ".asv-state" / "runs"
PROGRAMS = Path(__file__).resolve().parent / "programs"  # the children the tests start


def _kill_group(p, sig=signal.SIGTERM, wait=10.0):
    if p is None or p.poll() is not None:
        return
    try:
        os.killpg(p.pid, sig)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        p.wait(wait)
    except subprocess.TimeoutExpired:
        try:
            os.killpg(p.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        p.wait(5)


from asvctl.procstat import alive as _alive  # noqa: E402  (the one liveness check)


class Listener:
    """JSON lines from the listener child, read with timeouts."""

    def __init__(self, run_id, log_dir):
        env = dict(os.environ)
        self.err = open(Path(log_dir) / "listener.err", "w")
        self.p = subprocess.Popen(
            [str(VENV_PY), str(PROGRAMS / "join_listen.py"), run_id],
            stdout=subprocess.PIPE,
            stderr=self.err,
            env=env,
            process_group=0,
        )
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.p.stdout, selectors.EVENT_READ)
        self.buf = b""
        self.last_body = None
        self.commands = []

    def lines(self, timeout):
        deadline = time.monotonic() + timeout
        while True:
            while b"\n" in self.buf:
                line, self.buf = self.buf.split(b"\n", 1)
                m = json.loads(line)
                if m["ch"] == "BODY_STATE":
                    self.last_body = m
                elif m["ch"] == "DRIVER_COMMAND":
                    self.commands.append(m)
                yield m
            left = deadline - time.monotonic()
            if left <= 0:
                return
            if self.sel.select(min(left, 0.5)):
                chunk = os.read(self.p.stdout.fileno(), 65536)
                if not chunk:
                    return
                self.buf += chunk

    def wait_for(self, pred, timeout, what):
        for m in self.lines(timeout):
            if pred(m):
                return m
        raise AssertionError(f"timed out ({timeout} s) waiting for {what}; last BODY_STATE {self.last_body}")

    def drain(self, seconds):
        for _ in self.lines(seconds):
            pass

    def close(self):
        _kill_group(self.p, wait=3)
        self.p.stdout.close()
        self.err.close()


class AsvSet:
    """`./asv up` in its own process group; stopped by SIGTERM to the launcher at the end."""

    def __init__(self, tmp, run_id, extra=()):
        self.id = run_id
        self.log_path = Path(tmp) / f"up-{run_id}.log"
        self.log = open(self.log_path, "w")
        # the console is tested, not detection: a leg process descheduled for two ticks on this VM
        # would otherwise be a fault that stops the vehicle (docs/reliability.md)
        cmd = [str(ASV), "up", "--realtime", "--duration", "300", "--run-id", run_id, "--miss-limit", "6", *extra]
        self.p = subprocess.Popen(
            cmd, cwd=REPO, stdin=subprocess.DEVNULL, stdout=self.log, stderr=subprocess.STDOUT, process_group=0
        )
        self.run = None

    def output(self):
        return self.log_path.read_text(errors="replace")

    def wait_up(self, timeout=180):
        """Until the run file lists the supervisor and every process sent a heartbeat."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.p.poll() is not None:
                raise AssertionError(f"./asv up ended ({self.p.returncode}):\n{self.output()}")
            f = RUNS_DIR / f"{self.id}.json"
            if f.exists() and "processes are up" in self.output():
                try:
                    self.run = json.loads(f.read_text())
                except ValueError:
                    self.run = None
                if self.run and "supervisor" in self.run.get("pids", {}):
                    return self.run
            time.sleep(0.2)
        raise AssertionError(f"the set did not come up in {timeout} s:\n{self.output()}")

    def stop(self):
        if self.p.poll() is None:
            os.kill(self.p.pid, signal.SIGTERM)
            try:
                self.p.wait(30)
            except subprocess.TimeoutExpired:
                _kill_group(self.p, signal.SIGKILL)
        self.log.close()
        return self.p.returncode

    def assert_all_gone(self):
        assert self.p.poll() is not None
        if self.run:
            left = {n: pid for n, pid in self.run.get("pids", {}).items() if _alive(pid)}
            assert not left, f"still running after ./asv up ended: {left}"
            ns = self.run.get("namespace")
            if ns and self.run.get("mode") == "netns":
                assert not os.path.exists(f"/run/netns/{ns}"), f"namespace {ns} left behind"
        assert not (RUNS_DIR / f"{self.id}.json").exists()


def run_id(prefix):
    return prefix + os.urandom(2).hex()


class Tmux:
    """A detached tmux session on a private server socket (-L) of its own."""

    def __init__(self, sock, name, cmd, x=120, y=40):
        self.sock, self.name = sock, name
        self.tmux(["new-session", "-d", "-s", name, "-x", str(x), "-y", str(y), cmd])

    def tmux(self, args, check=True):
        return subprocess.run(
            ["tmux", "-L", self.sock, *args], capture_output=True, text=True, check=check, timeout=20, cwd=REPO
        )

    def keys(self, *keys):
        for k in keys:
            self.tmux(["send-keys", "-t", self.name, k])
            time.sleep(0.15)

    def capture(self):
        r = self.tmux(["capture-pane", "-p", "-t", self.name], check=False)
        return r.stdout

    def wait_text(self, text, timeout=60):
        deadline = time.monotonic() + timeout
        screen = ""
        while time.monotonic() < deadline:
            screen = self.capture()
            if text in screen:
                return screen
            time.sleep(0.3)
        raise AssertionError(f"{text!r} did not appear within {timeout} s; the pane shows:\n{screen}")

    def kill(self):
        self.tmux(["kill-server"], check=False)


def console_cmd(rid):
    # keep the pane open after the console ends, so that its exit status can be read
    return f"{ASV} drive --run {rid}; echo DRIVE-EXIT=$?; sleep 600"


# --------------------------------------------------------------------------------------------------
# The key rules (no terminal, no network)


def test_driver_keys_clamp_reset_and_stop():
    from asvctl.lcm_tools import drive_console as dc

    d = dc.Driver()
    assert d.key("w") == "changed" and d.active
    for _ in range(30):
        d.key("w")
    assert d.vx == 2.0  # clamped to the driver range
    m = d.command()
    assert (m.vx, m.seq, m.gait, m.reset, m.stop) == (2.0, 1, dc.WAVE, False, False)
    assert dc.text_of(m.source) == "drive"
    for k in "aaa":
        d.key(k)
    d.key("q")
    assert (round(d.vy, 6), round(d.wz, 6)) == (0.3, 0.05)  # a = left (+), q = left turn (+)
    for _ in range(40):
        d.key("e")
    assert d.wz == -1.0
    d.key(" ")
    m = d.command()
    assert m.stop and (m.vx, m.vy, m.wz) == (0.0, 0.0, 0.0)
    d.key("g")  # other gait, with reset in one command only
    m1, m2 = d.command(), d.command()
    assert m1.gait == m2.gait == dc.FTL and m1.reset and not m2.reset and not m2.stop
    assert m2.seq == m1.seq + 1
    for _ in range(15):
        d.key("w")
    for _ in range(20):
        d.key("a")
    assert (d.speed, d.heading) == (1.0, 0.375)
    d.key("q")  # no yaw key in FTL
    assert d.wz == 0.0
    for _ in range(15):
        d.key("s")
    assert d.speed == 0.0
    d.key("r")
    assert d.command().reset and d.gait == dc.FTL
    assert d.key("x") == "quit" and d.key("\x1b") == "quit"


def test_status_block_renders_without_data():
    from asvctl.lcm_tools import drive_console as dc

    lines = dc.status_lines(dc.Driver(), dc.Monitor(), "t", 120)
    text = "\n".join(t for t, _ in lines)
    assert "waiting for BODY_STATE" in text and "x/Esc quit" in text
    assert dc.fmt_period(1e6) == "inf (standing)" and dc.fmt_period(-2.5).startswith("2.500 s")
    assert dc.bar(0.5, 1.0, 21) == "          |#####     "
    assert dc.bar(-3, 1.0, 5).startswith("<")


# --------------------------------------------------------------------------------------------------
# The console on a running set


@pytest.fixture()
def workdir(tmp_path):
    return tmp_path


@pytest.mark.slow
def test_drive_console_on_a_running_set(workdir):
    if shutil.which("tmux") is None:
        pytest.fail("tmux is missing (tools/asvctl/apt-packages.txt lists it; run ./asv setup)")
    rid = run_id("dr")
    aset = AsvSet(workdir, rid)
    listener = t1 = t2 = None
    try:
        aset.wait_up()
        listener = Listener(rid, workdir)
        listener.wait_for(lambda m: m["ch"] == "BODY_STATE", 30, "BODY_STATE")
        b0 = listener.last_body
        assert b0["input_source"] != 2 and abs(b0["vx"]) < 1e-9  # standing, no live input yet

        t1 = Tmux(f"asvtest-{rid}", "drive", console_cmd(rid))
        screen = t1.wait_text("sim time", 60)
        assert "watching" in screen and "w/s vx" in screen
        t1.keys("w", "w", "w")
        b = listener.wait_for(
            lambda m: m["ch"] == "BODY_STATE" and m["input_source"] == 2 and abs(m["input_vx"] - 0.3) < 1e-9,
            10,
            "input vx 0.3 from the console",
        )
        listener.wait_for(lambda m: m["ch"] == "BODY_STATE" and abs(m["ordered_vx"] - 0.3) < 1e-6, 10, "ordered vx 0.3")
        cmds = [c for c in listener.commands if c["source"] == "drive"]
        assert cmds and all(abs(c["vx"] - 0.3) < 1e-9 or c["vx"] in (0.1, 0.2) for c in cmds)
        assert [c["seq"] for c in cmds] == sorted(c["seq"] for c in cmds)

        # the actual rate rises toward the order, and the body moves
        vx0 = listener.last_body["vx"]
        listener.drain(3.0)
        b1 = listener.last_body
        assert b1["vx"] > vx0 and b1["vx"] > 0.05, (vx0, b1)
        assert b1["x"] > b["x"]
        assert b1["ordered_vx"] == pytest.approx(0.3, abs=1e-6)

        # 20 Hz, whole input every time
        n0 = len(listener.commands)
        listener.drain(2.0)
        rate = (len(listener.commands) - n0) / 2.0
        assert 10 <= rate <= 26, rate  # 20 Hz (loose: a loaded 2-core machine delays it)

        screen = t1.capture()
        assert "DRIVING" in screen and "ordered wave: vx +0.30" in screen, screen
        assert "input live" in screen and "vx +0.30" in screen, screen
        vx_line = next(l for l in screen.splitlines() if l.startswith("vx "))
        ordered_shown, actual_shown = (float(v) for v in vx_line.split()[1:3])
        assert ordered_shown == pytest.approx(0.3, abs=1e-3) and actual_shown > 0.05, vx_line
        assert "sim time" in screen and "period" in screen and "pose" in screen
        assert (
            sum(any(s in l for s in ("support", "liftoff", "transfer", "placement")) for l in screen.splitlines()) >= 6
        ), screen
        assert "events:" in screen

        # a resize: the console keeps drawing (keys line at the bottom in a small window too)
        t1.tmux(["resize-window", "-t", "drive", "-x", "70", "-y", "20"])
        time.sleep(1.0)
        small = t1.capture()
        assert "x/Esc quit" in small and "sim time" in small, small
        t1.tmux(["resize-window", "-t", "drive", "-x", "130", "-y", "45"])
        time.sleep(0.5)
        assert "legs  sub-phase" in t1.capture()

        # quit: publishing stops; the vehicle keeps the last command
        t1.keys("x")
        t1.wait_text("DRIVE-EXIT=0", 15)
        listener.drain(0.5)
        n_quit = len(listener.commands)
        listener.drain(1.5)
        assert len(listener.commands) == n_quit, "the console still publishes after quitting"
        assert listener.last_body["input_vx"] == pytest.approx(0.3) and listener.last_body["ordered_vx"] > 0.29

        # a second console (only watching) survives the set going away, and Esc quits it
        t2 = Tmux(f"asvtest-{rid}b", "watch", console_cmd(rid))
        t2.wait_text("sim time", 60)
        listener.close()
        listener = None
        aset.stop()
        screen = t2.wait_text("no BODY_STATE for 2 s", 20)
        assert "watching" in screen
        t2.keys("Escape")
        t2.wait_text("DRIVE-EXIT=0", 15)
        assert "watched only; sent nothing" in t2.capture()
    finally:
        for t in (t1, t2):
            if t is not None:
                t.kill()
        if listener is not None:
            listener.close()
        aset.stop()
    aset.assert_all_gone()
