"""Hostile but well-formed messages (docs/security.md): they decode perfectly, and each carries a
defect that the content checks of every receiver of its channel can tell from the set's own
messages (common/include/asv/input_checks.hpp, tools/asvctl/lcm_tools/trust.py). Used by
`asvctl.lcm_tools.fuzz --hostile`.

The generator watches the set (observe(channel, data)): the newest LEG_COMMAND gives the current
tick, and the genuine messages it has heard are the material of copies, replays and forgeries. What
it never sends is what only keys can stop (docs/security.md "Forgeries only keys stop"): a message
for the awaited tick, on its own channel, with the set's names and in-range values.

Kinds (not every kind applies to every channel):

  nan            NaN in a checked number (a LEG_STATE as a garbled leg sends it, for the awaited tick)
  inf            +-inf in a position or rate
  huge           +-1e7 .. 1e308 in a position, or an enum / leg number far out of range
  denormal       a denormal (5e-324) as dt or t: the times no longer fit tick x dt
  tick_far       a tick far ahead of the run (beyond every receiver's window)
  tick_negative  a negative tick
  bad_time       t off tick x dt, utime negative or years ahead
  replay         a genuine message of the set heard at least REPLAY_AGE_S ago, sent again unchanged
  duplicate      the newest genuine message of the channel, sent again unchanged
  wrong_leg      LEG_STATE_n naming another leg (LEG_STATE_3 claiming to be leg 5)
  foreign        a sender name the set does not have (TICK_ACK, HEARTBEAT, EVENT, FAULT_INJECT)
  impersonate    a HEARTBEAT with a set's name and a pid that is not the set's; an EVENT of a kind
                 its named sender never reports (a leg fault from a leg)
  unterminated   a text field without its terminating NUL
  not_permitted  a FAULT_INJECT / CAN_FAULT_INJECT for a set's leg (refused without
                 --allow-fault-injection; never send it to a set started with it)
"""

import collections
import math
import os
import random
import struct
import time

import asv

from asvctl.lcm_tools import fuzz

REPLAY_AGE_S = 2.0  # a replay is at least this old (older than the legs' 200 ms staleness bound)
FAR_TICKS = 200_000  # beyond LEG_COMMAND's window (100,000) and the assemblers' (1,000)
FOREIGN_NAMES = ("intruder", "leg9", "leg0", "supervisor2", "recorder ", "LEG1", "")
SET_LEG_NAMES = tuple(f"leg{i}" for i in range(1, 7))

# the malformed fuzzer's channels but DRIVER_COMMAND (its own test: docs/security.md) and VEHICLE_FIT
# (nothing in the set acts on it), in the same order
CHANNELS = {c: t for c, t in fuzz.CHANNELS.items() if c not in ("DRIVER_COMMAND", "VEHICLE_FIT")}

KINDS_OF = {
    "leg_command_t": ("nan", "inf", "huge", "denormal", "tick_far", "tick_negative", "bad_time", "replay", "duplicate"),
    "leg_state_t": (
        "nan",
        "inf",
        "huge",
        "denormal",
        "tick_far",
        "tick_negative",
        "bad_time",
        "replay",
        "duplicate",
        "wrong_leg",
    ),
    "body_state_t": ("nan", "inf", "huge", "denormal", "tick_far", "tick_negative", "bad_time", "replay", "duplicate"),
    "tick_ack_t": ("tick_far", "tick_negative", "bad_time", "replay", "duplicate", "foreign", "unterminated"),
    "heartbeat_t": ("huge", "bad_time", "replay", "duplicate", "foreign", "impersonate", "unterminated"),
    "event_t": ("huge", "bad_time", "foreign", "impersonate", "unterminated"),
    "terrain_t": ("nan", "inf", "huge", "replay", "duplicate"),
    "vehicle_state_t": ("nan", "inf", "huge", "tick_far", "tick_negative", "replay", "duplicate"),
    "fault_inject_t": ("not_permitted", "foreign", "unterminated", "huge"),
    "can_fault_inject_t": ("not_permitted", "foreign", "unterminated", "huge"),
    "leg_actuators_t": ("huge", "tick_negative"),
}
KINDS = tuple(sorted({k for ks in KINDS_OF.values() for k in ks}))


