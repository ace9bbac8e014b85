"""./asv log record|play|export: LCM event logs of a running set."""

import os
import signal
import subprocess
import sys
import time

from .. import paths, proc, runs, ui
from ..errors import Failure, Interrupted, UsageError

NAME = "log"
ORDER = 28
HELP = "record / play back / export LCM event logs of a running set"
DESCRIPTION = """\
  ./asv log record F [--run ID] [--duration S]   lcm-logger inside the set's namespace, until Ctrl-C
                                                 or --duration; prints the message count per channel
  ./asv log play F [--run ID] [--speed X]        lcm-logplayer into the set
  ./asv log export F --csv DIR | --jsonl DIR     one DIR/CHANNEL.csv or .jsonl per channel, decoded with
     [--join]                                    the generated types (no running set needed); --join: F and
                                                 the parts a restarted recorder wrote (F.part002, ...) as
                                                 one log; a log cut inside an event (a killed recorder, a
                                                 full disk) is read to its last complete event, and the
                                                 export says where it ends
  ./asv log export F FILE.{blf,asc,log,csv}      the leg bus's frames (channel CAN_FRAME) as a python-can log
                                                 (docs/legbus.md "The frame log"): the log's timestamps,
                                                 channel = the bus's name

record and play run LCM's real binaries from the venv's site-packages/bin (the .venv/bin wrappers
leave their child running on SIGTERM) in their own process group, and stop them by signalling that
group. Export columns: _log_utime, _channel, _size, _type, the fields (arrays flattened as
field_0, field_0_1, ...; text arrays as strings), _error (set when a message could not be decoded:
it still has its row, so the count per channel is the log's)."""

_NEW_GROUP = {"process_group": 0} if sys.version_info >= (3, 11) else {"preexec_fn": os.setpgrp}


def add_arguments(p):
    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    r = sub.add_parser("record", help="record the set's messages to F")
    r.add_argument("file", metavar="F")
    runs.add_run_arguments(r)
    r.add_argument("--duration", type=float, metavar="S", help="stop after S seconds (default: Ctrl-C)")
    r.add_argument("--force", action="store_true", help="overwrite F if it exists")
    pl = sub.add_parser("play", help="play F into the set")
    pl.add_argument("file", metavar="F")
    runs.add_run_arguments(pl)
    pl.add_argument("--speed", type=float, default=1.0, metavar="X", help="playback speed (default 1)")
    e = sub.add_parser(
        "export", help="decode F to CSV or JSON Lines, one file per channel; or its CAN frames to FILE.blf/asc/log/csv"
    )
    e.add_argument("file", metavar="F")
    e.add_argument("out", metavar="FILE", nargs="?", help="the leg bus's frames to FILE (.blf, .asc, .log, .csv)")
    g = e.add_mutually_exclusive_group()
    g.add_argument("--csv", metavar="DIR")
    g.add_argument("--jsonl", metavar="DIR")
    e.add_argument("--quiet", action="store_true", help="no progress")
    e.add_argument(
        "--join",
        action="store_true",
        help="read F and the parts a restarted recorder wrote after it (F.part002, F.part003, ...) as one log",
    )


def _lcm_bin(env, name):
    exe = os.path.join(env.lcm_prefix, "bin", name)
    if not os.access(exe, os.X_OK):
        raise Failure(f"{exe} not found (the lcm wheel in .venv has no {name})")
    return exe


