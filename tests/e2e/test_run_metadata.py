"""The run metadata (TRACE.json) has one writer: asv_sim's file and the one asv_recorder --run-metadata
writes for the process set from the launcher's part come out of the same code (recorder/run_metadata.hpp)."""

import json
import subprocess

from conftest import BUILD, REPO, run_sim

RECORDER = BUILD / "bin" / "asv_recorder"


def write_metadata(trace, info=None, summary=None, extra=()):
    cmd = [str(RECORDER), "--run-metadata", str(trace)]
    if info is not None:
        cmd += ["--run-info", str(info)]
    if summary is not None:
        cmd += ["--summary-from", str(summary)]
    return subprocess.run(cmd + list(extra), capture_output=True, text=True, timeout=30)


def test_the_recorder_writes_what_asv_sim_writes(sim_built, tmp_path):
    trace = tmp_path / "mission.csv"
    r = run_sim(REPO / "scenarios" / "mission.json", trace)
    assert r.returncode == 0, r.stderr
    sim_text = (tmp_path / "mission.csv.json").read_text()
    sim = json.loads(sim_text)
    # the launcher's part: everything but what the writer adds (version, summary) and asv_sim's own key
    info = {k: v for k, v in sim.items() if k not in ("version", "summary", "vehicle")}
    (tmp_path / "info.json").write_text(json.dumps(info, indent=2))
    (tmp_path / "summary.json").write_text(json.dumps(sim["summary"]))
    other = tmp_path / "other.csv"
    r = write_metadata(other, tmp_path / "info.json", tmp_path / "summary.json")
    assert r.returncode == 0, r.stderr
    text = (tmp_path / "other.csv.json").read_text()
    # the same document, byte for byte, except asv_sim's "vehicle" key
    assert json.loads(text)["version"] == sim["version"]
    without_vehicle = json.loads(sim_text)
    del without_vehicle["vehicle"]
    assert text == json.dumps(without_vehicle, indent=2, sort_keys=True, ensure_ascii=False) + "\n"
    assert sim_text == json.dumps(sim, indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def test_the_launchers_part_as_asv_up_gives_it(tmp_path):
    info = {
        "program": "asv up",
        "transport": "udpm://239.255.76.67:7667?ttl=1",
        "clock": "realtime",
        "scenario": None,
        "options": {"trace": "t.csv", "log": None, "rate": 100.0, "duration": 2.5, "boards": 1},
        "complete": False,
        "supervisor_stats": {"ticks": 250, "late_leg_states": 3},
        "launcher_faults": [{"t": 1.0, "fault": "kill", "leg": 3}],
    }
    (tmp_path / "info.json").write_text(json.dumps(info))
    r = write_metadata(tmp_path / "t.csv", tmp_path / "info.json")
    assert r.returncode == 0, r.stderr
    meta = json.loads((tmp_path / "t.csv.json").read_text())
    assert meta.pop("version")
    assert meta.pop("summary") is None  # no --summary-from
    assert meta == info
    # no statistics, no faults: left out, as the launcher always did
    info["supervisor_stats"], info["launcher_faults"] = None, []
    (tmp_path / "info.json").write_text(json.dumps(info))
    assert write_metadata(tmp_path / "t.csv", tmp_path / "info.json").returncode == 0
    meta = json.loads((tmp_path / "t.csv.json").read_text())
    assert "supervisor_stats" not in meta and "launcher_faults" not in meta


def test_bad_input_is_named_and_exits_2(tmp_path):
    (tmp_path / "info.json").write_text('{\n  "program": "asv up",\n  "transport": "memq://",\n  "clock": 3\n}\n')
    r = write_metadata(tmp_path / "t.csv", tmp_path / "info.json")
    assert r.returncode == 2
    assert f"--run-info {tmp_path / 'info.json'}:4: clock: expected" in r.stderr, r.stderr
    r = write_metadata(tmp_path / "t.csv")
    assert r.returncode == 2 and "--run-metadata needs --run-info FILE" in r.stderr, r.stderr
    r = write_metadata(tmp_path / "t.csv", tmp_path / "missing.json")
    assert r.returncode == 2 and "missing.json: cannot read the file" in r.stderr, r.stderr
    r = write_metadata(tmp_path / "t.csv", tmp_path / "info.json", extra=["--trace", str(tmp_path / "x.csv")])
    assert r.returncode == 2 and "takes no --trace" in r.stderr, r.stderr
    assert not (tmp_path / "t.csv.json").exists()


def test_an_unwritable_place_exits_1(tmp_path):
    (tmp_path / "info.json").write_text(
        json.dumps(
            {
                "program": "p",
                "transport": "memq://",
                "clock": "lockstep",
                "scenario": None,
                "options": {},
                "complete": 1 == 1,
            }
        )
    )
    r = write_metadata(tmp_path / "no" / "such" / "t.csv", tmp_path / "info.json")
    assert r.returncode == 1
    assert "t.csv.json: cannot write the run metadata" in r.stderr, r.stderr
