"""asvctl.faults: the vocabulary, ./asv fault's parsing, a scenario's faults, texts and FAULT_INJECT."""

import pytest
from asvctl import faults
from asvctl.errors import Failure, UsageError


def test_vocabulary_kinds_and_flags(vocab):
    assert vocab.names == (
        "kill",
        "freeze",
        "thaw",
        "delay",
        "drop",
        "garble",
        "clear",
        "restart",
        "can-silence",
        "can-stuck",
        "can-corrupt",
        "can-stale",
        "can-babble",
        "can-busoff",
        "can-clear",
    )
    assert {k.name: k.can_inject_kind for k in vocab.can_injected()} == {
        "can-silence": 1,
        "can-stuck": 2,
        "can-corrupt": 3,
        "can-stale": 4,
        "can-babble": 5,
        "can-busoff": 6,
        "can-clear": 0,
    }
    assert all(k.leg_bus and k.needs_fault_injection for k in vocab.can_injected())
    assert vocab.legs == (1, 2, 3, 4, 5, 6)
    assert [k.name for k in vocab.injected()] == ["delay", "drop", "garble", "clear"]
    assert [k.name for k in vocab.kinds.values() if k.supervisor] == ["kill"]
    assert {k.name: k.inject_kind for k in vocab.injected()} == {"delay": 1, "drop": 2, "garble": 3, "clear": 0}
    assert {k.name: k.signal for k in vocab.kinds.values() if k.signal} == {
        "kill": "SIGKILL",
        "freeze": "SIGSTOP",
        "thaw": "SIGCONT",
    }


def test_vocabulary_refuses_what_is_not_one():
    with pytest.raises(Failure, match="not the fault vocabulary"):
        faults.Vocabulary.from_json({"kinds": [{"name": "kill"}]})
    with pytest.raises(Failure, match="empty"):
        faults.Vocabulary.from_json({"kinds": [], "legs": [1]})


@pytest.mark.parametrize(
    "argv, expect",
    [
        (("kill", "3"), {"fault": "kill", "leg": 3, "supervisor": False}),
        (("kill", "supervisor"), {"fault": "kill", "leg": 0, "supervisor": True}),
        (("freeze", "6"), {"fault": "freeze", "leg": 6}),
        (("delay", "2", "250"), {"fault": "delay", "leg": 2, "ms": 250.0}),
        (("delay", "2", "10000"), {"fault": "delay", "ms": 10000.0}),
        (("drop", "1", "0.5"), {"fault": "drop", "fraction": 0.5, "seed": 1}),
        (("drop", "1", "0", "7"), {"fault": "drop", "fraction": 0.0, "seed": 7}),
        (("drop", "1", "1"), {"fault": "drop", "fraction": 1.0}),
        (("garble", "4"), {"fault": "garble", "leg": 4}),
        (("restart", "5"), {"fault": "restart", "leg": 5}),
    ],
)
def test_parse_command_accepts(vocab, argv, expect):
    action, target, *rest = argv
    value = rest[0] if rest else None
    seed = rest[1] if len(rest) > 1 else None
    f = faults.parse_command(vocab, action, target, value, seed)
    for k, v in expect.items():
        assert f[k] == v, (k, f)


@pytest.mark.parametrize(
    "argv, words",
    [
        (("explode", "3"), ["'explode'", "kill, freeze, thaw, delay, drop, garble, clear, restart"]),
        (("kill", "7"), ["'7'", "1..6", "or supervisor"]),
        (("kill", "0"), ["'0'", "1..6"]),
        (("freeze", "x"), ["'x'", "1..6"]),
        (("freeze", "supervisor"), ["`kill supervisor`", "LEG 1..6"]),
        (("delay", "2"), ["ms is missing", "> 0 and <= 10000"]),
        (("delay", "2", "0"), ["delay MS 0 is not accepted", "> 0 and <= 10000"]),
        (("delay", "2", "10000.5"), ["10000.5 is not accepted"]),
        (("delay", "2", "abc"), ["delay MS 'abc'", "> 0 and <= 10000"]),
        (("delay", "2", "inf"), ["delay MS inf is not accepted"]),
        (("drop", "2", "1.5"), ["drop FRACTION 1.5 is not accepted", "from 0 to 1"]),
        (("drop", "2", "-0.1"), ["-0.1 is not accepted"]),
        (("drop", "2", "0.5", "-1"), ["--seed -1 is not accepted", "integer >= 0"]),
        (("drop", "2", "0.5", "1.5"), ["--seed '1.5'"]),
        (("garble", "2", "3"), ["takes no value", "'3'"]),
        (("kill", "2", None, "4"), ["--seed goes with drop / can-corrupt only"]),
    ],
)
def test_parse_command_refuses_naming_the_value(vocab, argv, words):
    action, target, *rest = argv
    value = rest[0] if rest else None
    seed = rest[1] if len(rest) > 1 else None
    with pytest.raises(UsageError) as e:
        faults.parse_command(vocab, action, target, value, seed)
    for w in words:
        assert w in str(e.value), str(e.value)


def check_output(*fs, **extra):
    return {"faults": list(fs), "auto_resume": False, "auto_restart": True, **extra}


