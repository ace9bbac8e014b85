"""Recordings that survive (docs/reliability.md "Recordings that survive").

- `./asv log export` reads a log cut in the middle of an event (a recorder killed mid-write) up to its
  last complete event and says where it ends; --join reads F, F.part002, ... as one log;
- the recorder's parts are named so they sort in order (process_set.part_path);
- a full disk: the lockstep set records onto a 192 KiB tmpfs mounted in a mount namespace of its own
  (unshare -m, inside which ./asv up makes its network namespace as always): the recorder reports an
  ERROR EVENT naming the file and "No space left on device", the set walks on to the end (exit 0), and
  what was written stays readable: the trace ends at a complete row, the log at a complete event.
"""

import json
import os
import shutil
import subprocess

import lcm
import pytest
from asvctl import process_set
from asvctl.reliability import matrix as rel
from test_processes import ASV, BIN, VENV_PY, assert_clean, new_id


def write_log(path, n, size=100, start=0):
    log = lcm.EventLog(str(path), "w", overwrite=True)
    for i in range(n):
        log.write_event(1_000_000 + start + i, "CH", bytes([i % 256]) * size)
    log.close()


def export(*args):
    return subprocess.run(
        [str(VENV_PY), "-m", "asvctl.lcm_tools.export", *map(str, args)], capture_output=True, text=True, timeout=60
    )


def test_export_reads_a_cut_log_and_says_where_it_ends(tmp_path):
    whole = tmp_path / "whole.lcmlog"
    write_log(whole, 10)
    data = whole.read_bytes()
    assert len(data) == 10 * (28 + 2 + 100)
    cut = tmp_path / "cut.lcmlog"
    cut.write_bytes(data[: 7 * 130 + 61])  # inside the eighth event's payload
    r = export(cut, "--csv", tmp_path / "x")
    assert r.returncode == 0, r.stderr
    assert "ends in the middle of an event: read up to its last complete event (event 7, byte 910 of 971)" in r.stdout
    assert "the last 61 bytes are ignored" in r.stdout
    assert len((tmp_path / "x" / "CH.csv").read_text().splitlines()) == 1 + 7
    cut.write_bytes(data[: 3 * 130 + 10])  # inside the fourth event's header
    r = export(cut, "--count")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["total"] == 3 and "byte 390 of 400" in out["cut"][0], out
    r = export(whole, "--count")
    assert "cut" not in json.loads(r.stdout)


def test_parts_sort_in_order_and_join(tmp_path):
    base = tmp_path / "run.lcmlog"
    names = [process_set.part_path(str(base), p) for p in (1, 2, 3, 10)]
    assert names[0] == str(base) and names[1].endswith("run.lcmlog.part002") and names[3].endswith(".part010")
    assert sorted(names) == names
    assert process_set.part_path(names[2], 4).endswith("run.lcmlog.part004")
    cmd = ["asv_recorder", "--trace", "t.csv", "--log", "l.lcmlog", "--summary-json", "s.json"]
    assert process_set.with_part(cmd, 2) == [
        "asv_recorder",
        "--trace",
        "t.csv.part002",
        "--log",
        "l.lcmlog.part002",
        "--summary-json",
        "s.json",
    ]
    write_log(base, 5)
    write_log(names[1], 4, start=5)
    write_log(names[2], 3, start=9)
    r = export(base, "--join", "--csv", tmp_path / "x")
    assert r.returncode == 0, r.stderr
    assert f"read as one log: {base}, {names[1]}, {names[2]}" in r.stdout
    rows = (tmp_path / "x" / "CH.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [1_000_000 + i for i in range(12)]


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() != 0, reason="needs root: a mount namespace and named network namespaces")
@pytest.mark.skipif(shutil.which("unshare") is None, reason="needs unshare(1)")
def test_full_disk_recorder_reports_and_the_set_walks_on(tmp_path):
    for b in ("asv_supervisor", "asv_recorder"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")
    sc = rel.base_scenario("wave", 4.0, name="full_disk")
    sp = tmp_path / "full_disk.json"
    sp.write_text(json.dumps(sc))
    mnt, kept = tmp_path / "small", tmp_path / "kept"
    mnt.mkdir()
    kept.mkdir()
    run_id = new_id()
    script = (
        f"mount -t tmpfs -o size=192k asv-test-full-disk {mnt} && "
        f"{ASV} up --lockstep --scenario {sp} --trace {mnt}/t.csv --log {mnt}/t.lcmlog --run-id {run_id}; "
        f"rc=$?; cp -a {mnt}/. {kept}/; exit $rc"
    )
    r = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", script],
        capture_output=True,
        text=True,
        timeout=180,
        stdin=subprocess.DEVNULL,
    )
    assert_clean(run_id)
    err = r.stderr
    assert r.returncode == 0, err[-5000:]
    assert "400 ticks" in err, err[-3000:]
    # the recorder's ERROR EVENT, as the launcher prints it, and its own clear message
    assert "EVENT ERROR from recorder" in err and "No space left on device" in err, err[-5000:]
    assert "cannot write the event log: No space left on device" in err, err[-3000:]
    # what was written is readable: the trace ends at a complete row, the log at a complete event
    trace = (kept / "t.csv").read_text()
    if trace:
        assert trace.endswith("\n")
        lines = trace.splitlines()
        width = len(lines[0].split(","))
        assert all(len(ln.split(",")) == width for ln in lines[1:])
        ticks = [int(ln.split(",")[77]) for ln in lines[1:]]
        assert ticks == list(range(1, len(ticks) + 1))
    x = export(kept / "t.lcmlog", "--csv", tmp_path / "x")
    assert x.returncode == 0, x.stderr
    assert "ends in the middle" not in x.stdout, x.stdout
    assert "(0 not decoded)" in x.stdout, x.stdout
