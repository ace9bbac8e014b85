"""asv_legbus_timing, the leg bus's timing table (docs/legbus.md, "Timing model"): exit status, JSON, and the
tables of docs/legbus.md being what the tool prints today."""

import json
import re
import subprocess

import pytest
from conftest import BUILD, REPO

TOOL = BUILD / "bin" / "asv_legbus_timing"


def run(*args):
    if not TOOL.exists():
        pytest.fail(f"{TOOL} is missing: run ./asv build (or ./asv test, which builds first)")
    return subprocess.run([str(TOOL), *args], capture_output=True, text=True, timeout=60)


def test_json_report_and_exit_status():
    r = run("--topology", "shared", "--bitrate", "1M", "--rate", "100", "--json")
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert j["accepted"] and j["refusal"] == "" and len(j["buses"]) == 1
    frames = {f["name"]: f for f in j["buses"][0]["frames"]}
    assert len(frames) == 31 and abs(j["buses"][0]["load"] - 0.1834) < 1e-12
    assert abs(frames["Setpoint_6"]["R"] - 1810e-6) < 1e-12 and frames["Setpoint_6"]["deadline"] == 0.005
    r = run("--topology", "shared", "--rate", "1000", "--json")
    assert r.returncode == 1
    j = json.loads(r.stdout)
    assert not j["accepted"] and "load 169.1 % > 70 %" in j["refusal"]
    assert frames["SYNC"]["bits"] == 55 and frames["Heartbeat_Actuator1"]["bits"] == 65
    r = run("--topology", "per-leg", "--bitrate", "1M", "--rate", "1000")
    assert r.returncode == 0 and r.stdout.count("accepted") == 7  # six buses and the verdict


@pytest.mark.parametrize(
    "args", [["--topology", "ring"], ["--bitrate", "2M"], ["--sync-offset", "1.5"], ["--rate", "-1"], ["--bogus"]]
)
def test_bad_usage_is_refused_with_the_reason(args):
    r = run(*args)
    assert r.returncode == 2
    assert r.stderr.strip(), args


def test_docs_tables_are_the_tools_output():
    doc = (REPO / "docs" / "legbus.md").read_text()
    blocks = re.findall(r"`asv_legbus_timing ([^`]+)`[^\n]*:\n\n```\n(.*?)\n```", doc, re.S)
    assert len(blocks) == 2
    for args, text in blocks:
        out = run(*args.split()).stdout.rstrip("\n").splitlines()
        assert text.splitlines() == out[: len(text.splitlines())], args
