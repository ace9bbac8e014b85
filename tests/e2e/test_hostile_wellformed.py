"""Well-formed hostile input (docs/security.md), the strong check: the set in lockstep (`./asv up
--lockstep`, separate processes over udpm:// in the set's private network namespace, where an
outsider can send) walks a scenario while `asvctl.lcm_tools.fuzz --hostile` sends >= 100,000
messages that decode perfectly and carry hostile contents, on every channel but DRIVER_COMMAND
(its hostile values: test_hostile_input.py). The trace must be byte-identical to asv_sim's trace of
the same scenario without fuzz (the lockstep set equals asv_sim: test_lockstep_equivalence.py), with
no leg fault; the processes count what they refused per reason (INPUT_REJECTIONS).

The default run sends 20,000 messages (slow); the heavy one 100,000 (ASV_HOSTILE_COUNT changes
it; ./asv reliability runs 1,000,000). On a loaded machine the lockstep set's 250 ms reply timeout
can end a long run early (a late TICK_ACK): docs/security.md "Measured".
"""

import json
import os
import subprocess

import pytest
from test_processes import SIM, VENV_PY, Background

pytestmark = pytest.mark.skipif(os.geteuid() != 0, reason="needs root for named network namespaces")

COUNT = int(os.environ.get("ASV_HOSTILE_COUNT", "100000"))
PER_TICK = 25


def scenario(path, ticks):
    """Wave gait: straight, sideways, turning; `ticks` ticks at 100 Hz (the walk of ./asv reliability's run)."""
    from asvctl.reliability import hostile  # noqa: PLC0415

    return type(path)(hostile.scenario(str(path), ticks))


def test_trust_mirrors_the_event_kinds():
    from asv import event_t
    from asvctl.lcm_tools import trust

    for name in ("TIMEOUT", "LEG_FAULT", "LEG_RECOVERED", "PROCESS_DIED", "PROCESS_RESTARTED", "SAFE_STOP"):
        assert getattr(trust, "KIND_" + name) == getattr(event_t, "KIND_" + name)
    for name in ("WALKING_RESUMED", "RUN_STARTED", "RUN_FINISHED", "LEG_HOLDING"):
        assert getattr(trust, "KIND_" + name) == getattr(event_t, "KIND_" + name)


@pytest.mark.slow
def test_lockstep_hostile_fuzz_gives_the_same_trace(tmp_path):
    identity_run(tmp_path, 20_000)


@pytest.mark.heavy
def test_lockstep_hostile_fuzz_100000_gives_the_same_trace(tmp_path):
    identity_run(tmp_path, COUNT)


def identity_run(tmp_path, count):
    from asvctl.lcm_tools import hostile

    COUNT = count
    # enough ticks for COUNT messages at PER_TICK per tick, with room for the start
    # (twice that: a fuzzer descheduled on a loaded machine falls behind the set and catches up later)
    scen = scenario(tmp_path / "walk.json", 2 * COUNT // PER_TICK + 600)
    ref = tmp_path / "sim.csv"
    r = subprocess.run([str(SIM), str(scen), "--trace", str(ref), "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    fuzzed = tmp_path / "set.csv"
    bg = Background(tmp_path, "--lockstep", "--scenario", scen, "--trace", fuzzed)
    try:
        bg.wait_up()
        f = subprocess.run(
            [
                str(VENV_PY),
                *("-m", "asvctl.lcm_tools.fuzz", "--hostile", "--run", bg.id),
                *("--per-tick", str(PER_TICK), "--count", str(COUNT), "--seed", "19"),
                *("--linger", "1.5", "--max-seconds", str(60 + COUNT / 1000)),
            ],
            capture_output=True,
            text=True,
            timeout=120 + COUNT / 1000,
            process_group=0,
        )
        rc = bg.p.wait(timeout=120 + COUNT / 1000)
    finally:
        bg.close()
    (tmp_path / "fuzz.json").write_text(f.stdout)
    rep = json.loads(f.stdout)
    print("hostile fuzz report:", f.stdout)
    assert f.returncode == 0, (f.stdout, f.stderr[-3000:])
    print("hostile fuzz:", json.dumps({k: rep[k] for k in ("count", "seconds", "rate", "sent_per_kind")}))
    print("sent per channel:", json.dumps(rep["sent_per_channel"]))
    print("refusals per process and reason:", json.dumps(rep["rejections"]))
    assert rc == 0, bg.stderr()[-3000:]
    assert rep["count"] == COUNT
    assert set(rep["sent_per_channel"]) == set(hostile.CHANNELS) and min(rep["sent_per_channel"].values()) > 0
    assert "DRIVER_COMMAND" not in rep["sent_per_channel"]
    assert min(rep["sent_per_kind"].values()) > 0, rep["sent_per_kind"]
    # the identity: as if nothing had been sent (and so no leg fault: the reference has none)
    assert fuzzed.read_bytes() == ref.read_bytes(), "the fuzzed trace differs from asv_sim's"
    # every receiver refused by content, per reason
    sup = rep["rejections"]["supervisor"]["rejected"]
    # (a copy for the current tick, "duplicate", depends on timing: not required)
    for reason in ("wrong_leg", "tick_ahead", "tick_old", "bad_time", "foreign", "impersonation"):
        assert sup[reason] > 0, (reason, sup)
    for leg in range(1, 7):
        got = rep["rejections"][f"leg{leg}"]["rejected"]
        for reason in ("non_finite", "tick_ahead", "tick_old", "not_permitted", "bad_text"):
            assert got[reason] > 0, (leg, reason, got)
    for name in ("recorder", "vehicle"):
        got = rep["rejections"][name]["rejected"]
        assert got["non_finite"] > 0 and got["wrong_leg"] > 0 and got["bad_time"] > 0, (name, got)
