"""The running process set as ./asv up sees it (docs/processes.md): its processes
(process_set.Processes), the restarts of dead legs (process_set.LegRestarts), what the set says
through the LCM monitor (lcm_tools/monitor_client.py), and the faults the launcher injects (the
vocabulary of faults.py). commands/up.py starts it and runs the loop; run_report.py ends the run."""

import os
import shutil
import signal
import sys
import time

from . import faults as faultlib
from . import paths, process_set, procstat, runs, ui
from .errors import Failure
from .lcm_tools.monitor_client import MonitorClient
from .process_set import LEGS

HOLD_WAIT = 3.0  # seconds to wait for every leg to hold after the supervisor died


def rt_enabled(args):
    """SCHED_FIFO for the set: a realtime clock, run as root, not --no-rt-priority."""
    return not args.lockstep and not args.no_rt_priority and os.geteuid() == 0


class StatusLine:
    def __init__(self):
        self.tty = sys.stderr.isatty()
        self.shown = False
        self.last = 0.0

    def show(self, text):
        now = time.monotonic()
        if now - self.last < (1.0 if self.tty else 5.0):  # not a terminal: a line every 5 s
            return
        self.last = now
        if self.tty:
            width = shutil.get_terminal_size((100, 24)).columns - 1
            sys.stderr.write("\r\033[K" + ("asv: " + text)[:width])
            self.shown = True
        else:
            sys.stderr.write("asv: " + text + "\n")
        sys.stderr.flush()

    def clear(self):
        if self.shown:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
            self.shown = False

    def message(self, fn, text):
        self.clear()
        fn(text)


class Labels:
    """Names of the generated types' constants for messages (imported after the build)."""

    def __init__(self):
        from asv import body_state_t, event_t, heartbeat_t

        self.event_t, self.heartbeat_t = event_t, heartbeat_t
        self.sev = {event_t.SEV_INFO: "INFO", event_t.SEV_WARNING: "WARNING", event_t.SEV_ERROR: "ERROR"}
        self.mode = {
            body_state_t.MODE_STANDING: "standing",
            body_state_t.MODE_WALKING: "walking",
            body_state_t.MODE_SAFE_STOP: "safe stop",
            body_state_t.MODE_FAULT: "fault",
        }
        self.warn = {
            body_state_t.WARN_OUTSIDE_CWV: "CWV",
            body_state_t.WARN_DECELERATION: "DECEL",
            body_state_t.WARN_CLAMPED: "CLAMPED",
            body_state_t.WARN_LEG_LATE: "LATE",
            body_state_t.WARN_UNSTABLE: "UNSTABLE",
            body_state_t.WARN_JOINT_LIMIT: "JOINT_LIMIT",
            body_state_t.WARN_IK_DOMAIN: "IK_DOMAIN",
        }


