"""What the launcher's LCM monitor takes as fact (asvctl.lcm_tools.trust; docs/security.md): forged
and replayed events, and BODY_STATE ticks that would poison the status line's ticks/s."""

from types import SimpleNamespace

from asvctl.lcm_tools import trust


def text(s, n):
    b = s.encode()
    return list(b + b"\0" * (n - len(b)))


def event(process="supervisor", kind=trust.KIND_LEG_FAULT, leg=3, utime=1_000, txt="leg 3 faulty"):
    return SimpleNamespace(
        process=text(process, 24), text=text(txt, 200), severity=2, kind=kind, leg=leg, utime=utime, t=float("nan")
    )


def body(tick, dt=0.01, t=None, utime=None):
    return SimpleNamespace(
        tick=tick,
        dt=dt,
        t=tick * dt if t is None else t,
        utime=tick * 10_000 if utime is None else utime,
        position=[1.0, 2.0, 0.0],
        euler=[0.0, 0.0, 0.1],
        rates=[0.0] * 6,
        ordered_rates=[0.0] * 6,
        body_phase=0.2,
        mode=1,
        gait=1,
    )


def test_events_from_who_reports_them():
    assert trust.event_problem(event()) is None
    assert trust.event_problem(event(leg=9))  # "leg 9" in the status line, as before
    assert trust.event_problem(event(process="intruder"))
    assert trust.event_problem(event(process="leg3"))  # a leg fault reported by a leg
    assert trust.event_problem(event(process="leg3", kind=trust.KIND_RUN_FINISHED, leg=0))
    assert trust.event_problem(event(process="vehicle", kind=trust.KIND_PROCESS_DIED))
    assert trust.event_problem(event(process="launcher", kind=trust.KIND_PROCESS_DIED)) is None
    assert trust.event_problem(event(process="leg4", kind=trust.KIND_LEG_HOLDING, leg=4)) is None
    assert trust.event_problem(event(process="leg4", kind=trust.KIND_LEG_HOLDING, leg=2))
    e = event()
    e.text = [ord("x")] * 200  # unterminated
    assert trust.event_problem(e)
    assert trust.event_problem(event(utime=-1))


def test_replayed_events_are_not_new():
    o = trust.EventOrder()
    assert o.take(event(utime=100)) is None
    assert o.take(event(utime=100))  # the same again
    assert o.take(event(utime=200, txt="other")) is None
    assert o.take(event(utime=150, txt="old"))  # older than its sender's newest
    assert o.take(event(process="launcher", utime=120)) is None  # another sender


def test_body_stream_keeps_the_ticks_per_second_honest():
    s = trust.BodyStream()
    assert s.take(body(10)) is None
    assert s.take(body(11)) is None
    assert s.take(body(11))  # duplicate
    assert s.take(body(5))  # replay
    assert s.take(body(10**9))  # far future
    assert s.take(body(-3))
    assert s.take(body(12, t=0.5))  # t is not tick x dt
    assert s.take(body(12, dt=0.02))  # not the run's dt
    b = body(12)
    b.position[0] = float("nan")
    assert s.take(b)
    assert s.take(body(12)) is None
    assert s.take(body(1, utime=5))  # a replayed tick 1 (older)
    assert s.take(body(1, utime=10**9)) is None  # a fresh supervisor's tick 1
    assert s.tick == 1
