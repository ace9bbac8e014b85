"""./asv up's option checks (commands/up.py) and the options a scenario sets."""

import argparse
from types import SimpleNamespace

import pytest
from asvctl.commands import up
from asvctl.errors import UsageError


def parse(*argv):
    p = argparse.ArgumentParser()
    up.add_arguments(p)
    return p.parse_args([str(a) for a in argv])


def test_defaults_pass():
    up._check_flags(parse())
    up._check_flags(parse("--lockstep", "--duration", 5, "--miss-limit", 1000, "--restart-tries", 0))


@pytest.mark.parametrize(
    "argv, words",
    [
        (("--lockstep", "--rate", 100), "--rate goes with --realtime"),
        (("--rate", 0), "--rate must be in (0, 10000] Hz, not 0"),
        (("--rate", 10001), "not 10001"),
        (("--duration", 0), "--duration must be a positive number of seconds, not 0"),
        (("--duration", "nan"), "not nan"),
        (("--start-timeout", 3600), "--start-timeout must be in (0, 3600) s, not 3600"),
        (("--miss-limit", 0), "--miss-limit must be 1 .. 1000, not 0"),
        (("--restart-tries", 101), "--restart-tries must be 0 .. 100, not 101"),
        (("--run-id", "a/b"), "--run-id 'a/b': up to 11 letters"),
        (("--run-id", "x" * 12), "up to 11 letters"),
        (("--video", "v.mp4"), "--video needs --display"),
        (("--trace", "same", "--log", "same"), "--trace and --log are the same file"),
        (("--scenario", "/nonexistent/s.json"), "scenario file not found: /nonexistent/s.json"),
    ],
)
def test_refused_with_the_value(argv, words):
    with pytest.raises(UsageError) as e:
        up._check_flags(parse(*argv))
    assert words in str(e.value)


def test_trace_into_a_directory_is_refused(tmp_path):
    with pytest.raises(UsageError, match="is a directory"):
        up._check_flags(parse("--trace", tmp_path))
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(UsageError, match="is not a directory"):
        up._check_flags(parse("--log", f / "x.lcmlog"))


def test_clock_arguments_for_the_supervisor():
    assert up._clock_args(parse()) == ["--realtime"]
    assert up._clock_args(parse("--lockstep", "--duration", 2.5)) == ["--lockstep", "--duration", "2.5"]
    assert up._clock_args(parse("--rate", 1000)) == ["--realtime", "--rate", "1000.0"]


def test_scenario_options_applied(vocab):
    args = SimpleNamespace(auto_resume=False, no_restart=False, allow_fault_injection=False)
    f = {"fault": "delay", "leg": 1, "ms": 30.0}
    notes = up.apply_scenario_options(args, {"auto_resume": True, "auto_restart": False}, [f], vocab)
    assert args.auto_resume and args.no_restart and args.allow_fault_injection
    assert len(notes) == 3 and "delay/drop/garble/clear" in notes[2]
    args = SimpleNamespace(auto_resume=False, no_restart=False, allow_fault_injection=False)
    assert up.apply_scenario_options(args, {"auto_resume": False, "auto_restart": True}, [], vocab) == []
    assert not (args.auto_resume or args.no_restart or args.allow_fault_injection)
