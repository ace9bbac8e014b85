"""asvctl.runs: run files (write, read, select), ids, the request files of ./asv fault restart,
and procstat's liveness check that they rely on."""

import json
import os
import subprocess
import sys
import time

import psutil
import pytest
from asvctl import procstat, runs
from asvctl.errors import UsageError


@pytest.fixture
def runs_dir(tmp_path, monkeypatch):
    d = tmp_path / "runs"
    monkeypatch.setattr(runs, "RUNS_DIR", str(d))
    return d


def test_round_trip_of_a_run_file(runs_dir):
    r = runs.Run("ab12", mode="userns", holder_pid=123, pids={"leg1": 4}, pid_starts={"leg1": 5.5}, boards=1)
    r.allow_fault_injection = True
    r.save()
    data = json.loads((runs_dir / "ab12.json").read_text())
    assert set(data) == set(runs.Run.FIELDS)
    assert data["launcher_pid"] == os.getpid() and data["launcher_start"] == procstat.start_time(os.getpid())
    back = runs.load("ab12")
    assert back.to_json() == r.to_json()
    assert back.alive()  # this process is its launcher
    r.remove()
    assert runs.load("ab12") is None


def test_stale_runs_are_removed_and_live_ones_selected(runs_dir):
    live = runs.Run("live")
    live.save()
    dead = runs.Run("dead", launcher_pid=os.getpid(), launcher_start=1.0)  # another process's start time
    dead.save()
    (runs_dir / "broken.json").write_text("{not json")
    assert [r.id for r in runs.list_runs()] == ["live"]
    assert not (runs_dir / "dead.json").exists()
    assert runs.select().id == "live"
    assert runs.select("live").id == "live"
    with pytest.raises(UsageError, match="no running set 'nope' \\(running: live\\)"):
        runs.select("nope")
    runs.Run("two").save()
    with pytest.raises(UsageError, match="2 sets running"):
        runs.select()


def test_no_running_set(runs_dir):
    with pytest.raises(UsageError, match="no running set: start one with ./asv up"):
        runs.select()


@pytest.mark.parametrize(
    "rid, ok",
    [("ab12", True), ("a-b_c", True), ("x" * 11, True), ("x" * 12, False), ("", False), ("a/b", False), ("a b", False)],
)
def test_valid_id(rid, ok):
    assert runs.valid_id(rid) is ok


def test_requests_are_answered_in_order(runs_dir):
    r = runs.Run("req1")
    r.save()
    os.makedirs(runs.requests_dir("req1"))
    for leg in (2, 5):
        rid = f"r{leg}"
        with open(os.path.join(runs.requests_dir("req1"), f"{rid}.json"), "w") as f:
            json.dump({"action": "restart", "leg": leg, "id": rid}, f)
        os.utime(os.path.join(runs.requests_dir("req1"), f"{rid}.json"), (leg, leg))
    got = runs.take_requests("req1")
    assert [(rid, q["leg"]) for rid, q in got] == [("r2", 2), ("r5", 5)]
    assert runs.take_requests("req1") == []  # taken: removed
    runs.answer_request("req1", "r2", {"ok": True, "text": "leg2 restarted"})
    with open(os.path.join(runs.requests_dir("req1"), "r2.reply")) as f:
        assert json.load(f) == {"ok": True, "text": "leg2 restarted"}


def test_submit_request_fails_without_a_launcher(runs_dir):
    r = runs.Run("gone", launcher_pid=os.getpid(), launcher_start=1.0)
    r.save()
    os.makedirs(runs.requests_dir("gone"))
    with pytest.raises(Exception, match="ended before answering"):
        runs.submit_request(r, {"action": "restart", "leg": 1}, timeout=2.0)


def test_liveness_zombies_and_reused_pids():
    assert procstat.alive(os.getpid())
    assert procstat.alive(os.getpid(), procstat.start_time(os.getpid()))
    assert not procstat.alive(os.getpid(), procstat.start_time(os.getpid()) - 10.0)  # another process's pid
    assert not procstat.alive(0) and not procstat.alive(-1)
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and psutil.Process(p.pid).status() != psutil.STATUS_ZOMBIE:
        time.sleep(0.01)
    assert psutil.Process(p.pid).status() == psutil.STATUS_ZOMBIE  # ended, not waited for
    assert not procstat.alive(p.pid)  # a zombie is not alive
    p.wait()
    assert not procstat.alive(p.pid)
    assert procstat.start_time(p.pid) is None


def test_stop_group_ends_a_process_that_ignores_sigterm():
    p = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import signal, time; signal.signal(signal.SIGTERM, signal.SIG_IGN); print(1, flush=True); time.sleep(60)",
        ],
        stdout=subprocess.PIPE,
        process_group=0,
    )
    p.stdout.readline()
    assert procstat.stop_group(p, timeout=0.3) == -9
    assert not procstat.alive(p.pid)
