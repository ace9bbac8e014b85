"""./asv fault [--run ID] ACTION ...: inject a fault into a running set (docs/fault_tolerance.md)."""

import json
import os
import signal

from .. import faults as faultlib
from .. import paths, proc
from ..errors import Failure, UsageError

NAME = "fault"
ORDER = 57
HELP = (
    "inject a fault into a running set: kill/freeze/thaw/delay/drop/garble/clear/restart LEG, kill supervisor, "
    "can-silence/can-stuck/can-corrupt/can-stale/can-babble/can-busoff/can-clear LEG"
)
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

The leg bus's faults (a set started with --leg-bus; docs/legbus.md "Faults"), each a CAN_FAULT_INJECT that
asv_vehicle, which runs the actuator boards, carries out on leg LEG's board:
  can-silence LEG [S]       the node sends nothing, for S seconds (absent or 0: until can-clear)
  can-stuck LEG JOINT       one actuator (d1, d2 or theta) freezes where it stands [--duration S]
  can-corrupt LEG FRACTION  that share of the node's feedback frames with a bad CRC [--seed N] [--duration S]
  can-stale LEG [S]         the node's E2E counter stops
  can-babble LEG S [--id ID]  the node floods its bus with identifier ID (default 0x001) for S seconds
  can-busoff LEG [S]        the node leaves the bus and rejoins after S seconds (default 0.5)
  can-clear LEG             every CAN fault of that node ends

The kinds, their targets and parameters are the fault vocabulary of `asv_supervisor --fault-kinds`
(common/include/asv/fault_kinds.hpp); ACTION is checked against it. LEG is 1..6. delay/drop/garble/clear and
the can-* kinds need a set started with ./asv up --allow-fault-injection (the legs ignore FAULT_INJECT and
asv_vehicle CAN_FAULT_INJECT otherwise). Signals go to the pids of the run file, checked to be still the
processes ./asv up started. A set started with ./asv up --command-key takes FAULT_INJECT and CAN_FAULT_INJECT only
signed: give the same key with --command-key FILE (docs/security.md "Authenticated commands").

