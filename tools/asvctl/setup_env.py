"""Set-up: Debian packages, the project venv (.venv) and its stamp, and the whole ensure() sequence.

This module runs in both stages of ./asv (docs/setup.md): stage 1 is the standard-library python3
(only ensure_setup(), then ./asv re-executes itself under .venv/bin/python), stage 2 the venv. It
therefore uses the standard library only.

ensure() is what every command that needs a built tree calls:
  1. apt packages from apt-packages.txt (one dpkg-query call; apt-get only when something is missing;
     not root -> print the apt-get command, exit 2),
  2. .venv (made with /usr/bin/python3 -m venv if that exists, else python3),
     `pip install -r requirements.txt` and `pip install -e tools` (the package asvctl, editable),
     skipped when the stamp .venv/.asv-stamp.json matches
     sha256(requirements.txt + apt-packages.txt + tools/pyproject.toml + venv interpreter),
  3. cmake configure (only when build/build.ninja is missing or the LCM prefix changed) and build,
     then the file asv_lcmgen.pth in the venv's site-packages that puts build/lcmgen (the generated
     LCM types, package `asv`) on the venv's import path.
"""

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import time

from . import paths, proc, ui
from .errors import Failure, UsageError

LOGS = os.path.join(paths.STATE, "logs")

_SITE_PACKAGES_CODE = "import lcm,os;print(os.path.dirname(os.path.dirname(os.path.abspath(lcm.__file__))))"


def log_path(name):
    return os.path.join(LOGS, name + ".log")


# ---------------------------------------------------------------------------------------------- apt


def apt_packages():
    pkgs = []
    with open(paths.APT_LIST) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            if line:
                pkgs.extend(line.split())
    return pkgs


def missing_apt_packages(pkgs):
    """The subset of pkgs that dpkg does not report as 'install ok installed' (one dpkg-query call)."""
    status, out = proc.run(
        ["dpkg-query", "-W", "-f=${Package} ${Status}\\n", *pkgs], capture_stdout=True, stderr=subprocess.DEVNULL
    )
    installed = set()
    for line in out.splitlines():
        parts = line.split()
        if len(parts) >= 4 and parts[1:4] == ["install", "ok", "installed"]:
            installed.add(parts[0].split(":", 1)[0])
    return [p for p in pkgs if p not in installed]


def apt_install_command(missing):
    return ["apt-get", "install", "-y", "--no-install-recommends", *missing]


def ensure_apt():
    pkgs = apt_packages()
    if shutil.which("dpkg-query") is None:
        ui.warn("dpkg-query not found (not Debian?): not checking system packages; need: " + " ".join(pkgs))
        return
    missing = missing_apt_packages(pkgs)
    if not missing:
        return
    install = apt_install_command(missing)
    if os.geteuid() != 0:
        raise UsageError(
            "missing Debian packages: " + " ".join(missing) + "\n"
            "  install them as root, then re-run:\n"
            "    apt-get update && " + " ".join(install)
        )
    ui.info(f"installing {len(missing)} Debian package(s): {' '.join(missing)} ...")
    t0 = time.monotonic()
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    proc.run_step("apt-get update", ["apt-get", "update"], log_path("apt-update"), env=env)
    proc.run_step("apt-get install", install, log_path("apt-install"), env=env)
    still = missing_apt_packages(pkgs)
    if still:
        raise Failure("apt-get finished but these packages are still not installed: " + " ".join(still))
    ui.info(f"Debian packages installed ({time.monotonic() - t0:.0f} s)")


# --------------------------------------------------------------------------------------------- venv


def _base_python():
    if os.access("/usr/bin/python3", os.X_OK):
        return "/usr/bin/python3"
    found = shutil.which("python3")
    if not found:
        raise Failure("python3 not found: apt-get install python3 python3-venv")
    return found


def stamp_hash():
    h = hashlib.sha256()
    for p in (paths.REQUIREMENTS, paths.APT_LIST, paths.PYPROJECT):
        h.update(os.path.basename(p).encode() + b"\0")
        with open(p, "rb") as f:
            h.update(f.read())
        h.update(b"\0")
    h.update(os.path.realpath(paths.VENV_PYTHON).encode())
    return h.hexdigest()


def read_stamp():
    try:
        with open(paths.STAMP) as f:
            return json.load(f)
    except (OSError, ValueError):
        return {}


def _venv_usable():
    # exists() follows the symlink: false when the interpreter the venv was made from is gone.
    return os.path.exists(paths.VENV_PYTHON) and os.access(paths.VENV_PYTHON, os.X_OK)


def venv_ready():
    """The venv exists, its stamp is current and LCM's prefix is there: no set-up step is due."""
    stamp = read_stamp()
    try:
        return _venv_usable() and stamp.get("hash") == stamp_hash() and os.path.isdir(stamp.get("lcm_prefix") or "")
    except OSError:
        return False


