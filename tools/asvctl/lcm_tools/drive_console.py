#!/usr/bin/env python3
"""ASV Walker drive console: a curses control panel for a running process set (./asv drive).

Run with the project venv's python (python -m asvctl.lcm_tools.drive_console), inside the set's network namespace:
    drive_console.py --lcm-url 'udpm://239.255.76.67:7667?ttl=0'

It watches BODY_STATE, LEG_STATE_1..6 and EVENT and shows a live status block. It starts passive
(it only watches); the first driving key takes over: from then on it publishes DRIVER_COMMAND
(source "drive", seq rising from 1) at 20 Hz, always the whole ordered input, until you quit. The
vehicle then keeps the last command. Keys are listed on screen (and in docs/drive.md).

The emergency key `!` sends the leg bus's ESTOP itself, NMT "stop all nodes" (ID 0x000, data 02 00;
docs/legbus.md "ESTOP"), with python-can on every bus given with --leg-bus NAME=SPEC (./asv drive
passes the set's buses from its run file); without a bus it says so on the status line.
"""

import argparse
import collections
import curses
import math
import os
import re
import select
import signal
import sys
import time

import lcm
from asv import body_state_t, driver_command_t, event_t, leg_state_t

WAVE = driver_command_t.GAIT_WAVE
FTL = driver_command_t.GAIT_FTL
# the creep gait (docs/creep.md) shows in BODY_STATE only: it is driven with FTL commands
CREEP = body_state_t.GAIT_CREEP
GAIT_NAMES = {WAVE: "wave", FTL: "FTL", CREEP: "creep"}
MODE_NAMES = {
    body_state_t.MODE_STANDING: "STANDING",
    body_state_t.MODE_WALKING: "WALKING",
    body_state_t.MODE_SAFE_STOP: "SAFE_STOP",
    body_state_t.MODE_FAULT: "FAULT",
}
SOURCE_NAMES = {
    body_state_t.SOURCE_NONE: "none",
    body_state_t.SOURCE_SCENARIO: "scenario",
    body_state_t.SOURCE_LIVE: "live",
}
SUB_NAMES = {
    leg_state_t.SUB_SUPPORT: "support",
    leg_state_t.SUB_LIFTOFF: "liftoff",
    leg_state_t.SUB_TRANSFER: "transfer",
    leg_state_t.SUB_PLACEMENT: "placement",
}
LEG_MODE_NAMES = {
    leg_state_t.MODE_WALKING: "walking",
    leg_state_t.MODE_READY: "ready",
    leg_state_t.MODE_HOLDING: "holding",
    leg_state_t.MODE_FAULTY: "faulty",
}
BODY_WARNINGS = [
    (body_state_t.WARN_OUTSIDE_CWV, "OUTSIDE CWV"),
    (body_state_t.WARN_DECELERATION, "DECELERATION"),
    (body_state_t.WARN_CLAMPED, "CLAMPED"),
    (body_state_t.WARN_LEG_LATE, "LEG LATE"),
    (body_state_t.WARN_UNSTABLE, "UNSTABLE"),
    (body_state_t.WARN_JOINT_LIMIT, "JOINT LIMIT"),
    (body_state_t.WARN_IK_DOMAIN, "IK DOMAIN"),
]
LEG_WARNINGS = [
    (leg_state_t.WARN_OUTSIDE_CWV, "cwv"),
    (leg_state_t.WARN_JOINT_LIMIT, "joint"),
    (leg_state_t.WARN_IK_DOMAIN, "ik"),
    (leg_state_t.WARN_FAULT_INJECTED, "fault"),
]
SEV_NAMES = {event_t.SEV_INFO: "info", event_t.SEV_WARNING: "WARN", event_t.SEV_ERROR: "ERROR"}

