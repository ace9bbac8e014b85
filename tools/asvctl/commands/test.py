"""./asv test: set-up + build, GoogleTest via ctest, then pytest tests/e2e; one summed result line."""

import glob
import json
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

Three tiers. The default skips tests labelled (ctest) or marked (pytest) `heavy`: long matrices and
soaks. --fast also skips those labelled/marked `slow` (under about 5 minutes here) and sets
ASV_FAST=1 for the tests; --heavy runs everything. The markers are declared in pytest.ini. The run
ends with the time spent in each test module (gtest executable, pytest file), longest first.
Tests get ASV_ROOT, ASV_BUILD_DIR, ASV_BIN_DIR, ASV_VENV, ASV_LCM_PREFIX, build/bin and .venv/bin
first on PATH (the generated Python types come from the build's .pth file)."""

RESULTS = os.path.join(paths.BUILD, "test-results")
CTEST_TIMEOUT = 600  # seconds per test unless the test sets its own TIMEOUT


def add_arguments(p):
    p.add_argument("-k", metavar="EXPR", dest="k", help="pytest -k expression (selects e2e tests)")
    tier = p.add_mutually_exclusive_group()
    tier.add_argument("--fast", action="store_true", help="the quick tier: also skip tests labelled/marked slow")
    tier.add_argument("--heavy", action="store_true", help="also run tests labelled/marked heavy (soaks, matrices)")


# ctest label expression (-LE) and pytest marker expression (-m) of each tier
TIERS = {
    "fast": ("slow|heavy", "not slow and not heavy"),
    "default": ("heavy", "not heavy"),
    "heavy": (None, None),
}


def _tier(args):
    return "fast" if args.fast else "heavy" if args.heavy else "default"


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


def _ctest_modules(env):
    """ctest test name -> the gtest executable that runs it (from ctest --show-only=json-v1)."""
    status, out = proc.run(["ctest", "--test-dir", paths.BUILD, "--show-only=json-v1"], env=env, capture_stdout=True)
    if status != 0:
        return {}
    try:
        tests = json.loads(out).get("tests", [])
    except ValueError:
        return {}
    return {t.get("name"): os.path.basename((t.get("command") or ["?"])[0]) for t in tests}


def _module_times(xml_path, module_of):
    """{module: (tests, seconds)} from a JUnit file; module_of(testcase element) names the module."""
    try:
        root = ET.parse(xml_path).getroot()
    except (OSError, ET.ParseError):
        return {}
    times = {}
    for case in root.iter("testcase"):
        m = module_of(case)
        n, t = times.get(m, (0, 0.0))
        try:
            dt = float(case.get("time") or 0.0)
        except ValueError:
            dt = 0.0
        times[m] = (n + 1, t + dt)
    return times


def _pytest_module(case):
    """tests/e2e/test_x.py from a pytest testcase's classname (tests.e2e.test_x[.Class])."""
    parts = (case.get("classname") or "?").split(".")
    for i in range(len(parts), 0, -1):
        cand = os.path.join(paths.ROOT, *parts[:i]) + ".py"
        if os.path.exists(cand):
            return paths.rel(cand)
    return ".".join(parts)


def _print_module_times(times):
    if not times:
        return
    width = max(len(m) for m in times)
    print("time per test module (longest first):")
    for m, (n, t) in sorted(times.items(), key=lambda kv: -kv[1][1]):
        print(f"  {m:<{width}}  {n:4d} tests  {t:8.1f} s")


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
    tier = _tier(args)
    ctest_exclude, pytest_markers = TIERS[tier]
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
    if ctest_exclude:
        cmd += ["-LE", ctest_exclude]
    ui.info(f"running GoogleTest suite (ctest, {tier} tier) ...")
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
    if pytest_markers:
        cmd += ["-m", pytest_markers]
    ui.info(f"running e2e suite (pytest tests/e2e, {tier} tier) ...")
    status = proc.run(cmd, env=child_env, cwd=paths.ROOT)
    counts = _pytest_counts(py_xml) or (0, 0, 0)
    usage_error = False
    if status == 5 and not files:
        lines.append("pytest: no test files in tests/e2e yet")
    else:
        lines.append(f"pytest tests/e2e: {counts[0]} passed, {counts[1]} failed, {counts[2]} skipped")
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

    modules = _ctest_modules(child_env)
    times = _module_times(ctest_xml, lambda c: modules.get(c.get("name"), "ctest"))
    times.update(_module_times(unit_xml, _pytest_module))
    times.update(_module_times(py_xml, _pytest_module))
    _print_module_times(times)
    for l in lines:
        print(l)
    print(f"{total_pass} passed, {total_fail} failed", flush=True)
    if usage_error and total_fail == 0:
        return 2
    return 0 if ok else 1