class Launcher:
    """The running set as ./asv up sees it: its processes (process_set.Processes), the leg restarts
    (process_set.LegRestarts), the LCM monitor (what the set says), the faults it injects."""

    def __init__(self, args, env, run, vocab):
        self.args, self.env, self.run, self.vocab = args, env, run, vocab
        self.k = Labels()
        rt = rt_enabled(args)
        bus = bool(getattr(args, "leg_bus_on", False))  # the leg bus: the vehicle and arbiters are control processes
        terrain = bool(getattr(args, "terrain_on", False))  # on a terrain the vehicle is a control process too
        self.procs = process_set.Processes(
            run.out_dir, env, prefix=lambda name: process_set.rt_prefix(name, rt, leg_bus=bus, terrain=terrain)
        )
        self.restarts = process_set.LegRestarts(args.restart_tries, auto_restart=not args.no_restart)
        self.monitor = None
        self.seen = {}  # heartbeat name -> pid
        self.status = {}
        self.events = {"WARNING": 0, "ERROR": 0}
        self.finished_event = False
        self.line = StatusLine()
        self.signals = []
        self._event_budget = {}
        self.hb = {}  # heartbeat name -> {"pid", "state", "at"} (latest change)
        self.faulty = set()  # legs declared faulty (KIND_LEG_FAULT) and not yet recovered
        self.forged = {}  # channel -> messages not taken as fact (docs/security.md)
        self.self_holding = {}  # leg -> monotonic time its KIND_LEG_HOLDING (hold on silence) came
        self.time_marks = []  # simulated times reported by the monitor ({"kind": "time"})
        self.launcher_events = []  # what the launcher did about faults (TRACE.json)
        self.t_start = None
        self.sim_t = None  # newest simulated time seen (status or time notification)
        self.sup_gone = False  # the supervisor has ended (no more restarts or faults)

    @property
    def children(self):
        return self.procs.children

    @property
    def down(self):
        return self.restarts.down

    # ---------------------------------------------------------------------------- signals
    def on_signal(self, signum, frame):
        self.signals.append(signum)
        if len(self.signals) >= 3:
            self.procs.kill_all(signal.SIGKILL)

    def interrupted(self):
        return len(self.signals) >= 3

    # ---------------------------------------------------------------------------- spawning
    def spawn(self, name, cmd, **kw):
        c = self.procs.spawn(name, cmd, **kw)
        self.run.pids[name] = c.pid
        self.run.pid_starts[name] = procstat.start_time(c.pid)
        return c

    def respawn(self, name):
        c = self.procs.respawn(name)
        self.run.pids[name] = c.pid
        self.run.pid_starts[name] = procstat.start_time(c.pid)
        return c

    def start_monitor(self, at=()):
        self.monitor = MonitorClient(
            self.run.lcm_url,
            self.env,
            os.path.join(self.run.out_dir, "monitor.log"),
            at=at,
            command_key=getattr(self.args, "command_key", None),  # it signs the scenario's faults (docs/security.md)
        )
        self.monitor.on_message = self.handle
        try:
            self.monitor.start(interrupted=lambda: bool(self.signals))
        finally:
            if self.monitor.pid:
                self.run.pids["monitor"] = self.monitor.pid

    def read_monitor(self, timeout):
        if self.monitor is None:
            time.sleep(timeout)
            return []
        return self.monitor.read(timeout)

    # ---------------------------------------------------------------------------- messages
    def handle(self, m):
        ev = self.k.event_t
        k = m.get("kind")
        if k == "heartbeat":
            # the launcher knows its children's pids: a heartbeat under another pid (or a name that is
            # not a child) is an impersonation, not a fact (docs/security.md)
            if m.get("pid") != self.run.pids.get(m.get("name")):
                self.forged["HEARTBEAT"] = self.forged.get("HEARTBEAT", 0) + 1
                return
            self.seen.setdefault(m.get("name"), m.get("pid"))
            self.hb[m.get("name")] = {"pid": m.get("pid"), "state": m.get("state"), "at": time.monotonic()}
        elif k == "status":
            self.status = m
            if isinstance(m.get("t"), (int, float)):
                self.sim_t = max(self.sim_t or 0.0, m["t"])
        elif k == "event":
            if not self.event_is_fact(m):
                self.forged["EVENT"] = self.forged.get("EVENT", 0) + 1
                return
            sev = m.get("severity", 0)
            code = m.get("code")
            if code == ev.KIND_RUN_FINISHED:
                self.finished_event = True
            elif code == ev.KIND_LEG_FAULT and m.get("leg"):
                self.faulty.add(m["leg"])
            elif code == ev.KIND_LEG_RECOVERED and m.get("leg"):
                self.faulty.discard(m["leg"])
            elif code == ev.KIND_LEG_HOLDING and m.get("leg"):
                if sev >= ev.SEV_WARNING:
                    self.self_holding[m["leg"]] = time.monotonic()
                else:
                    self.self_holding.pop(m["leg"], None)
            if sev >= ev.SEV_WARNING:
                name = self.k.sev.get(sev, str(sev))
                self.events[name] = self.events.get(name, 0) + 1
                if m.get("process") != "launcher":  # our own: already printed when sent
                    self.print_event(m, name)
        elif k == "time":
            self.time_marks.append(m.get("t"))
            if isinstance(m.get("body_t"), (int, float)):
                self.sim_t = m["body_t"]
        elif k == "error":
            self.line.message(ui.warn, f"LCM monitor: {m.get('text')}")

    def event_is_fact(self, m):
        """An EVENT the launcher acts on and counts (docs/security.md): the monitor's content check
        (asvctl.lcm_tools.trust: well formed, from the set, each kind from who reports it, no replay)."""
        return bool(m.get("trusted", True))

    # ---------------------------------------------------------------------------- publishing
    def send(self, cmd, wait=1.0):
        """A command to the monitor (it publishes on LCM); True when it confirmed it within `wait` s."""
        problem = self.monitor.send(cmd, wait) if self.monitor is not None else "no LCM monitor"
        if problem:
            self.line.message(ui.warn, problem)
        return problem is None

    def event(self, kind, severity, leg, text, process="launcher"):
        """EVENT on LCM (through the monitor) and a note for TRACE.json."""
        self.launcher_events.append(
            {
                "wall_s": round(time.monotonic() - (self.t_start or time.monotonic()), 3),
                "t": self.sim_t,
                "kind": kind,
                "leg": leg,
                "text": text,
            }
        )
        return self.send(
            {"cmd": "event", "severity": severity, "kind": kind, "leg": leg, "process": process, "text": text}
        )

    def print_event(self, m, sev):
        # at most 5 lines per event kind and second (late-leg events can come every tick)
        now = int(time.monotonic())
        key = (m.get("code"), now)
        n = self._event_budget.get(key, 0) + 1
        self._event_budget = {k: v for k, v in self._event_budget.items() if k[1] >= now - 1}
        self._event_budget[key] = n
        if n > 5:
            return
        where = m.get("process") or "?"
        t = m.get("t")
        at = f" t={t:.2f}" if isinstance(t, (int, float)) else ""
        leg = f" leg {m['leg']}" if m.get("leg") else ""
        more = " (more of this kind this second are not shown)" if n == 5 else ""
        self.line.message(ui.info, f"EVENT {sev} from {where}{at}{leg}: {m.get('text', '')}{more}")

    def progress_text(self):
        s = self.status
        if "tick" not in s:
            return "waiting for the first BODY_STATE ..."
        total = (s.get("run_ticks") or 0) * (s.get("dt") or 0)
        t = s.get("t") or 0.0
        tt = f"t {t:7.2f} / {total:.2f} s" if total > 0 else f"t {t:7.2f} s"
        warn = [n for b, n in self.k.warn.items() if (s.get("warnings") or 0) & b]
        ev = (
            f", events: {self.events['WARNING']} warnings {self.events['ERROR']} errors"
            if (self.events["WARNING"] or self.events["ERROR"])
            else ""
        )
        if self.faulty:
            ev += ", faulty legs " + ",".join(map(str, sorted(self.faulty)))
        if self.down:
            ev += ", DOWN legs " + ",".join(map(str, sorted(self.down)))
        return (
            f"{tt}  {s.get('ticks_per_s', 0):6.1f} ticks/s  late leg states {s.get('late_leg_states', 0)}"
            f"  {self.k.mode.get(s.get('mode'), '?')}  warnings {','.join(warn) or '-'}{ev}"
        )

    # ---------------------------------------------------------------------------- faults
    def leg_died(self, c):
        """A leg process ended while the set runs: report it (EVENT KIND_PROCESS_DIED), then plan its
        restart, or leave it down (--no-restart), or fail when its restarts are used up."""
        ev = self.k.event_t
        leg = int(c.name[3:])
        c.handled = True
        st = c.status_text()
        self.line.message(
            ui.error, f"{c.name} (pid {c.pid}) died: {st}; its log {paths.rel(c.log)}:\n" + process_set.tail(c.log, 5)
        )
        self.event(ev.KIND_PROCESS_DIED, ev.SEV_ERROR, leg, f"{c.name} (pid {c.pid}) died: {st}")
        now = time.monotonic()
        what, value = self.restarts.died(leg, now, ran_s=now - c.started_at)
        if what == "down":
            self.line.message(
                ui.warn,
                f"{c.name} stays down (--no-restart); restart it with ./asv fault --run {self.run.id} restart {leg}",
            )
        elif what == "restart":
            used = self.restarts.used.get(leg, 0)
            self.line.message(
                ui.info, f"restarting {c.name} in {value:g} s (try {used + 1} of {self.args.restart_tries})"
            )
        else:
            raise Failure(
                f"{c.name} (pid {c.pid}) died unexpectedly: {st}"
                + (
                    f"; its {value} restart(s) (--restart-tries {self.args.restart_tries}) are used up"
                    if self.args.restart_tries
                    else " (--restart-tries 0)"
                )
            )

    def restart_leg(self, leg, why, auto=False):
        """Start leg N again (killing a live process of it first: a fresh process). EVENT
        KIND_PROCESS_RESTARTED right after the spawn. Returns the message."""
        ev = self.k.event_t
        name = f"leg{leg}"
        old = self.children.get(name)
        if old is not None and old.poll() is None:
            old.handled = True
            procstat.signal_group(old.pid, signal.SIGKILL)
            process_set.wait_for([old], 2.0)
            self.line.message(ui.info, f"{name} (pid {old.pid}) killed (SIGKILL) for a fresh process")
        c = self.respawn(name)
        n = self.restarts.restarted(leg, auto)
        self.self_holding.pop(leg, None)
        self.run.save()
        how = f"try {n} of {self.args.restart_tries}" if auto else why
        msg = f"{name} restarted: pid {c.pid} ({how})"
        self.event(ev.KIND_PROCESS_RESTARTED, ev.SEV_INFO, leg, msg)
        self.line.message(ui.info, msg)
        return msg

    def due_restarts(self):
        if self.sup_gone:
            return
        for leg in self.restarts.due(time.monotonic()):
            self.restart_leg(leg, "automatic", auto=True)

    def inject(self, f, source):
        """Carry out one fault (a scenario's, or a request): EVENT KIND_FAULT_INJECTED first, then the
        action. Returns a line saying what was done."""
        ev = self.k.event_t
        kind = self.vocab.kinds[f["fault"]]
        text = faultlib.describe(f, self.vocab)
        where = f" ({source})" if source else ""
        if f.get("supervisor"):
            sup = self.children.get("supervisor")
            if sup is None or sup.poll() is not None:
                return f"{kind.name} supervisor{where}: it is not running; nothing done"
            self.event(ev.KIND_FAULT_INJECTED, ev.SEV_WARNING, 0, f"{text}{where}")
            procstat.signal_group(sup.pid, getattr(signal, kind.signal))
            return f"{text}{where}: {kind.signal} sent to pid {sup.pid}"
        leg = f["leg"]
        name = f"leg{leg}"
        c = self.children.get(name)
        running = c is not None and c.poll() is None
        if kind.name == "restart":
            self.event(ev.KIND_FAULT_INJECTED, ev.SEV_WARNING, leg, f"{text}{where}")
            self.restart_leg(leg, f"restart{where}")  # prints its own line
            return None
        if kind.signal and not running:
            return f"{text}{where}: {name} is not running; nothing done"
        self.event(ev.KIND_FAULT_INJECTED, ev.SEV_WARNING, leg, f"{text}{where}")
        if kind.signal:
            procstat.signal_group(c.pid, getattr(signal, kind.signal))
            return f"{text}{where}: {kind.signal} sent to {name} (pid {c.pid})"
        if kind.can_inject_kind is not None:  # the leg bus's faults: asv_vehicle carries them out on the boards
            # nested: the command's own "id" is the monitor's confirmation, the request's "id" the babble's identifier
            ok = self.send({"cmd": "can_fault_inject", "fault": faultlib.can_inject_request(f, self.vocab, "launcher")})
            return f"{text}{where}: CAN_FAULT_INJECT " + ("published" if ok else "NOT confirmed by the monitor")
        ok = self.send({"cmd": "fault_inject", **faultlib.inject_request(f, self.vocab, "launcher")})
        return f"{text}{where}: FAULT_INJECT " + ("published" if ok else "NOT confirmed by the monitor")

    def run_scenario_faults(self, faults):
        """Every scenario fault whose time the monitor has reported (BODY_STATE t >= fault t)."""
        while self.time_marks:
            t = self.time_marks.pop(0)
            while faults and faults[0]["t"] <= (t if t is not None else -1) + 1e-9:
                f = faults.pop(0)
                if self.sup_gone:
                    continue
                msg = self.inject(f, f"scenario t={f['t']:g}")
                if msg:
                    self.line.message(ui.info, msg)

    def handle_requests(self):
        """./asv fault restart LEG: requests in .asv-state/runs/ID.requests/ (runs.submit_request)."""
        for rid, req in runs.take_requests(self.run.id):
            action, leg = req.get("action"), req.get("leg")
            try:
                if action != "restart" or leg not in self.vocab.legs:
                    reply = {"ok": False, "text": f"unknown request {action!r} (leg {leg!r})"}
                elif self.sup_gone:
                    reply = {"ok": False, "text": "the supervisor has ended: the set is stopping"}
                else:
                    who = req.get("who") or "asv fault"
                    reply = {"ok": True, "text": self.restart_leg(leg, f"requested by {who}")}
            except Failure as e:
                reply = {"ok": False, "text": str(e)}
            runs.answer_request(self.run.id, rid, reply)

    def wait_for_hold(self, t_death, final=True):
        """The supervisor died: wait (at most HOLD_WAIT s) until every live leg holds by itself (its
        KIND_LEG_HOLDING event, or its heartbeat turning to STATE_HOLDING after the death: a heartbeat
        that said HOLDING before only reflected ORDER_HOLD); print which legs hold and when. `final`:
        the set stops afterwards (no more leg restarts); False: the supervisor is restarted."""
        if final:
            self.sup_gone = True
            self.restarts.cancel()
        t0 = time.monotonic()
        legs = [self.children[n] for n in LEGS if n in self.children and self.children[n].poll() is None]
        holding_state = self.k.heartbeat_t.STATE_HOLDING

        def holding(c):
            if int(c.name[3:]) in self.self_holding:
                return True
            h = self.hb.get(c.name)
            return (
                h is not None
                and h["state"] == holding_state
                and h["at"] >= t_death
                and (h["pid"] == c.pid or h["at"] >= c.started_at)
            )

        while time.monotonic() - t0 < HOLD_WAIT and not all(holding(c) for c in legs) and not self.signals:
            self.read_monitor(0.05)
        dt = time.monotonic() - t0
        hold = [c.name for c in legs if holding(c)]
        not_hold = [c.name for c in legs if not holding(c)]
        dead = [n for n in LEGS if n not in [c.name for c in legs]]
        if not not_hold:
            msg = f"every live leg holds ({', '.join(hold) or 'none'}) {dt:.2f} s after the supervisor's death"
            fn = ui.info
        else:
            msg = f"after {dt:.2f} s: holding {', '.join(hold) or 'none'}; NOT holding " + ", ".join(
                f"{n} (heartbeat state {self.hb.get(n, {}).get('state', 'none')})" for n in not_hold
            )
            fn = ui.warn
        if dead:
            msg += f"; not running: {', '.join(dead)}"
        self.line.message(fn, msg)
        self.launcher_events.append(
            {
                "wall_s": round(time.monotonic() - (self.t_start or t0), 3),
                "kind": "supervisor_died",
                "holding": hold,
                "not_holding": not_hold,
                "hold_wait_s": round(dt, 3),
            }
        )
        return not not_hold

    # ---------------------------------------------------------------------------- supervisor restart
    def supervisor_died(self, sup, t_death):
        """The supervisor died during the run (docs/fault_tolerance.md "Supervisor restart"): EVENT
        KIND_PROCESS_DIED (leg 0), wait until every live leg holds, then, unless --no-restart or its
        --restart-tries are used up, start it again after its back-off (0.2, 0.4, 0.8 s, ...) with
        --rebuild: it rebuilds from the recorder's held BODY_STATE / LEG_COMMAND and the legs' states
        and walks on. Returns True when it was restarted (the caller takes the new child), False
        when the run ends (the legs hold; the caller fails the run)."""
        ev = self.k.event_t
        self.event(ev.KIND_PROCESS_DIED, ev.SEV_ERROR, 0, f"supervisor (pid {sup.pid}) died: {sup.status_text()}")
        used = process_set.restarts_in_a_row(getattr(self, "sup_restarts_used", 0), t_death - sup.started_at)
        self.sup_restarts_used = used
        restart = not self.args.no_restart and used < self.args.restart_tries
        self.line.message(
            ui.info,
            f"the supervisor died: waiting (at most {HOLD_WAIT:g} s) for every leg to hold"
            + (f", then restarting it (try {used + 1} of {self.args.restart_tries}) ..." if restart else " ..."),
        )
        if not restart:
            self.wait_for_hold(t_death)
            if not self.args.no_restart:
                self.line.message(
                    ui.error, f"the supervisor's restarts (--restart-tries {self.args.restart_tries}) are used up"
                )
            return False
        self.wait_for_hold(t_death, final=False)
        if not self._backoff(used, t_death):
            return False
        cmd = list(self.procs.base_cmds["supervisor"])
        if "--rebuild" not in cmd:
            cmd.append("--rebuild")
        c = self._respawn("supervisor", cmd)
        self.sup_restarts_used = used + 1
        self._restarted(
            c,
            t_death,
            f"supervisor restarted: pid {c.pid} (try {used + 1} of {self.args.restart_tries}), "
            f"{time.monotonic() - t_death:.2f} s after its death; it rebuilds from the held state",
            {"kind": "supervisor_restarted", "after_s": round(time.monotonic() - t_death, 3)},
        )
        return True

    # a dead supervisor's or recorder's restart: the back-off, the new process, its announcement
    def _backoff(self, used, t_death):
        """Wait the back-off of restart `used` + 1 (0.2, 0.4, 0.8 s, ...) from the death, reading the
        monitor meanwhile; False when a signal came (no restart then)."""
        delay = process_set.backoff_delay(used)
        while time.monotonic() - t_death < delay and not self.signals:
            self.read_monitor(0.02)
        return not self.signals

    def _respawn(self, name, cmd):
        c = self.procs.spawn(name, cmd, append=True, namespace=self.procs.namespaces.get(name))
        self.run.pids[name] = c.pid
        self.run.pid_starts[name] = procstat.start_time(c.pid)
        self.run.save()
        return c

    def _restarted(self, c, t_death, msg, record):
        """EVENT KIND_PROCESS_RESTARTED, the status line's message and the launcher's event record."""
        ev = self.k.event_t
        self.event(ev.KIND_PROCESS_RESTARTED, ev.SEV_INFO, 0, msg)
        self.line.message(ui.info, msg)
        wall = round(time.monotonic() - (self.t_start or t_death), 3)
        self.launcher_events.append({"wall_s": wall, "kind": record["kind"], "pid": c.pid, **record})

    # ---------------------------------------------------------------------------- recorder restart
    def recorder_died(self, rec):
        """The recorder died during the run (docs/reliability.md "Recordings that survive"): EVENT
        KIND_PROCESS_DIED, then, unless --no-restart or its --restart-tries are used up, start it again
        after its back-off (0.2, 0.4, 0.8 s, ...) writing the next file part (process_set.part_path:
        F.part002, F.part003, ... beside F, so the names sort in order; ./asv log export --join reads
        them as one log). In lockstep the supervisor waits for it (--ack-restart-wait-ms) and goes on
        without the acknowledgement of the tick it missed. Returns True when it was restarted."""
        ev = self.k.event_t
        rec.handled = True
        self.line.message(
            ui.error,
            f"recorder (pid {rec.pid}) died: {rec.status_text()}; its log {paths.rel(rec.log)}:\n"
            + process_set.tail(rec.log, 5),
        )
        self.event(ev.KIND_PROCESS_DIED, ev.SEV_ERROR, 0, f"recorder (pid {rec.pid}) died: {rec.status_text()}")
        used = process_set.restarts_in_a_row(getattr(self, "rec_restarts_used", 0), time.monotonic() - rec.started_at)
        self.rec_restarts_used = used
        if self.args.no_restart or used >= self.args.restart_tries:
            return False
        t0 = time.monotonic()
        if not self._backoff(used, t0):
            return False
        part = used + 2
        cmd = process_set.with_part(self.procs.base_cmds["recorder"], part)
        c = self._respawn("recorder", cmd)
        self.procs.base_cmds["recorder"] = process_set.with_part(cmd, 1)  # the next restart numbers from F again
        self.rec_restarts_used = used + 1
        files = ", ".join(process_set.part_files(cmd)) or "no files"
        self._restarted(
            c,
            t0,
            f"recorder restarted: pid {c.pid} (try {used + 1} of {self.args.restart_tries}), "
            f"{time.monotonic() - t0:.2f} s after its death, writing part {part}: {files}",
            {"kind": "recorder_restarted", "part": part, "files": process_set.part_files(cmd)},
        )
        return True

    # ---------------------------------------------------------------------------- stopping
    def alive(self):
        return self.procs.alive()

    def stop(self, reason=None):
        """SIGTERM every process still running (the supervisor first), wait up to STOP_WAIT,
        then SIGKILL with a message. Also ends the monitor."""
        if reason and self.alive():
            self.line.message(ui.info, f"stopping the set ({reason}) ...")

        def killing(c):
            self.line.message(
                ui.warn,
                f"{c.name} (pid {c.pid}) did not stop within {process_set.STOP_WAIT:g} s of SIGTERM: "
                "killing it (SIGKILL)",
            )

        self.procs.stop(on_kill=killing, interrupted=self.interrupted)
        if self.monitor is not None:
            self.monitor.stop()