# driver ranges (docs/state_machines.md, driver.c)
RANGES = {"vx": (-2.0, 2.0), "vy": (-1.0, 1.0), "wz": (-1.0, 1.0), "speed": (0.0, 1.0), "heading": (-0.375, 0.375)}
STEPS = {"vx": 0.1, "vy": 0.1, "wz": 0.05, "speed": 0.1, "heading": 0.025}
# key -> (gait, field, sign)
KEYMAP = {
    WAVE: {"w": ("vx", +1), "s": ("vx", -1), "a": ("vy", +1), "d": ("vy", -1), "q": ("wz", +1), "e": ("wz", -1)},
    FTL: {"w": ("speed", +1), "s": ("speed", -1), "a": ("heading", +1), "d": ("heading", -1)},
}
# the emergency key: the leg bus's ESTOP (docs/legbus.md "ESTOP"); not one of the driving keys above
ESTOP_KEY = "!"
ESTOP_ID = 0x000  # CiA 301 NMT node control
ESTOP_DATA = bytes([0x02, 0x00])  # command 0x02 "stop", node 0 = every node
STANDING_PERIOD = 5e5
STALE_S = 2.0
PUBLISH_HZ = 20.0


def text_of(arr):
    """A NUL-padded int8 array as text."""
    b = bytes((x & 0xFF) for x in arr)
    return b.split(b"\0", 1)[0].decode("utf-8", "replace")


def text_field(s, n):
    b = s.encode("utf-8")[: n - 1]
    return [(x - 256 if x > 127 else x) for x in b] + [0] * (n - len(b))


def clamp(field, v):
    lo, hi = RANGES[field]
    return min(hi, max(lo, v))


class Driver:
    """The ordered input and the key rules, without any terminal or network (unit-testable)."""

    def __init__(self, source="drive", gait=WAVE):
        self.source = source
        self.gait = gait
        self.vx = self.vy = self.wz = self.speed = self.heading = 0.0
        self.stop = False
        self.reset_pending = False  # the next command carries reset (once)
        self.active = False  # publishing (after the first driving key)
        self.seq = 0
        self.note = ""

    def zero(self):
        self.vx = self.vy = self.wz = self.speed = self.heading = 0.0

    def adopt(self, body):
        """Before taking over: start from what the vehicle is doing now (its gait and active input)."""
        if body is None:
            return
        if body.gait in (WAVE, FTL):
            self.gait = body.gait
        elif body.gait == CREEP:
            self.gait = FTL  # creep takes FTL steering; a reset from here leaves it (docs/drive.md)
        self.vx = clamp("vx", body.input_vx)
        self.vy = clamp("vy", body.input_vy)
        self.wz = clamp("wz", body.input_wz)
        self.speed = clamp("speed", body.input_speed)
        self.heading = clamp("heading", body.input_heading)
        self.stop = bool(body.input_stop)
        for f in RANGES:
            if not math.isfinite(getattr(self, f)):
                setattr(self, f, 0.0)

    def key(self, ch, body=None):
        """Apply one key (a str of length 1). Returns 'quit', 'estop', 'changed' or None. The emergency key
        changes no ordered input and does not take over: the ESTOP goes on the leg bus, not in DRIVER_COMMAND."""
        if ch in ("x", "X", "\x1b"):
            return "quit"
        if ch == ESTOP_KEY:
            return "estop"
        lower = ch.lower() if len(ch) == 1 else ch
        m = KEYMAP[self.gait].get(lower)
        driving = m is not None or lower in ("g", "r", " ")
        if not driving:
            return None
        if not self.active:
            self.adopt(body)
            self.active = True
        if m is not None:
            field, sign = m
            v = round(getattr(self, field) + sign * STEPS[field], 6)
            setattr(self, field, clamp(field, v))
            self.stop = False
            self.note = f"{field} {getattr(self, field):+.3f}"
        elif lower == "g":
            self.gait = FTL if self.gait == WAVE else WAVE
            self.zero()
            self.stop = False
            self.reset_pending = True
            self.note = f"gait {GAIT_NAMES[self.gait]} (with reset)"
        elif lower == "r":
            self.zero()
            self.stop = False
            self.reset_pending = True
            self.note = f"reset in {GAIT_NAMES[self.gait]}"
        elif lower == " ":
            self.zero()
            self.stop = True
            self.note = "stop"
        return "changed"

    def command(self, utime=None):
        """The next DRIVER_COMMAND (advances seq; a pending reset goes out in this one only)."""
        self.seq += 1
        m = driver_command_t()
        m.utime = int(time.time() * 1e6) if utime is None else utime
        m.seq = self.seq
        m.source = text_field(self.source, 24)
        m.gait = self.gait
        m.vx, m.vy, m.wz = clamp("vx", self.vx), clamp("vy", self.vy), clamp("wz", self.wz)
        m.speed, m.heading = clamp("speed", self.speed), clamp("heading", self.heading)
        m.stop = bool(self.stop)
        m.reset = bool(self.reset_pending)
        self.reset_pending = False
        return m