def test_scenario_faults_sorted_and_normalised(vocab):
    options = check_output(
        {"t": 5.0, "fault": "drop", "leg": 2, "fraction": 0.25, "seed": 9},
        {"t": 1.0, "fault": "kill", "target": "supervisor"},
        {"t": 5.0, "fault": "delay", "leg": 4, "ms": 30.0},
        {"t": 0.5, "fault": "freeze", "leg": 1},
    )
    fl = faults.scenario_faults(options, vocab)
    assert [(f["t"], f["fault"], f["leg"], f["supervisor"]) for f in fl] == [
        (0.5, "freeze", 1, False),
        (1.0, "kill", 0, True),
        (5.0, "drop", 2, False),  # same t: the order of the file
        (5.0, "delay", 4, False),
    ]
    assert [f["i"] for f in fl] == [3, 1, 0, 2]
    assert fl[2]["fraction"] == 0.25 and fl[2]["seed"] == 9 and fl[2]["ms"] is None
    assert fl[3]["ms"] == 30.0
    assert faults.needs_injection(fl, vocab)
    assert not faults.needs_injection(fl[:2], vocab)


def test_scenario_faults_refuse_a_kind_outside_the_vocabulary(vocab):
    with pytest.raises(Failure, match="'melt' is not in --fault-kinds"):
        faults.scenario_faults(check_output({"t": 1.0, "fault": "melt", "leg": 1}), vocab)


def test_describe(vocab):
    d = lambda **kw: faults.describe(faults.fault(**kw), vocab)  # noqa: E731
    assert d(kind="kill", leg=3) == "kill leg 3 (SIGKILL)"
    assert d(kind="kill", supervisor=True) == "kill supervisor (SIGKILL)"
    assert d(kind="freeze", leg=2) == "freeze leg 2 (SIGSTOP)"
    assert d(kind="thaw", leg=2) == "thaw leg 2 (SIGCONT)"
    assert d(kind="delay", leg=5, ms=30.0) == "delay leg 5 30 ms"
    assert d(kind="drop", leg=1, fraction=0.5, seed=4) == "drop leg 1 fraction 0.5 seed 4"
    assert d(kind="drop", leg=1, fraction=0.5) == "drop leg 1 fraction 0.5 seed 1"  # the default seed
    assert d(kind="garble", leg=6) == "garble leg 6"
    assert d(kind="restart", leg=6) == "restart leg 6"


def test_inject_request(vocab):
    r = faults.inject_request(faults.fault("delay", leg=2, ms=250.0), vocab, "launcher")
    assert r == {"leg": 2, "kind": 1, "delay_s": 0.25, "fraction": 0.0, "seed": 0, "source": "launcher"}
    r = faults.inject_request(faults.fault("drop", leg=3, fraction=0.02), vocab, "asv fault")
    assert r == {"leg": 3, "kind": 2, "delay_s": 0.0, "fraction": 0.02, "seed": 1, "source": "asv fault"}
    assert faults.inject_request(faults.fault("clear", leg=1), vocab, "x")["kind"] == 0
    with pytest.raises(ValueError):
        faults.inject_request(faults.fault("kill", leg=1), vocab, "x")


@pytest.mark.parametrize(
    "argv, options, expect",
    [
        (("can-silence", "3"), {}, {"fault": "can-silence", "leg": 3, "duration": None}),
        (("can-silence", "3", "1.5"), {}, {"duration": 1.5}),
        (("can-stuck", "2", "theta"), {"duration": "2"}, {"joint": "theta", "duration": 2.0}),
        (("can-corrupt", "6", "0.1", "7"), {}, {"fraction": 0.1, "seed": 7}),
        (("can-babble", "1", "0.3"), {"id": "0x010"}, {"duration": 0.3, "id": 16}),
        (("can-busoff", "4"), {}, {"fault": "can-busoff", "duration": None}),
        (("can-clear", "4"), {}, {"fault": "can-clear", "leg": 4}),
    ],
)
def test_parse_can_fault_commands(vocab, argv, options, expect):
    action, leg, *rest = argv
    value = rest[0] if rest else None
    seed = rest[1] if len(rest) > 1 else None
    f = faults.parse_command(vocab, action, leg, value, seed, **options)
    for k, v in expect.items():
        assert f[k] == v, (k, f)


@pytest.mark.parametrize(
    "argv, options, says",
    [
        (("can-stuck", "2", "knee"), {}, "joint is the actuator that freezes"),
        (("can-stuck", "2"), {}, "joint is missing"),
        (("can-babble", "1"), {}, "duration is missing"),
        (("can-babble", "1", "0.3"), {"id": "4096"}, "id is the 11-bit identifier"),
        (("can-busoff", "1", "0"), {}, "duration is the time off the bus"),
        (("can-silence", "1"), {"id": "1"}, "--id goes with can-babble only"),
        (("can-silence", "1", "1"), {"duration": "2"}, "give duration once"),
    ],
)
def test_bad_can_fault_commands_say_what_is_accepted(vocab, argv, options, says):
    action, leg, *rest = argv
    with pytest.raises(UsageError, match=says):
        faults.parse_command(vocab, action, leg, rest[0] if rest else None, **options)


def test_can_inject_request_and_description(vocab):
    f = faults.parse_command(vocab, "can-stuck", "2", "d2", duration="1.5")
    assert faults.can_inject_request(f, vocab, "asv fault") == {
        "leg": 2,
        "kind": 2,
        "joint": 1,
        "fraction": 0.0,
        "id": 1,
        "duration_s": 1.5,
        "seed": 1,
        "source": "asv fault",
    }
    assert faults.describe(f, vocab) == "can-stuck leg 2 joint d2 for 1.5 s"
    b = faults.parse_command(vocab, "can-busoff", "5")
    assert faults.can_inject_request(b, vocab, "x")["duration_s"] == 0.5  # the kind's default rejoin time
    assert (
        faults.describe(faults.parse_command(vocab, "can-silence", "1"), vocab) == "can-silence leg 1 until can-clear"
    )
    with pytest.raises(ValueError):
        faults.inject_request(f, vocab, "x")
