"""Hostile input for a running set: malformed LCM messages on every channel (docs/hostile_input.md).

    .venv/bin/python -m asvctl.lcm_tools.fuzz --run ID            # joins the set ./asv up started
    .venv/bin/python -m asvctl.lcm_tools.fuzz --lcm-url URL       # already inside the set's namespace

Sends --count messages (default 100,000) at no more than --rate per second (default 5,000),
round-robin over the channels of docs/messages.md, each one of these kinds (chosen by a seeded RNG,
so the same --seed gives the same bytes):

  random     random bytes (1 .. 2 x the channel type's size; never the channel's fingerprint)
  truncated  a valid message of the channel's own type cut short (1 .. size-1 bytes)
  wrong_fp   a complete, valid message of another type (its fingerprint is not the channel's)
  oversized  a valid message of the channel's type followed by 1 .. 512 extra bytes
  garbage    the channel's fingerprint followed by random bytes of a wrong length
  zero       an empty payload

Every message is built so that it cannot decode exactly as the channel's type: a subscriber that
decodes strictly must drop and count every one (heartbeat_t.malformed). Raw lcm.LCM.publish only.

With --hostile it sends well-formed hostile messages instead (asvctl.lcm_tools.hostile: NaN,
inf, huge and denormal numbers, far or negative ticks, bad times, replays, duplicates, the wrong leg,
foreign and impersonated senders, unterminated text, fault injection without permission), built from
the set's own traffic, which it watches; every channel but DRIVER_COMMAND (its hostile values have
their own test). `--per-tick N` sends N of them after each LEG_COMMAND it hears (so that every tick
gets its share, whatever the set's pace) instead of pacing by --rate; it then also reports the last
INPUT_REJECTIONS of each process (refusals per reason) it heard.

Prints one JSON object on stdout: count, seconds, rate achieved, sent per channel and per kind,
publish errors. Bounded: it stops after --count messages or --max-seconds, whichever comes first.
"""

import argparse
import json
import random
import signal
import sys
import time

CHANNELS = {
    "DRIVER_COMMAND": "driver_command_t",
    "LEG_COMMAND": "leg_command_t",
    **{f"LEG_STATE_{n}": "leg_state_t" for n in range(1, 7)},
    "BODY_STATE": "body_state_t",
    "TICK_ACK": "tick_ack_t",
    "HEARTBEAT": "heartbeat_t",
    "EVENT": "event_t",
    "TERRAIN": "terrain_t",
    "VEHICLE_STATE": "vehicle_state_t",
    "VEHICLE_FIT": "vehicle_fit_t",
    "FAULT_INJECT": "fault_inject_t",
    "CAN_FAULT_INJECT": "can_fault_inject_t",  # asv_vehicle subscribes (and refuses it without --allow-fault-injection)
    **{f"LEG_ACTUATORS_{n}": "leg_actuators_t" for n in range(1, 7)},  # the leg bus's (the recorder's with the bus on)
}
KINDS = ("random", "truncated", "wrong_fp", "oversized", "garbage", "zero")


class Tally:
    """What a fuzz run sent: per channel, per kind, and the publish errors."""

    def __init__(self, channels, kinds):
        self.per_channel = {c: 0 for c in channels}
        self.per_kind = {k: 0 for k in kinds}
        self.sent = self.errors = 0

    def publish(self, lc, channel, kind, data):
        try:
            lc.publish(channel, data)
        except Exception:
            self.errors += 1
            return
        self.sent += 1
        self.per_channel[channel] += 1
        self.per_kind[kind] += 1


def _types():
    import asv

    return {name: getattr(asv, name) for name in set(CHANNELS.values())}


