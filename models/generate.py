"""The ASV as a model file: one description, written as a URDF (models/asv.urdf) and an MJCF (models/asv.xml).

Run: ``.venv/bin/python models/generate.py [--leg-mass-fraction F] [--out-dir DIR]``. The files in models/ are the
output of the defaults and are committed; ``tests/e2e/test_model_file.py`` checks that they are what this script
writes. The model, its joints and every assumed number are described in docs/dynamics.md.

Geometry (SI): the body frame of docs/conventions.md (x forward, y left, z up, origin at the body centre). Each leg:

- ``leg{i}_theta``: the hip roll (revolute about the body's x axis through the hip (hx, hy, hz)), the thesis's θ;
- ``leg{i}_v``: prismatic along the leg plane's -v axis, joint value s_v = 4·d1 (the foot's downward travel);
- ``leg{i}_u``: prismatic along the leg plane's u axis (+x, or -x for the rear legs 5, 6), joint value s_u = 5·d2.

With the roll frame's origin at the hip and the foot at (±s_u, l4, -(5·L3 + s_v)) in it, the foot map is exactly
the pantograph's (eqs. 3.40-3.42 in the form of docs/conventions.md): x = hx ± 5·d2, y = hy + a·sinθ + l4·cosθ,
z = hz + l4·sinθ - a·cosθ with a = 5·L3 + 4·d1. The MJCF's actuators act on d1, d2, θ themselves (gear 1/4, 1/5, 1).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from pathlib import Path

# ---------------------------------------------------------------- the listing's geometry (walk.h, walk.c, init.c)
L3, L4 = 0.24, 0.32
RATIO = 5.0
HIP_X = (1.55, 1.55, 0.0, 0.0, -1.55, -1.55)
HIP_Y = (0.50, -0.50, 0.50, -0.50, 0.50, -0.50)
HIP_Z = 0.23
TOTAL_MASS = 2700.0  # kg, thesis ch. II
GRAVITY = 9.80665

# Joint ranges [m, m, rad]: the exact ranges over each leg's full working volume (core joint_limits(), printed by
# build/bin/asv_model_tool limits: d1 -0.102..0.439 m, d2 -0.155..0.155 m, theta -0.608..0.608 rad), widened by
# about 5 cm / 0.05 rad of travel.
D1_RANGE = (-0.15, 0.49)
D2_RANGE = (-0.21, 0.21)
THETA_RANGE = (-0.66, 0.66)

# Body and cab: boxes around the display's outlines of the listing (docs/display.md; cm in the listing):
# body x -200..206, y +-50 (top) / +-30 (bottom), z -101..22; cab x 206..318, y +-48, z -101..74.
BODY_BOX = ((-2.00, 2.06), (-0.40, 0.40), (-1.01, 0.22))
CAB_BOX = ((2.06, 3.18), (-0.48, 0.48), (-1.01, 0.74))

# Stated assumptions (docs/dynamics.md)
CAB_SHARE = 0.10  # of the body-and-cab mass
LEG_SPLIT = (0.40, 0.30, 0.30)  # of a leg's mass: baseplate (roll link), thigh (d1 stage), shank (d2 stage)
# m: the foot's contact sphere; its centre is the kinematic foot point. Small, because the sphere is fixed to the shank:
# as the shank turns over a stance it rolls, and its centre moves by radius x angle without sliding (with 1 cm that
# was ~3 mm a stance, docs/dynamics.md "The foot contact").
FOOT_RADIUS = 0.001
FRICTION = 0.8  # Coulomb friction coefficient foot-ground (<= 0.8)

# Servos (docs/dynamics.md "Actuators"): stiffness, damping and force limits in actuator units
SERVO = {
    "d1": {"kp": 7.2e7, "kv": 4.8e6, "force": 8.0e4},  # N/m, N s/m, N
    "d2": {"kp": 2.4e7, "kv": 1.6e6, "force": 4.0e4},  # N/m, N s/m, N
    "theta": {"kp": 2.0e7, "kv": 1.2e6, "force": 3.0e4},  # N m/rad, N m s/rad, N m
}
TIMESTEP = 0.0005  # s: MuJoCo's physics step; several per tick (docs/dynamics.md)
# The foot contact's time constant and damping ratio (MuJoCo's solref): its normal and its friction directions give
# like a spring-damper of this time constant, so a softer contact lets a loaded foot creep inside the friction cone.
# MuJoCo needs at least two physics steps per time constant (docs/dynamics.md "The foot contact").
CONTACT_SOLREF = (0.001, 1.0)


def is_rear(leg: int) -> bool:
    return leg >= 5


def l4_signed(leg: int) -> float:
    return L4 if leg % 2 == 1 else -L4


@dataclass
class Link:
    name: str
    mass: float
    com: tuple[float, float, float]  # in the link frame
    inertia: tuple[float, float, float]  # principal moments about the com, axes of the link frame


@dataclass
class Joint:
    name: str
    kind: str  # revolute | prismatic | fixed
    parent: str
    child: str
    origin: tuple[float, float, float]
    axis: tuple[float, float, float]
    limit: tuple[float, float]  # in joint units (s_v = 4 d1, s_u = 5 d2, theta)
    actuator: str = ""  # d1 | d2 | theta
    gear: float = 1.0  # actuator length = gear * joint value


def box_inertia(m: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (m * (sy * sy + sz * sz) / 12.0, m * (sx * sx + sz * sz) / 12.0, m * (sx * sx + sy * sy) / 12.0)


def rod_inertia(m: float, length: float, radius: float) -> tuple[float, float, float]:
    """A slender rod along the link's z axis."""
    t = m * (3.0 * radius * radius + length * length) / 12.0
    return (t, t, 0.5 * m * radius * radius)