def _text(s, n):
    b = s.encode("utf-8")[: n - 1]
    return list(b + b"\0" * (n - len(b)))


def _unterminated(n, rng):
    return [rng.randrange(1, 127) for _ in range(n)]


class Hostile:
    """Deterministic for a seed and the same observed traffic: next() -> (channel, kind, bytes)."""

    def __init__(self, seed, channels=None, kinds=None):
        self.rng = random.Random(seed)
        self.channels = list(channels or CHANNELS)
        self.kinds = set(kinds or KINDS)
        for c in self.channels:
            if c not in CHANNELS:
                raise ValueError(f"unknown channel {c!r}")
        self.types = {c: getattr(asv, CHANNELS[c]) for c in CHANNELS}
        self.fp = {c: t._get_packed_fingerprint() for c, t in self.types.items()}
        self.latest = {}  # channel -> newest genuine bytes
        self.history = {c: collections.deque(maxlen=64) for c in CHANNELS}  # (monotonic, bytes)
        self.tick = 0  # the current tick: the newest genuine LEG_COMMAND's
        self.dt = 0.01
        self.i = 0
        self.mine = set()  # hashes of what we sent (not taken as genuine when it comes back)

    # ------------------------------------------------------------------ watching the set
    def observe(self, channel, data):
        if channel not in CHANNELS or hash(data) in self.mine:
            return
        if len(data) < 8 or data[:8] != self.fp[channel]:
            return  # malformed (another fuzzer's)
        if channel == "LEG_COMMAND":  # fingerprint, utime, tick, t, dt: big-endian (LCM)
            if len(data) < 40:
                return
            tick, dt = struct.unpack_from(">q", data, 16)[0], struct.unpack_from(">d", data, 32)[0]
            if not (math.isfinite(dt) and 0 < dt < 10 and 1 <= tick and (self.tick == 0 or tick < self.tick + 10_000)):
                return
            self.tick = max(self.tick, tick)
            self.dt = dt
        now = time.monotonic()
        self.latest[channel] = bytes(data)
        h = self.history[channel]
        if not h or now - h[-1][0] >= 0.25:
            h.append((now, bytes(data)))

    def ready(self):
        return self.tick > 0

    # ------------------------------------------------------------------ building
    def _base(self, channel):
        t = self.types[channel]
        data = self.latest.get(channel)
        if data is not None:
            return t.decode(data)
        m = t()
        if hasattr(m, "tick"):
            m.tick = max(1, self.tick)
        if hasattr(m, "dt"):
            m.dt = self.dt
        if hasattr(m, "t") and hasattr(m, "tick"):
            m.t = m.tick * self.dt
        if hasattr(m, "utime"):
            m.utime = int(time.time() * 1e6)
        return m

    def _replay(self, channel):
        now = time.monotonic()
        old = [d for (t, d) in self.history[channel] if now - t >= REPLAY_AGE_S]
        return self.rng.choice(old) if old else None

    def _set_tick(self, m, tick):
        m.tick = tick
        if hasattr(m, "t") and hasattr(m, "dt") and isinstance(m.dt, float) and m.dt > 0:
            m.t = tick * m.dt
        elif hasattr(m, "t"):
            m.t = tick * self.dt

    def _huge(self):
        return self.rng.choice((1.0, -1.0)) * 10.0 ** self.rng.uniform(7, 308)

    def applicable(self, channel):
        tname = CHANNELS[channel]
        ks = [k for k in KINDS_OF[tname] if k in self.kinds]
        if "replay" in ks and self._replay_ready(channel) is False:
            ks.remove("replay")
        if "duplicate" in ks and channel not in self.latest:
            ks.remove("duplicate")
        return ks

    def _replay_ready(self, channel):
        h = self.history[channel]
        return bool(h) and time.monotonic() - h[0][0] >= REPLAY_AGE_S

    def build(self, channel, kind):
        """One hostile message of `kind` on `channel` (bytes), or None when it cannot be built yet."""
        r = self.rng
        if kind == "duplicate":
            return self.latest.get(channel)
        if kind == "replay":
            return self._replay(channel)
        m = self._base(channel)
        tname = CHANNELS[channel]
        k = self.tick
        nan, inf = math.nan, r.choice((math.inf, -math.inf))
        if tname == "leg_state_t":
            n = int(channel[-1])
            m.leg = n
            self._set_tick(m, k)  # the awaited tick (or the one just done)
            if kind == "nan":  # as a garbled leg: NaN feet and a NaN joint
                m.foot_earth = [nan] * 3
                m.foot_body = [nan] * 3
                m.d1 = nan
            elif kind == "inf":
                m.foot_body = [inf, m.foot_body[1], m.foot_body[2]]
            elif kind == "huge":
                if r.random() < 0.5:
                    m.foot_earth = [self._huge(), m.foot_earth[1], m.foot_earth[2]]
                else:
                    m.sub_phase = r.choice((4, 9, 127, -1, -128))
            elif kind == "denormal":
                m.t = 5e-324
            elif kind == "wrong_leg":
                m.leg = r.choice([x for x in range(1, 7) if x != n] + [0, 7, 9, -1, 127])
            else:
                self._tick_kind(m, kind, k)
        elif tname == "leg_command_t":
            self._set_tick(m, k + 1)  # the next tick: refused by content before it could count
            if kind == "nan":
                h = [list(row) for row in m.h]
                h[r.randrange(4)][r.randrange(4)] = nan
                m.h = h
            elif kind == "inf":
                m.trans_rate = [inf, m.trans_rate[1], m.trans_rate[2]]
            elif kind == "huge":
                if r.random() < 0.5:
                    h = [list(row) for row in m.h]
                    h[r.randrange(3)][3] = self._huge()
                    m.h = h
                else:
                    m.order = [r.choice((3, 9, 127, -1))] * 6
            elif kind == "denormal":
                m.dt = 5e-324
            else:
                self._tick_kind(m, kind, k, negative_from=0)
        elif tname == "body_state_t":
            self._set_tick(m, k)  # the awaited head
            if kind == "nan":
                m.position = [nan, m.position[1], m.position[2]]
            elif kind == "inf":
                m.rates = [inf] + list(m.rates[1:])
            elif kind == "huge":
                if r.random() < 0.5:
                    m.position = [self._huge(), m.position[1], m.position[2]]
                else:
                    m.mode = r.choice((4, 9, 127, -1))
            elif kind == "denormal":
                m.dt = 5e-324
            else:
                self._tick_kind(m, kind, k)
        elif tname == "tick_ack_t":
            m.node = _text(r.choice(("recorder", "vehicle", "display")), 24)
            if kind == "tick_far":
                m.tick = k + FAR_TICKS + r.randrange(1 << 40)
            elif kind == "tick_negative":
                m.tick = -r.randrange(1, 1 << 62)
            elif kind == "bad_time":
                m.tick = k - 1000 - r.randrange(1000)  # a tick long done ...
                m.utime = -r.randrange(1, 1 << 62)  # ... and a negative time
            elif kind == "foreign":
                m.tick = k
                m.node = _text(r.choice(FOREIGN_NAMES[:-1]), 24)
            elif kind == "unterminated":
                m.tick = k
                m.node = _unterminated(24, r)
        elif tname == "heartbeat_t":
            m.name = _text(r.choice(("supervisor", *SET_LEG_NAMES, "recorder", "vehicle", "terrain")), 24)
            m.seq = m.seq + 1_000_000 + r.randrange(1 << 40)
            m.pid = 5_000_000 + r.randrange(1 << 20)  # above Linux's largest pid_max (2^22): never a live process
            if kind == "huge":
                m.state = r.choice((5, 9, 127, -1))
            elif kind == "bad_time":
                m.utime = -r.randrange(1, 1 << 62)
            elif kind == "foreign":
                m.name = _text(r.choice(FOREIGN_NAMES), 24)
            elif kind == "impersonate":
                m.pid = r.choice((5_000_000 + r.randrange(1 << 20), os.getpid()))
            elif kind == "unterminated":
                m.name = _unterminated(24, r)
        elif tname == "event_t":
            ev = asv.event_t
            m.utime = int(time.time() * 1e6)
            m.tick = k
            m.t = k * self.dt
            m.severity = ev.SEV_ERROR
            m.kind = ev.KIND_LEG_FAULT
            m.leg = r.randrange(1, 7)
            m.process = _text("supervisor", 24)
            m.text = _text(f"leg {m.leg} faulty: forged", 200)
            if kind == "huge":
                if r.random() < 0.5:
                    m.leg = r.choice((9, 7, 127, -1))  # "leg 9" in the launcher's status line, as today
                else:
                    m.kind = r.choice((0, 999, -3, 32767))
            elif kind == "bad_time":
                m.utime = -r.randrange(1, 1 << 62)
            elif kind == "foreign":
                m.process = _text(r.choice(FOREIGN_NAMES), 24)
            elif kind == "impersonate":  # a leg fault reported by a leg, a run's end by a leg
                m.process = _text(f"leg{m.leg}", 24)
                m.kind = r.choice((ev.KIND_LEG_FAULT, ev.KIND_LEG_RECOVERED, ev.KIND_RUN_FINISHED))
            elif kind == "unterminated":
                if r.random() < 0.5:
                    m.text = _unterminated(200, r)
                else:
                    m.process = _unterminated(24, r)
        elif tname in ("fault_inject_t", "can_fault_inject_t"):
            m.utime = int(time.time() * 1e6)
            m.leg = r.randrange(1, 7)
            m.source = _text("fuzz", 24)
            if tname == "fault_inject_t":
                m.kind = r.choice((1, 2, 3))
                m.delay_s, m.fraction = 0.03, 0.5
            else:
                m.kind = r.choice((1, 2, 3, 4))
                m.fraction, m.duration_s = 0.5, 1.0
            if kind == "foreign":
                m.source = _text(r.choice(FOREIGN_NAMES), 24)
            elif kind == "unterminated":
                m.source = _unterminated(24, r)
            elif kind == "huge":
                m.leg = r.choice((0, 7, 9, 127, -1))
        elif tname in ("terrain_t", "vehicle_state_t"):
            if tname == "vehicle_state_t":
                self._set_tick(m, k)
            if kind in ("tick_far", "tick_negative"):
                self._tick_kind(m, kind, k)
            else:
                v = {"nan": nan, "inf": inf, "huge": self._huge()}[kind]
                if tname == "terrain_t":
                    m.plane = [m.plane[0], m.plane[1], v, m.plane[3]]
                else:
                    m.max_slip = v
        elif tname == "leg_actuators_t":
            m.tick = -r.randrange(1, 1 << 62) if kind == "tick_negative" else k
            m.leg = int(channel[-1]) if kind == "tick_negative" else r.choice((0, 7, 9, 127, -1))
        return m.encode()

    def _tick_kind(self, m, kind, k, negative_from=1):
        """The kinds shared by the ticked messages (LEG_STATE, LEG_COMMAND, BODY_STATE)."""
        r = self.rng
        if kind == "tick_far":
            self._set_tick(m, k + FAR_TICKS + r.randrange(1 << 40))
        elif kind == "tick_negative":
            self._set_tick(m, -r.randrange(negative_from, 1 << 62))
        elif kind == "bad_time":
            self._bad_time(m)

    def _bad_time(self, m):
        r = self.rng
        c = r.randrange(3)
        if c == 0:
            m.t = m.t + r.choice((0.37, -1.0, 1e3, 0.005))
        elif c == 1:
            m.utime = -r.randrange(1, 1 << 62)
        else:
            m.utime = int(time.time() * 1e6) + (10 * 365 * 86400 + r.randrange(1 << 30)) * 1_000_000

    def next(self):
        """(channel, kind, bytes), round-robin over the channels; None when nothing can be built yet."""
        for _ in range(len(self.channels)):
            channel = self.channels[self.i % len(self.channels)]
            self.i += 1
            ks = self.applicable(channel)
            if not ks:
                continue
            kind = self.rng.choice(ks)
            data = self.build(channel, kind)
            if data is None:
                continue
            self.mine.add(hash(data))
            if len(self.mine) > 200_000:
                self.mine.clear()
            return channel, kind, data
        return None
