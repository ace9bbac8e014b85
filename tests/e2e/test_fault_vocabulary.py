"""The fault vocabulary has one source, in C++ (common/include/asv/fault_kinds.hpp): the scenario
parser, `asv_supervisor --fault-kinds` and the launcher's Python (asvctl.faults, ./asv fault) agree.

- `asv_supervisor --fault-kinds` prints exactly tests/unit/data/fault_kinds.json (the unit tests'
  fixture, so that they test the real vocabulary without a built binary);
- every kind the scenario parser accepts is in --fault-kinds, and nothing else: its error message for
  an unknown kind lists exactly those names, and a scenario with each kind passes `--check`;
- the parameter ranges agree: a value just outside a range is refused by the parser (exit 2) and by
  ./asv fault's parser, the boundary value is accepted by both;
- `./asv fault` offers exactly those kinds (exit 2 naming them for any other).
"""

import json
import os
import subprocess
from pathlib import Path

import pytest
from asvctl import faults
from asvctl.errors import UsageError

REPO = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("ASV_BUILD_DIR", REPO / "build")) / "bin"
SUPERVISOR = BIN / "asv_supervisor"
FIXTURE = REPO / "tests" / "unit" / "data" / "fault_kinds.json"


@pytest.fixture(scope="module")
def printed():
    if not SUPERVISOR.exists():
        pytest.fail(f"{SUPERVISOR} is missing: run ./asv build")
    r = subprocess.run([str(SUPERVISOR), "--fault-kinds"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def vocab(printed):
    return faults.Vocabulary.from_json(printed)


def check(tmp_path, fault_list, name="s.json"):
    sc = {
        "gait": "wave",
        "dt": 0.01,
        "duration": 5,
        "commands": [{"t": 0, "vx": 0.3, "vy": 0, "wz": 0}],
        "faults": fault_list,
    }
    p = tmp_path / name
    p.write_text(json.dumps(sc))
    return subprocess.run(
        [str(SUPERVISOR), "--check", "--scenario", str(p)], capture_output=True, text=True, timeout=30
    )


def valid_value(p):
    """A value inside the parameter's range (its minimum, or just above an exclusive one; a word parameter's
    first word)."""
    if p.choices:
        return p.choices[0]
    return p.min + (1.0 if p.min_exclusive else 0.0)


def test_the_binary_prints_the_fixture_of_the_unit_tests(printed):
    assert printed == json.loads(FIXTURE.read_text()), (
        "asv_supervisor --fault-kinds changed: update tests/unit/data/fault_kinds.json (and the unit tests)"
    )


def test_the_parser_accepts_exactly_the_vocabulary(tmp_path, vocab):
    r = check(tmp_path, [{"t": 1, "fault": "explode", "leg": 1}])
    assert r.returncode == 2, r.stderr
    accepted = r.stderr.split("is not a fault; accepted: ", 1)[1].split(";")[0].strip()
    assert [a.strip().strip('"') for a in accepted.split(",")] == list(vocab.names), r.stderr


def test_every_kind_passes_check_with_its_parameters(tmp_path, vocab):
    fl = []
    t = 0.5
    for k in vocab.kinds.values():
        f = {"t": t, "fault": k.name, "leg": 2}
        for p in k.params:
            if p.required:
                f[p.name] = valid_value(p)
        fl.append(f)
        if k.supervisor:
            fl.append({"t": t + 0.1, "fault": k.name, "target": "supervisor"})
        t += 0.25  # every kind inside the check scenario's 5 s
    r = check(tmp_path, fl)
    assert r.returncode == 0, r.stderr
    out = faults.scenario_faults(json.loads(r.stdout), vocab)
    assert [f["fault"] for f in out] == [f["fault"] for f in fl]
    assert [f["supervisor"] for f in out] == ["target" in f for f in fl]
    for f, src in zip(out, fl, strict=True):
        for k in src.keys() - {"t", "fault", "leg", "target"}:
            assert f[k] == (src[k] if isinstance(src[k], str) else pytest.approx(src[k])), (k, f, src)


def test_a_supervisor_target_only_where_the_vocabulary_says(tmp_path, vocab):
    for k in vocab.kinds.values():
        if k.supervisor:
            continue
        r = check(tmp_path, [{"t": 1, "fault": k.name, "target": "supervisor"}])
        assert r.returncode == 2 and '"target" is accepted only with' in r.stderr, (k.name, r.stderr)
        with pytest.raises(UsageError):
            faults.parse_command(vocab, k.name, "supervisor")


def test_parameter_ranges_agree(tmp_path, vocab):
    n = 0
    for k in vocab.kinds.values():
        for i, p in enumerate(k.params):
            others = {q.name: valid_value(q) for q in k.params if q.required and q is not p}
            if p.choices:  # a word: each word accepted by both parsers, another word refused by both
                for word, ok in [(w, True) for w in p.choices] + [("knee", False)]:
                    r = check(tmp_path, [{"t": 1, "fault": k.name, "leg": 3, **others, p.name: word}])
                    assert (r.returncode == 0) is ok, (k.name, p.name, word, r.stderr)
                    if i == 0 and ok:
                        faults.parse_command(vocab, k.name, "3", word)
                    elif i == 0:
                        with pytest.raises(UsageError):
                            faults.parse_command(vocab, k.name, "3", word)
                continue
            above = p.max * 1.01 + 1.0  # clearly outside, also where doubles are 1 apart (seed)
            for value, ok in ((p.max, True), (above, False), (p.min - 1.0, False), (valid_value(p), True)):
                r = check(tmp_path, [{"t": 1, "fault": k.name, "leg": 3, **others, p.name: value}])
                assert (r.returncode == 0) is ok, (k.name, p.name, value, r.stderr)
                if not ok:
                    assert p.accepted in r.stderr, r.stderr
                # ./asv fault: the first parameter is VALUE, "seed" is --seed
                if i == 0:
                    call = (k.name, "3", repr(value), None)
                elif p.name == "seed":
                    first = valid_value(k.params[0])
                    call = (k.name, "3", first if isinstance(first, str) else repr(first), str(int(value)))
                else:
                    continue
                if ok:
                    faults.parse_command(vocab, *call)
                else:
                    with pytest.raises(UsageError):
                        faults.parse_command(vocab, *call)
                n += 1
    assert n >= 8  # delay's ms, drop's fraction and seed


def test_asv_fault_offers_exactly_the_vocabulary(vocab):
    r = subprocess.run(
        [str(REPO / "asv"), "fault", "explode", "1"],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    assert r.returncode == 2, r.stderr
    assert f"accepted are {', '.join(vocab.names)}" in r.stderr, r.stderr
    for name in vocab.names:
        try:
            faults.parse_command(vocab, name, "1", None if not vocab.kinds[name].params else "0.5")
        except UsageError as e:  # only a parameter may be refused, never the kind
            assert "ACTION" not in str(e), (name, e)
