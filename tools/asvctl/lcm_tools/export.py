"""Export an LCM event log: one CHANNEL.csv or CHANNEL.jsonl per channel, decoded with the generated
types (build/lcmgen). Run with the venv's python (./asv log export does that).

Every logged message gets exactly one row/line, in log order, with
  _log_utime (the log's timestamp [us]), _channel, _size (payload bytes), _type (generated type name),
  the message's fields, and _error (empty unless it could not be decoded: unknown fingerprint,
  truncated or garbled payload; then the fields are empty).
Text arrays (int8 fields named source, node, name, process, text) become strings; other arrays are
flattened in CSV as field_0, field_0_1, ... and kept as lists in JSON Lines. Non-finite numbers:
CSV nan/inf/-inf, JSON null/"inf"/"-inf".

  export.py LOG [LOG ...] --csv DIR | --jsonl DIR [--quiet]
  export.py LOG [LOG ...] --count   per-channel message counts as JSON (no decoding)

Several logs are read as one, in the order given: the parts a restarted recorder wrote (F, F.part002,
F.part003, ...; --join adds them to F). A log that ends in the middle of an event (its recorder was
killed, or its disk filled) is read up to its last complete event, and the export says where it ends.
"""

import argparse
import csv
import json
import os
import re
import sys
import time

import lcm

from asvctl.lcm_tools import asvtypes

META = ["_log_utime", "_channel", "_size", "_type"]


def safe_name(channel, used):
    base = re.sub(r"[^A-Za-z0-9_.-]", "_", channel) or "_"
    if base.startswith("."):
        base = "_" + base
    name, n = base, 1
    while name.lower() in used:
        n += 1
        name = f"{base}~{n}"
    used.add(name.lower())
    return name


HEADER = 28  # an event's header in the file: magic, event number, timestamp, channel and data lengths


class Logs:
    """The events of one or more logs in order, and where each ends: LCM's reader stops silently at an
    event cut short; the bytes it read are counted here, so a cut is found and told (cuts())."""

    def __init__(self, paths):
        self.paths = list(paths)
        self.sizes = [os.path.getsize(p) for p in self.paths]
        self.ends = [0] * len(self.paths)  # bytes of complete events read, per log
        self.counts = [0] * len(self.paths)
        self.done = 0  # bytes of the logs before the current one

    def size(self):
        return sum(self.sizes)

    def tell(self):
        return self.done + (self._log.tell() if getattr(self, "_log", None) else 0)

    def __iter__(self):
        self.ends = [0] * len(self.paths)
        self.counts = [0] * len(self.paths)
        self.done = 0
        for i, p in enumerate(self.paths):
            self._log = lcm.EventLog(p, "r")
            try:
                for ev in self._log:
                    self.ends[i] += HEADER + len(ev.channel.encode()) + len(ev.data)
                    self.counts[i] += 1
                    yield ev
            finally:
                self._log.close()
                self._log = None
                self.done += self.sizes[i]

    def close(self):
        pass

    def cuts(self):
        """One sentence per log that does not end at a complete event."""
        out = []
        for p, size, end, n in zip(self.paths, self.sizes, self.ends, self.counts):
            if end < size:
                out.append(
                    f"{p}: ends in the middle of an event: read up to its last complete event (event {n}, "
                    f"byte {end} of {size}); the last {size - end} bytes are ignored"
                )
        return out


class Progress:
    def __init__(self, log, quiet, what):
        self.log, self.what = log, what
        self.size = max(log.size(), 1)
        self.on = not quiet and self.size > 4 * 1024 * 1024
        self.last = time.monotonic()
        self.tty = sys.stderr.isatty()

    def tick(self, n):
        if not self.on or n % 2000:
            return
        now = time.monotonic()
        if now - self.last < 1.0:
            return
        self.last = now
        pct = 100.0 * self.log.tell() / self.size
        msg = f"export: {self.what} {pct:5.1f} % ({n} messages)"
        sys.stderr.write(("\r\033[K" + msg) if self.tty else (msg + "\n"))
        sys.stderr.flush()

    def done(self):
        if self.on and self.tty:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()


def events(path):
    """The events of a log path, or of a list of paths read as one (Logs)."""
    return Logs(path if isinstance(path, (list, tuple)) else [path])


def scan(path, quiet):
    """First pass: per channel, the count and the types seen (in order of appearance); the number of
    messages; and where a log ends inside an event (Logs.cuts)."""
    log = events(path)
    prog = Progress(log, quiet, "scanning")
    chans = {}
    n = 0
    for ev in log:
        n += 1
        c = chans.setdefault(ev.channel, {"count": 0, "types": []})
        c["count"] += 1
        t = asvtypes.type_of(ev.data)
        if t is not None and t not in c["types"]:
            c["types"].append(t)
        prog.tick(n)
    prog.done()
    log.close()
    return chans, n, log.cuts()


def with_parts(path):
    """A log and the parts a restarted recorder wrote after it (path.part002, path.part003, ...)."""
    d = os.path.dirname(path) or "."
    base = os.path.basename(path)
    parts = sorted(f for f in os.listdir(d) if re.fullmatch(re.escape(base) + r"\.part\d{3}", f))
    return [path] + [os.path.join(os.path.dirname(path), f) for f in parts]