class Generator:
    """Deterministic malformed payloads: Generator(seed).next() -> (channel, kind, bytes)."""

    def __init__(self, seed, channels=None, kinds=None, max_bytes=None):
        self.max_bytes = max_bytes  # cap on the random lengths (random, garbage, truncated)
        self.rng = random.Random(seed)
        self.types = _types()
        self.channels = list(channels or CHANNELS)
        self.kinds = list(kinds or KINDS)
        self.i = 0
        # one valid sample per type, with random field values where it is cheap (first bytes vary)
        self.valid = {}
        for name, t in self.types.items():
            m = t()
            m.utime = self.rng.randrange(1, 1 << 62)
            self.valid[name] = m.encode()
        self.fp = {name: t._get_packed_fingerprint() for name, t in self.types.items()}

    def _bytes(self, n):
        return self.rng.randbytes(n)

    def _len(self, lo, hi):
        """A random length in lo .. hi-1, below --max-bytes when given."""
        if self.max_bytes is not None:
            hi = max(lo + 1, min(hi, self.max_bytes + 1))
        return self.rng.randrange(lo, hi)

    def payload(self, channel, kind):
        tname = CHANNELS[channel]
        valid = self.valid[tname]
        size = len(valid)
        r = self.rng
        if kind == "zero":
            return b""
        if kind == "truncated":
            return valid[: self._len(1, size)]
        if kind == "oversized":
            return valid + self._bytes(r.randrange(1, 513))
        if kind == "wrong_fp":
            other = r.choice(sorted(n for n in self.valid if n != tname))
            return self.valid[other]
        if kind == "garbage":
            n = size - 8
            while n == size - 8:
                n = self._len(0, 2 * size)
            return self.fp[tname] + self._bytes(n)
        # random
        while True:
            data = self._bytes(self._len(1, 2 * size + 1))
            if data[:8] != self.fp[tname]:
                return data

    def next(self):
        channel = self.channels[self.i % len(self.channels)]
        self.i += 1
        kind = self.rng.choice(self.kinds)
        return channel, kind, self.payload(channel, kind)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    where = ap.add_mutually_exclusive_group(required=True)
    where.add_argument("--lcm-url", help="LCM URL of the set (run this inside its namespace)")
    where.add_argument("--run", metavar="ID", nargs="?", const="", help="join the running set ID (or the only one)")
    ap.add_argument("--count", type=int, default=100_000, help="messages to send (default 100000)")
    ap.add_argument("--rate", type=float, default=5000.0, help="at most this many messages per second (default 5000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--channels", help="comma-separated subset of the channels (default: all of docs/messages.md)")
    ap.add_argument("--kinds", help="comma-separated subset of " + ",".join(KINDS))
    ap.add_argument(
        "--max-bytes",
        type=int,
        default=None,
        help="cap the random lengths of random, garbage and truncated payloads (default: up to "
        "2 x the type's size; TERRAIN's is 16,485 bytes)",
    )
    ap.add_argument("--max-seconds", type=float, default=None, help="hard stop (default count/rate x 2 + 10 s)")
    ap.add_argument("--hostile", action="store_true", help="well-formed hostile messages (asvctl.lcm_tools.hostile)")
    ap.add_argument("--per-tick", type=int, default=0, help="--hostile: N messages after each LEG_COMMAND heard")
    ap.add_argument(
        "--linger", type=float, default=0.0, help="--hostile: listen S seconds more at the end (the last reports)"
    )
    a = ap.parse_args(argv)
    if a.hostile:
        from asvctl.lcm_tools import hostile

        CH, KI = hostile.CHANNELS, hostile.KINDS
    else:
        CH, KI = CHANNELS, KINDS
    if a.count < 0 or not (a.rate > 0):
        ap.error("--count must be >= 0 and --rate > 0")
    channels = a.channels.split(",") if a.channels else None
    kinds = a.kinds.split(",") if a.kinds else None
    for c in channels or ():
        if c not in CH:
            ap.error(f"unknown channel {c!r}")
    for k in kinds or ():
        if k not in KI:
            ap.error(f"unknown kind {k!r}")
    if a.per_tick < 0 or (a.per_tick and not a.hostile):
        ap.error("--per-tick N >= 1 goes with --hostile")

    url = a.lcm_url
    if a.lcm_url is None:
        from asvctl import runs
        from asvctl.errors import UsageError

        try:
            run = runs.select(a.run or None)
        except UsageError as e:
            print(f"fuzz: {e}", file=sys.stderr)
            return 2
        runs.enter(run)  # before lcm starts any thread
        url = run.lcm_url

    import lcm

    if a.hostile:
        return run_hostile(a, url, channels, kinds)
    gen = Generator(a.seed, channels, kinds, a.max_bytes)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    max_s = a.max_seconds if a.max_seconds is not None else a.count / a.rate * 2 + 10
    lc = lcm.LCM(url)
    tally = Tally(gen.channels, gen.kinds)
    t0 = time.monotonic()
    batch = max(1, int(a.rate / 1000))  # pace in steps of about 1 ms
    while tally.sent < a.count and not stop:
        now = time.monotonic()
        if now - t0 > max_s:
            break
        allowed = int((now - t0) * a.rate) + 1
        if tally.sent >= allowed:
            time.sleep(min(0.001, (tally.sent - allowed + 1) / a.rate))
            continue
        for _ in range(min(batch, a.count - tally.sent, allowed - tally.sent)):
            tally.publish(lc, *gen.next())
    sent, errors, per_channel, per_kind = tally.sent, tally.errors, tally.per_channel, tally.per_kind
    secs = time.monotonic() - t0
    del lc
    print(
        json.dumps(
            {
                "url": url,
                "seed": a.seed,
                "count": sent,
                "requested": a.count,
                "seconds": round(secs, 3),
                "rate": round(sent / secs, 1) if secs > 0 else None,
                "rate_limit": a.rate,
                "max_bytes": a.max_bytes,
                "sent_per_channel": per_channel,
                "sent_per_kind": per_kind,
                "publish_errors": errors,
                "complete": sent == a.count,
            }
        )
    )
    return 0 if sent == a.count else 1


