"""Subcommand registry.

Every module in this package that defines NAME is a subcommand of ./asv; nothing else needs to
change to add one. A module defines:

  NAME = "up"                  # the subcommand
  HELP = "one line for ./asv --help"
  DESCRIPTION = "longer text for ./asv up --help" (optional; defaults to HELP)
  ORDER = 50                   # position in ./asv --help (optional; then sorted by NAME)
  PASSTHROUGH = False          # True: unknown options are passed on in args.extra (e.g. to asv_sim)
  def add_arguments(parser): ...   # argparse options of the subcommand
  def run(args) -> int: ...        # the exit status (0/1/2/130) or raise errors.Failure/UsageError

run() typically starts with `env = setup_env.ensure()` (set-up + build; returns setup_env.Env, whose
child_env() gives the environment for children) and runs children with proc.run(), which forwards
Ctrl-C and raises errors.Interrupted (exit 130).
"""

import importlib
import pkgutil


def discover():
    mods = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if getattr(mod, "NAME", None):
            mods.append(mod)
    mods.sort(key=lambda m: (getattr(m, "ORDER", 100), m.NAME))
    return mods
