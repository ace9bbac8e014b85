"""./asv render LOG --mp4 OUT.mp4 [...]: set-up + build, then build/bin/asv_display --from-log LOG."""

import os

from .. import paths, proc, setup_env, ui
from ..errors import Failure, UsageError

NAME = "render"
ORDER = 35
HELP = "render a recorded LCM log to an MP4 video and/or PNG frames (build/bin/asv_display)"
DESCRIPTION = """\
Set up and build, then render the LCM log LOG offline with build/bin/asv_display --from-log: the
vehicle (OSMesa), the status report, the control panel and the warnings, at simulation-time instants
(frame i shows the tick nearest to i/fps s), with a progress bar on stderr. A log of a run with the physical
plant (./asv sim --plant mujoco --log) shows the vehicle at its true pose (PLANT_STATE) with the supervisor's pose
as a ghost outline (--commanded-pose, passed on to asv_display: as without the plant). A run on a terrain: give its
scenario, --scenario S.json (the true terrain as the ground), and the overlays --map height|sigma, --scan,
--support-plane, --probes; --forces with a log recorded with --dynamics (all passed on). Exit status: 0 ok, 1 a
failure while rendering or encoding, 2 bad input (a file that is not an LCM log, an unwritable output,
an unknown view), 130 Ctrl-C. See docs/display.md."""
PASSTHROUGH = True

DISPLAY_BINARY = "asv_display"
VIEWS = ("chase", "side", "top", "free")


def add_arguments(p):
    p.add_argument("log", metavar="LOG", help="an LCM log (./asv sim --log, asv_recorder --log, lcm-logger)")
    p.add_argument("--mp4", metavar="OUT.mp4", help="write the video here (H.264, yuv420p)")
    p.add_argument("--png-dir", metavar="DIR", help="write every frame as DIR/frame_NNNNNN.png")
    p.add_argument("--fps", type=float, default=30.0, help="frames per second of simulation time (default 30)")
    p.add_argument("--size", default="1280x720", metavar="WxH", help="image size (default 1280x720)")
    p.add_argument("--view", default="chase", help="camera: " + ", ".join(VIEWS) + " (default chase)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def display_binary():
    exe = paths.binary(DISPLAY_BINARY)
    if not os.access(exe, os.X_OK):
        raise Failure(f"{paths.rel(exe)} was not built (the build has no target {DISPLAY_BINARY})")
    return exe


def check_args(args):
    if not os.path.exists(args.log):
        raise UsageError(f"log not found: {args.log}")
    if not os.path.isfile(args.log):
        raise UsageError(f"log is not a file: {args.log}")
    if not os.access(args.log, os.R_OK):
        raise UsageError(f"log is not readable: {args.log}")
    if args.view not in VIEWS:
        raise UsageError(f"--view {args.view}: unknown view (one of {', '.join(VIEWS)})")
    if not args.mp4 and not args.png_dir:
        raise UsageError("nothing to write: give --mp4 OUT.mp4 and/or --png-dir DIR")
    if not args.fps > 0:
        raise UsageError("--fps must be positive")


def render_command(log, mp4=None, png_dir=None, fps=30.0, size="1280x720", view="chase", quiet=False, extra=()):
    cmd = [display_binary(), "--from-log", log, "--fps", repr(float(fps)), "--size", size, "--view", view]
    if mp4:
        parent = os.path.dirname(os.path.abspath(mp4))
        if os.path.isdir(os.path.dirname(parent)) and not os.path.exists(parent):
            os.makedirs(parent, exist_ok=True)
        cmd += ["--mp4", mp4]
    if png_dir:
        cmd += ["--png-dir", png_dir]
    if quiet:
        cmd.append("--quiet")
    return cmd + list(extra)


def run(args):
    check_args(args)
    env = setup_env.ensure()
    cmd = render_command(args.log, args.mp4, args.png_dir, args.fps, args.size, args.view, args.quiet, args.extra)
    status = proc.run(cmd, env=env.child_env())
    if status in (0, 1, 2, 130):
        return status
    ui.error(f"{DISPLAY_BINARY} ended with {proc.describe_status(status)}")
    return 1
