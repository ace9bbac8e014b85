"""Write legbus/asv_legbus.dbc, the leg bus's frame definitions (docs/legbus.md).

The committed DBC is the source the build generates the codec from; this script is how it was written and how to
rewrite it after changing a field here (`python legbus/protocol/tools/make_dbc.py` rewrites it in place, `--check`
exits 1 when the committed file differs). Ranges and scales, and why, are in docs/legbus.md ("Fields").
"""

import argparse
import math
import os
import sys

DBC = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "asv_legbus.dbc"))

LEGS = range(1, 7)
LC_NODE = 0x10  # leg controller n is node 0x10 + n; actuator n is node n

# Mechanical joint limits over the full working volume, every leg (docs/leg_kinematics.md, "Joint limits").
D1_LIMITS = (-0.101785, 0.438912)  # m
D2_LIMITS = (-0.155, 0.155)  # m
THETA_LIMITS = (-0.608064, 0.608064)  # rad (left legs -0.469560..0.608064, right legs the mirror)
MARGIN_FRACTION = 0.25  # each field reaches a quarter of the joint's span beyond each limit, rounded out to 0.01


def _field_range(limits):
    lo, hi = limits
    m = MARGIN_FRACTION * (hi - lo)
    return math.floor((lo - m) * 100 + 1e-9) / 100, math.ceil((hi + m) * 100 - 1e-9) / 100


D1_RANGE = _field_range(D1_LIMITS)  # (-0.24, 0.58)
D2_RANGE = _field_range(D2_LIMITS)  # (-0.24, 0.24)
THETA_RANGE = _field_range(THETA_LIMITS)  # (-0.92, 0.92)

# Load frame: the whole weight of the vehicle (2,700 kg, thesis ch. II) on one foot bounds every static share;
# through the pantograph (virtual work, docs/legbus.md "Load frame") |F_d1| <= 4 W, |F_d2| <= 5 W,
# |tau_theta| <= W sqrt(a_max^2 + L4^2); the fields take 1.5 times that, rounded up.
WEIGHT = 2700.0 * 9.80665  # N
A_MAX = 5 * 0.24 + 4 * D1_LIMITS[1]  # m, 5 L3 + 4 d1_max
F_D1_MAX = 1.5 * 4 * WEIGHT  # 158,868 N -> 160 kN
F_D2_MAX = 1.5 * 5 * WEIGHT  # 198,585 N -> 200 kN
TORQUE_MAX = 1.5 * WEIGHT * math.hypot(A_MAX, 0.32)  # 118,074 N m -> 120 kN m

HEARTBEAT_STATES = [(0, "BootUp"), (4, "Stopped"), (5, "Operational"), (127, "PreOperational")]
NMT_COMMANDS = [
    (1, "Start"),
    (2, "Stop"),
    (128, "EnterPreOperational"),
    (129, "ResetNode"),
    (130, "ResetCommunication"),
]
EMCY_CODES = [
    (0x0000, "NoError"),
    (0x1000, "Generic"),
    (0x5000, "DeviceHardware"),
    (0x8110, "CanOverrun"),
    (0x8120, "ErrorPassive"),
    (0x8130, "HeartbeatError"),
    (0x8140, "RecoveredFromBusOff"),
    (0x8200, "ProtocolError"),
    (0x8210, "PdoLengthError"),
    (0x8250, "RpdoTimeout"),
    (0x8611, "FollowingError"),
]


def _num(x):
    return repr(float(x)) if not float(x).is_integer() else str(int(x))


def _sig(name, start, bits, signed, scale, offset, lo, hi, unit, receivers):
    return (
        f' SG_ {name} : {start}|{bits}@1{"-" if signed else "+"} ({_num(scale)},{_num(offset)}) '
        f'[{_num(lo)}|{_num(hi)}] "{unit}" {",".join(receivers)}'
    )


def _round_up(x, step):
    return math.ceil(x / step) * step


