"""What the launcher's LCM monitor takes as fact (docs/security.md): the same content checks as the
C++ receivers (common/include/asv/input_checks.hpp), for EVENT and BODY_STATE. Without keys only
content can be judged: a forgery with the set's names, the awaited tick and in-range values passes.
"""

import collections
import math

SET_NAMES = {"supervisor", "terrain", "recorder", "vehicle", "display", "arbiter"} | {
    f"{stem}{i}" for stem in ("leg", "arbiter") for i in range(1, 7)
}
EVENT_SENDERS = SET_NAMES | {"launcher", "sim"}
# event_t.KIND_* (lcmtypes/event_t.lcm; tests/e2e/test_hostile_wellformed.py checks them against the type)
KIND_TIMEOUT, KIND_LEG_FAULT, KIND_LEG_RECOVERED = 7, 8, 9
KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED = 10, 11
KIND_SAFE_STOP, KIND_WALKING_RESUMED, KIND_RUN_STARTED, KIND_RUN_FINISHED, KIND_LEG_HOLDING = 13, 14, 19, 20, 21
# the kinds only the supervisor reports (its decisions)
SUPERVISOR_KINDS = (
    KIND_LEG_FAULT,
    KIND_LEG_RECOVERED,
    KIND_SAFE_STOP,
    KIND_WALKING_RESUMED,
    KIND_RUN_STARTED,
    KIND_RUN_FINISHED,
    KIND_TIMEOUT,
)
MAX_TICK_JUMP = 1000  # BODY_STATE: at most this many ticks past the last one taken
MAX_CLOCK_SKEW_US = 24 * 3600 * 1_000_000


def terminated(arr):
    """A fixed-size text field as the set writes it (NUL-terminated)."""
    return any((x & 0xFF) == 0 for x in arr)


def text(arr):
    b = bytes((x & 0xFF) for x in arr)
    return b.split(b"\0", 1)[0].decode("utf-8", "replace")


def event_problem(m, now_us=None):
    """None when the EVENT is well formed and from a process of the set, else why not."""
    if not terminated(m.process) or not terminated(m.text):
        return "text without its terminating NUL"
    if not 0 <= m.severity <= 2:
        return f"severity {m.severity}"
    if not 1 <= m.kind <= 63:
        return f"kind {m.kind}"
    if not 0 <= m.leg <= 6:
        return f"leg {m.leg}"
    if m.utime < 0 or (now_us is not None and m.utime > now_us + MAX_CLOCK_SKEW_US):
        return "utime negative or a day ahead"
    who = text(m.process)
    if who not in EVENT_SENDERS:
        return f"process {who!r} is not the set's"
    if m.kind in SUPERVISOR_KINDS and who != "supervisor":
        return f"{who!r} reports a kind only the supervisor reports"
    if m.kind in (KIND_PROCESS_DIED, KIND_PROCESS_RESTARTED) and who not in ("launcher", "sim"):
        return f"{who!r} reports a process death or restart"
    if m.kind == KIND_LEG_HOLDING and who != f"leg{m.leg}":
        return "a hold not reported by its leg"
    return None


class EventOrder:
    """Replays of EVENTs: per sender, a message older than its newest one, or the same message again
    (utime, kind, leg, text), is not new. take(m) -> None (new) or why not."""

    def __init__(self, keep=256):
        self.newest = {}
        self.recent = collections.OrderedDict()
        self.keep = keep

    def take(self, m):
        who = text(m.process)
        key = (who, m.utime, m.kind, m.leg, bytes((x & 0xFF) for x in m.text))
        if key in self.recent:
            return "the same event again"
        if m.utime < self.newest.get(who, -1):
            return "older than the newest event of its sender (a replay)"
        self.newest[who] = m.utime
        self.recent[key] = True
        while len(self.recent) > self.keep:
            self.recent.popitem(last=False)
        return None


def _finite(*xs):
    return all(math.isfinite(x) for x in xs)


class BodyStream:
    """BODY_STATE as the status line takes it: well formed, t = tick x dt, the run's dt, and a tick
    past the last one taken (by at most MAX_TICK_JUMP; tick 1 again only newer than the last: a fresh
    supervisor, not a replay). take(m) -> None (taken) or why it was refused."""

    def __init__(self):
        self.dt = None
        self.tick = None
        self.utime = None

    def take(self, m, now_us=None):
        if not (_finite(m.dt) and 0 < m.dt <= 10):
            return "dt"
        if self.dt is not None and m.dt != self.dt:
            return "dt not the run's"
        if not _finite(m.t, *m.position, *m.euler, *m.rates, *m.ordered_rates, m.body_phase):
            return "non-finite"
        if m.tick < 0 or abs(m.t - m.tick * m.dt) > 1e-6 * max(1.0, abs(m.tick * m.dt)):
            return "t is not tick x dt"
        if m.utime < 0 or (now_us is not None and m.utime > now_us + MAX_CLOCK_SKEW_US):
            return "utime"
        if not (0 <= m.mode <= 3 and m.gait in (1, 2, 3)):  # wave, FTL, creep (docs/creep.md)
            return "mode or gait"
        if self.tick is not None:
            fresh = m.tick == 1 and m.utime >= self.utime
            if not fresh and not (self.tick < m.tick <= self.tick + MAX_TICK_JUMP):
                return "tick out of order or too far ahead"
        self.dt, self.tick, self.utime = m.dt, m.tick, max(m.utime, self.utime or 0)
        return None