def csv_value(v):
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return asvtypes.number_text(v)
    return v


def decode_row(ev):
    """(type_name, dict of fields or None, error text)."""
    data = ev.data
    if ev.channel == "LCM_SELF_TEST" and bytes(data) == b"lcm self test":
        return "lcm_self_test", {}, ""  # LCM's own start-up message (not one of our types)
    t = asvtypes.type_of(data)
    if t is None:
        fp = bytes(data[:8]).hex() if len(data) >= 8 else "(shorter than a fingerprint)"
        return "", None, f"unknown fingerprint {fp}"
    try:
        msg = t.decode(bytes(data))
    except Exception as e:  # struct.error, ValueError
        return t.__name__, None, f"cannot decode as {t.__name__}: {e}"
    # the generated decoder ignores trailing bytes; a payload longer than the type is not a clean message
    try:
        if len(msg.encode()) != len(data):
            return t.__name__, None, f"payload of {len(data)} bytes is not a {t.__name__} ({len(msg.encode())} bytes)"
    except Exception:
        pass
    return t.__name__, asvtypes.to_dict(t, msg), ""


def export(path, out_dir, fmt, quiet):
    chans, total, cuts = scan(path, quiet)
    os.makedirs(out_dir, exist_ok=True)
    used = set()
    files = {}
    for ch in sorted(chans):
        info = chans[ch]
        fn = os.path.join(out_dir, safe_name(ch, used) + "." + fmt)
        f = open(fn, "w", newline="")
        entry = {"file": fn, "f": f, "count": 0, "errors": 0}
        if fmt == "csv":
            cols = []
            for t in info["types"]:
                for c in asvtypes.columns(t):
                    if c not in cols:
                        cols.append(c)
            header = META + cols + ["_error"]
            w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore", lineterminator="\n")
            w.writeheader()
            entry["w"] = w
        files[ch] = entry
    log = events(path)
    prog = Progress(log, quiet, "exporting")
    n = 0
    try:
        for ev in log:
            n += 1
            e = files[ev.channel]
            tname, fields, err = decode_row(ev)
            e["count"] += 1
            if err:
                e["errors"] += 1
            if fmt == "csv":
                row = {
                    "_log_utime": ev.timestamp,
                    "_channel": ev.channel,
                    "_size": len(ev.data),
                    "_type": tname,
                    "_error": err,
                }
                if fields:
                    flat = {}
                    for k, v in fields.items():
                        asvtypes.flatten(k, v, flat)
                    row.update({k: csv_value(v) for k, v in flat.items()})
                e["w"].writerow(row)
            else:
                obj = {"_log_utime": ev.timestamp, "_channel": ev.channel, "_size": len(ev.data), "_type": tname}
                if fields:
                    obj.update({k: asvtypes.json_safe(v) for k, v in fields.items()})
                obj["_error"] = err
                e["f"].write(json.dumps(obj, allow_nan=False) + "\n")
            prog.tick(n)
    finally:
        prog.done()
        log.close()
        for e in files.values():
            e["f"].close()
    return chans, files, n, cuts


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("log", nargs="+")
    ap.add_argument(
        "--join", action="store_true", help="each LOG with its parts LOG.part002, LOG.part003, ... (in order)"
    )
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--csv", metavar="DIR")
    g.add_argument("--jsonl", metavar="DIR")
    g.add_argument("--count", action="store_true")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    for p in a.log:
        if not os.path.isfile(p):
            print(f"export: log not found: {p}", file=sys.stderr)
            return 2
    logs = [q for p in a.log for q in (with_parts(p) if a.join else [p])]
    try:
        if a.count:
            chans, total, cuts = scan(logs, True)
            out = {"total": total, "channels": {c: v["count"] for c, v in sorted(chans.items())}}
            if len(logs) > 1:
                out["logs"] = logs
            if cuts:
                out["cut"] = cuts
            print(json.dumps(out))
            return 0
        fmt, out = ("csv", a.csv) if a.csv else ("jsonl", a.jsonl)
        t0 = time.monotonic()
        chans, files, n, cuts = export(logs, out, fmt, a.quiet)
    except (OSError, ValueError) as e:
        print(f"export: {' + '.join(logs)}: {e}", file=sys.stderr)
        return 1
    w = max([7] + [len(c) for c in files])
    print(f"{'channel':<{w}}  {'messages':>8}  {'undecoded':>9}  file")
    for ch in sorted(files):
        e = files[ch]
        print(f"{ch:<{w}}  {e['count']:>8}  {e['errors']:>9}  {e['file']}")
    if len(logs) > 1:
        print(f"read as one log: {', '.join(logs)}")
    for c in cuts:
        print(c)
    errs = sum(e["errors"] for e in files.values())
    print(
        f"{n} messages on {len(files)} channels exported to {out} as {fmt.upper()} "
        f"({errs} not decoded) in {time.monotonic() - t0:.1f} s"
    )
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
