"""./asv spy [--run ID] [--screenshot F.png [--after S]]: lcm-spy inside a running set's namespace."""

import contextlib
import os
import re
import select
import shutil
import signal
import subprocess
import time

from .. import paths, setup_env, ui
from ..errors import Failure, Interrupted, UsageError

NAME = "spy"
ORDER = 56
HELP = "lcm-spy on a running set, every channel decoded (asv types jar); --screenshot for a PNG"
DESCRIPTION = """\
Join a running set (--run ID when there are several) and start lcm-spy (java lcm.spy.Spy) in its
network namespace with the LCM jars of the venv and build/java/asv_types.jar on the class path, so
every channel shows its decoded type.

With a DISPLAY and without --screenshot it runs on that display until you close it or press Ctrl-C.
Without a DISPLAY, or with --screenshot, it starts its own Xvfb in the same namespace (on a free
display number, screen --size). --screenshot F.png takes a screenshot of the whole screen with
ImageMagick (`import -window root`) --after S seconds (default 5) and then stops lcm-spy and Xvfb.
lcm-spy's output goes to .asv-state/logs/spy-RUN.log."""

SPY_JARS = ("lcm.jar", "jchart2d-3.2.2.jar", "xmlgraphics-commons-1.3.1.jar", "jide-oss-2.9.7.jar")
TYPES_JAR = os.path.join(paths.BUILD, "java", "asv_types.jar")
WINDOW_NAME = "LCM Spy"


def add_arguments(p):
    from .. import runs  # imported here: ./asv works for every other command even without it

    runs.add_run_arguments(p)
    p.add_argument("--screenshot", metavar="F.png", help="take a screenshot on Xvfb, then stop")
    p.add_argument(
        "--after",
        metavar="S",
        type=float,
        default=5.0,
        help="seconds after lcm-spy's start to take the screenshot (default 5)",
    )
    p.add_argument(
        "--size",
        metavar="WxH",
        default="1024x768",
        help="Xvfb screen size (default 1024x768); lcm-spy's window is made to fill it",
    )


def spy_classpath(lcm_prefix):
    """lcm.jar + the jars lcm-spy needs (as site-packages/bin/lcm-spy finds them) + our types jar."""
    java_dir = os.path.join(lcm_prefix, "share", "java")
    jars = [os.path.join(java_dir, j) for j in SPY_JARS]
    missing = [j for j in jars if not os.path.isfile(j)]
    if missing:
        raise Failure("lcm-spy's jars are missing from the venv's LCM: " + ", ".join(missing))
    if not os.path.isfile(TYPES_JAR):
        raise Failure(f"{paths.rel(TYPES_JAR)} is missing (the build makes it when Java is found): run ./asv build")
    return os.pathsep.join(jars + [TYPES_JAR])


def spy_command(classpath, lcm_url, title):
    return [
        "java",
        "-Djava.net.preferIPv4Stack=true",
        "-Xmx128m",
        "-Xms64m",
        "-ea",
        "-cp",
        classpath,
        "lcm.spy.Spy",
        f"--lcm-url={lcm_url}",
        "--title",
        title,
    ]


def _need(tool, package):
    if shutil.which(tool) is None:
        raise Failure(f"{tool} not found (Debian package {package}; ./asv setup installs it)")


def _popen(cmd, env, log=None, pass_fds=()):
    out = open(log, "ab") if log else subprocess.DEVNULL
    try:
        return subprocess.Popen(
            cmd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            process_group=0,
            pass_fds=pass_fds,
        )
    except OSError as e:
        raise Failure(f"cannot start {cmd[0]}: {e.strerror or e}") from None
    finally:
        if log:
            out.close()


def _stop(p, what, grace=3.0):
    """SIGTERM to the child's process group, SIGKILL after `grace` s; waits for it."""
    if p is None or p.poll() is not None:
        return
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(p.pid, sig)
        try:
            p.wait(wait)
            return
        except subprocess.TimeoutExpired:
            continue
    ui.warn(f"{what} (pid {p.pid}) did not end")


def start_xvfb(size, env, log):
    """Xvfb on a display number it picks itself (-displayfd); returns (Popen, ':N')."""
    _need("Xvfb", "xvfb")
    r, w = os.pipe()
    try:
        p = _popen(
            ["Xvfb", "-displayfd", str(w), "-screen", "0", f"{size}x24", "-nolisten", "tcp"], env, log, pass_fds=(w,)
        )
    finally:
        os.close(w)
    buf = b""
    deadline = time.monotonic() + 15
    try:
        while not buf.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0 or p.poll() is not None:
                _stop(p, "Xvfb")
                raise Failure(f"Xvfb did not start (see {paths.rel(log)})")
            ready, _, _ = select.select([r], [], [], min(left, 0.5))
            if ready:
                chunk = os.read(r, 64)
                if not chunk:
                    continue
                buf += chunk
    finally:
        os.close(r)
    return p, ":" + buf.decode().strip()


