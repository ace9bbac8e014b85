"""./asv fault [--run ID] ACTION ...: inject a fault into a running set (docs/fault_tolerance.md)."""

import json
import os
import signal
import subprocess

from .. import paths
from ..errors import Failure, UsageError

NAME = "fault"
ORDER = 57
HELP = "inject a fault into a running set: kill/freeze/thaw/delay/drop/garble/clear/restart LEG, kill supervisor"
DESCRIPTION = """\
Join a running set (the one `./asv up` started; --run ID when there are several) and inject one fault
(docs/fault_tolerance.md). Every action is first announced by an EVENT KIND_FAULT_INJECTED (severity
WARNING, process "asv fault"), then carried out:

  kill LEG                  SIGKILL to the leg controller (./asv up restarts it unless --no-restart)
  freeze LEG / thaw LEG     SIGSTOP / SIGCONT to the leg controller
  delay LEG MS              FAULT_INJECT KIND_DELAY: the leg holds each state MS ms before sending it
  drop LEG FRACTION         FAULT_INJECT KIND_DROP: states are not sent with that probability (0..1),
      [--seed S]            random generator seeded S (default 1)
  garble LEG                FAULT_INJECT KIND_GARBLE: states are sent with NaN foot positions
  clear LEG                 FAULT_INJECT KIND_CLEAR: delay/drop/garble end
  restart LEG               the launcher starts the leg again (a live process is killed first); for
                            sets run with ./asv up --no-restart
  kill supervisor           SIGKILL to the supervisor: every leg holds, ./asv up stops the set (exit 1)

LEG is 1..6. delay/drop/garble/clear need a set started with ./asv up --allow-fault-injection (the
legs ignore FAULT_INJECT otherwise). Signals go to the pids of the run file, checked to be still the
processes ./asv up started.

exit status: 0 done, 1 the process is not running or the launcher did not answer, 2 bad usage (also
delay/drop/garble/clear on a set without --allow-fault-injection)."""

INJECT = "lcm_tools.inject"  # python -m asvctl.lcm_tools.inject
ACTIONS = ("kill", "freeze", "thaw", "delay", "drop", "garble", "clear", "restart")
INJECT_KINDS = {"clear": 0, "delay": 1, "drop": 2, "garble": 3}  # fault_inject_t.KIND_*
SIGNALS = {"kill": signal.SIGKILL, "freeze": signal.SIGSTOP, "thaw": signal.SIGCONT}
KIND_FAULT_INJECTED = 12
SEV_WARNING = 1
MAX_DELAY_MS = 60000.0


def add_arguments(p):
    from .. import runs  # imported here: ./asv works for every other command even without it

    runs.add_run_arguments(p)
    p.add_argument("action", metavar="ACTION", help="kill, freeze, thaw, delay, drop, garble, clear, restart")
    p.add_argument("target", metavar="LEG", help="1..6 (kill also: supervisor)")
    p.add_argument("value", metavar="MS|FRACTION", nargs="?", help="delay: milliseconds; drop: fraction 0..1")
    p.add_argument("--seed", metavar="S", help="drop: seed of the random generator (default 1)")


def parse(args):
    """The fault as a dict (fault, leg, supervisor, ms, fraction, seed); UsageError naming the value."""
    a = args.action
    if a not in ACTIONS:
        raise UsageError(f"ACTION {a!r}: accepted are {', '.join(ACTIONS)} (and `kill supervisor`)")
    f = {"fault": a, "leg": 0, "supervisor": False, "ms": None, "fraction": None, "seed": None}
    if args.target == "supervisor":
        if a != "kill":
            raise UsageError(f"`{a} supervisor`: only `kill supervisor` acts on the supervisor; {a} takes a LEG 1..6")
        f["supervisor"] = True
    else:
        try:
            leg = int(args.target)
        except ValueError:
            leg = None
        if leg is None or not 1 <= leg <= 6:
            raise UsageError(f"LEG {args.target!r}: accepted are 1..6" + (" or supervisor" if a == "kill" else ""))
        f["leg"] = leg
    if a == "delay":
        if args.value is None:
            raise UsageError("delay LEG MS: MS (milliseconds, > 0) is missing")
        try:
            ms = float(args.value)
        except ValueError:
            ms = float("nan")
        if not 0 < ms <= MAX_DELAY_MS:
            raise UsageError(f"delay MS {args.value!r}: accepted are milliseconds in (0, {MAX_DELAY_MS:g}]")
        f["ms"] = ms
    elif a == "drop":
        if args.value is None:
            raise UsageError("drop LEG FRACTION: FRACTION (0..1) is missing")
        try:
            fr = float(args.value)
        except ValueError:
            fr = float("nan")
        if not 0 <= fr <= 1:
            raise UsageError(f"drop FRACTION {args.value!r}: accepted is a number in 0..1")
        f["fraction"] = fr
        seed = 1
        if args.seed is not None:
            try:
                seed = int(args.seed)
            except ValueError:
                seed = None
            if seed is None or not -(2**63) <= seed < 2**63:
                raise UsageError(f"--seed {args.seed!r}: accepted is an integer (64 bit)")
        f["seed"] = seed
    elif args.value is not None:
        raise UsageError(f"{a} takes no value after LEG (got {args.value!r})")
    if args.seed is not None and a != "drop":
        raise UsageError("--seed goes with drop only")
    return f


