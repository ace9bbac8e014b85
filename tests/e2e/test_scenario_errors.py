"""A bad scenario file stops `./asv sim` before anything runs: exit status 2, a message on stderr that names
the file and the field (docs/scenarios.md), and no trace written. Also: an unknown flag is a usage error (2).

Run: pytest tests/e2e/test_scenario_errors.py  (needs the `asv` launcher at the repo root; it builds on first use,
hence the generous timeout).
"""

import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
ASV = REPO / "asv"
BAD = pathlib.Path(__file__).resolve().parent / "bad_scenarios"
TIMEOUT_S = 120

# file -> text that stderr must contain besides the file's name: the field (or, for a syntax error, the
# line:column that follows the file name)
CASES = {
    "syntax_error.json": ":5:12: syntax error",
    "unknown_key.json": "durration: unknown key; accepted keys:",
    "missing_field.json": "commands[0].wz: missing",
    "wrong_type.json": "dt: expected a number",
    "non_finite.json": "commands[0].vx: number 1e999 is out of range",
    "first_t_not_zero.json": "commands[0].t: 0.5 is not 0",
    "t_not_rising.json": "commands[2].t: 0.5 is not greater than the previous command's t",
    "unknown_gait.json": "gait: \"trot\" is not a gait",
    "wave_key_in_ftl.json": "commands[1].vx: a wave-gait key, but the gait at this command is ftl",
}


def run_sim(args, cwd):
    return subprocess.run([str(ASV), "sim", *args], cwd=cwd, capture_output=True, text=True, timeout=TIMEOUT_S)


def no_trace(trace: pathlib.Path):
    siblings = sorted(p.name for p in trace.parent.iterdir())
    return not trace.exists() and not any(n.startswith(trace.name) for n in siblings), siblings


def test_every_bad_scenario_has_a_case():
    assert sorted(p.name for p in BAD.glob("*.json")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_scenario_is_rejected_before_running(name, tmp_path):
    scenario = BAD / name
    trace = tmp_path / "x.csv"
    r = run_sim([str(scenario), "--trace", str(trace)], cwd=REPO)
    assert r.returncode == 2, f"exit {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert name in r.stderr, r.stderr
    assert CASES[name] in r.stderr, r.stderr
    ok, files = no_trace(trace)
    assert ok, f"a trace was written: {files}"


def test_unknown_flag_is_a_usage_error(tmp_path):
    trace = tmp_path / "x.csv"
    r = run_sim([str(REPO / "scenarios" / "wave_straight.json"), "--trace", str(trace), "--no-such-flag"], cwd=REPO)
    assert r.returncode == 2, f"exit {r.returncode}\nstdout:\n{r.stdout}\nstderr:\n{r.stderr}"
    assert "--no-such-flag" in r.stderr, r.stderr
    ok, files = no_trace(trace)
    assert ok, f"a trace was written: {files}"
