"""Running child processes.

Every child is started (by default) in its own process group. While it runs, SIGINT and SIGTERM sent
to the launcher (Ctrl-C in a terminal reaches only the launcher's group) are forwarded to the child's
whole group (so grandchildren such as the real binaries behind .venv/bin/lcm-* wrappers get them too);
the launcher then waits for the child and raises Interrupted (exit 130). A third signal kills the group.

own_group=False keeps the child in the terminal's foreground group (for children that read the
terminal, e.g. a future `drive`); then the terminal already delivers Ctrl-C to it and SIGINT is not
forwarded a second time (SIGTERM still is).
"""

import os
import signal
import subprocess
import sys

from . import ui
from .errors import Failure, Interrupted

_FORWARDED = (signal.SIGINT, signal.SIGTERM)
# If our caller made us ignore SIGINT (e.g. a background job of a non-interactive shell), keep it so.
_SIGINT_IGNORED_AT_START = signal.getsignal(signal.SIGINT) == signal.SIG_IGN


class _Forwarder:
    def __init__(self, own_group):
        self.own_group = own_group
        self.proc = None
        self.received = []
        self._old = {}

    def __enter__(self):
        for s in _FORWARDED:
            if s == signal.SIGINT and _SIGINT_IGNORED_AT_START:
                continue
            self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False

    def attach(self, proc):
        self.proc = proc
        for s in list(self.received):
            self._send(s)

    def _handler(self, signum, frame):
        self.received.append(signum)
        if self.proc is not None:
            if len(self.received) >= 3:
                self._send(signal.SIGKILL)
            else:
                self._send(signum)

    def _send(self, signum):
        if self.proc is None or self.proc.returncode is not None:
            return
        try:
            if self.own_group:
                os.killpg(self.proc.pid, signum)
            elif signum != signal.SIGINT:
                self.proc.send_signal(signum)
        except (ProcessLookupError, PermissionError):
            pass


def run(
    cmd,
    *,
    cwd=None,
    env=None,
    log=None,
    capture_stdout=False,
    stdout=None,
    stderr=None,
    stdin=None,
    own_group=True,
    on_line=None,
):
    """Run cmd; return its exit status (or (status, stdout_text) with capture_stdout).

    log: a path; stdout and stderr go there (stdin from /dev/null) instead of the terminal.
    on_line: with log, also call on_line(text) for every line of output (for a live status line).
    stdout/stderr/stdin: file objects (or subprocess.DEVNULL) for the child; None inherits.
    Status: the child's exit code, or 128+N when it died of signal N.
    Raises Interrupted after the child has ended when SIGINT/SIGTERM arrived meanwhile, and
    Failure when the program cannot be started.
    """
    cmd = [str(c) for c in cmd]
    logf = None
    kwargs = dict(cwd=cwd, env=env)
    if own_group:
        kwargs["process_group"] = 0
    if log is not None:
        os.makedirs(os.path.dirname(log) or ".", exist_ok=True)
        logf = open(log, "w")
        logf.write("$ " + " ".join(cmd) + "\n")
        logf.flush()
        kwargs.update(stdout=subprocess.PIPE if on_line else logf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    else:
        if capture_stdout:
            kwargs["stdout"] = subprocess.PIPE
        elif stdout is not None:
            kwargs["stdout"] = stdout
        if stderr is not None:
            kwargs["stderr"] = stderr
        if stdin is not None:
            kwargs["stdin"] = stdin
    out = None
    try:
        with _Forwarder(own_group) as fwd:
            try:
                proc = subprocess.Popen(cmd, **kwargs)
            except OSError as e:
                raise Failure(f"cannot start {cmd[0]}: {e.strerror or e}") from None
            fwd.attach(proc)
            if log is not None and on_line is not None:
                for raw in proc.stdout:
                    line = raw.decode("utf-8", "replace")
                    logf.write(line)
                    try:
                        on_line(line.rstrip("\n"))
                    except Exception:  # a status line must never break the step
                        pass
                proc.stdout.close()
                proc.wait()
            elif capture_stdout and log is None:
                data, _ = proc.communicate()
                out = data.decode("utf-8", "replace")
            else:
                proc.wait()
        if fwd.received:
            raise Interrupted(f"interrupted while running {os.path.basename(cmd[0])}")
    finally:
        if logf is not None:
            logf.close()
    rc = proc.returncode
    status = 128 - rc if rc < 0 else rc
    if rc == -signal.SIGINT:
        raise Interrupted(f"{os.path.basename(cmd[0])} was interrupted")
    return (status, out) if capture_stdout else status


def capture(cmd, *, env=None, timeout=30, what=None):
    """Run a short child to completion: stdin /dev/null, stdout and stderr captured as text, in a
    session of its own (Ctrl-C in the terminal does not reach it). Returns the CompletedProcess;
    Failure naming `what` (default: the command) when it cannot start or outlives `timeout` s."""
    try:
        return subprocess.run(
            [str(c) for c in cmd],
            stdin=subprocess.DEVNULL,
            capture_output=True,
            text=True,
            env=env,
            timeout=timeout,
            start_new_session=True,
        )
    except (OSError, subprocess.TimeoutExpired) as e:
        raise Failure(f"{what or ' '.join(map(str, cmd))}: {e}") from None


def describe_status(status):
    if status > 128:
        try:
            return f"killed by {signal.Signals(status - 128).name}"
        except ValueError:
            pass
    return f"exit status {status}"


def run_step(what, cmd, log, *, cwd=None, env=None, status_line=None):
    """A set-up/build step: output to `log` (or to the terminal with -v); on failure show it, raise.

    status_line: a prefix; on a terminal the step's latest '[n/m]' progress is shown after it on one
    line that is rewritten in place (ninja's output format).
    """
    if ui.VERBOSE:
        status = run(cmd, cwd=cwd, env=env)
    elif status_line and sys.stderr.isatty():
        live = _StatusLine(status_line)
        try:
            status = run(cmd, cwd=cwd, env=env, log=log, on_line=live.update)
        finally:
            live.clear()
    else:
        status = run(cmd, cwd=cwd, env=env, log=log)
    if status != 0:
        if not ui.VERBOSE:
            ui.show_log(log)
        raise Failure(f"{what} failed ({describe_status(status)})" + ("" if ui.VERBOSE else f"; full output in {log}"))


class _StatusLine:
    """One terminal line showing the newest '[n/m] ...' line of a step."""

    def __init__(self, prefix):
        self.prefix = prefix
        self.shown = False

    def update(self, line):
        if not line.startswith("["):
            return
        import shutil

        width = shutil.get_terminal_size((80, 24)).columns - 1
        text = f"asv: {self.prefix} {line}"[:width]
        sys.stderr.write("\r\033[K" + text)
        sys.stderr.flush()
        self.shown = True

    def clear(self):
        if self.shown:
            sys.stderr.write("\r\033[K")
            sys.stderr.flush()
