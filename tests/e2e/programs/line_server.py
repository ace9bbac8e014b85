"""The loop of the test programs that join a running set and answer commands on stdin
(hostile_monitor.py, auth_probe.py; their client is tests/e2e/line_client.py).

    serve(lc, do, seconds)

Pumps the LCM instance `lc` while waiting for lines on stdin; each non-empty line, split into words,
goes to do(words), whose dict is written back as one JSON line. `quit`, the end of stdin or
`seconds` of wall clock end the program.

    DriverCommands(source).next(vx, vy, wz)

The DRIVER_COMMANDs both programs send: wave gait, rising seq, unclamped values (NaN and inf pass).
"""

import json
import os
import selectors
import sys
import time


class DriverCommands:
    def __init__(self, source):
        self.source = source.encode()
        self.seq = 0

    def next(self, vx, vy=0.0, wz=0.0):
        from asv import driver_command_t

        self.seq += 1
        c = driver_command_t()
        c.utime = int(time.time() * 1e6)
        c.seq = self.seq
        c.source = list(self.source) + [0] * (24 - len(self.source))
        c.gait = driver_command_t.GAIT_WAVE
        c.vx, c.vy, c.wz = vx, vy, wz
        return c


def reply(d):
    sys.stdout.write(json.dumps(d) + "\n")
    sys.stdout.flush()


def serve(lc, do, seconds):
    sel = selectors.DefaultSelector()
    sel.register(lc.fileno(), selectors.EVENT_READ, "lcm")
    sel.register(sys.stdin.fileno(), selectors.EVENT_READ, "stdin")
    buf = b""
    t_end = time.monotonic() + float(seconds)
    while time.monotonic() < t_end:
        for key, _ in sel.select(0.1):
            if key.data == "lcm":
                lc.handle_timeout(0)
                continue
            chunk = os.read(sys.stdin.fileno(), 4096)
            if not chunk:
                sys.exit(0)
            buf += chunk
            while b"\n" in buf:
                line, buf = buf.split(b"\n", 1)
                w = line.decode().split()
                if not w:
                    continue
                if w[0] == "quit":
                    sys.exit(0)
                reply(do(w))