def _window(env):
    """The id of lcm-spy's window, or None."""
    if shutil.which("xdotool") is None:
        return None
    try:
        out = subprocess.run(
            ["xdotool", "search", "--onlyvisible", "--name", WINDOW_NAME],
            env=env,
            capture_output=True,
            text=True,
            timeout=5,
        ).stdout.split()
    except (OSError, subprocess.TimeoutExpired):
        return None
    return out[0] if out else None


def _fill_screen(env, win, size):
    """Move lcm-spy's window to the top left corner and make it as large as the screen (no window
    manager on Xvfb). Returns True when xdotool did it."""
    w, h = size.split("x")
    try:
        r = subprocess.run(
            ["xdotool", "windowmove", win, "0", "0", "windowsize", win, w, h],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=5,
        )
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


class _Signals:
    """SIGINT/SIGTERM -> Interrupted while our children run (they get stopped in `finally`)."""

    def __enter__(self):
        self.old = {s: signal.signal(s, self._raise) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _raise(self, signum, frame):
        raise Interrupted(f"{signal.Signals(signum).name} received")

    def __exit__(self, *exc):
        for s, h in self.old.items():
            signal.signal(s, h)
        return False


def run(args):
    from .. import runs

    if not re.fullmatch(r"\d{2,5}x\d{2,5}", args.size or ""):
        raise UsageError("--size must be WIDTHxHEIGHT, e.g. 1024x768")
    if args.after < 0 or args.after > 3600:
        raise UsageError("--after must be 0 .. 3600 seconds")
    shot = os.path.abspath(args.screenshot) if args.screenshot else None
    if shot:
        if not shot.lower().endswith(".png"):
            raise UsageError("--screenshot must name a .png file")
        if not os.path.isdir(os.path.dirname(shot)):
            raise UsageError(f"directory of --screenshot does not exist: {os.path.dirname(shot)}")
    env = setup_env.ensure(build=False)  # before joining the namespace: set-up may need the network
    classpath = spy_classpath(env.lcm_prefix)
    _need("java", "default-jre")
    if shot:
        _need("import", "imagemagick")
    run_ = runs.select(getattr(args, "run", None))
    runs.enter(run_)

    log = os.path.join(paths.STATE, "logs", f"spy-{run_.id}.log")
    os.makedirs(os.path.dirname(log), exist_ok=True)
    with open(log, "w") as f:
        f.write(f"# ./asv spy, run {run_.id}, {run_.lcm_url}\n")
    child_env = env.child_env()
    xvfb = spy = None
    with _Signals():
        try:
            if shot or not os.environ.get("DISPLAY"):
                xvfb, display = start_xvfb(args.size, child_env, log)
                child_env["DISPLAY"] = display
                child_env.pop("XAUTHORITY", None)
                ui.info(f"Xvfb {display} ({args.size}) in run {run_.id}'s namespace, pid {xvfb.pid}")
            cmd = spy_command(classpath, run_.lcm_url, f"asv run {run_.id}")
            spy = _popen(cmd, child_env, log)
            ui.info(f"lcm-spy on {child_env['DISPLAY']} (pid {spy.pid}); output in {paths.rel(log)}")
            if shot:
                return _screenshot(spy, child_env, shot, args, log)
            if xvfb is not None:
                ui.info("no DISPLAY: lcm-spy runs on Xvfb only; Ctrl-C stops it (see --screenshot)")
            win = None
            while spy.poll() is None:
                if win is None and xvfb is not None:
                    win = _window(child_env)
                    if win:
                        _fill_screen(child_env, win, args.size)
                time.sleep(0.5)
            ui.info(f"lcm-spy ended (exit status {spy.returncode})")
            return 0 if spy.returncode in (0, 130, 143) else 1
        finally:
            _stop(spy, "lcm-spy")
            _stop(xvfb, "Xvfb")


def _screenshot(spy, env, shot, args, log):
    t_end = time.monotonic() + args.after
    win = None
    while True:
        if spy.poll() is not None:
            raise Failure(f"lcm-spy ended early (exit status {spy.returncode}); see {paths.rel(log)}")
        if win is None:
            win = _window(env)
            if win:
                _fill_screen(env, win, args.size)
        if time.monotonic() >= t_end:
            if win is not None or time.monotonic() >= t_end + 15:
                break
        time.sleep(0.25)
    if win is None:
        ui.warn("lcm-spy's window did not appear (or xdotool is missing); taking the screenshot anyway")
    elif _fill_screen(env, win, args.size):  # again: a resize while the window was being mapped is lost
        time.sleep(0.7)  # let Swing repaint
    tmp = shot + ".tmp.png"
    r = subprocess.run(["import", "-window", "root", tmp], env=env, capture_output=True, text=True, timeout=60)
    if r.returncode != 0 or not os.path.isfile(tmp):
        with contextlib.suppress(OSError):
            os.remove(tmp)
        raise Failure(f"import -window root failed ({r.returncode}): {r.stderr.strip()}")
    os.replace(tmp, shot)
    print(f"screenshot: {paths.rel(shot)} ({args.size}, after {args.after:g} s)", flush=True)
    return 0
