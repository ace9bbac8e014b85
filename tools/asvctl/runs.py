"""Running process sets (`./asv up`): their run files .asv-state/runs/<id>.json, selection, joining.

Other commands (channels, log, drive, fault, ...) use:

    run = runs.select(args.run)   # the one running set, or --run ID; UsageError otherwise
    runs.enter(run)               # this process (and children started afterwards) is now inside
    ... lcm.LCM(run.lcm_url) ...

A run file is written by `./asv up` (launcher) and removed by it at the end. A run whose launcher
is gone is stale: list_runs() removes its file and its namespace(s) when they are ours and empty.
"""

import json
import os
import shutil
import time

from . import netns, paths, procstat
from .errors import Failure, UsageError

RUNS_DIR = os.path.join(paths.STATE, "runs")
MODES = ("netns", "userns", "host")


def proc_start(pid):
    """Start time of a pid (None when it is gone), recorded in the run file: procstat.start_time."""
    return procstat.start_time(pid)


def pid_alive(pid, start=None):
    """The one liveness check (procstat.alive): exists, not a zombie, still the same process."""
    return procstat.alive(pid, start)


class Run:
    """A running set, as recorded in its run file."""

    FIELDS = (
        "id",
        "mode",
        "namespace",
        "namespaces",
        "holder_pid",
        "lcm_url",
        "pids",
        "launcher_pid",
        "launcher_start",
        "started",
        "scenario",
        "clock",
        "boards",
        "out_dir",
        "pid_starts",
        "allow_fault_injection",
        "auto_restart",
        "leg_buses",
        "command_auth",
    )

    def __init__(
        self,
        id,
        mode="netns",
        namespace=None,
        holder_pid=None,
        lcm_url=None,
        pids=None,
        launcher_pid=None,
        started=None,
        scenario=None,
        clock="realtime",
        namespaces=None,
        launcher_start=None,
        boards=1,
        out_dir=None,
        pid_starts=None,
        allow_fault_injection=False,
        auto_restart=True,
        leg_buses=None,
        command_auth=False,
    ):
        self.id = id
        self.mode = mode
        self.namespace = namespace  # netns: the namespace to join (supervisor's board)
        self.namespaces = dict(namespaces or {})  # netns, --boards 2: board name -> namespace
        self.holder_pid = holder_pid  # userns: /proc/PID/ns/{user,net}
        self.lcm_url = lcm_url or netns.lcm_url(0)
        self.pids = dict(pids or {})  # process name -> pid
        self.launcher_pid = launcher_pid if launcher_pid is not None else os.getpid()
        self.launcher_start = launcher_start if launcher_start is not None else proc_start(self.launcher_pid)
        self.started = started if started is not None else time.time()
        self.scenario = scenario
        self.clock = clock
        self.boards = boards
        self.out_dir = out_dir
        self.pid_starts = dict(pid_starts or {})  # process name -> start time (procstat.start_time) of its pid
        self.allow_fault_injection = bool(allow_fault_injection)  # legs obey FAULT_INJECT
        self.auto_restart = True if auto_restart is None else bool(auto_restart)  # up restarts dead legs
        # the leg buses as the tools reach them from `namespace` (./asv can): {NAME: SPEC}, {} without a bus
        self.leg_buses = dict(leg_buses or {})
        # ./asv up --command-key: DRIVER_COMMAND / FAULT_INJECT / CAN_FAULT_INJECT are taken only signed
        self.command_auth = bool(command_auth)

    # --------------------------------------------------------------------------------- file
    @property
    def path(self):
        return run_file(self.id)

    def to_json(self):
        return {k: getattr(self, k) for k in self.FIELDS}

    @classmethod
    def from_json(cls, d):
        return cls(**{k: d.get(k) for k in cls.FIELDS if k in d})

    def save(self):
        os.makedirs(RUNS_DIR, exist_ok=True)
        tmp = self.path + f".tmp{os.getpid()}"
        with open(tmp, "w") as f:
            json.dump(self.to_json(), f, indent=1)
            f.write("\n")
        os.replace(tmp, self.path)

    def remove(self):
        try:
            os.remove(self.path)
        except FileNotFoundError:
            pass
        shutil.rmtree(requests_dir(self.id), ignore_errors=True)

    def pid_is(self, name):
        """The pid recorded for `name` when it is still alive and still that process, else None."""
        pid = self.pids.get(name)
        if not pid:
            return None
        return pid if pid_alive(pid, self.pid_starts.get(name)) else None

    def all_namespaces(self):
        out = list(self.namespaces.values())
        if self.namespace and self.namespace not in out:
            out.insert(0, self.namespace)
        return out

    def alive(self):
        return pid_alive(self.launcher_pid, self.launcher_start)

    def describe(self):
        sc = os.path.basename(self.scenario) if self.scenario else "none (standing)"
        when = time.strftime("%H:%M:%S", time.localtime(self.started))
        return f"{self.id} (scenario {sc}, {self.clock}, started {when})"

    def __repr__(self):
        return f"Run({self.id!r}, mode={self.mode!r}, namespace={self.namespace!r}, url={self.lcm_url!r})"


def run_file(run_id):
    return os.path.join(RUNS_DIR, f"{run_id}.json")


def requests_dir(run_id):
    """Requests to a running launcher (./asv fault restart LEG): one REQ.json file each, written
    atomically; the launcher answers with REQ.reply and removes the request."""
    return os.path.join(RUNS_DIR, f"{run_id}.requests")


