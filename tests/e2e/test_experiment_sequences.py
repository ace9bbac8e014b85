"""./asv experiment sequences (docs/creep.md): two sequences at two placing offsets through the command, its
CSV, report and plot, the eps = 0 rows equal to each other (the FTL gait), the cache, and the refused options."""

import csv
import re
import subprocess

import pytest
from asvctl.experiments import sequences
from conftest import REPO

ASV = REPO / "asv"
pytestmark = pytest.mark.slow


def asv(*args, timeout=600):
    return subprocess.run([str(ASV), *map(str, args)], capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def result(sim_built, tmp_path_factory):
    d = tmp_path_factory.mktemp("sequences")
    out, cache = d / "out", d / "cache.sqlite"
    args = ["experiment", "sequences", "--sequences", "1,25", "--offsets", "0,0.05", "--out", out, "--cache", cache]
    r = asv(*args, "--jobs", 2, "--quiet")
    assert r.returncode == 0, f"{r.stdout}\n{r.stderr}"
    with open(out / "sequences.csv") as f:
        rows = list(csv.DictReader(f))
    again = asv(*args, "--jobs", 1, "--quiet")
    return {"out": out, "rows": rows, "stdout": r.stdout, "again": again}


def test_table_and_outputs(result):
    rows = result["rows"]
    assert len(rows) == 4
    for col in ("number", "sequence", "position", "placing_offset", "min_margin", "stable"):
        assert col in rows[0]
    by = {(int(r["number"]), float(r["placing_offset"])): r for r in rows}
    assert by[(1, 0.0)]["sequence"] == "123645" and by[(25, 0.0)]["sequence"] == "145236"
    assert by[(1, 0.0)]["position"] == "1" and by[(25, 0.0)]["position"] == "3"
    # eps = 0 is the FTL tripod gait for every sequence: the same margin, statically stable
    assert by[(1, 0.0)]["min_margin"] == by[(25, 0.0)]["min_margin"]
    assert float(by[(1, 0.0)]["min_margin"]) > 0.1 and by[(1, 0.0)]["stable"] == "True"
    for r in rows:
        assert float(r["speed"]) > 0.5  # it walks
        assert float(r["follow_max"]) < 1e-3  # the FTL chain holds
    for name in ("report.md", "margin_vs_offset.png", "sequences_summary.csv"):
        assert (result["out"] / name).stat().st_size > 0
    assert "Best at" in (result["out"] / "report.md").read_text()
    assert re.search(r"best\s+sequence", result["stdout"]), result["stdout"]


def test_second_run_from_the_cache(result):
    again = result["again"]
    assert again.returncode == 0, again.stderr
    # nothing runs again (the first time 6 runs for 8 scenarios: sequence 1's eps = 0 runs stand for both)
    assert "(0 runs executed, 8 cached)" in again.stdout, again.stdout


def test_table21_matches_the_core():
    # the Python construction is the one the CSV prints; tests/core checks the core's against the table
    assert sequences.table21(1) == ("123645", 1, "145", "236")
    assert sequences.table21(29) == ("145623", 3, "145", "623")
    assert sequences.table21(36) == ("154632", 3, "154", "632")
    assert len({sequences.table21(n)[0] for n in range(1, 37)}) == 36


@pytest.mark.parametrize("opt, words", [(("--offsets", "0.1"), "< 0.1"), (("--sequences", "37"), "1..36")])
def test_refused(sim_built, tmp_path, opt, words):
    r = asv("experiment", "sequences", *opt, "--out", tmp_path / "o", "--cache", tmp_path / "c.sqlite")
    assert r.returncode == 2 and words in r.stderr, r.stderr
