"""asvctl: the ./asv launcher and the project's Python tools, one package (tools/pyproject.toml).

Stage 1 of ./asv (docs/setup.md) runs on the standard-library python3 and uses only cli, errors,
ui, paths, proc and setup_env; every other module runs in .venv (stage 2) and may use lcm, numpy,
psutil and the generated LCM types (package `asv`, after the build).

Layout:
  cli.py              argparse front end, exit-status mapping, the re-execution into .venv
  errors.py           UsageError (exit 2), Failure (exit 1), Interrupted (exit 130)
  ui.py               progress/warning lines on stderr
  paths.py            repository paths (root, build/, .venv/, out/, ...), module_cmd()
  proc.py             running children: own process group, SIGINT/SIGTERM forwarding, captured logs
  procstat.py         the one liveness check and the one way to stop a process group (psutil)
  setup_env.py        apt packages (apt-packages.txt), the .venv, its stamp, the .pth of build/lcmgen
  cmake_build.py      configure (when needed) + build
  netns.py            private network namespaces (ip netns, unshare -rn), setns through ctypes
  runs.py             run files of running sets, selecting and joining one
  commands/           one module per subcommand, discovered automatically (see commands/__init__.py)
  lcm_tools/          programs that speak LCM inside a set's namespace (python -m asvctl.lcm_tools.X)
  fault_metrics.py, trace_properties.py, plot_trace.py, regen_golden.py: analysis programs
  api.py              the Python API for notebooks: asvctl.sim, asvctl.read_log, asvctl.experiment
  experiments/        the thesis's experiments (./asv experiment, docs/reproduction.md)
"""

_API = ("sim", "read_log", "experiment")


def __getattr__(name):
    # stage 1 imports this package on the standard library alone: the API (pandas) loads on first use
    if name in _API:
        from . import api  # noqa: PLC0415

        return getattr(api, name)
    raise AttributeError(f"module 'asvctl' has no attribute {name!r}")