def estop_message():
    """The bus-wide ESTOP as a python-can message: NMT "stop all nodes" (ID 0x000, DLC 2, data 02 00)."""
    import can

    return can.Message(arbitration_id=ESTOP_ID, is_extended_id=False, data=ESTOP_DATA, check=True)


class Estop:
    """The emergency key's sender: a python-can bus per leg bus of the set ({NAME: SPEC}), opened at start (the
    private-network check of asvctl.can_tools included), so that the key only sends."""

    def __init__(self, buses):
        self.specs = dict(buses)
        self.buses = {}
        self.problem = ""
        self.sent = 0
        if not self.specs:
            self.problem = "this set has no leg bus (its run file records none): no ESTOP can be sent from here"
            return
        from ..can_tools import common, spec

        for name, text in self.specs.items():
            try:
                self.buses[name] = common.open_bus(spec.parse(text))
            except (spec.SpecError, RuntimeError, OSError) as e:
                self.problem = f"leg bus {name} ({text}) cannot be opened: {e}"

    def send(self):
        """Sends the ESTOP on every open bus; returns the status line."""
        if not self.buses:
            return f"ESTOP NOT SENT: {self.problem}"
        ok, failed = [], []
        msg = estop_message()
        for name, bus in self.buses.items():
            try:
                bus.send(msg)
                ok.append(name)
            except Exception as e:  # noqa: BLE001 -- python-can raises CanError and OSError subclasses
                failed.append(f"{name} ({e})")
        self.sent += len(ok)
        line = "ESTOP sent: NMT stop all nodes (000#0200) on " + (", ".join(ok) or "no bus")
        if failed or self.problem:
            line += "; NOT on " + ", ".join(failed + ([self.problem] if self.problem else []))
        return line + "; r (reset) releases it"

    def close(self):
        for bus in self.buses.values():
            bus.shutdown()
        self.buses.clear()


class Monitor:
    """The newest BODY_STATE, LEG_STATE_n and the last EVENT texts."""

    def __init__(self, n_events=6):
        self.body = None
        self.body_wall = None
        self.legs = {}
        self.events = collections.deque(maxlen=n_events)
        self.counts = collections.Counter()
        self.malformed = 0

    def handle(self, channel, data):
        try:
            if channel == "BODY_STATE":
                self.body = body_state_t.decode(data)
                self.body_wall = time.monotonic()
            elif channel.startswith("LEG_STATE_"):
                m = leg_state_t.decode(data)
                self.legs[m.leg] = m
            elif channel == "EVENT":
                e = event_t.decode(data)
                text = text_of(e.text)
                key = (e.severity, text_of(e.process), text)
                same = (e.severity, key[1], re.sub(r"#\d+", "#", text))
                if self.events and self.events[-1][3] == same:  # collapse repeats (e.g. stop at 20 Hz)
                    _, t, n, _ = self.events[-1]
                    self.events[-1] = (key, e.t, n + 1, same)
                else:
                    self.events.append((key, e.t, 1, same))
            self.counts[channel] += 1
        except Exception:  # noqa: BLE001 -- a payload that does not decode
            self.malformed += 1

    def stale(self):
        return self.body_wall is None or time.monotonic() - self.body_wall > STALE_S


