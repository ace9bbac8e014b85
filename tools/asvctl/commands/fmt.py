"""./asv fmt: format and lint the tree (clang-format for C++, ruff for Python)."""

import os
import re
import shutil

from .. import paths, proc, setup_env, ui
from ..errors import Failure

NAME = "fmt"
ORDER = 45
HELP = "format C++ (clang-format) and Python (ruff); --check only reports"
DESCRIPTION = """\
Without options: format every C++ file (`clang-format -i`, the repository's .clang-format) and
every Python file (`ruff format`), then fix what ruff's linter can fix (`ruff check --fix`) and
list what it cannot. With --check nothing is changed: the files that would be reformatted and the
lint findings are listed, and the exit status is 1 when there is any. Files are those git knows
(tracked, or new and not ignored); build/, .venv/ and out/ are never touched. Versions are pinned:
clang-format 14 (Debian 12's package `clang-format`), ruff from requirements.txt. The commit that
formatted the whole tree is listed in .git-blame-ignore-revs (`git config blame.ignoreRevsFile
.git-blame-ignore-revs` makes `git blame` skip it)."""

CLANG_FORMAT_MAJOR = "14"
CPP_SUFFIXES = (".cpp", ".hpp", ".h", ".cc")


def add_arguments(p):
    p.add_argument("--check", action="store_true", help="change nothing; exit 1 if anything would change")


def _git_files():
    status, out = proc.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=paths.ROOT, capture_stdout=True
    )
    if status != 0:
        raise Failure("git ls-files failed: ./asv fmt needs the repository's git checkout")
    return sorted({f for f in out.split("\0") if f and os.path.isfile(os.path.join(paths.ROOT, f))})


def _clang_format():
    exe = shutil.which("clang-format")
    if not exe:
        raise Failure("clang-format not found (Debian 12: apt-get install clang-format)")
    status, out = proc.run([exe, "--version"], capture_stdout=True)
    m = re.search(r"version (\d+)\.", out or "")
    if not m or m.group(1) != CLANG_FORMAT_MAJOR:
        ui.warn(
            f"clang-format {m.group(1) if m else '?'} found; the tree is formatted with clang-format "
            f"{CLANG_FORMAT_MAJOR} (Debian 12): results may differ"
        )
    return exe


def run(args):
    setup_env.ensure(build=False)
    ruff = os.path.join(paths.VENV, "bin", "ruff")
    if not os.path.exists(ruff):
        raise Failure(f"{paths.rel(ruff)} missing: requirements.txt pins ruff; run ./asv setup")
    files = _git_files()
    cpp = [f for f in files if f.endswith(CPP_SUFFIXES)]
    clang = _clang_format()
    findings = 0

    if args.check:
        status = proc.run([clang, "--dry-run", "-Werror", *cpp], cwd=paths.ROOT) if cpp else 0
        if status != 0:
            findings += 1
            ui.warn("clang-format: the files above are not formatted (./asv fmt fixes them)")
        if proc.run([ruff, "format", "--check", "."], cwd=paths.ROOT) != 0:
            findings += 1
            ui.warn("ruff format: the files above are not formatted (./asv fmt fixes them)")
        if proc.run([ruff, "check", "."], cwd=paths.ROOT) != 0:
            findings += 1
        ui.info(
            f"fmt --check: {len(cpp)} C++ files, Python by ruff: " + ("clean" if not findings else "findings above")
        )
        return 1 if findings else 0

    if cpp and proc.run([clang, "-i", *cpp], cwd=paths.ROOT) != 0:
        raise Failure("clang-format -i failed (see above)")
    if proc.run([ruff, "format", "."], cwd=paths.ROOT) != 0:
        raise Failure("ruff format failed (see above)")
    if proc.run([ruff, "check", "--fix", "."], cwd=paths.ROOT) != 0:
        ui.warn("ruff check: the findings above need a hand")
        return 1
    ui.info(f"fmt: {len(cpp)} C++ files and the Python files formatted; lint clean")
    return 0