def ensure_venv():
    """Make/refresh .venv when needed; return LCM's prefix (the venv's site-packages)."""
    if not os.path.isfile(paths.REQUIREMENTS):
        raise Failure(f"{paths.rel(paths.REQUIREMENTS)} is missing")
    stamp = read_stamp()
    if _venv_usable() and stamp.get("hash") == stamp_hash() and os.path.isdir(stamp.get("lcm_prefix") or ""):
        return stamp["lcm_prefix"]

    t0 = time.monotonic()
    if not _venv_usable():
        base = _base_python()
        ui.info(f"creating Python venv {paths.rel(paths.VENV)}/ ({base} -m venv) ...")
        args = [base, "-m", "venv"]
        if os.path.exists(paths.VENV):
            args.append("--clear")
        proc.run_step("creating the venv", args + [paths.VENV], log_path("venv"))
    with contextlib.suppress(OSError):
        os.remove(paths.STAMP)
    ui.info(f"installing Python packages into {paths.rel(paths.VENV)}/ (pip install -r requirements.txt) ...")
    env = dict(os.environ, PIP_NO_INPUT="1", PIP_DISABLE_PIP_VERSION_CHECK="1")
    proc.run_step(
        "pip install -r requirements.txt",
        [paths.VENV_PYTHON, "-m", "pip", "install", "-r", paths.REQUIREMENTS],
        log_path("pip"),
        env=env,
    )
    ui.info(f"installing the package asvctl editable (pip install -e {paths.rel(paths.TOOLS)}) ...")
    proc.run_step(
        "pip install -e tools",
        [paths.VENV_PYTHON, "-m", "pip", "install", "--no-build-isolation", "--no-deps", "-e", paths.TOOLS],
        log_path("pip-asvctl"),
        env=env,
    )
    status, out = proc.run([paths.VENV_PYTHON, "-c", _SITE_PACKAGES_CODE], capture_stdout=True)
    prefix = (out or "").strip()
    if status != 0 or not os.path.isdir(prefix):
        raise Failure("the venv has no usable lcm module (is lcm pinned in requirements.txt?)")
    with open(paths.STAMP, "w") as f:
        json.dump(
            {"hash": stamp_hash(), "lcm_prefix": prefix, "created": time.strftime("%Y-%m-%dT%H:%M:%S")}, f, indent=1
        )
        f.write("\n")
    ui.info(f"Python venv ready ({time.monotonic() - t0:.0f} s)")
    return prefix


# ---------------------------------------------------------------------------------------- ensure()


@contextlib.contextmanager
def _setup_lock():
    """Serialise set-up/build between concurrent ./asv runs (not held while tests/sims run)."""
    os.makedirs(paths.STATE, exist_ok=True)
    with open(os.path.join(paths.STATE, "setup.lock"), "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            ui.info("waiting for another ./asv set-up/build to finish ...")
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


class Env:
    """What ensure() found: passed to commands."""

    def __init__(self, lcm_prefix):
        self.lcm_prefix = lcm_prefix

    def child_env(self, extra=None):
        """Environment for asv_sim, tests and tools: ASV_* variables, build/bin and .venv/bin on PATH."""
        env = dict(os.environ)
        env.update(
            ASV_ROOT=paths.ROOT,
            ASV_BUILD_DIR=paths.BUILD,
            ASV_BIN_DIR=paths.BIN,
            ASV_VENV=paths.VENV,
            ASV_LCM_PREFIX=self.lcm_prefix,
        )
        env["PATH"] = os.pathsep.join([paths.BIN, os.path.join(paths.VENV, "bin"), env.get("PATH", "")])
        if extra:
            env.update(extra)
        return env


def write_lcmgen_pth(prefix):
    """The venv's import path gets build/lcmgen (the generated package `asv`) through a .pth file
    in its site-packages `prefix`; rewritten only when its content differs. The directory is made
    too: python adds a .pth's directory only when it exists at start-up, and a launcher that builds
    the types imports them in the same process afterwards."""
    os.makedirs(paths.LCMGEN, exist_ok=True)
    pth = os.path.join(prefix, paths.LCMGEN_PTH)
    want = paths.LCMGEN + "\n"
    try:
        with open(pth) as f:
            if f.read() == want:
                return pth
    except OSError:
        pass
    tmp = pth + f".tmp{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(want)
    os.replace(tmp, pth)
    return pth


def ensure_setup():
    """Stage 1 of ./asv: apt + venv (+ the editable package) under the set-up lock, when due; then
    the .pth of build/lcmgen (before the venv's python starts). Returns the LCM prefix."""
    if venv_ready():  # no lock: joining a running set never waits for another terminal's build
        prefix = read_stamp()["lcm_prefix"]
    else:
        with _setup_lock():
            ensure_apt()
            prefix = ensure_venv()
    write_lcmgen_pth(prefix)
    return prefix


def ensure(build=True):
    """apt + venv (+ configure + build + the .pth of build/lcmgen); returns an Env."""
    from . import cmake_build

    with _setup_lock():
        ensure_apt()
        prefix = ensure_venv()
        if build:
            cmake_build.configure(prefix)
            cmake_build.build()
            write_lcmgen_pth(prefix)
    return Env(prefix)
