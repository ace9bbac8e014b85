"""Authenticated commands in the process set (docs/security.md "Authenticated commands").

`./asv keygen` writes the key; `./asv up --command-key KEY` (realtime, standing, --allow-fault-injection) in its
private namespace; tests/e2e/programs/auth_probe.py joins it and sends DRIVER_COMMANDs:
  - signed: it drives (BODY_STATE input_vx follows);
  - unsigned, bad tag, another key, a replay of the last one, and after a sender restart (a new epoch) an envelope
    of the old epoch: each refused (input_vx unchanged) and counted in the supervisor's INPUT_REJECTIONS
    (REASON_UNSIGNED, REASON_BAD_TAG, REASON_REPLAY), each reported by an EVENT from the supervisor;
  - a flood of 1,000 refused ones: at most one EVENT per reason per second;
and `./asv fault`: unsigned (straight through asvctl.lcm_tools.inject) leg 3 does not obey it and counts it;
`./asv fault` without the key is a usage error; `./asv fault --command-key KEY delay 3 1` is obeyed (LEG_STATE_3
carries WARN_FAULT_INJECTED). A world-readable key is refused with the fix named. The launcher's own scenario
faults signed: test_scenario_faults_are_signed (slow).
"""

import json
import math
import os
import subprocess
import time
from pathlib import Path

import lcm
import pytest
from asv import event_t, input_rejections_t, leg_state_t
from asvctl.lcm_tools.asvtypes import text
from line_client import LineClient
from test_processes import ASV, BIN, SCEN, VENV_PY, Background, up

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")

R = input_rejections_t
KIND_COMMAND_REJECTED = event_t.KIND_COMMAND_REJECTED


@pytest.fixture(scope="module")
def built():
    for b in ("asv_supervisor", "asv_leg_controller", "asv_terrain_model", "asv_recorder", "asv_vehicle"):
        if not (BIN / b).exists():
            pytest.fail(f"{BIN / b} is missing: run ./asv build")


