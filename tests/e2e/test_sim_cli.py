"""asv_sim's command line (CLI11, the fault options shared with asv_supervisor), --stats, and
--version on every binary (the git version and the SHA-256 of the binary itself)."""

import hashlib
import os
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
SIM = BIN / "asv_sim"
WAVE = REPO / "scenarios" / "wave_straight.json"
BINARIES = [
    "asv_sim",
    "asv_supervisor",
    "asv_leg_controller",
    "asv_terrain_model",
    "asv_recorder",
    "asv_vehicle",
    "asv_display",
]


def run(*args):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("name", BINARIES)
def test_version_names_the_git_version_and_the_binarys_sha256(name):
    binary = BIN / name
    if not binary.exists():
        pytest.fail(f"{binary} is missing: run ./asv build")
    r = run(binary, "--version")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2, r.stdout
    m = re.fullmatch(rf"{name} (\S+)", lines[0])
    assert m, lines[0]
    assert re.fullmatch(r"[0-9a-f]{12}(-dirty)?|unknown", m.group(1)), m.group(1)
    m = re.fullmatch(r"sha256 ([0-9a-f]{64})  (.+)", lines[1])
    assert m, lines[1]
    assert m.group(1) == hashlib.sha256(binary.read_bytes()).hexdigest()
    assert Path(m.group(2)).resolve() == binary.resolve()


@pytest.mark.parametrize(
    "args,message",
    [
        ((), "scenario is required"),
        ((WAVE, "--miss-limit", "0"), "--miss-limit: '0': expected an integer 1..1000"),
        ((WAVE, "--miss-limit", "1001"), "--miss-limit: '1001': expected an integer 1..1000"),
        ((WAVE, "--miss-limit", "two"), "--miss-limit: 'two': expected an integer 1..1000"),
        ((WAVE, "--engine", "udpm"), "--engine: udpm not in {inproc,memq}"),
        ((WAVE, "--bogus"), "--bogus"),
        ((WAVE, WAVE), "not expected"),
        ((WAVE, "--trace"), "--trace"),
    ],
)
def test_usage_errors_exit_2_naming_the_value(args, message):
    r = run(SIM, *args)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stderr.startswith("asv_sim: "), r.stderr
    assert message in r.stderr, r.stderr
    assert r.stdout == ""


def test_supervisor_shares_the_fault_options():
    r = run(BIN / "asv_supervisor", "--miss-limit", "0")
    assert r.returncode == 2
    assert "--miss-limit: '0': expected an integer 1..1000" in r.stderr
    h = run(BIN / "asv_supervisor", "--help").stdout
    for option in ("--miss-limit", "--auto-resume", "--no-containment"):
        assert option in h
    assert re.search(r"--miss-limit N:INT in 1\.\.1000=2", run(SIM, "--help").stdout)


def stats(stdout):
    out = {}
    for m in re.finditer(r"^    (\S+)\s+(\d+) messages\s+(\d+) bytes$", stdout, re.M):
        out[m.group(1)] = (int(m.group(2)), int(m.group(3)))
    return out


def test_stats_count_every_channel_and_both_engines_agree(tmp_path):
    runs = {}
    for engine in ("inproc", "memq"):
        r = run(SIM, WAVE, "--quiet", "--stats", "--engine", engine, "--trace", tmp_path / f"{engine}.csv")
        assert r.returncode == 0, r.stderr
        runs[engine] = stats(r.stdout)
    s = runs["inproc"]
    assert s == runs["memq"]
    ticks = 2000  # 20 s at 10 ms
    for channel in (
        "LEG_COMMAND",
        "BODY_STATE",
        "VEHICLE_STATE",
        "VEHICLE_FIT",
        *(f"LEG_STATE_{i}" for i in range(1, 7)),
    ):
        assert s[channel][0] == ticks, (channel, s[channel])
    assert s["TICK_ACK"][0] == 2 * ticks  # the recorder's and the vehicle's
    assert s["TERRAIN"][0] == 1
    assert s["EVENT"][0] == 2  # run started, run finished
    assert s["LEG_COMMAND"][1] == ticks * 1189  # 1,189 bytes each, with the fingerprint
    assert s["LEG_STATE_1"][1] == ticks * 225
    total = s.pop("total")
    assert total == (sum(c[0] for c in s.values()), sum(c[1] for c in s.values()))
    assert (tmp_path / "inproc.csv").read_bytes() == (tmp_path / "memq.csv").read_bytes()
