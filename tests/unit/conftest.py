"""Unit tests of the launcher's pure parts (tests/unit): no root, no network namespace, no built
binaries. The fault vocabulary comes from data/fault_kinds.json, which tests/e2e/test_fault_vocabulary.py
checks against what the built `asv_supervisor --fault-kinds` prints."""

import json
from pathlib import Path

import pytest
from asvctl.faults import Vocabulary

DATA = Path(__file__).resolve().parent / "data"


@pytest.fixture(scope="session")
def vocab():
    return Vocabulary.from_json(json.loads((DATA / "fault_kinds.json").read_text()))
