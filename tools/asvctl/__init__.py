"""asvctl: the Python part of the ./asv launcher (standard library only).

Layout:
  cli.py          argparse front end, exit-status mapping
  errors.py       UsageError (exit 2), Failure (exit 1), Interrupted (exit 130)
  ui.py           progress/warning lines on stderr
  paths.py        repository paths (root, build/, .venv/, out/, ...)
  proc.py         running children: own process group, SIGINT/SIGTERM forwarding, captured logs
  setup_env.py    apt packages (apt-packages.txt), the .venv and its stamp
  cmake_build.py  configure (when needed) + build
  commands/       one module per subcommand, discovered automatically (see commands/__init__.py)
"""
