"""configure (only when needed) and build the CMake tree in build/ with Ninja."""

import os
import re
import time

from . import paths, proc, ui
from .errors import Failure


def _cache_value(key):
    try:
        with open(os.path.join(paths.BUILD, "CMakeCache.txt"), errors="replace") as f:
            for line in f:
                m = re.match(rf"{re.escape(key)}:[A-Za-z_]+=(.*)$", line.rstrip("\n"))
                if m:
                    return m.group(1)
    except OSError:
        pass
    return None


def needs_configure(prefix):
    if not os.path.exists(os.path.join(paths.BUILD, "build.ninja")):
        return "build/build.ninja is missing"
    if _cache_value("CMAKE_PREFIX_PATH") != prefix:
        return "the LCM prefix changed"
    return None


def configure(prefix):
    generator = _cache_value("CMAKE_GENERATOR")
    if generator is not None and generator != "Ninja":
        raise Failure(f"build/ was configured with the '{generator}' generator; remove it (rm -rf build) and re-run")
    why = needs_configure(prefix)
    if not why:
        return
    ui.info(f"configuring build/ (cmake -G Ninja; {why}) ...")
    proc.run_step(
        "cmake configure",
        ["cmake", "-S", paths.ROOT, "-B", paths.BUILD, "-G", "Ninja", f"-DCMAKE_PREFIX_PATH={prefix}"],
        os.path.join(paths.STATE, "logs", "configure.log"),
    )


def build():
    ui.info("building (cmake --build build) ...")
    log = os.path.join(paths.STATE, "logs", "build.log")
    t0 = time.monotonic()
    proc.run_step("build", ["cmake", "--build", paths.BUILD], log, status_line="building")
    if ui.VERBOSE:
        return
    try:
        with open(log, errors="replace") as f:
            up_to_date = "ninja: no work to do." in f.read()
    except OSError:
        up_to_date = False
    if not up_to_date and time.monotonic() - t0 >= 1.0:
        ui.info(f"build done ({time.monotonic() - t0:.1f} s)")
