"""Malformed datagrams onto a udp leg bus at a bounded rate (docs/legbus-transports.md "Strict
receive"): --count datagrams, round-robin over the C++ receiver's reasons (oversize, malformed,
not_a_map, bad_key, missing_key, bad_type, bad_value, unsupported), each made to be refused for
exactly that reason, then --sentinels valid heartbeats (0x701, state 5) that show the receivers are
alive and make the kernel report its drops. Prints one JSON object: the count per reason.

    python -m asvctl.can_tools.fuzz --bus udp:GROUP:PORT --count 100000 --rate 12000 [--seed S]
"""

import argparse
import json
import math
import random
import socket
import struct
import sys
import time

import msgpack

from . import spec as specs

REASONS = ("oversize", "malformed", "not_a_map", "bad_key", "missing_key", "bad_type", "bad_value", "unsupported")


def frame_dict(rng):
    n = rng.randint(0, 8)
    return {
        "timestamp": time.time(),
        "arbitration_id": rng.randint(0, 0x7FF),
        "is_extended_id": False,
        "is_remote_frame": False,
        "is_error_frame": False,
        "channel": None,
        "dlc": n,
        "data": bytes(rng.getrandbits(8) for _ in range(n)),
        "is_fd": False,
        "bitrate_switch": False,
        "error_state_indicator": False,
    }


def pack(d):
    return msgpack.packb(d, use_bin_type=True)


BOOLS = ("is_extended_id", "is_remote_frame", "is_error_frame", "is_fd", "bitrate_switch", "error_state_indicator")


def make(reason, rng):
    d = frame_dict(rng)
    if reason == "oversize":
        return rng.randbytes(rng.randint(4097, 6000))
    if reason == "malformed":
        good = pack(d)
        k = rng.randrange(4)
        if k == 0:
            return good[: rng.randrange(len(good))]  # truncated
        if k == 1:
            return good + pack(rng.randint(0, 100))  # a second object after the map
        if k == 2:
            return b"\xc1" + good[1:]  # the never-used type byte
        d["channel"] = "x"
        return pack(d).replace(b"\xa1x", b"\xa1\xff")  # invalid UTF-8 in a str
    if reason == "not_a_map":
        return pack(
            rng.choice(
                [
                    rng.randint(-(2**31), 2**31),
                    rng.random(),
                    "arbitration_id",
                    [rng.randint(0, 255) for _ in range(rng.randint(0, 12))],
                    rng.randbytes(rng.randint(0, 16)),
                    None,
                    True,
                ]
            )
        )
    if reason == "bad_key":
        if rng.random() < 0.5:
            d[rng.choice(["sender", "Timestamp", "arbitration", "id", "x" * 40])] = 1
            return pack(d)
        body = pack(d)  # an int key in place of the map's last entry
        return bytes([body[0]]) + body[1:].rsplit(b"\xb5error_state_indicator", 1)[0] + b"\x05\xc2"
    if reason == "missing_key":
        del d[rng.choice(list(d))]
        return pack(d)
    if reason == "bad_type":
        field = rng.choice(["timestamp", "arbitration_id", "dlc", "data", "channel", *BOOLS])
        d[field] = {
            "timestamp": None,
            "arbitration_id": 1.5,
            "dlc": "8",
            "data": "text",
            "channel": [1],
        }.get(field, 1 if rng.random() < 0.5 else "true")
        return pack(d)
    if reason == "bad_value":
        k = rng.randrange(7)
        if k == 0:
            d["arbitration_id"] = rng.randint(0x800, 0xFFFF)
        elif k == 1:
            d["arbitration_id"] = -rng.randint(1, 100)
        elif k == 2:
            d["dlc"] = (d["dlc"] + rng.randint(1, 7)) % 9 if d["dlc"] < 8 else 3
            if d["dlc"] == len(d["data"]):
                d["dlc"] = 9
        elif k == 3:
            d["timestamp"] = rng.choice([-1.0, math.nan, math.inf])
        elif k == 4:
            d["is_remote_frame"] = True
            d["data"] = b"\x01"
            d["dlc"] = 1
        elif k == 5:
            d["bitrate_switch"] = True
        else:
            d["dlc"] = 9
            d["data"] = bytes(9)
        return pack(d)
    if reason == "unsupported":
        if rng.random() < 0.5:
            d["is_fd"] = True
        else:
            d["is_error_frame"] = True
        return pack(d)
    raise ValueError(reason)


def main(argv):
    ap = argparse.ArgumentParser(prog="python -m asvctl.can_tools.fuzz", description=__doc__.split("\n\n")[0])
    ap.add_argument("--bus", required=True, help="udp:GROUP:PORT")
    ap.add_argument("--count", type=int, default=100000)
    ap.add_argument("--rate", type=float, default=12000.0, help="datagrams per second (at most 100000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sentinels", type=int, default=5)
    args = ap.parse_args(argv)
    spec = specs.parse(args.bus)
    if spec.kind != "udp":
        ap.error("--bus must be a udp bus")
    if not (0 < args.rate <= 100000) or args.count < 0 or not 1 <= args.sentinels <= 1000:
        ap.error("--rate in (0, 100000], --count >= 0, --sentinels 1 .. 1000")
    problem = specs.private_network_problem(spec)
    if problem:
        print(f"error: {problem}", file=sys.stderr)
        return 1
    rng = random.Random(args.seed)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, struct.pack("b", spec.ttl))
    s.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4 * 1024 * 1024)
    to = (spec.group, spec.port)
    sent = dict.fromkeys(REASONS, 0)
    t0 = time.monotonic()
    for i in range(args.count):
        reason = REASONS[i % len(REASONS)]
        data = make(reason, rng)
        while True:
            try:
                s.sendto(data, to)
                break
            except BlockingIOError:
                time.sleep(0.001)
        sent[reason] += 1
        due = t0 + (i + 1) / args.rate
        if i % 32 == 31:
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    junk_seconds = time.monotonic() - t0
    for _ in range(args.sentinels):
        time.sleep(0.05)
        s.sendto(pack({**frame_dict(rng), "arbitration_id": 0x701, "dlc": 1, "data": b"\x05"}), to)
    s.close()
    print(
        json.dumps({"sent": sent, "total": args.count, "sentinels": args.sentinels, "seconds": round(junk_seconds, 3)})
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
