"""The footholds experiment (docs/terrain.md "The footholds experiment") in its --quick form: the level and rough
courses straight ahead for 10 s in both gaits, through asv_sim on the experiment runner. The thesis's argument for
follow-the-leader, as counts: in FTL only the front legs probe, every follower touches down within 1 cm of the
foothold its leader abandoned (no search failure), and FTL needs fewer probes per metre and fewer known map cells than
the wave gait, where every leg probes every step."""

import csv
import re
import subprocess

import pytest
from asvctl.experiments import experiments, footholds
from conftest import REPO

ASV = REPO / "asv"


@pytest.fixture(scope="module")
def quick(sim_built, tmp_path_factory):
    d = tmp_path_factory.mktemp("footholds")
    table = experiments.footholds(quick=True, jobs=2, out=str(d / "out"), cache=str(d / "cache.sqlite"))
    return table, d


def test_quick_cells_are_the_level_and_rough_courses_in_both_gaits(quick):
    table, _ = quick
    assert sorted(zip(table.course, table.gait, strict=True)) == [
        ("level", "ftl"),
        ("level", "wave"),
        ("rough", "ftl"),
        ("rough", "wave"),
    ]
    assert table.complete.all()
    assert table.attrs["executed"] == 4 and table.attrs["cached"] == 0
    # 10 s at 0.5 m/s from rest: measured 4.8 to 4.9 m (the body accelerates over the first step)
    assert (table.distance_m > 4.0).all() and (table.distance_m < 5.0).all()
    assert ((table.speed_m_s > 0.4) & (table.speed_m_s < 0.5)).all()


def test_ftl_probes_only_with_the_front_legs_and_followers_find_their_leaders_footholds(quick):
    table, _ = quick
    ftl = table[table.gait == "ftl"]
    for _, r in ftl.iterrows():
        legs = [int(p) for p in r.probes_legs.split()]
        assert legs[0] >= 3 and legs[1] >= 3, r.probes_legs  # a probe per front-leg step
        assert legs[2:] == [0, 0, 0, 0] and r.rear_probes == 0, r.probes_legs
        # followers: touchdowns checked against their leader's abandoned foothold, none farther than 1 cm
        assert r.follower_touchdowns >= 4
        assert r.search_failures == 0
        assert r.max_follower_offset_m <= footholds.FOLLOWER_TOLERANCE_M
        assert r.max_follower_offset_m < 1e-9  # measured: 1e-15 m (they step into the same point)
    wave = table[table.gait == "wave"]
    for _, r in wave.iterrows():
        assert all(int(p) >= 2 for p in r.probes_legs.split()), r.probes_legs  # every wave leg probes its steps
        assert r.rear_probes > 0 and r.follower_touchdowns != r.follower_touchdowns  # NaN: no followers


def test_ftl_needs_fewer_probes_and_map_cells_per_metre_than_the_wave_gait(quick):
    table, _ = quick
    by = table.set_index(["course", "gait"])
    for course in ("level", "rough"):
        w, f = by.loc[(course, "wave")], by.loc[(course, "ftl")]
        # measured (level): wave 7.0 probes/m, FTL 2.2 probes/m
        assert f.probes_per_m < 0.5 * w.probes_per_m, (course, f.probes_per_m, w.probes_per_m)
        assert f.map_cells < w.map_cells
        for r in (w, f):
            assert r.touchdown_faults == 0
            assert r.min_static_margin_m > 0.1 and r.min_energy_margin_m > 0.0
            assert r.max_support_clearance_m < 1e-6 and r.max_slip_m < 1e-6


def test_quick_writes_the_table_and_a_second_run_comes_from_the_cache(quick):
    table, d = quick
    out = d / "out"
    rows = list(csv.DictReader(open(out / "footholds.csv")))
    assert len(rows) == 4 and set(rows[0]) == set(footholds.COLUMNS)
    report = (out / "report.md").read_text()
    assert "| course | path | gait | distance_m |" in report and "requires probing and testing" in report
    assert (out / "table.md").read_text().count("\n") == 4 + 2
    again = experiments.footholds(quick=True, jobs=2, out=str(out), cache=str(d / "cache.sqlite"))
    assert again.attrs["executed"] == 0 and again.attrs["cached"] == 4
    assert again.drop(columns=["key"]).equals(table.drop(columns=["key"]))


def test_the_command_prints_the_per_gait_lines(quick):
    _, d = quick
    r = subprocess.run(
        [
            str(ASV),
            "experiment",
            "footholds",
            "--quick",
            "--quiet",
            "--out",
            str(d / "cli"),
            "--cache",
            str(d / "cache.sqlite"),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    # the same cache: nothing to run (unless the command's build step relinked asv_sim, a new engine version)
    assert re.search(r"footholds: 4 rows \((0 runs executed, 4|4 runs executed, 0) cached\)", r.stdout), r.stdout
    assert re.search(r"wave: \d+\.\d\d probes/m .*ftl : \d+\.\d\d probes/m", r.stdout, re.S), r.stdout
    assert "rear-leg probes 0, search failures 0" in r.stdout
    assert (d / "cli" / "footholds.csv").exists()