def submit_request(run, request, timeout=10.0):
    """Hand a request (a dict) to the run's launcher and wait for its reply (a dict).
    Failure when the launcher is gone or does not answer within `timeout` s."""
    d = requests_dir(run.id)
    if not os.path.isdir(d):
        raise Failure(f"run {run.id}: its launcher takes no requests ({paths.rel(d)} is missing)")
    rid = f"{os.getpid()}-{os.urandom(3).hex()}"
    tmp = os.path.join(d, f".{rid}.tmp")
    with open(tmp, "w") as f:
        json.dump(dict(request, id=rid), f)
    os.replace(tmp, os.path.join(d, f"{rid}.json"))
    reply = os.path.join(d, f"{rid}.reply")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            with open(reply) as f:
                out = json.load(f)
            os.remove(reply)
            return out
        except FileNotFoundError:
            pass
        except ValueError:
            pass  # being written (it is renamed into place, but be tolerant)
        if not run.alive():
            raise Failure(f"run {run.id}: its launcher (pid {run.launcher_pid}) ended before answering")
        time.sleep(0.05)
    try:
        os.remove(os.path.join(d, f"{rid}.json"))
    except OSError:
        pass
    raise Failure(f"run {run.id}: the launcher did not answer within {timeout:g} s")


def take_requests(run_id):
    """Launcher side: the pending requests [(rid, dict)], oldest first; each file is removed."""
    d = requests_dir(run_id)
    try:
        names = [n for n in os.listdir(d) if n.endswith(".json") and not n.startswith(".")]
    except OSError:
        return []
    out = []
    for n in sorted(names, key=lambda n: _mtime(os.path.join(d, n))):
        p = os.path.join(d, n)
        try:
            with open(p) as f:
                req = json.load(f)
        except (OSError, ValueError):
            req = None
        try:
            os.remove(p)
        except OSError:
            pass
        if isinstance(req, dict):
            out.append((n[:-5], req))
    return out


def answer_request(run_id, rid, reply):
    d = requests_dir(run_id)
    tmp = os.path.join(d, f".{rid}.rtmp")
    try:
        with open(tmp, "w") as f:
            json.dump(reply, f)
        os.replace(tmp, os.path.join(d, f"{rid}.reply"))
    except OSError:
        pass


def _mtime(p):
    try:
        return os.stat(p).st_mtime
    except OSError:
        return 0.0


def new_id():
    while True:
        rid = os.urandom(2).hex()
        if not os.path.exists(run_file(rid)) and not netns.exists(netns.PREFIX + rid):
            return rid


def valid_id(run_id):
    return bool(run_id) and len(run_id) <= 11 and all(c.isalnum() or c in "-_" for c in run_id)


def load(run_id):
    try:
        with open(run_file(run_id)) as f:
            return Run.from_json(json.load(f))
    except FileNotFoundError:
        return None
    except (OSError, ValueError, TypeError):
        return None


def cleanup_stale(run):
    """Remove a stale run's file and its namespaces if they are ours and empty."""
    for ns in run.all_namespaces():
        if netns.is_ours(ns) and netns.exists(ns) and netns.is_empty(ns):
            netns.delete(ns)
    run.remove()


def list_runs():
    """Live runs, oldest first. Stale run files (launcher gone) are cleaned up."""
    out = []
    try:
        names = sorted(os.listdir(RUNS_DIR))
    except OSError:
        return out
    for fn in names:
        if not fn.endswith(".json"):
            continue
        run = load(fn[:-5])
        if run is None:
            continue
        if run.alive():
            out.append(run)
        else:
            cleanup_stale(run)
    out.sort(key=lambda r: r.started)
    return out


def select(run_id=None):
    """The run named run_id, or the only running one. UsageError otherwise."""
    live = list_runs()
    if run_id:
        for r in live:
            if r.id == run_id:
                return r
        known = ", ".join(r.id for r in live) or "none"
        raise UsageError(f"no running set {run_id!r} (running: {known})")
    if not live:
        raise UsageError("no running set: start one with ./asv up")
    if len(live) > 1:
        raise UsageError(
            f"{len(live)} sets running: " + ", ".join(r.describe() for r in live) + "; choose one with --run ID"
        )
    return live[0]


def enter(run):
    """Join the run's network namespace in this process (children and sockets opened afterwards are
    inside). No-op for host mode. Call it before any thread is started (setns of a user namespace
    needs a single-threaded process)."""
    if run.mode == "netns":
        if not run.namespace:
            raise Failure(f"run {run.id} has no namespace recorded")
        netns.join_named(run.namespace)
    elif run.mode == "userns":
        if not run.holder_pid or not pid_alive(run.holder_pid):
            raise Failure(f"run {run.id}: its namespace holder (pid {run.holder_pid}) is gone")
        netns.join_holder(run.holder_pid)
    elif run.mode != "host":
        raise Failure(f"run {run.id}: unknown mode {run.mode!r}")


def quick_env():
    """setup_env.Env without taking the set-up lock when the venv is already set up and built (tools
    that join a running set must not wait for another terminal's build); else setup_env.ensure()."""
    from . import setup_env

    if setup_env.venv_ready() and os.path.isdir(os.path.join(paths.LCMGEN, "asv")):
        return setup_env.Env(setup_env.read_stamp()["lcm_prefix"])
    return setup_env.ensure(build=not os.path.isdir(os.path.join(paths.LCMGEN, "asv")))


def add_run_arguments(parser):
    parser.add_argument(
        "--run",
        metavar="ID",
        default=None,
        help="the running set to use (needed when two or more are running; IDs are shown by ./asv up)",
    )