def keygen(path):
    r = subprocess.run([str(ASV), "keygen", str(path)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert "key id" in r.stdout, r.stdout
    assert (os.stat(path).st_mode & 0o777) == 0o600
    assert len(Path(path).read_text().strip()) == 64
    return path


@pytest.fixture(scope="module")
def keys(tmp_path_factory):
    d = tmp_path_factory.mktemp("keys")
    return keygen(d / "set.key"), keygen(d / "other.key")


def Probe(run_id, key, wrong, max_seconds=120):
    return LineClient("auth_probe.py", run_id, key, wrong, max_seconds)


@pytest.fixture(scope="module")
def keyed_set(built, keys, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("auth")
    bg = Background(tmp, "--realtime", "--duration", 120, "--allow-fault-injection", "--command-key", keys[0])
    probe = None
    try:
        bg.wait_up()
        probe = Probe(bg.id, *keys)
        yield bg, probe
    finally:
        if probe:
            probe.close()
        bg.close()  # SIGINT, then checks by PID and `ip netns list` that nothing is left


def counts(snap, name):
    r = snap["rej"].get(name)
    assert r is not None, f"no INPUT_REJECTIONS from {name}: {snap['rej'].keys()}"
    return r["count"]


def wait_vx(probe, vx, timeout=5.0):
    deadline = time.monotonic() + timeout
    while True:
        s = probe.ask("snap")
        if math.isclose(s["body"].get("input_vx", math.nan), vx, abs_tol=1e-9) or time.monotonic() > deadline:
            return s


def supervisor_rejections(probe, since):
    return [
        e
        for e in probe.ask("events")["events"]
        if e["kind"] == KIND_COMMAND_REJECTED and e["process"] == "supervisor" and e["at"] >= since
    ]


def test_signed_drives_the_rest_is_refused_and_counted(keyed_set):
    bg, probe = keyed_set
    s0 = probe.ask("snap")
    c0 = counts(s0, "supervisor")
    # a signed command drives
    for _ in range(3):
        probe.ask("signed 0.2")
        time.sleep(0.05)
    s = wait_vx(probe, 0.2)
    assert math.isclose(s["body"]["input_vx"], 0.2), s["body"]
    t_refusals = time.monotonic()
    # each of these is refused: the ordered vx stays 0.2
    probe.ask("unsigned 0.35")
    probe.ask("badtag 0.35")
    probe.ask("wrongkey 0.35")
    probe.ask("replay last")  # the newest signed one again
    probe.ask("hold 0.3")  # signed by the old sender, kept back
    r = probe.ask("restart")  # a restarted sender: a larger epoch
    assert r["epoch"] > r["old"]
    probe.ask("signed 0.25")  # the new epoch drives
    s = wait_vx(probe, 0.25)
    assert math.isclose(s["body"]["input_vx"], 0.25), s["body"]
    probe.ask("replay held")  # an envelope of the old epoch (seq above any sent): a replay across the restart
    time.sleep(1.5)  # INPUT_REJECTIONS is published at 1 Hz
    s = probe.ask("snap")
    assert math.isclose(s["body"]["input_vx"], 0.25), s["body"]
    c1 = counts(s, "supervisor")
    d = {n: c1[i] - c0[i] for n, i in (("unsigned", 13), ("bad_tag", 14), ("replay", 15))}
    print("supervisor refusals:", d)
    assert (R.REASON_UNSIGNED, R.REASON_BAD_TAG, R.REASON_REPLAY) == (13, 14, 15)
    assert d == {"unsigned": 1, "bad_tag": 2, "replay": 2}, d
    texts = [e["text"] for e in supervisor_rejections(probe, t_refusals)]
    print("\n".join(texts))
    for what in ("(unsigned)", "(bad tag)", "(unknown key id)", "(replay)"):
        assert any(f"DRIVER_COMMAND from 'authtest' refused {what}" in t for t in texts), (what, texts)
    assert any("epoch" in t and "(replay)" in t for t in texts), texts
    assert bg.p.poll() is None, bg.stderr()[-3000:]


def test_flood_gives_a_bounded_number_of_events(keyed_set):
    bg, probe = keyed_set
    time.sleep(1.1)  # a fresh second for every reason's budget
    c0 = counts(probe.ask("snap"), "supervisor")
    t0 = time.monotonic()
    r = probe.ask("flood 1000")
    time.sleep(1.5)
    s = probe.ask("snap")
    seconds = time.monotonic() - t0
    c1 = counts(s, "supervisor")
    n_unsigned, n_bad = c1[13] - c0[13], c1[14] - c0[14]
    evs = supervisor_rejections(probe, t0)
    print(f"flood: {r}, refused unsigned {n_unsigned}, bad tag {n_bad}, EVENTs {len(evs)} in {seconds:.1f} s")
    # every datagram is counted but for what the kernel may drop under this load (docs/hostile_input.md)
    assert 475 <= n_unsigned <= 500 and 475 <= n_bad <= 500, (n_unsigned, n_bad)
    # at most one EVENT per reason per second (+1 for the partial second at each end)
    assert 2 <= len(evs) <= 2 * (math.ceil(seconds) + 1), [e["text"] for e in evs]
    assert any("more since the last such EVENT" in e["text"] for e in evs) or len(evs) == 2, [e["text"] for e in evs]
    assert math.isclose(s["body"]["input_vx"], 0.25), s["body"]  # nothing of the flood drove


def fault(run_id, *args, key=None):
    cmd = [str(ASV), "fault", "--run", run_id, *map(str, args)] + (["--command-key", str(key)] if key else [])
    return subprocess.run(cmd, capture_output=True, text=True, timeout=180)  # ./asv fault on a loaded machine


def test_signed_fault_injects_unsigned_does_not(keyed_set, keys):
    bg, probe = keyed_set
    flag = leg_state_t.WARN_FAULT_INJECTED
    s0 = probe.ask("snap")
    assert not s0["leg3"]["warnings"] & flag
    c0 = counts(s0, "leg3")
    # ./asv fault without the key: a usage error naming the option
    r = fault(bg.id, "delay", 3, 1)
    assert r.returncode == 2 and "--command-key" in r.stderr, r.stderr
    # an unsigned FAULT_INJECT on the group: leg 3 refuses it and counts it
    from asvctl import runs

    run_ = runs.load(bg.id)
    ns = run_.namespace
    plain = subprocess.run(
        [
            "ip",
            "netns",
            "exec",
            ns,
            str(VENV_PY),
            "-m",
            "asvctl.lcm_tools.inject",
            "--lcm-url",
            run_.lcm_url,
            "--fault",
            json.dumps({"leg": 3, "kind": "delay", "delay_s": 0.001, "source": "intruder"}),
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert plain.returncode == 0, plain.stderr
    time.sleep(1.5)
    s1 = probe.ask("snap")
    assert not s1["leg3"]["warnings"] & flag, s1["leg3"]
    c1 = counts(s1, "leg3")
    assert c1[R.REASON_UNSIGNED] - c0[R.REASON_UNSIGNED] == 1, (c0, c1)
    assert any(
        e["process"] == "leg3" and "FAULT_INJECT from 'intruder' refused (unsigned)" in e["text"]
        for e in probe.ask("events")["events"]
    )
    # signed: obeyed
    r = fault(bg.id, "delay", 3, 1, key=keys[0])
    assert r.returncode == 0, r.stderr
    deadline = time.monotonic() + 5
    while not probe.ask("snap")["leg3"]["warnings"] & flag:
        assert time.monotonic() < deadline, "leg 3 did not obey the signed FAULT_INJECT"
        time.sleep(0.1)
    # a wrong key: refused by ./asv fault's leg (bad tag counted), the delay stays until a signed clear
    r = fault(bg.id, "clear", 3, key=keys[1])
    assert r.returncode == 0, r.stderr
    time.sleep(1.5)
    s2 = probe.ask("snap")
    assert s2["leg3"]["warnings"] & flag
    assert counts(s2, "leg3")[R.REASON_BAD_TAG] - c1[R.REASON_BAD_TAG] == 1
    r = fault(bg.id, "clear", 3, key=keys[0])
    assert r.returncode == 0, r.stderr
    deadline = time.monotonic() + 5
    while probe.ask("snap")["leg3"]["warnings"] & flag:
        assert time.monotonic() < deadline, "leg 3 did not obey the signed clear"
        time.sleep(0.1)
    assert bg.p.poll() is None, bg.stderr()[-3000:]


def test_world_readable_key_is_refused(built, tmp_path):
    k = tmp_path / "open.key"
    k.write_text("ab" * 32 + "\n")
    os.chmod(k, 0o644)
    r = subprocess.run([str(ASV), "up", "--command-key", str(k), "--duration", "1"], capture_output=True, text=True)
    assert r.returncode == 2 and "mode 0644" in r.stderr and f"chmod 600 {k}" in r.stderr, r.stderr
    for b in ("asv_supervisor", "asv_vehicle"):
        r = subprocess.run([str(BIN / b), "--command-key", str(k)], capture_output=True, text=True, timeout=10)
        assert r.returncode == 2 and "mode 0644" in r.stderr, (b, r.stderr)
    r = subprocess.run(
        [str(BIN / "asv_leg_controller"), "--leg", "1", "--command-key", str(k)], capture_output=True, text=True
    )
    assert r.returncode == 2 and "mode 0644" in r.stderr, r.stderr


@pytest.mark.slow
def test_scenario_faults_are_signed(built, keys, tmp_path):
    """The launcher signs the scenario's faults: with --command-key a garble of leg 3 still faults it (detected,
    recovered), and the log has FAULT_INJECT_SIGNED from the launcher and no plain FAULT_INJECT."""
    d = json.loads((SCEN / "wave_straight.json").read_text())
    d.update(name="auth_faults", duration=8.0, auto_resume=True)
    d["faults"] = [{"t": 1.5, "fault": "garble", "leg": 3}, {"t": 2.0, "fault": "clear", "leg": 3}]
    sc = tmp_path / "auth_faults.json"
    sc.write_text(json.dumps(d))
    log = tmp_path / "auth.lcmlog"
    r, _ = up("--lockstep", "--scenario", sc, "--command-key", keys[0], "--log", log, timeout=120)
    assert r.returncode == 0, r.stderr[-4000:]
    channels, faults = {}, []
    from asv import signed_command_t

    for ev in lcm.EventLog(str(log), "r"):
        channels[ev.channel] = channels.get(ev.channel, 0) + 1
        if ev.channel == "FAULT_INJECT_SIGNED":
            faults.append(text(signed_command_t.decode(ev.data).source))
        if ev.channel == "EVENT":
            e = event_t.decode(ev.data)
            if e.kind == event_t.KIND_LEG_FAULT:
                faults.append(f"fault leg {e.leg}")
    assert "FAULT_INJECT" not in channels, channels
    assert faults[:1] == ["launcher"] and "fault leg 3" in faults, faults
    assert channels.get("FAULT_INJECT_SIGNED") == 2, channels
