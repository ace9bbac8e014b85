"""The heavy tier (./asv test --heavy): the whole in-process fault matrix of docs/fault_tolerance.md.

192 deterministic runs through asv_sim (every fault kind on every leg, at a support and at a transfer phase, in both
gaits), measured from their logs; every in-process goal must be met. A few minutes here, so not in the default tier.
"""

import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
ASV = REPO / "asv"


@pytest.mark.heavy
def test_in_process_fault_matrix_meets_every_goal(tmp_path):
    report = tmp_path / "reliability.md"
    r = subprocess.run(
        [str(ASV), "reliability", "--no-realtime", "--no-build", "--out", str(report)],
        capture_output=True,
        text=True,
        timeout=1800,
        stdin=subprocess.DEVNULL,
    )
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    text = report.read_text()
    m = re.search(r"\| runs \| (\d+) in-process", text)
    assert m and int(m.group(1)) == 192, text[:2000]
    goals = [line for line in text.splitlines() if line.startswith("| in-process:")]
    assert len(goals) >= 10, goals
    assert all("| PASS |" in g for g in goals), "\n".join(g for g in goals if "| PASS |" not in g)
    # detection within 3 ticks over all 144 faults above the threshold
    m = re.search(r"detection within 3 ticks[^|]*\| PASS \| max (\d+) ticks over (\d+) faults", text)
    assert m and int(m.group(1)) <= 3 and int(m.group(2)) == 144, text[:3000]