def describe(leg_mass_fraction: float = 0.20):
    """The model: links and joints. Leg masses are leg_mass_fraction of TOTAL_MASS, shared by the six legs."""
    if not 0.0 < leg_mass_fraction < 1.0:
        raise ValueError(f"leg mass fraction {leg_mass_fraction} is not in (0, 1)")
    m_legs = TOTAL_MASS * leg_mass_fraction
    m_leg = m_legs / 6.0
    m_frame = TOTAL_MASS - m_legs
    m_cab = CAB_SHARE * m_frame
    m_body = m_frame - m_cab
    size = lambda b: tuple(hi - lo for lo, hi in b)  # noqa: E731
    centre = lambda b: tuple(0.5 * (lo + hi) for lo, hi in b)  # noqa: E731
    cab_c = centre(CAB_BOX)
    # the body's centre of mass balances the cab in x (the engine and pumps behind the cab): the whole vehicle's
    # centre of mass lies on the body's z axis, where the thesis's stability margin takes it
    body_c = centre(BODY_BOX)
    body_com = (-m_cab * cab_c[0] / m_body, 0.0, body_c[2])
    links = [
        Link("body", m_body, body_com, box_inertia(m_body, *size(BODY_BOX))),
        Link("cab", m_cab, (0.0, 0.0, 0.0), box_inertia(m_cab, *size(CAB_BOX))),
    ]
    joints = [Joint("cab_mount", "fixed", "body", "cab", cab_c, (1, 0, 0), (0, 0))]
    m_base, m_thigh, m_shank = (f * m_leg for f in LEG_SPLIT)
    for leg in range(1, 7):
        p = f"leg{leg}_"
        sx = -1.0 if is_rear(leg) else 1.0
        l4 = l4_signed(leg)
        # baseplate: the actuators' housing, lumped 0.3 m below the hip in the leg plane
        links.append(Link(p + "baseplate", m_base, (0.0, l4, -0.30), rod_inertia(m_base, 0.6, 0.1)))
        # thigh (moves with d1): lumped 0.6 m above its frame origin (the foot at zero d1 travel)
        links.append(Link(p + "thigh", m_thigh, (0.0, 0.0, 0.60), rod_inertia(m_thigh, 1.0, 0.05)))
        # shank (moves with d1 and d2; its frame origin is the foot): lumped 0.5 m above the foot
        links.append(Link(p + "shank", m_shank, (0.0, 0.0, 0.50), rod_inertia(m_shank, 1.0, 0.05)))
        links.append(Link(p + "foot", 0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
        joints.append(
            Joint(p + "theta", "revolute", "body", p + "baseplate", (HIP_X[leg - 1], HIP_Y[leg - 1], HIP_Z),
                  (1, 0, 0), THETA_RANGE, "theta", 1.0))  # fmt: skip
        joints.append(
            Joint(p + "v", "prismatic", p + "baseplate", p + "thigh", (0.0, l4, -RATIO * L3), (0, 0, -1),
                  (4.0 * D1_RANGE[0], 4.0 * D1_RANGE[1]), "d1", 0.25))  # fmt: skip
        joints.append(
            Joint(p + "u", "prismatic", p + "thigh", p + "shank", (0.0, 0.0, 0.0), (sx, 0, 0),
                  (RATIO * D2_RANGE[0], RATIO * D2_RANGE[1]), "d2", 1.0 / RATIO))  # fmt: skip
        joints.append(Joint(p + "foot_point", "fixed", p + "shank", p + "foot", (0, 0, 0), (1, 0, 0), (0, 0)))
    return links, joints


def f(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def v3(t) -> str:
    return " ".join(f(x) for x in t)


HEADER = "generated by models/generate.py (docs/dynamics.md); do not edit, run the script"


def urdf(links, joints, fraction: float) -> str:
    out = ['<?xml version="1.0"?>', f"<!-- {HEADER}; leg mass fraction {fraction} -->", '<robot name="asv">']
    for ln in links:
        out.append(f'  <link name="{ln.name}">')
        out += [f"    {v}" for v in urdf_visuals(ln.name)]
        if ln.mass > 0:
            ix, iy, iz = ln.inertia
            out.append(f'    <inertial><origin xyz="{v3(ln.com)}" rpy="0 0 0"/><mass value="{f(ln.mass)}"/>')
            out.append(f'      <inertia ixx="{f(ix)}" ixy="0" ixz="0" iyy="{f(iy)}" iyz="0" izz="{f(iz)}"/></inertial>')
        out.append("  </link>")
    for j in joints:
        out.append(f'  <joint name="{j.name}" type="{j.kind}">')
        out.append(f'    <parent link="{j.parent}"/><child link="{j.child}"/>')
        out.append(f'    <origin xyz="{v3(j.origin)}" rpy="0 0 0"/>')
        if j.kind != "fixed":
            force = SERVO[j.actuator]["force"] * j.gear  # the joint's force limit: the actuator's, through the gear
            out.append(f'    <axis xyz="{v3(j.axis)}"/>')
            out.append(
                f'    <limit lower="{f(j.limit[0])}" upper="{f(j.limit[1])}" effort="{f(force)}" velocity="10"/>'
            )
        out.append("  </joint>")
    out.append("</robot>")
    return "\n".join(out) + "\n"


def urdf_visuals(name: str) -> list[str]:
    """Shapes to look at (Rerun's URDF view, docs/dynamics.md): the body and cab boxes, the legs as rods."""

    def vis(origin, geometry, rgba):
        return (
            f'<visual><origin xyz="{v3(origin)}" rpy="0 0 0"/><geometry>{geometry}</geometry>'
            f'<material name="{name}"><color rgba="{rgba}"/></material></visual>'
        )

    def box(b, centre_at_origin=False):
        size = tuple(hi - lo for lo, hi in b)
        c = (0.0, 0.0, 0.0) if centre_at_origin else tuple(0.5 * (lo + hi) for lo, hi in b)
        return c, f'<box size="{v3(size)}"/>'

    if name == "body":
        c, g = box(BODY_BOX)
        return [vis(c, g, "1 0.9 0.5 1")]
    if name == "cab":
        c, g = box(CAB_BOX, centre_at_origin=True)
        return [vis(c, g, "0.98 0.8 0.12 1")]
    if name.endswith("_baseplate"):
        return [vis((0.0, 0.0, -0.3), '<cylinder radius="0.06" length="0.6"/>', "0.2 0.5 0.3 1")]
    if name.endswith("_thigh"):
        return [vis((0.0, 0.0, 0.65), '<cylinder radius="0.05" length="0.7"/>', "0.8 0.12 0.1 1")]
    if name.endswith("_shank"):
        return [vis((0.0, 0.0, 0.45), '<cylinder radius="0.04" length="0.9"/>', "0.2 0.3 0.7 1")]
    if name.endswith("_foot"):
        return [vis((0.0, 0.0, 0.0), f'<sphere radius="{f(max(FOOT_RADIUS, 0.05))}"/>', "0.1 0.1 0.1 1")]
    return []


def mjcf(links, joints, fraction: float) -> str:
    by_name = {ln.name: ln for ln in links}
    children: dict[str, list[Joint]] = {}
    for j in joints:
        children.setdefault(j.parent, []).append(j)
    o = [f"<!-- {HEADER}; leg mass fraction {fraction} -->", '<mujoco model="asv">']
    o.append('  <compiler angle="radian" autolimits="true"/>')
    o.append(f'  <option timestep="{f(TIMESTEP)}" integrator="implicitfast" cone="elliptic" noslip_iterations="10"/>')
    o.append("  <default>")
    o.append('    <geom contype="0" conaffinity="0" density="0"/>')
    o.append("  </default>")
    o.append("  <worldbody>")
    # the ground: the foot sphere's centre is the kinematic foot point, so the plane lies one radius below z = 0
    o.append(
        f'    <geom name="ground" type="plane" size="0 0 1" pos="0 0 {f(-FOOT_RADIUS)}" conaffinity="1" '
        f'friction="{f(FRICTION)} 0 0" solref="{f(CONTACT_SOLREF[0])} {f(CONTACT_SOLREF[1])}"/>'
    )

    def inertial(ln: Link, ind: str) -> list[str]:
        if ln.mass <= 0:
            return []
        return [f'{ind}<inertial pos="{v3(ln.com)}" mass="{f(ln.mass)}" diaginertia="{v3(ln.inertia)}"/>']

    def body(name: str, pos, ind: str, joint: Joint | None) -> list[str]:
        ln = by_name[name]
        lines = [f'{ind}<body name="{name}" pos="{v3(pos)}">']
        inner = ind + "  "
        if joint is None:
            lines.append(f'{inner}<freejoint name="root"/>')
        elif joint.kind != "fixed":
            kind = "hinge" if joint.kind == "revolute" else "slide"
            lines.append(
                f'{inner}<joint name="{joint.name}" type="{kind}" axis="{v3(joint.axis)}" '
                f'range="{f(joint.limit[0])} {f(joint.limit[1])}" armature="0.1" damping="0"/>'
            )
        lines += inertial(ln, inner)
        if name == "body":
            (x0, x1), (y0, y1), (z0, z1) = BODY_BOX
            c = ((x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2)
            lines.append(
                f'{inner}<geom name="body" type="box" pos="{v3(c)}" size="{v3(((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2))}" rgba="1 0.9 0.5 1"/>'
            )  # noqa: E501
        elif name == "cab":
            (x0, x1), (y0, y1), (z0, z1) = CAB_BOX
            lines.append(
                f'{inner}<geom name="cab" type="box" size="{v3(((x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2))}" rgba="0.98 0.8 0.12 1"/>'
            )  # noqa: E501
        elif name.endswith("_baseplate"):
            lines.append(f'{inner}<geom type="capsule" fromto="0 0 0 {v3(ln.com)}" size="0.06" rgba="0.2 0.5 0.3 1"/>')
        elif name.endswith("_thigh"):
            lines.append(f'{inner}<geom type="capsule" fromto="0 0 0.3 0 0 1.0" size="0.05" rgba="0.8 0.12 0.1 1"/>')
        elif name.endswith("_shank"):
            lines.append(f'{inner}<geom type="capsule" fromto="0 0 0 0 0 0.9" size="0.04" rgba="0.2 0.3 0.7 1"/>')
        elif name.endswith("_foot"):
            leg = name[3]
            lines.append(
                f'{inner}<geom name="foot{leg}" type="sphere" size="{f(FOOT_RADIUS)}" contype="1" condim="3" '
                f'friction="{f(FRICTION)} 0 0" solref="{f(CONTACT_SOLREF[0])} {f(CONTACT_SOLREF[1])}"/>'
            )
            lines.append(f'{inner}<site name="foot{leg}" size="0.02"/>')
        for j in children.get(name, []):
            lines += body(j.child, j.origin, inner, j)
        lines.append(f"{ind}</body>")
        return lines

    o += body("body", (0.0, 0.0, 1.6), "    ", None)
    o.append("  </worldbody>")
    o.append("  <actuator>")
    for j in joints:
        if j.kind == "fixed":
            continue
        s = SERVO[j.actuator]
        lim = s["force"]
        o.append(
            f'    <position name="{j.name}" joint="{j.name}" gear="{f(j.gear)}" kp="{f(s["kp"])}" kv="{f(s["kv"])}" '
            f'forcerange="{f(-lim)} {f(lim)}"/>'
        )
    o.append("  </actuator>")
    o.append("</mujoco>")
    return "\n".join(o) + "\n"


def write(out_dir: Path, fraction: float, stem: str = "asv") -> tuple[Path, Path]:
    links, joints = describe(fraction)
    out_dir.mkdir(parents=True, exist_ok=True)
    u, m = out_dir / f"{stem}.urdf", out_dir / f"{stem}.xml"
    u.write_text(urdf(links, joints, fraction))
    m.write_text(mjcf(links, joints, fraction))
    return u, m


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--leg-mass-fraction", type=float, default=0.20, help="legs' share of the 2,700 kg (default 0.2)")
    ap.add_argument("--out-dir", type=Path, default=Path(__file__).resolve().parent, help="default: models/")
    ap.add_argument("--stem", default="asv", help="file names STEM.urdf, STEM.xml (default asv)")
    a = ap.parse_args(argv)
    try:
        u, m = write(a.out_dir, a.leg_mass_fraction, a.stem)
    except ValueError as e:
        print(f"generate.py: {e}", file=sys.stderr)
        return 2
    print(f"wrote {u} and {m} (legs {a.leg_mass_fraction:.0%} of {TOTAL_MASS:.0f} kg)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
