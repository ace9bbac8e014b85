"""asvctl.process_set: the restart back-off of dead legs, and the set's command lines."""

import pytest
from asvctl import process_set
from asvctl.process_set import LegRestarts, backoff_delay


def test_backoff_doubles_from_the_base():
    assert [backoff_delay(n) for n in range(4)] == pytest.approx([0.2, 0.4, 0.8, 1.6])
    assert backoff_delay(2, base=0.5) == pytest.approx(2.0)


def test_restarts_after_back_off_until_the_tries_are_used_up():
    r = LegRestarts(tries=3)
    t = 100.0
    for n, delay in enumerate((0.2, 0.4, 0.8)):
        what, d = r.died(3, t)
        assert (what, d) == ("restart", pytest.approx(delay))
        assert r.down == {3}
        assert r.due(t + delay - 1e-6) == []  # not before its time
        assert r.due(t + delay) == [3]
        assert r.restarted(3, auto=True) == n + 1
        assert r.down == set() and r.due(t + 10) == []
        t += 5.0
    assert r.died(3, t) == ("exhausted", 3)
    assert r.down == {3}


def test_a_process_that_ran_long_enough_starts_its_count_afresh():
    # a crash loop backs off and runs out of tries; a process that ran RESTART_STABLE_S before it died
    # was not crash-looping: its next restart is the first again (an hour-long soak kills the same
    # process every few minutes: without the reset the tenth back-off would be 102 s)
    stable = process_set.RESTART_STABLE_S
    r = LegRestarts(tries=2)
    assert r.died(5, 0.0, ran_s=0.5) == ("restart", pytest.approx(0.2))
    r.restarted(5, auto=True)
    assert r.died(5, 1.0, ran_s=0.5) == ("restart", pytest.approx(0.4))
    r.restarted(5, auto=True)
    assert r.died(5, 2.0, ran_s=stable - 0.1) == ("exhausted", 2)
    r = LegRestarts(tries=2)
    for n in range(10):
        assert r.died(5, 100.0 * n, ran_s=stable) == ("restart", pytest.approx(0.2)), n
        r.restarted(5, auto=True)
    assert process_set.restarts_in_a_row(7, stable) == 0
    assert process_set.restarts_in_a_row(7, stable - 1e-3) == 7
    assert process_set.restarts_in_a_row(7, None) == 7


def test_tries_are_per_leg_and_a_manual_restart_does_not_count():
    r = LegRestarts(tries=1)
    assert r.died(1, 0.0)[0] == "restart"
    assert r.died(2, 0.0)[0] == "restart"
    assert r.due(0.2) == [1, 2]  # in leg order
    r.restarted(1, auto=True)
    r.restarted(2, auto=False)  # ./asv fault restart 2
    assert r.died(1, 1.0) == ("exhausted", 1)
    assert r.died(2, 1.0) == ("restart", pytest.approx(0.2))


def test_no_restart_leaves_the_leg_down():
    r = LegRestarts(tries=3, auto_restart=False)
    assert r.died(4, 0.0) == ("down", None)
    assert r.down == {4} and r.due(99.0) == []
    r.restarted(4, auto=False)
    assert r.down == set()


def test_zero_tries_fails_at_the_first_death():
    assert LegRestarts(tries=0).died(1, 0.0) == ("exhausted", 0)


def test_cancel_drops_the_planned_restarts():
    r = LegRestarts(tries=3)
    r.died(5, 0.0)
    r.cancel()
    assert r.due(10.0) == []


def test_set_commands_order_and_arguments():
    url = "udpm://239.255.76.67:7667?ttl=0"
    cmds = process_set.set_commands(
        "/b", url, recorder=["--trace", "t.csv"], legs=["--miss-limit", 3], vehicle=[], supervisor=["--lockstep"]
    )
    assert [n for n, _ in cmds] == ["terrain", "recorder", *process_set.LEGS, "vehicle", "supervisor"]
    d = dict(cmds)
    assert d["recorder"] == ["/b/asv_recorder", "--lcm-url", url, "--trace", "t.csv"]
    assert d["leg4"] == ["/b/asv_leg_controller", "--leg", "4", "--lcm-url", url, "--miss-limit", "3"]
    assert d["supervisor"] == ["/b/asv_supervisor", "--lcm-url", url, "--lockstep"]
    assert "display" not in d
    with_display = dict(process_set.set_commands("/b", url, display=["--quiet"]))
    assert with_display["display"] == ["/b/asv_display", "--lcm-url", url, "--quiet"] and "vehicle" not in with_display


def test_status_text():
    assert process_set.status_text(None) == "running"
    assert process_set.status_text(0) == "exit status 0"
    assert process_set.status_text(-9) == "killed by SIGKILL"
    assert process_set.status_text(-200) == "killed by signal 200"