exit status: 0 done, 1 the process is not running or the launcher did not answer, 2 bad usage (also
delay/drop/garble/clear and can-* on a set without --allow-fault-injection, and can-* on a set without a leg bus:
its run file records no "leg_buses")."""

INJECT = "lcm_tools.inject"  # python -m asvctl.lcm_tools.inject


def add_arguments(p):
    from .. import runs  # imported here: ./asv works for every other command even without it

    runs.add_run_arguments(p)
    p.add_argument("action", metavar="ACTION", help="a kind of `asv_supervisor --fault-kinds`: kill, freeze, ...")
    p.add_argument("target", metavar="LEG", help="1..6 (kill also: supervisor)")
    p.add_argument(
        "value",
        metavar="MS|FRACTION|JOINT|S",
        nargs="?",
        help="delay: milliseconds; drop, can-corrupt: fraction 0..1; can-stuck: d1|d2|theta; can-silence, "
        "can-stale, can-babble, can-busoff: seconds",
    )
    p.add_argument("--seed", metavar="S", help="drop, can-corrupt: seed of the random generator (default 1)")
    p.add_argument("--duration", metavar="S", help="can-stuck, can-corrupt: how long the fault lasts [s]")
    p.add_argument("--id", dest="can_id", metavar="ID", help="can-babble: the identifier it floods (default 0x001)")
    p.add_argument(
        "--command-key",
        metavar="FILE",
        help="sign the FAULT_INJECT / CAN_FAULT_INJECT with the key in FILE (a set started with ./asv up "
        "--command-key takes them only signed; docs/security.md)",
    )


def parse(args, vocab):
    """The fault (faults.fault()) of ACTION LEG [VALUE] [--seed S]; UsageError naming the value."""
    return faultlib.parse_command(
        vocab,
        args.action,
        args.target,
        args.value,
        args.seed,
        duration=getattr(args, "duration", None),
        id=getattr(args, "can_id", None),
    )


def _publish(env, run_, event, fault=None, can_fault=None, command_key=None):
    cmd = paths.module_cmd(INJECT, "--lcm-url", run_.lcm_url, "--event", json.dumps(event))
    if command_key:
        cmd += ["--command-key", command_key]
    if fault is not None:
        cmd += ["--fault", json.dumps(fault)]
    if can_fault is not None:
        cmd += ["--can-fault", json.dumps(can_fault)]
    r = proc.capture(cmd, env=env, what=f"cannot publish on run {run_.id} (asvctl.{INJECT})")
    if r.returncode != 0:
        raise Failure(f"asvctl.{INJECT} failed ({r.returncode}): {r.stderr.strip()}")


def _command_key(args, run_, kind):
    """The key file to sign with (absolute), checked; None without --command-key. UsageError when the set takes
    injections only signed and there is none, or the file is no key."""
    from ..lcm_tools import command_auth

    path = getattr(args, "command_key", None)
    carried = kind.inject_kind is not None or kind.can_inject_kind is not None
    if not path:
        if carried and getattr(run_, "command_auth", False):
            raise UsageError(
                f"set {run_.id} was started with --command-key: it takes "
                f"{'CAN_FAULT_INJECT' if kind.leg_bus else 'FAULT_INJECT'} only signed; give the key with "
                "./asv fault --command-key FILE"
            )
        return None
    if carried and not getattr(run_, "command_auth", False):
        raise UsageError(
            f"set {run_.id} was started without --command-key: it takes plain "
            f"{'CAN_FAULT_INJECT' if kind.leg_bus else 'FAULT_INJECT'} and nobody hears a signed one (drop "
            "--command-key)"
        )
    try:
        command_auth.load_key(path)
    except command_auth.CommandKeyError as e:
        raise UsageError(str(e)) from None
    return os.path.abspath(path)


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

    env = runs.quick_env()  # before joining the namespace; builds when the generated types are missing
    from asv import event_t

    vocab = faultlib.vocabulary(env=env.child_env())
    f = parse(args, vocab)
    kind = vocab.kinds[f["fault"]]
    run_ = runs.select(getattr(args, "run", None))
    if kind.needs_fault_injection and not run_.allow_fault_injection:
        raise UsageError(
            f"set {run_.id} was started without --allow-fault-injection: its legs ignore "
            f"{'CAN_FAULT_INJECT' if kind.leg_bus else 'FAULT_INJECT'}, so `{kind.name}` cannot act (start it with "
            "./asv up --allow-fault-injection)"
        )
    if kind.leg_bus and not run_.leg_buses:  # the run file's "leg_buses" (docs/legbus.md "In the process set")
        raise UsageError(
            f"set {run_.id} has no leg bus (its run file records no \"leg_buses\"): `{kind.name}` acts on an "
            "actuator board of the leg bus (start the set with ./asv up --leg-bus)"
        )
    key = _command_key(args, run_, kind)
    name = "supervisor" if f["supervisor"] else f"leg{f['leg']}"
    pid = None
    if kind.signal:
        pid = run_.pid_is(name)
        if pid is None:
            raise Failure(
                f"{name} of set {run_.id} is not running (pid {run_.pids.get(name)} of the run file "
                "is gone" + ("; the launcher may be restarting it)" if name != "supervisor" else ")")
            )
    text = faultlib.describe(f, vocab)
    event = {
        "severity": event_t.SEV_WARNING,
        "kind": event_t.KIND_FAULT_INJECTED,
        "leg": f["leg"],
        "process": "asv fault",
        "text": f"{text} (./asv fault)",
    }
    fault = faultlib.inject_request(f, vocab, "asv fault") if kind.inject_kind is not None else None
    can_fault = faultlib.can_inject_request(f, vocab, "asv fault") if kind.can_inject_kind is not None else None
    runs.enter(run_)
    _publish(env.child_env(), run_, event, fault, can_fault, command_key=key)
    if kind.signal:
        sig = getattr(signal, kind.signal)
        _signal(pid, sig)
        msg = f"set {run_.id}: {text}: {sig.name} sent to {name} (pid {pid})"
        if sig == signal.SIGSTOP:
            thaw = next((k.name for k in vocab.kinds.values() if k.signal == "SIGCONT"), None)
            if thaw:
                msg += f"; thaw it with ./asv fault --run {run_.id} {thaw} {f['leg']}"
        elif sig == signal.SIGKILL and f["supervisor"]:
            msg += (
                "; the launcher waits for every leg to hold, then restarts it (--rebuild)"
                if run_.auto_restart
                else "; the launcher waits for every leg to hold, then stops the set (--no-restart)"
            )
        elif sig == signal.SIGKILL:
            msg += (
                "; the launcher restarts it"
                if run_.auto_restart
                else f"; restart it with ./asv fault --run {run_.id} restart {f['leg']}"
            )
    elif kind.name == "restart":
        reply = runs.submit_request(run_, {"action": "restart", "leg": f["leg"], "who": "asv fault"})
        if not reply.get("ok"):
            raise Failure(f"set {run_.id}: restart leg {f['leg']} refused by the launcher: {reply.get('text')}")
        msg = f"set {run_.id}: {reply.get('text')}"
    elif can_fault is not None:
        msg = f"set {run_.id}: {text}: CAN_FAULT_INJECT published (asv_vehicle carries it out)"
    else:
        msg = f"set {run_.id}: {text}: FAULT_INJECT published"
    print(msg, flush=True)
    return 0
