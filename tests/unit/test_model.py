"""The envelope model of docs/reproduction.md, section 3 (tools/asvctl/experiments/model.py and its foothold
recursion, recursion.py), on worked cases. No binaries: the comparison with the engine's bisected limits is
tests/e2e/test_experiment.py."""

import math

import pytest
from asvctl.experiments import model, recursion


def test_front_foothold_is_ft_traj_c():
    # straight: HALFLENGTH + 0.21666 LENGTH ahead of the centre, on the foothold lines y = +-0.82 m
    assert recursion.front_foothold_body(0.0, True) == pytest.approx((1.55 + 0.21666 * 3.10, 0.82))
    assert recursion.front_foothold_body(0.0, False) == pytest.approx((1.55 + 0.21666 * 3.10, -0.82))
    # heading 0.2 rad (left): x = HL + d cos(hd) - (y - d sin(hd)) tan(hd)
    d, hd = 0.21666 * 3.10, 0.2
    x_in = 1.55 + d * math.cos(hd) - (0.82 - d * math.sin(hd)) * math.tan(hd)
    x_out = 1.55 + d * math.cos(hd) - (-0.82 - d * math.sin(hd)) * math.tan(hd)
    assert recursion.front_foothold_body(hd, True)[0] == pytest.approx(x_in)
    assert recursion.front_foothold_body(hd, False)[0] == pytest.approx(x_out)
    assert x_out - x_in == pytest.approx(1.64 * math.tan(hd))  # the outer foothold further ahead


def test_volumes_are_init_c():
    c, f = recursion.volumes("constrained"), recursion.volumes("full")
    assert c[0] == (0.95, 2.15, 0.60, 1.31) and c[3] == (-0.60, 0.60, -1.31, -0.60)
    assert c[4] == (-2.15, -0.95, 0.60, 1.31)
    assert f[4] == pytest.approx((-2.325, -0.775, 0.425, 1.485))


def test_straight_walk_keeps_the_foothold_chain():
    """Heading 0: no failure; every foot lands on its foothold line inside its volume, and each middle and
    rear foot exactly where the foot ahead of it (leg i-2) stood before."""
    r = recursion.run("constrained", 0.5, 0.0, straight_s=40.0, max_turn_s=0.0, record=True)
    assert r["fail_kind"] == ""
    tds = r["record"]["touchdowns"]
    late = [td for td in tds if td[1] > 25.0]
    for leg in range(1, 7):
        mine = [td for td in late if td[0] == leg]
        assert len(mine) >= 5
        x0, x1, _, _ = recursion.volumes("constrained")[leg - 1]
        assert all(x0 < x < x1 and abs(abs(y) - 0.82) < 0.01 for (_, _, x, y, _, _) in mine), (leg, mine)
        if leg >= 3:
            ahead = {(round(ex, 9), round(ey, 9)) for (lg, _, _, _, ex, ey) in tds if lg == leg - 2}
            assert all((round(ex, 9), round(ey, 9)) in ahead for (_, _, _, _, ex, ey) in mine), leg


def test_beyond_the_envelope_the_inner_rear_foot_lands_ahead_of_its_volume():
    # constrained, 1.0 m/s, 0.22 rad: the turn runs away within its first cycles and the inner rear foot
    # (leg 5 in a left turn) stands ahead of the rear volume's front face
    r = recursion.run("constrained", 1.0, 0.22)
    assert (r["outcome"], r["fail_kind"], r["fail_leg"], r["fail_face"]) == ("fail", "cwv", 5, "x_max")
    assert 5.0 < r["fail_deg"] < 45.0
    # a gentle turn is stable, with a radius of tens of body lengths
    g = recursion.run("constrained", 1.0, 0.02, max_turn_s=120.0)
    assert g["outcome"] in ("clean", "decel") and 10.0 < g["radius_L"] < 60.0


def test_settled_turn_closed_form():
    # the closed form's settled turn (part 1): tripod (2, 3, 6) is cut short in a left turn, and the inner
    # rear touchdown moves forward as the radius shrinks; its bound is below the sweep's limit (3.6 L)
    wide, tight = model.steady_turn(100.0, "constrained", 1.0), model.steady_turn(10.0, "constrained", 1.0)
    assert tight["b"] < tight["a"] and tight["td5"] > wide["td5"]
    assert 1.5 < model.settled_bound("constrained", 1.0) / 3.10 < 3.0


def test_engine_feet_reproduce_the_outer_middle_failure():
    """Constrained, 0.3 m/s, +0.09592 rad: with the foot's own approach of its foothold and the project's
    off-foothold rule (engine_feet) leg 4 touches down short of a foothold, steps back to it and is left
    behind its rear face 40° into the turn, as in the sweep; with the listing's rule alone the turn holds."""
    e = recursion.run("constrained", 0.3, 0.09592, engine_feet=True)  # the sweep grid's cell
    assert (e["fail_kind"], e["fail_leg"], e["fail_face"]) == ("cwv", 4, "x_min")
    assert 35.0 < e["fail_deg"] < 45.0 and e["fail_by_m"] > 0.3
    listing = recursion.run("constrained", 0.3, 0.09592, max_turn_s=60.0)
    assert listing["fail_kind"] == ""
