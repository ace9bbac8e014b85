"""./asv log record / play / export (LCM event logs), on sets started by ./asv up in private namespaces."""

import csv
import json
import os
import subprocess
import time
from pathlib import Path

import pytest
from test_processes import ASV, SCEN, Background, procs_mentioning, up

lcm = pytest.importorskip("lcm")

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")


def counts(path):
    """Messages per channel, counted with lcm.EventLog."""
    out = {}
    log = lcm.EventLog(str(path), "r")
    for ev in log:
        out[ev.channel] = out.get(ev.channel, 0) + 1
    log.close()
    return out


def export(log, fmt, out_dir):
    r = subprocess.run(
        [str(ASV), "log", "export", str(log), f"--{fmt}", str(out_dir)], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 0, r.stderr
    return r


def exported_counts(out_dir, fmt):
    got = {}
    errors = {}
    for f in Path(out_dir).iterdir():
        if fmt == "csv":
            with open(f, newline="") as fh:
                rows = list(csv.DictReader(fh))
        else:
            rows = [json.loads(ln) for ln in f.read_text().splitlines()]
        for row in rows:
            got[row["_channel"]] = got.get(row["_channel"], 0) + 1
            if row["_error"]:
                errors[row["_channel"]] = errors.get(row["_channel"], 0) + 1
    return got, errors


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """The recorder's log of a short lockstep run."""
    tmp = tmp_path_factory.mktemp("runlog")
    log = tmp / "run.lcmlog"
    r, _ = up("--lockstep", "--scenario", SCEN / "wave_straight.json", "--duration", 3, "--log", log)
    assert r.returncode == 0, r.stderr
    return log


@pytest.mark.parametrize("fmt", ["csv", "jsonl"])
def test_export_reproduces_counts(run_log, tmp_path, fmt):
    expect = counts(run_log)
    assert expect.get("BODY_STATE") == 300 and expect.get("LEG_STATE_1") == 300
    export(run_log, fmt, tmp_path / "out")
    got, errors = exported_counts(tmp_path / "out", fmt)
    assert got == expect
    assert not errors
    f = tmp_path / "out" / f"BODY_STATE.{fmt}"
    if fmt == "csv":
        with open(f, newline="") as fh:
            rows = list(csv.DictReader(fh))
        assert "position_0" in rows[0] and "ordered_rates_5" in rows[0]
        assert float(rows[-1]["t"]) == pytest.approx(3.0)
        hb = list(csv.DictReader(open(tmp_path / "out" / "HEARTBEAT.csv", newline="")))
        assert {r["name"] for r in hb} >= {"supervisor", "leg1", "recorder"}
    else:
        rows = [json.loads(ln) for ln in f.read_text().splitlines()]
        assert len(rows[0]["position"]) == 3 and rows[-1]["tick"] == 300
        lc = [json.loads(ln) for ln in (tmp_path / "out" / "LEG_COMMAND.jsonl").read_text().splitlines()]
        assert len(lc[0]["H"] if "H" in lc[0] else next(v for v in lc[0].values() if isinstance(v, list))) > 0


def test_export_undecodable_messages_keep_their_rows(tmp_path):
    from asv import body_state_t, heartbeat_t

    log_path = tmp_path / "junk.lcmlog"
    log = lcm.EventLog(str(log_path), "w", overwrite=True)
    hb = heartbeat_t()
    hb.name = list(b"leg1") + [0] * 20
    good = hb.encode()
    body = body_state_t().encode()
    t = 1_000_000
    for i, (ch, data) in enumerate(
        [
            ("HEARTBEAT", good),
            ("HEARTBEAT", good[:20]),
            ("JUNK", b"\x01\x02\x03"),
            ("JUNK", os.urandom(64)),
            ("BODY_STATE", body),
            ("BODY_STATE", body + b"x"),
            ("weird/chan name", good),
            ("EMPTY", b""),
        ]
    ):
        log.write_event(t + i, ch, data)
    log.close()
    expect = counts(log_path)
    for fmt in ("csv", "jsonl"):
        r = export(log_path, fmt, tmp_path / fmt)
        got, errors = exported_counts(tmp_path / fmt, fmt)
        assert got == expect, fmt
        assert errors == {"HEARTBEAT": 1, "JUNK": 2, "BODY_STATE": 1, "EMPTY": 1}, fmt
        assert "8 messages" in r.stdout


def test_record_and_play(tmp_path):
    """log play into a running set while log record records it: the played messages are in the record."""
    from asv import tick_ack_t

    src = tmp_path / "play.lcmlog"
    log = lcm.EventLog(str(src), "w", overwrite=True)
    m = tick_ack_t()
    m.node = list(b"playtest") + [0] * 16
    for i in range(20):
        m.tick = i
        log.write_event(1_000_000 + i * 10_000, "PLAYBACK_TEST", m.encode())
    log.close()

    bg = Background(tmp_path, "--realtime", "--duration", 60)
    rec_path = tmp_path / "rec.lcmlog"
    rec = None
    try:
        bg.wait_up()
        rec = subprocess.Popen(
            [str(ASV), "log", "record", str(rec_path), "--run", bg.id, "--duration", "4"],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            process_group=0,
        )
        time.sleep(1.5)
        r = subprocess.run(
            [str(ASV), "log", "play", str(src), "--run", bg.id], capture_output=True, text=True, timeout=60
        )
        assert r.returncode == 0, r.stderr
        out, err = rec.communicate(timeout=60)
        assert rec.returncode == 0, err
        assert not procs_mentioning(str(rec_path)), "lcm-logger left running"
        assert not procs_mentioning(str(src)), "lcm-logplayer left running"
        c = counts(rec_path)
        assert c.get("PLAYBACK_TEST") == 20, c
        assert c.get("HEARTBEAT", 0) >= 20 and c.get("BODY_STATE", 0) > 100
        assert "messages" in err
    finally:
        if rec is not None and rec.poll() is None:
            os.killpg(rec.pid, 9)
            rec.wait()
        bg.close()


def test_record_needs_a_set(tmp_path):
    r = subprocess.run(
        [str(ASV), "log", "record", str(tmp_path / "x.lcmlog"), "--run", "nosuchset"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "no running set" in r.stderr