class _Stopper:
    """SIGINT/SIGTERM -> flag (the child is in its own group and gets SIGTERM from us)."""

    def __init__(self):
        self.got = []

    def __enter__(self):
        self.old = {s: signal.signal(s, lambda n, f: self.got.append(n)) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def __exit__(self, *a):
        for s, h in self.old.items():
            signal.signal(s, h)


def _stop_group(p, what, timeout=5.0):
    if p.poll() is None:
        try:
            os.killpg(p.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
        try:
            p.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            ui.warn(f"{what} did not stop within {timeout:g} s of SIGTERM: killing it")
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
    try:
        os.killpg(p.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass


def _record(args, env):
    if args.duration is not None and not args.duration > 0:
        raise UsageError("--duration must be positive")
    if os.path.exists(args.file) and not args.force:
        raise UsageError(f"{args.file} exists (use --force to overwrite)")
    run = runs.select(args.run)
    os.makedirs(os.path.dirname(os.path.abspath(args.file)), exist_ok=True)
    runs.enter(run)
    cmd = [_lcm_bin(env, "lcm-logger"), "-f", "-q", f"--lcm-url={run.lcm_url}", args.file]
    ui.info(
        f"recording set {run.id} to {args.file}"
        + (f" for {args.duration:g} s" if args.duration else " (Ctrl-C to stop)")
    )
    with _Stopper() as st:
        p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env.child_env(), **_NEW_GROUP)
        t0 = time.monotonic()
        try:
            while p.poll() is None and not st.got:
                if args.duration is not None and time.monotonic() - t0 >= args.duration:
                    break
                if not runs.pid_alive(run.launcher_pid):
                    ui.info(f"set {run.id} ended")
                    break
                time.sleep(0.05)
        finally:
            died = p.poll()
            _stop_group(p, "lcm-logger")
    if died is not None and died != 0:
        raise Failure(f"lcm-logger ended with {proc.describe_status(died if died >= 0 else 128 - died)}")
    if os.path.exists(args.file):
        r = subprocess.run(
            paths.module_cmd("lcm_tools.export", args.file, "--count"),
            stdout=subprocess.PIPE,
            env=env.child_env(),
            text=True,
        )
        try:
            import json

            d = json.loads(r.stdout)
            ui.info(f"{args.file}: {d['total']} messages: " + ", ".join(f"{c} {n}" for c, n in d["channels"].items()))
        except (ValueError, KeyError):
            pass
    if st.got:
        raise Interrupted("recording stopped")
    return 0


def _play(args, env):
    if not os.path.isfile(args.file):
        raise UsageError(f"log not found: {args.file}")
    if not args.speed > 0:
        raise UsageError("--speed must be positive")
    run = runs.select(args.run)
    runs.enter(run)
    cmd = [_lcm_bin(env, "lcm-logplayer"), f"--lcm-url={run.lcm_url}", f"--speed={args.speed!r}", args.file]
    ui.info(f"playing {args.file} into set {run.id} ...")
    with _Stopper() as st:
        p = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env.child_env(), **_NEW_GROUP)
        try:
            while p.poll() is None and not st.got:
                time.sleep(0.05)
        finally:
            rc = p.poll()
            _stop_group(p, "lcm-logplayer")
    if st.got:
        raise Interrupted("playback stopped")
    if rc != 0:
        raise Failure(f"lcm-logplayer ended with {proc.describe_status(rc if rc >= 0 else 128 - rc)}")
    ui.info("playback finished")
    return 0


def _export(args, env):
    if not os.path.isfile(args.file):
        raise UsageError(f"log not found: {args.file}")
    if args.out is not None:
        if args.csv or args.jsonl:
            raise UsageError("give either FILE (the CAN frames) or --csv DIR / --jsonl DIR (every channel), not both")
        return _export_frames(args.file, args.out)
    if not (args.csv or args.jsonl):
        raise UsageError("export needs FILE.{blf,asc,log,csv} (the CAN frames) or --csv DIR / --jsonl DIR")
    cmd = paths.module_cmd("lcm_tools.export", args.file)
    cmd += ["--csv", args.csv] if args.csv else ["--jsonl", args.jsonl]
    if args.join:
        cmd.append("--join")
    if args.quiet:
        cmd.append("--quiet")
    return proc.run(cmd, env=env.child_env())


def _export_frames(log_path, out_path):
    from ..lcm_tools import can_export

    if os.path.splitext(out_path)[1].lower() not in can_export.SUFFIXES:
        raise UsageError(f"{out_path}: the frames go to a .blf, .asc, .log or .csv file (python-can's writers)")
    try:
        counts = can_export.export(log_path, out_path)
    except can_export.ExportError as e:  # the log is not what the export needs: bad input
        raise UsageError(str(e)) from None
    total = sum(counts.values())
    ui.info(f"{out_path}: {total} frames ({', '.join(f'{b} {n}' for b, n in sorted(counts.items()))})")
    return 0


def run(args):
    env = runs.quick_env()
    return {"record": _record, "play": _play, "export": _export}[args.action](args, env)