def describe(f):
    if f["supervisor"]:
        return "kill supervisor (SIGKILL)"
    a, what = f["fault"], f"{f['fault']} leg {f['leg']}"
    if a in SIGNALS:
        return f"{what} ({SIGNALS[a].name})"
    if a == "delay":
        return f"{what} {f['ms']:g} ms"
    if a == "drop":
        return f"{what} fraction {f['fraction']:g} seed {f['seed']}"
    return what


def _publish(env, run_, event, fault=None):
    cmd = paths.module_cmd(INJECT, "--lcm-url", run_.lcm_url, "--event", json.dumps(event))
    if fault is not None:
        cmd += ["--fault", json.dumps(fault)]
    try:
        r = subprocess.run(
            cmd,
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            env=env,
            timeout=30,
            start_new_session=True,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        raise Failure(f"cannot publish on run {run_.id} (asvctl.{INJECT}): {e}") from None
    if r.returncode != 0:
        raise Failure(f"asvctl.{INJECT} failed ({r.returncode}): {r.stderr.strip()}")


def _signal(pid, sig):
    """To the process group ./asv up gave the process (its pgid is its pid), else to the pid."""
    try:
        if os.getpgid(pid) == pid:
            os.killpg(pid, sig)
        else:
            os.kill(pid, sig)
    except ProcessLookupError:
        raise Failure(f"pid {pid} ended before {sig.name} could be sent") from None


def run(args):
    from .. import runs

    f = parse(args)
    a = f["fault"]
    env = runs.quick_env()  # before joining the namespace
    if not os.path.isdir(os.path.join(paths.BUILD, "lcmgen", "asv")):
        raise Failure(f"{paths.rel(paths.BUILD)}/lcmgen/asv is missing: run ./asv build")
    run_ = runs.select(getattr(args, "run", None))
    if a in INJECT_KINDS and not run_.allow_fault_injection:
        raise UsageError(
            f"set {run_.id} was started without --allow-fault-injection: its legs ignore "
            f"FAULT_INJECT, so `{a}` cannot act (start it with ./asv up --allow-fault-injection)"
        )
    name = "supervisor" if f["supervisor"] else f"leg{f['leg']}"
    pid = None
    if a in SIGNALS:
        pid = run_.pid_is(name)
        if pid is None:
            raise Failure(
                f"{name} of set {run_.id} is not running (pid {run_.pids.get(name)} of the run file "
                "is gone" + ("; the launcher may be restarting it)" if name != "supervisor" else ")")
            )
    text = describe(f)
    event = {
        "severity": SEV_WARNING,
        "kind": KIND_FAULT_INJECTED,
        "leg": f["leg"],
        "process": "asv fault",
        "text": f"{text} (./asv fault)",
    }
    fault = None
    if a in INJECT_KINDS:
        fault = {
            "leg": f["leg"],
            "kind": INJECT_KINDS[a],
            "delay_s": (f["ms"] or 0) / 1000.0,
            "fraction": f["fraction"] or 0.0,
            "seed": f["seed"] or 0,
            "source": "asv fault",
        }
    runs.enter(run_)
    _publish(env.child_env(), run_, event, fault)
    if a in SIGNALS:
        _signal(pid, SIGNALS[a])
        msg = f"set {run_.id}: {text}: {SIGNALS[a].name} sent to {name} (pid {pid})"
        if a == "freeze":
            msg += f"; thaw it with ./asv fault --run {run_.id} thaw {f['leg']}"
        elif a == "kill" and f["supervisor"]:
            msg += "; the launcher waits for every leg to hold, then stops the set"
        elif a == "kill":
            msg += (
                "; the launcher restarts it"
                if run_.auto_restart
                else f"; restart it with ./asv fault --run {run_.id} restart {f['leg']}"
            )
    elif a == "restart":
        reply = runs.submit_request(run_, {"action": "restart", "leg": f["leg"], "who": "asv fault"})
        if not reply.get("ok"):
            raise Failure(f"set {run_.id}: restart leg {f['leg']} refused by the launcher: {reply.get('text')}")
        msg = f"set {run_.id}: {reply.get('text')}"
    else:
        msg = f"set {run_.id}: {text}: FAULT_INJECT published"
    print(msg, flush=True)
    return 0