def build():
    lines = [
        'VERSION "asv_legbus 1"',
        "",
        "NS_ :",
        "    CM_",
        "    BA_DEF_",
        "    BA_",
        "    VAL_",
        "    BO_TX_BU_",
        "",
    ]
    lines += ["BS_:", ""]
    nodes = [f"Actuator{n}" for n in LEGS] + [f"LegController{n}" for n in LEGS] + ["Supervisor", "DriveConsole"]
    lines += ["BU_: " + " ".join(nodes), ""]
    comments, values, tx = [], [], []

    def message(frame_id, name, dlc, sender, signals, comment):
        lines.append(f"BO_ {frame_id} {name}: {dlc} {sender}")
        lines.extend(signals)
        lines.append("")
        comments.append(f'CM_ BO_ {frame_id} "{comment}";')

    all_nodes = [n for n in nodes if n not in ("Supervisor", "DriveConsole")]
    message(
        0x000,
        "NMT",
        2,
        "Supervisor",
        [
            _sig("Command", 0, 8, False, 1, 0, 0, 255, "", all_nodes),
            _sig("Node", 8, 8, False, 1, 0, 0, 127, "", all_nodes),
        ],
        "CiA 301 NMT node control; Node 0 = every node. ESTOP = Stop (2) to node 0.",
    )
    values.append("VAL_ 0 Command " + " ".join(f'{v} "{n}"' for v, n in NMT_COMMANDS) + " ;")
    tx.append("BO_TX_BU_ 0 : Supervisor,DriveConsole," + ",".join(f"LegController{n}" for n in LEGS) + ";")
    lines += ["BO_ 128 SYNC: 0 LegController1", ""]
    comments.append('CM_ BO_ 128 "CiA 301 SYNC, once per tick and bus: actuators latch their setpoints.";')
    tx.append("BO_TX_BU_ 128 : " + ",".join(f"LegController{n}" for n in LEGS) + ";")

    for n in LEGS:
        act, lc = f"Actuator{n}", f"LegController{n}"
        joints = [
            ("D1", 16, 17, False, 1e-5, D1_RANGE[0], D1_RANGE, "m"),
            ("D2", 33, 16, True, 1e-5, 0.0, D2_RANGE, "m"),
            ("Theta", 49, 15, True, 1e-4, 0.0, THETA_RANGE, "rad"),
        ]
        for kind, frame_id, sender, receiver, bits, what in (
            ("Feedback", 0x180 + n, act, lc, ("Holding", "Watchdog", "Fault", "Clamped"), "TPDO1: measured joints"),
            ("Setpoint", 0x200 + n, lc, act, ("Hold", "Support", "Clamped"), "RPDO1: joint setpoints"),
        ):
            sigs = [
                _sig("CRC", 0, 8, False, 1, 0, 0, 255, "", [receiver]),
                _sig("Counter", 8, 4, False, 1, 0, 0, 15, "", [receiver]),
            ]
            sigs += [_sig(b, 12 + i, 1, False, 1, 0, 0, 1, "", [receiver]) for i, b in enumerate(bits)]
            sigs += [_sig(j, s, w, sg, sc, off, r[0], r[1], u, [receiver]) for j, s, w, sg, sc, off, r, u in joints]
            message(frame_id, f"{kind}_{n}", 8, sender, sigs, f"{what} of leg {n} (E2E profile 2)")
        message(
            0x280 + n,
            f"Load_{n}",
            8,
            act,
            [
                _sig("F_D1", 0, 20, True, 0.5, 0, -_round_up(F_D1_MAX, 10000), _round_up(F_D1_MAX, 10000), "N", [lc]),
                _sig("F_D2", 20, 20, True, 0.5, 0, -_round_up(F_D2_MAX, 10000), _round_up(F_D2_MAX, 10000), "N", [lc]),
                _sig(
                    "Torque_Theta",
                    40,
                    20,
                    True,
                    0.25,
                    0,
                    -_round_up(TORQUE_MAX, 10000),
                    _round_up(TORQUE_MAX, 10000),
                    "N.m",
                    [lc],
                ),
                _sig("Counter", 60, 4, False, 1, 0, 0, 15, "", [lc]),
            ],
            f"TPDO2: static actuator loads of leg {n}",
        )
    for node, name in [(n, f"Actuator{n}") for n in LEGS] + [(LC_NODE + n, f"LegController{n}") for n in LEGS]:
        message(
            0x080 + node,
            f"EMCY_{name}",
            8,
            name,
            [
                _sig("ErrorCode", 0, 16, False, 1, 0, 0, 65535, "", ["Supervisor"]),
                _sig("ErrorRegister", 16, 8, False, 1, 0, 0, 255, "", ["Supervisor"]),
                _sig("Manufacturer", 24, 40, False, 1, 0, 0, 1099511627775, "", ["Supervisor"]),
            ],
            f"CiA 301 EMCY of node {node}",
        )
        values.append(f"VAL_ {0x080 + node} ErrorCode " + " ".join(f'{v} "{c}"' for v, c in EMCY_CODES) + " ;")
    for node, name in [(n, f"Actuator{n}") for n in LEGS] + [(LC_NODE + n, f"LegController{n}") for n in LEGS]:
        message(
            0x700 + node,
            f"Heartbeat_{name}",
            1,
            name,
            [_sig("State", 0, 8, False, 1, 0, 0, 127, "", ["Supervisor"])],
            f"CiA 301 heartbeat of node {node}",
        )
        values.append(f"VAL_ {0x700 + node} State " + " ".join(f'{v} "{s}"' for v, s in HEARTBEAT_STATES) + " ;")

    lines += tx + [""] + comments + [""] + values + [""]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when the committed DBC differs")
    ap.add_argument("--out", default=DBC, help="where to write (default: legbus/asv_legbus.dbc)")
    args = ap.parse_args(argv)
    text = build()
    if args.check:
        with open(args.out) as f:
            same = f.read() == text
        print(f"{args.out}: {'up to date' if same else 'differs from make_dbc.py'}")
        return 0 if same else 1
    with open(args.out, "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
