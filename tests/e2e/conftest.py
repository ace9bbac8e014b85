"""Shared fixtures for the end-to-end tests: they run the real binaries built by ./asv build."""

import json
import os
import subprocess
from pathlib import Path

import pytest

# The generated LCM types (package `asv`) are on the venv's path through the build's .pth file and
# the package asvctl is installed editable (docs/setup.md): nothing here edits sys.path.
from asvctl.trace_properties import Trace

REPO = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build"))
SIM = BUILD / "bin" / "asv_sim"
SCENARIOS = sorted((REPO / "scenarios").glob("*.json"))


def run_sim(scenario, trace, log=None, timeout=300):
    cmd = [str(SIM), str(scenario), "--trace", str(trace), "--quiet"]
    if log:
        cmd += ["--log", str(log)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="session")
def sim_built():
    if not SIM.exists():
        pytest.fail(f"{SIM} is missing: run ./asv build (or ./asv test, which builds first)")
    return SIM


LEG_BUS_SET_BINARIES = (
    "asv_supervisor",
    "asv_leg_controller",
    "asv_recorder",
    "asv_vehicle",
    "asv_sim",
    "asv_can_arbiter",
)


@pytest.fixture(scope="session")
def leg_bus_set_built():
    """The programs of a process set on the leg bus (./asv up --leg-bus) and asv_sim to compare with."""
    for b in LEG_BUS_SET_BINARIES:
        if not (BUILD / "bin" / b).exists():
            pytest.fail(f"{BUILD / 'bin' / b} is missing: run ./asv build")


@pytest.fixture(scope="session")
def shipped_traces(sim_built, tmp_path_factory):
    """Every shipped scenario run once: name -> (scenario json, Trace, trace path, stdout)."""
    out = {}
    d = tmp_path_factory.mktemp("traces")
    for sc in SCENARIOS:
        trace = d / (sc.stem + ".csv")
        r = run_sim(sc, trace)
        assert r.returncode == 0, f"{sc.name}: exit {r.returncode}\n{r.stderr}"
        out[sc.stem] = (json.loads(sc.read_text()), Trace(trace), trace, r.stdout)
    return out