def run_hostile(a, url, channels, kinds):
    """--hostile: watch the set, send hostile messages built from its traffic (docs/security.md)."""
    import select

    import lcm
    from asv import input_rejections_t

    from asvctl.lcm_tools import asvtypes, hostile

    gen = hostile.Hostile(a.seed, channels, kinds)
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    max_s = a.max_seconds if a.max_seconds is not None else a.count / a.rate * 2 + 30
    lc = lcm.LCM(url)
    due = [0]  # --per-tick: messages owed to the ticks heard
    reports = {}  # process -> its last INPUT_REJECTIONS

    def on_any(ch, data):
        if ch == "LEG_COMMAND" and a.per_tick:
            t0 = gen.tick
            gen.observe(ch, data)
            if t0 and gen.tick > t0:  # per tick advanced (a command it did not hear still counts)
                due[0] += a.per_tick * (gen.tick - t0)
            return
        gen.observe(ch, data)

    def on_rejections(ch, data):
        try:
            m = input_rejections_t.decode(data)
        except Exception:
            return
        reports[asvtypes.text(m.name)] = {
            "pid": m.pid,
            "received": m.received,
            "malformed": m.malformed,
            "rejected": dict(zip(REASONS, m.count)),
        }

    for ch in hostile.CHANNELS:
        lc.subscribe(ch, on_any)
    lc.subscribe("INPUT_REJECTIONS", on_rejections)
    tally = Tally(gen.channels, sorted(gen.kinds))
    fd = lc.fileno()
    t0 = time.monotonic()
    t_first = None
    while tally.sent < a.count and not stop:
        now = time.monotonic()
        if now - t0 > max_s:
            break
        r, _, _ = select.select([fd], [], [], 0.001)
        for _ in range(200 if r else 0):
            lc.handle_timeout(0)
            r, _, _ = select.select([fd], [], [], 0)
            if not r:
                break
        if not gen.ready():
            continue
        sent = tally.sent
        if a.per_tick:
            n = min(due[0], a.count - sent)
            due[0] -= n
        else:
            t_first = t_first or now
            n = min(max(1, int(a.rate / 1000)), a.count - sent, int((now - t_first) * a.rate) + 1 - sent)
        for _ in range(max(0, n)):
            got = gen.next()
            if got is None:
                break
            tally.publish(lc, *got)
    sent, errors, per_channel, per_kind = tally.sent, tally.errors, tally.per_channel, tally.per_kind
    secs = time.monotonic() - t0
    end = time.monotonic() + max(0.0, a.linger)
    while time.monotonic() < end and not stop:
        r, _, _ = select.select([fd], [], [], 0.05)
        if r:
            lc.handle_timeout(0)
    del lc
    print(
        json.dumps(
            {
                "url": url,
                "mode": "hostile",
                "seed": a.seed,
                "count": sent,
                "requested": a.count,
                "seconds": round(secs, 3),
                "rate": round(sent / secs, 1) if secs > 0 else None,
                "per_tick": a.per_tick,
                "last_tick_seen": gen.tick,
                "sent_per_channel": per_channel,
                "sent_per_kind": per_kind,
                "publish_errors": errors,
                "rejections": reports,
                "complete": sent == a.count,
            }
        )
    )
    return 0 if sent == a.count else 1


REASONS = (
    "other",
    "non_finite",
    "out_of_range",
    "wrong_leg",
    "tick_ahead",
    "tick_old",
    "duplicate",
    "bad_time",
    "foreign",
    "impersonation",
    "not_permitted",
    "bad_text",
    "stale",
    "unsigned",
    "bad_tag",
    "replay",
)  # input_rejections_t.REASON_* in order (docs/security.md)


if __name__ == "__main__":
    sys.exit(main())
