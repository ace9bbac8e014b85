"""The launcher's side of its LCM monitor (asvctl.lcm_tools.monitor, a child process: why it is a
process and not a thread is in docs/processes.md): start it, read the JSON lines of what it heard,
send it commands to publish and wait for their confirmation."""

import json
import os
import selectors
import signal
import subprocess
import time

from .. import paths, procstat
from ..errors import Failure, Interrupted

MODULE = "lcm_tools.monitor"


class MonitorClient:
    def __init__(self, lcm_url, env, log_path, at=(), interval=0.5, command_key=None):
        self.lcm_url, self.env, self.log_path = lcm_url, env, log_path
        self.command_key = command_key  # the fault injections it publishes are signed with it
        self.at = sorted({float(t) for t in at})
        self.interval = interval
        self.p = None
        self.buf = b""
        self.sel = None
        self.acks = set()  # ids of commands that were published
        self._next_id = 0
        self.on_message = None  # called with every message read (the launcher's handler)

    @property
    def pid(self):
        return self.p.pid if self.p is not None else None

    def running(self):
        return self.p is not None and self.p.poll() is None

    def start(self, interrupted=lambda: False, timeout=20.0):
        """Start the monitor in this process's namespace and wait for its "ready" line."""
        cmd = paths.module_cmd(MODULE, "--lcm-url", self.lcm_url, "--interval", self.interval)
        if self.at:
            cmd += ["--at", ",".join(repr(t) for t in self.at)]
        if self.command_key:
            cmd += ["--command-key", self.command_key]
        err = open(self.log_path, "w")
        try:
            self.p = subprocess.Popen(
                cmd,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=err,
                env=self.env,
                close_fds=True,
                process_group=0,
            )
        except OSError as e:
            raise Failure(f"cannot start the monitor (asvctl.{MODULE}): {e}") from None
        finally:
            err.close()
        self.sel = selectors.DefaultSelector()
        os.set_blocking(self.p.stdout.fileno(), False)
        self.sel.register(self.p.stdout, selectors.EVENT_READ)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not interrupted():
            for msg in self.read(0.2):
                if msg.get("kind") == "ready":
                    return
            if self.p.poll() is not None:
                break
        if interrupted():
            raise Interrupted("interrupted while starting")
        from ..process_set import tail

        raise Failure(f"the LCM monitor did not start (see {paths.rel(self.log_path)}):\n" + tail(self.log_path))

    def read(self, timeout):
        """The messages that arrive within `timeout` s (each also given to on_message)."""
        msgs = []
        if self.p is None or self.p.stdout is None:
            time.sleep(timeout)
            return msgs
        try:
            ready = self.sel.select(timeout)
        except InterruptedError:
            ready = []
        if ready:
            try:
                data = os.read(self.p.stdout.fileno(), 65536)
            except (BlockingIOError, InterruptedError):
                data = None
            if data == b"":
                self.sel.unregister(self.p.stdout)
                self.p.stdout.close()
                self.p.stdout = None
            elif data:
                self.buf += data
                *lines, self.buf = self.buf.split(b"\n")
                for ln in lines:
                    try:
                        msgs.append(json.loads(ln))
                    except ValueError:
                        pass
        for m in msgs:
            if m.get("kind") == "published":
                self.acks.add(m.get("id"))
            if self.on_message is not None:
                self.on_message(m)
        return msgs

    def send(self, cmd, wait=1.0):
        """A command for the monitor to publish; waits up to `wait` s until it is out. Returns None
        when confirmed, else the reason (a text for a warning)."""
        if self.p is None or self.p.poll() is not None:
            return f"LCM monitor is gone: cannot publish {cmd.get('cmd')}"
        self._next_id += 1
        cmd = dict(cmd, id=self._next_id)
        try:
            self.p.stdin.write((json.dumps(cmd) + "\n").encode())
            self.p.stdin.flush()
        except (OSError, ValueError):
            return f"LCM monitor is gone: cannot publish {cmd.get('cmd')}"
        deadline = time.monotonic() + wait
        while cmd["id"] not in self.acks and time.monotonic() < deadline:
            self.read(0.02)
        ok = cmd["id"] in self.acks
        self.acks.discard(cmd["id"])
        return None if ok else f"LCM monitor did not confirm {cmd.get('cmd')} within {wait:g} s"

    def stop(self):
        """EOF on its stdin (it ends by itself), SIGTERM after that, SIGKILL after 3 s."""
        m = self.p
        if m is None:
            return
        try:
            m.stdin.close()
        except OSError:
            pass
        if m.poll() is None:
            procstat.signal_group(m.pid, signal.SIGTERM)
            try:
                m.wait(timeout=3)
            except subprocess.TimeoutExpired:
                procstat.signal_group(m.pid, signal.SIGKILL)
                m.wait()
        procstat.signal_group(m.pid, signal.SIGKILL)
        if m.stdout is not None:
            try:
                self.sel.unregister(m.stdout)
            except (KeyError, ValueError):
                pass
            m.stdout.close()
            m.stdout = None