def bar(value, full, width):
    """A centred bar: '     |###  ' for +, '  ###|     ' for -; '<'/'>' when beyond full scale."""
    half = max(1, (width - 1) // 2)
    cells = [" "] * half + ["|"] + [" "] * half
    if not math.isfinite(value):
        return "".join(cells)
    n = int(round(abs(value) / full * half))
    over = n > half
    n = min(n, half)
    for i in range(n):
        if value > 0:
            cells[half + 1 + i] = "#"
        else:
            cells[half - 1 - i] = "#"
    if over:
        if value > 0:
            cells[-1] = ">"
        else:
            cells[0] = "<"
    return "".join(cells)


def fmt_period(p):
    if not math.isfinite(p) or abs(p) >= STANDING_PERIOD:
        return "inf (standing)"
    return f"{abs(p):.3f} s" + (" (backward wave)" if p < 0 else "")


def f3(v, w=7, p=3):
    return f"{v:{w}.{p}f}" if math.isfinite(v) else f"{'nan':>{w}}"


def status_lines(drv, mon, title, width):
    """The whole screen as a list of (text, attr-name) lines."""
    L = []
    add = lambda s, a="": L.append((s, a))  # noqa: E731
    state = "DRIVING (publishing DRIVER_COMMAND 20 Hz)" if drv.active else "watching (a driving key takes over)"
    add(f"ASV Walker drive -- {title} -- {state}", "title")
    b = mon.body
    if b is None:
        add("waiting for BODY_STATE (none received yet)", "warn")
    elif mon.stale():
        add(
            f"no BODY_STATE for {STALE_S:.0f} s (last {time.monotonic() - mon.body_wall:.0f} s ago): "
            "is the set still running?",
            "warn",
        )
    else:
        add("")
    if b is not None:
        add(
            f"sim time {b.t:9.2f} s   tick {b.tick:<8d} gait {GAIT_NAMES.get(b.gait, b.gait):<5} "
            f"mode {MODE_NAMES.get(b.mode, b.mode):<9} period {fmt_period(b.period)}"
        )
        x, y, z = b.position
        r, p, yw = b.euler
        add(f"pose  x {f3(x, 8)} y {f3(y, 8)} z {f3(z, 7)} m   roll {f3(r, 7)} pitch {f3(p, 7)} yaw {f3(yw, 7)} rad")
        add(
            f"input {SOURCE_NAMES.get(b.input_source, b.input_source)} #{b.input_seq}: vx {b.input_vx:+.2f} "
            f"vy {b.input_vy:+.2f} wz {b.input_wz:+.3f} | speed {b.input_speed:.2f} heading "
            f"{b.input_heading:+.3f}{'  STOP' if b.input_stop else ''}   margin {f3(b.stability_margin, 6)} m"
        )
        warns = [name for bit, name in BODY_WARNINGS if b.warnings & bit]
        add("warnings: " + (", ".join(warns) if warns else "none"), "warn" if warns else "")
        bw = max(11, min(41, width - 40))
        add(f"{'rate':<4} {'ordered':>8} {'actual':>8}   ordered / actual")
        for i, name, full, unit in ((0, "vx", 1.0, "m/s"), (1, "vy", 0.5, "m/s"), (5, "wz", 0.5, "rad/s")):
            o, a = b.ordered_rates[i], b.rates[i]
            add(f"{name:<4} {f3(o, 8)} {f3(a, 8)}   o [{bar(o, full, bw)}] {unit}")
            add(f"{'':<4} {'':>8} {'':>8}   a [{bar(a, full, bw)}]")
    else:
        for _ in range(10):
            add("")
    add("legs  sub-phase  mode     foot earth x      y      z   body x      y      z  warn")
    for n in range(1, 7):
        m = mon.legs.get(n)
        if m is None:
            add(f"  {n}   (no LEG_STATE_{n})")
            continue
        fe, fb = m.foot_earth, m.foot_body
        w = [name for bit, name in LEG_WARNINGS if m.warnings & bit]
        add(
            f"  {n}   {SUB_NAMES.get(m.sub_phase, m.sub_phase):<9}  {LEG_MODE_NAMES.get(m.mode, m.mode):<8} "
            f"{f3(fe[0])}{f3(fe[1])}{f3(fe[2])}   {f3(fb[0])}{f3(fb[1])}{f3(fb[2])}  {','.join(w)}"
        )
    add("events:")
    for (sev, proc, text), t, n, _ in list(mon.events):
        add(
            f"  {t:8.2f} {SEV_NAMES.get(sev, sev):<5} {proc}: {text}" + (f"  (x{n})" if n > 1 else ""),
            "warn" if sev else "",
        )
    for _ in range(mon.events.maxlen - len(mon.events)):
        add("")
    if drv.gait == WAVE:
        ordered = f"ordered wave: vx {drv.vx:+.2f} m/s  vy {drv.vy:+.2f} m/s  wz {drv.wz:+.3f} rad/s"
        keys = "w/s vx +-0.1  a/d vy +-0.1 (a left)  q/e wz +-0.05 (q left)"
    else:
        ordered = f"ordered FTL: speed {drv.speed:.2f} m/s  heading {drv.heading:+.3f} rad"
        keys = "w/s speed +-0.1  a/d heading +-0.025 (a left)"
    add(f"{ordered}{'  STOP' if drv.stop else ''}   seq {drv.seq}   {drv.note}", "title")
    add(f"keys: {keys}")
    add("      g other gait (with reset)  r reset  space stop  x/Esc quit (vehicle keeps last command)")
    add(f"      {ESTOP_KEY} ESTOP: NMT stop all nodes on the leg bus (r releases it)")
    return L


class Console:
    def __init__(self, lc, drv, title, rate, estop=None, publish_command=None):
        self.lc = lc
        self.drv = drv
        # DRIVER_COMMAND plain, or signed (command_auth.publisher: ./asv drive --command-key, docs/security.md)
        self.publish_command = publish_command or (lambda lc, ch, m: lc.publish(ch, m.encode()))
        self.estop = estop if estop is not None else Estop({})
        self.mon = Monitor()
        self.title = title
        self.period = 1.0 / rate
        self.next_pub = 0.0
        for ch in ["BODY_STATE", "EVENT"] + [f"LEG_STATE_{n}" for n in range(1, 7)]:
            lc.subscribe(ch, self.mon.handle)

    def publish(self):
        self.publish_command(self.lc, "DRIVER_COMMAND", self.drv.command())
        self.next_pub = time.monotonic() + self.period

    def draw(self, scr):
        try:
            h, w = scr.getmaxyx()
            scr.erase()
            lines = status_lines(self.drv, self.mon, self.title, w)
            if len(lines) > h:  # a small terminal: keep the head and the key lines at the bottom
                lines = lines[: max(0, h - 3)] + lines[-3:][-h:]
            for y, (text, attr) in enumerate(lines[:h]):
                a = {"title": curses.A_BOLD, "warn": curses.A_REVERSE if attr == "warn" else 0}.get(attr, 0)
                try:
                    scr.addnstr(y, 0, text, max(0, w - 1), a)
                except curses.error:
                    pass
            scr.noutrefresh()
            curses.doupdate()
        except curses.error:
            pass

    def loop(self, scr):
        curses.curs_set(0) if hasattr(curses, "curs_set") else None
        scr.nodelay(True)
        scr.keypad(True)
        fd = self.lc.fileno()
        next_draw = 0.0
        while True:
            now = time.monotonic()
            timeout = max(0.0, min(next_draw, self.next_pub if self.drv.active else next_draw + 1) - now)
            try:
                r, _, _ = select.select([fd, sys.stdin], [], [], timeout)
            except InterruptedError:
                r = []
            if fd in r:
                for _ in range(200):  # drain, but keep the keyboard responsive
                    if self.lc.handle_timeout(0) <= 0:
                        break
            while True:
                try:
                    k = scr.get_wch()
                except curses.error:
                    break
                if k == curses.KEY_RESIZE:
                    try:
                        curses.update_lines_cols()
                    except AttributeError:
                        pass
                    scr.clear()  # repaint everything: the terminal's old content is not to be trusted
                    next_draw = 0.0
                    continue
                if isinstance(k, int):
                    if k == 27:
                        k = "\x1b"
                    else:
                        continue
                res = self.drv.key(k, self.mon.body)
                if res == "quit":
                    return
                if res == "estop":
                    self.drv.note = self.estop.send()
                    next_draw = 0.0
                if res == "changed":
                    self.publish()  # at once, then the 20 Hz cadence
                    next_draw = 0.0
            now = time.monotonic()
            if self.drv.active and now >= self.next_pub:
                self.publish()
            if now >= next_draw:
                self.draw(scr)
                next_draw = now + 0.1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--lcm-url", default="udpm://239.255.76.67:7667?ttl=0")
    ap.add_argument("--source", default="drive", help="source name in DRIVER_COMMAND (default drive)")
    ap.add_argument("--rate", type=float, default=PUBLISH_HZ, help="publishing rate while driving [Hz]")
    ap.add_argument("--title", default=None, help="label shown on the first line (e.g. the run id)")
    ap.add_argument(
        "--command-key",
        metavar="FILE",
        help="sign DRIVER_COMMAND with the key in FILE (on DRIVER_COMMAND_SIGNED; docs/security.md)",
    )
    ap.add_argument(
        "--leg-bus",
        action="append",
        default=[],
        metavar="NAME=SPEC",
        help="a leg bus of the set for the emergency key (repeat for per-leg buses)",
    )
    args = ap.parse_args(argv)
    buses = {}
    for item in args.leg_bus:
        name, eq, spec_text = item.partition("=")
        if not eq or not name:
            ap.error(f"--leg-bus {item!r}: NAME=SPEC (e.g. shared=udp:239.255.65.86:47300)")
        buses[name] = spec_text
    if not (0.5 <= args.rate <= 200):
        ap.error("--rate must be 0.5 .. 200 Hz")
    from asvctl.lcm_tools import command_auth

    try:
        publish_command = command_auth.publisher(args.command_key, args.source)
    except command_auth.CommandKeyError as e:
        ap.error(str(e))
    if not sys.stdin.isatty() or not sys.stdout.isatty():
        print("drive_console: needs a terminal (stdin and stdout)", file=sys.stderr)
        return 2
    try:
        lc = lcm.LCM(args.lcm_url)
    except Exception as e:  # noqa: BLE001
        print(f"drive_console: cannot open LCM {args.lcm_url}: {e}", file=sys.stderr)
        return 1
    os.environ.setdefault("ESCDELAY", "25")
    # LINES/COLUMNS in the environment (pytest, some shells export them) would pin curses to that size
    # and make it ignore resizes: always ask the terminal.
    os.environ.pop("LINES", None)
    os.environ.pop("COLUMNS", None)

    def on_term(signum, frame):
        raise SystemExit(0)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGHUP, on_term)
    console = Console(lc, Driver(args.source), args.title or args.lcm_url, args.rate, Estop(buses), publish_command)
    try:
        curses.wrapper(console.loop)
    except KeyboardInterrupt:
        pass
    finally:
        console.estop.close()
    d = console.drv
    if console.estop.sent:
        print(f"drive: sent the ESTOP (NMT stop all nodes) {console.estop.sent} time(s)")
    if d.active:
        print(
            f"drive: sent {d.seq} commands; the vehicle keeps the last one "
            f"({GAIT_NAMES[d.gait]}: vx {d.vx:+.2f} vy {d.vy:+.2f} wz {d.wz:+.3f} speed {d.speed:.2f} "
            f"heading {d.heading:+.3f}{' stop' if d.stop else ''})"
        )
    else:
        print("drive: watched only; sent nothing")
    return 0


if __name__ == "__main__":
    sys.exit(main())
