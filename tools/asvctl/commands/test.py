"""./asv test: set-up + build, GoogleTest via ctest, then pytest tests/e2e; one summed result line."""

import glob
import os
import xml.etree.ElementTree as ET

from .. import paths, proc, setup_env, ui

NAME = "test"
ORDER = 40
HELP = "run the GoogleTest (ctest) and pytest (tests/unit, tests/e2e) suites"
DESCRIPTION = """\
Set up and build, then run `ctest --test-dir build --output-on-failure`,
`.venv/bin/python -m pytest tests/unit -q` and `.venv/bin/python -m pytest tests/e2e -q`, and print
`N passed, N failed` over all three (counted from JUnit XML written to build/test-results/). Exit
status 1 when a suite failed.

--fast skips tests labelled/marked `slow` (ctest -LE slow, pytest -m "not slow") and sets
ASV_FAST=1 for the tests. Tests get ASV_ROOT, ASV_BUILD_DIR, ASV_BIN_DIR, ASV_VENV, ASV_LCM_PREFIX,
build/bin and .venv/bin first on PATH (the generated Python types come from the build's .pth file)."""

RESULTS = os.path.join(paths.BUILD, "test-results")
CTEST_TIMEOUT = 600  # seconds per test unless the test sets its own TIMEOUT


def add_arguments(p):
    p.add_argument("-k", metavar="EXPR", dest="k", help="pytest -k expression (selects e2e tests)")
    p.add_argument("--fast", action="store_true", help="skip tests labelled/marked slow; ASV_FAST=1")


def _e2e_test_files():
    files = []
    for pat in ("test_*.py", "*_test.py"):
        files += glob.glob(os.path.join(paths.TESTS_E2E, "**", pat), recursive=True)
    return sorted(set(files))


def _ctest_counts(xml_path):
    """(passed, failed, skipped) from ctest's --output-junit file, or None."""
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError):
        return None
    passed = failed = skipped = 0
    for case in root.iter("testcase"):
        st = case.get("status")
        if st == "run":
            passed += 1
        elif st == "fail":
            failed += 1
        else:
            skipped += 1
    return passed, failed, skipped


def _pytest_counts(xml_path):
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError):
        return None
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    passed = failed = skipped = 0
    for s in suites:
        tests, fails, errs, skips = (int(s.get(k, 0)) for k in ("tests", "failures", "errors", "skipped"))
        failed += fails + errs
        skipped += skips
        passed += tests - fails - errs - skips
    return passed, failed, skipped


def run(args):
    env = setup_env.ensure()
    extra = {"ASV_FAST": "1"} if args.fast else None
    child_env = env.child_env(extra)
    os.makedirs(RESULTS, exist_ok=True)
    total_pass = total_fail = 0
    ok = True
    lines = []

    # --- GoogleTest through ctest
    ctest_xml = os.path.join(RESULTS, "ctest.xml")
    if os.path.exists(ctest_xml):
        os.remove(ctest_xml)
    cmd = [
        "ctest",
        "--test-dir",
        paths.BUILD,
        "--output-on-failure",
        "-j",
        str(os.cpu_count() or 2),
        "--timeout",
        str(CTEST_TIMEOUT),
        "--output-junit",
        ctest_xml,
    ]
    if args.fast:
        cmd += ["-LE", "slow"]
    ui.info("running GoogleTest suite (ctest) ...")
    status = proc.run(cmd, env=child_env, cwd=paths.ROOT)
    counts = _ctest_counts(ctest_xml)
    if counts is None:
        counts = (0, 1 if status != 0 else 0, 0)
        if status != 0:
            lines.append(f"ctest: failed ({proc.describe_status(status)}) without a result file")
    if status != 0:
        ok = False
    total_pass += counts[0]
    total_fail += counts[1]
    lines.insert(0, f"ctest: {counts[0]} passed, {counts[1]} failed, {counts[2]} skipped")

    # --- pytest tests/unit (the launcher's pure parts: no root, no namespace, no binaries); a call
    # of its own: each suite has a conftest.py of its own, imported as `conftest`
    unit_xml = os.path.join(RESULTS, "pytest-unit.xml")
    if os.path.exists(unit_xml):
        os.remove(unit_xml)
    cmd = [paths.VENV_PYTHON, "-m", "pytest", paths.TESTS_UNIT, "-q", f"--junitxml={unit_xml}"]
    if args.k:
        cmd += ["-k", args.k]
    ui.info("running unit tests (pytest tests/unit) ...")
    status = proc.run(cmd, env=child_env, cwd=paths.ROOT)
    counts = _pytest_counts(unit_xml) or (0, 1 if status not in (0, 5) else 0, 0)
    if status not in (0, 5):  # 5: -k selected none
        ok = False
    total_pass += counts[0]
    total_fail += counts[1]
    lines.append(f"pytest tests/unit: {counts[0]} passed, {counts[1]} failed, {counts[2]} skipped")

    # --- pytest tests/e2e
    py_xml = os.path.join(RESULTS, "pytest-e2e.xml")
    if os.path.exists(py_xml):
        os.remove(py_xml)
    files = _e2e_test_files()
    cmd = [paths.VENV_PYTHON, "-m", "pytest", paths.TESTS_E2E, "-q", f"--junitxml={py_xml}"]
    if args.k:
        cmd += ["-k", args.k]
    if args.fast:
        cmd += ["-m", "not slow"]
    ui.info("running e2e suite (pytest tests/e2e) ...")
    status = proc.run(cmd, env=child_env, cwd=paths.ROOT)
    counts = _pytest_counts(py_xml) or (0, 0, 0)
    usage_error = False
    if status == 5 and not files:
        lines.append("pytest: no test files in tests/e2e yet")
    else:
        lines.append(f"pytest: {counts[0]} passed, {counts[1]} failed, {counts[2]} skipped")
        if status != 0:
            ok = False
            if status == 5:
                lines.append("pytest: no tests collected (exit 5) although tests/e2e has test files")
            elif status == 4:
                usage_error = True
                lines.append("pytest: usage error (exit 4), e.g. a bad -k expression")
            elif counts[1] == 0:
                counts = (counts[0], 1, counts[2])
                lines.append(f"pytest: {proc.describe_status(status)} without a recorded failure")
    total_pass += counts[0]
    total_fail += counts[1]

    for l in lines:
        print(l)
    print(f"{total_pass} passed, {total_fail} failed", flush=True)
    if usage_error and total_fail == 0:
        return 2
    return 0 if ok else 1
