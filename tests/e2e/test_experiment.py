"""./asv experiment (docs/reproduction.md): the turning envelope in --quick form with its numbers, the result
cache (a second run executes nothing, a wider grid runs only the new cells), the Dask cluster path (a
LocalCluster inside a private network namespace; a worker with another engine refused), envelope-dt, and
the envelope model against a bisected limit."""

import csv
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from asvctl.experiments import experiments, runner
from conftest import REPO, SIM

ASV = REPO / "asv"
PROGRAMS = Path(__file__).resolve().parent / "programs"


@pytest.fixture(scope="module")
def built(sim_built):
    return sim_built


def asv_experiment(*args, timeout=600):
    r = subprocess.run([str(ASV), "experiment", *map(str, args)], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r


def executed(stdout):
    m = re.search(r"\((\d+) runs executed, (\d+) cached\)", stdout)
    assert m, stdout
    return int(m.group(1)), int(m.group(2))


@pytest.fixture(scope="module")
def quick(built, tmp_path_factory):
    """./asv experiment turning --quick on the constrained volume, with stills."""
    d = tmp_path_factory.mktemp("turning")
    out, cache = d / "out", d / "cache.sqlite"
    r = asv_experiment(
        "turning", "--quick", "--working-volume", "constrained", "--out", out, "--cache", cache, "--jobs", 2
    )
    with open(out / "turning.csv") as f:
        rows = list(csv.DictReader(f))
    return {"out": out, "cache": cache, "rows": rows, "stdout": r.stdout}


def cell(rows, speed, heading):
    (r,) = [r for r in rows if float(r["speed"]) == speed and float(r["heading"]) == heading]
    return r


def test_quick_turning_numbers(quick):
    rows = quick["rows"]
    assert len(rows) == 2 * 3 * 2  # speeds x magnitudes x sides
    for col in "working_volume,speed,heading,outcome,radius_L,decel_duty,fail_kind,fail_leg,fail_deg".split(","):
        assert col in rows[0]
    # a gentle turn at 0.3 m/s is clean, with the radius the heading gives (about 30 body lengths)
    gentle = cell(rows, 0.3, 0.01)
    assert gentle["outcome"] == "clean"
    assert 25.0 < float(gentle["radius_L"]) < 35.0
    assert float(gentle["decel_duty"]) == 0.0
    # the hardest turn fails: a supporting foot leaves its volume early in the turn, the foot named
    hard = cell(rows, 0.3, 0.375)
    assert hard["outcome"] == "fail" and hard["fail_kind"] == "cwv"
    assert int(hard["fail_leg"]) == 2  # the right front leg in a left turn
    assert 0.0 < float(hard["fail_deg"]) < 20.0
    assert hard["radius_L"] in ("", "nan") or math.isnan(float(hard["radius_L"]))
    right = cell(rows, 0.3, -0.375)
    assert right["outcome"] == "fail" and int(right["fail_leg"]) == 1  # the mirror image: the left front leg


def test_quick_outputs(quick):
    out = quick["out"]
    for name in ("turning.csv", "envelope_thesis.png", "envelope_strict.png", "radius.png", "report.md"):
        assert (out / name).stat().st_size > 1000, name
    report = (out / "report.md").read_text()
    assert "18 times the body length" in report  # the thesis's words next to ours
    assert "./asv experiment turning --quick" in report  # the command that made it
    stills = sorted(p.name for p in out.glob("still_*.png"))
    assert "still_fail.png" in stills and "still_clean.png" in stills
    assert "![fail](still_fail.png)" in report


def test_cache_second_run_executes_nothing_and_a_wider_grid_only_the_new_cells(quick):
    r = asv_experiment(
        "turning",
        "--quick",
        "--working-volume",
        "constrained",
        "--out",
        quick["out"],
        "--cache",
        quick["cache"],
        "--no-stills",
    )
    assert executed(r.stdout) == (0, 12)
    r = asv_experiment(
        "turning",
        "--working-volume",
        "constrained",
        "--speeds",
        "0.3,1.0",
        "--headings",
        "0.01,0.05,0.375,0.1",
        "--out",
        quick["out"],
        "--cache",
        quick["cache"],
        "--no-stills",
    )
    assert executed(r.stdout) == (4, 12)  # 2 speeds x 1 new magnitude x 2 sides


def test_cluster_runs_on_the_workers_and_refuses_another_engine(built, tmp_path):
    # another engine: the same binary with one byte appended (same git version, another SHA-256)
    other = tmp_path / "asv_sim_other"
    shutil.copyfile(SIM, other)
    with open(other, "ab") as f:
        f.write(b"\0")
    other.chmod(0o755)
    prog = PROGRAMS / "experiment_cluster.py"
    cmd = f"ip link set lo up && exec {sys.executable} {prog} {tmp_path} {other} 1.0 0.05,0.375"
    r = subprocess.run(["unshare", "-n", "sh", "-c", cmd], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert len(out["worker_pids"]) == 2 and out["client_pid"] not in out["worker_pids"]
    assert out["executed"] == 4
    assert set(out["pids"]) <= set(out["worker_pids"])  # every run executed in a worker process
    assert out["refused"] and "refused" in out["refused"] and "2 of 2 workers" in out["refused"]
    # the cluster's rows equal a local run's, number for number (where and how long they ran aside)
    local = experiments.turning(
        working_volume="constrained",
        speeds=[1.0],
        headings=[0.05, 0.375],
        cache=str(tmp_path / "local.sqlite"),
        stills=False,
    )
    assert local.attrs["executed"] == 4
    where = {"pid", "host", "wall_s"}
    local_rows = runner.Cache(str(tmp_path / "local.sqlite")).all_rows()
    assert [{k: v for k, v in r.items() if k not in where} for r in out["rows"]] == [
        {k: v for k, v in r.items() if k not in where} for r in local_rows
    ]
    assert {r["outcome"] for r in local_rows} == {"decel", "fail"}


def test_envelope_dt_quick(built, tmp_path):
    s = experiments.envelope_dt(
        speeds=[1.0], headings=[0.05, 0.2], dts=[0.02, 0.01], cache=str(tmp_path / "c.sqlite"), out=str(tmp_path)
    )
    strict = s[s.rule == "strict"].set_index("dt")
    assert set(strict.index) == {0.02, 0.01}
    for dt in (0.02, 0.01):
        assert 0.05 <= strict.loc[dt, "heading_limit_left"] < 0.2
        assert 0.05 <= strict.loc[dt, "heading_limit_right"] < 0.2
    assert (tmp_path / "envelope_dt.png").exists() and (tmp_path / "report.md").exists()


def test_model_against_bisected_limits(built, tmp_path):
    """The model of docs/reproduction.md (its foothold recursion) against the engine's bisected heading
    limits at 1.0 m/s, constrained volume, both sides: the limit and the radius at it within 15 %, and the
    foot that fails just beyond it the same (leg 5 in left turns, leg 6 in right ones, at x_max)."""
    table = experiments.turning(
        working_volume="constrained",
        speeds=[1.0],
        headings=[0.15, 0.3],
        cache=str(tmp_path / "c.sqlite"),
        bisect=True,
        stills=False,
    )
    lim = table.attrs["limits"].set_index("side")
    pred = table.attrs["model"].set_index("side")
    runs = table.attrs["bisect_runs"]
    for side, leg in (("left", 5), ("right", 6)):
        sweep, m = lim.loc[side], pred.loc[side]
        assert sweep.limit_reached and m.limit_reached
        assert sweep.outcome_at_limit in ("clean", "decel") and m.outcome_at_limit in ("clean", "decel")
        assert abs(m.heading_limit - sweep.limit) <= 0.15 * sweep.limit, (side, m.heading_limit, sweep.limit)
        assert abs(m.radius_L - sweep.radius_L_at_limit) <= 0.15 * sweep.radius_L_at_limit, (
            side,
            m.radius_L,
            sweep.radius_L_at_limit,
        )
        g = runs[(runs.side == side) & (runs.outcome == "fail")]
        beyond = g.loc[g.heading.abs().idxmin()]
        assert int(beyond.fail_leg) == int(m.failing_leg) == leg, beyond.fail_detail
        assert beyond.first_cwv_face == m.face == "x_max"
