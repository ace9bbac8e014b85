"""./asv reliability: the fault matrix (docs/fault_tolerance.md) -> docs/reliability.md."""

import datetime
import os
import shlex
import sys
import time

from .. import paths, runs, setup_env
from ..errors import UsageError
from ..reliability import hostile
from ..reliability.evaluation import Metrics
from ..reliability.matrix import write_json
from ..reliability.report import goal_rows, write_report
from ..reliability.runner import DEFAULT_REPORT, OUT_DIR, run_fuzz, run_matrix, run_realtime

NAME = "reliability"
ORDER = 45
HELP = "run the fault matrix (in-process and realtime) and write docs/reliability.md"
DESCRIPTION = """\
Set up and build (--no-build: use build/ as it is), then run the fault matrix of
docs/fault_tolerance.md and write the reliability report (default docs/reliability.md):

1. in-process (build/bin/asv_sim, deterministic): every fault kind -- kill (automatic restart),
   freeze + thaw, delay above (30 ms) and below (5 ms) the miss limit at dt 10 ms, drop above (0.5)
   and below (0.02) with a seed, garble -- on every leg 1..6, injected once in the middle of a
   support phase and once in the middle of a transfer phase of that leg (the phases are read from
   a fault-free run's trace), in both gaits (wave: vx 0.5 m/s straight; FTL: speed 0.5 m/s),
   with "auto_resume": true. The scenario files are written to out/reliability/. Then the leg bus's faults
   (docs/legbus.md "Faults": can-silence, can-stuck, can-corrupt, can-stale, can-babble, can-busoff) through
   `asv_sim --leg-bus`, both gaits, every leg (--quick: leg 3), in out/reliability/can/ (--no-can skips them).
2. realtime (skipped with --no-realtime): a few runs of each kind through
   `./asv up --scenario F --allow-fault-injection --log L`, a fuzz run of
   asvctl.lcm_tools.fuzz against a standing set (HEARTBEAT counters before and after), and (unless --no-can)
   each leg-bus fault kind once through `./asv up --lockstep --leg-bus` on leg 3 (without --quick also leg 2),
   in out/reliability/can_set/ (asvctl.reliability.can_faults_set).

Each run's log is measured by asvctl.fault_metrics (the venv's python). One line per run; a
summary at the end. Goals (docs/fault_tolerance.md): detection within 3 ticks at 100 Hz (drop: of the first run of
missed states that makes a fault), zero healthy-foot slip (< 1e-6 m), drag of a failed supporting
foot <= the body's stopping distance from the moment of the fault, recovery within 2 s of the
restarted process starting (thaw/clear for the other kinds), below the threshold no fault, no false
fault, walking resumed, and in FTL after the resume following feet within 1 mm of the leading
feet's footholds.

--runs N: N injection moments per (kind, leg, phase, gait), spread over the phase (and a different
drop seed each), and N realtime runs per kind. --quick: legs 1 and 3 only and fewer realtime runs
and fuzz messages.

--soak S (e.g. 300): only the trust figures: supervisor restarts (asv_sim, both gaits, three moments; ./asv up
--lockstep, both gaits), a recorder kill -9 with its resume in a new file part, and an S-second soak (a
fault every 60 s, or every S/7.5 s for a short soak, cycling kinds and legs; RSS, fds, CPU every 10 s),
into the section "Supervisor restart, recordings that survive, soak" of the report.

--plant mujoco: instead of the matrix, its faults that hold a leg (kill, delay 30 ms, drop 0.5, garble) with
the physical plant (asv_sim --plant mujoco, docs/dynamics.md): from each log's PLANT_STATE which foot slides when the
held leg conflicts with the moving body, how far, and the body's tilt (tipping), into the section "The physical
plant" of the report (asvctl.reliability.plant). Its figures are measurements, not goals: exit 0 when every run ran.

exit status: 0 every goal met, 1 a goal missed (or a run failed), 2 bad options, 130 Ctrl-C."""


def add_arguments(p):
    p.add_argument(
        "--runs",
        type=int,
        default=1,
        metavar="N",
        help="injection moments per matrix cell and realtime runs per kind (default 1)",
    )
    p.add_argument("--out", metavar="F.md", default=DEFAULT_REPORT, help="the report (default docs/reliability.md)")
    p.add_argument("--quick", action="store_true", help="legs 1 and 3 only; fewer realtime runs and fuzz messages")
    p.add_argument("--no-realtime", action="store_true", help="in-process runs only (no ./asv up, no fuzz run)")
    p.add_argument("--no-build", action="store_true", help="use build/ as it is (no set-up or build)")
    p.add_argument(
        "--no-can",
        action="store_true",
        help="skip the leg bus's faults (asv_sim --leg-bus, and ./asv up --lockstep --leg-bus; docs/legbus.md "
        "\"Faults\")",
    )
    p.add_argument(
        "--keep-logs",
        action="store_true",
        help="keep every run's log in out/reliability/logs (default: those of the first 2 runs per kind "
        "and gait that missed a goal)",
    )
    p.add_argument(
        "--soak",
        type=float,
        default=None,
        metavar="S",
        help="instead of the matrix: the supervisor restart (in process and in the set), the recorder kill, and an "
        "S-second soak of the lockstep set with a fault every minute (asvctl.reliability.soak; bench/soak.py runs the "
        "hour); replaces their section of the report",
    )
    p.add_argument(
        "--plant",
        choices=("kinematic", "mujoco"),
        default="kinematic",
        help="mujoco: instead of the matrix, its faults that hold a leg with the physical plant (asv_sim --plant "
        "mujoco): which foot slides, how far, the tilt (asvctl.reliability.plant); replaces their section of the "
        "report",
    )
    p.add_argument(
        "--fuzz-count",
        type=int,
        default=None,
        metavar="N",
        help="malformed messages of the fuzz run (default 100000, --quick 20000)",
    )


def run_soak(args):
    """--soak S: the supervisor restart, the recorder kill and an S-second soak (asvctl.reliability.trust);
    their section of the report is replaced (or appended), the rest of it kept."""
    from ..reliability import trust

    if not 60 <= args.soak <= 86400:
        raise UsageError(f"--soak must be 60 .. 86400 seconds, not {args.soak:g}")
    if os.geteuid() != 0:
        raise UsageError("--soak runs the process set in named network namespaces: run it as root")
    env = runs.quick_env() if args.no_build else setup_env.ensure()
    t0 = time.monotonic()
    data = trust.measure(args.soak, os.path.join(OUT_DIR, "trust"), env.child_env())
    trust.splice(args.out, trust.section(data))
    goals = trust.goals(data)
    for g, ok, m in goals:
        print(f"  {'PASS' if ok else 'MISS'}  {g}: {m}")
    print(
        f"report: {paths.rel(os.path.abspath(args.out))} (section \"{trust.HEADING[3:]}\"); {time.monotonic() - t0:.0f} s"
    )
    return 0 if all(ok for _, ok, _ in goals) else 1


def run_plant(args):
    """--plant mujoco: the faults that hold a leg, with the physical plant (asvctl.reliability.plant); their section
    of the report is replaced (or appended), the rest of it kept."""
    from ..reliability import plant

    env = runs.quick_env() if args.no_build else setup_env.ensure()
    t0 = time.monotonic()
    argv = "./asv reliability" + "".join(" " + shlex.quote(a) for a in sys.argv[2:])
    date = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    work = os.path.join(OUT_DIR, "plant")
    data = plant.run_matrix(args, env.child_env(), work)
    write_json(os.path.join(work, "results.json"), data)
    plant.persist(data, argv, date)
    plant.splice(args.out, plant.section(data, argv, date))
    tipped = sum(1 for r in data["runs"] if r["tipped"])
    print(
        f"reliability --plant mujoco: {len(data['runs'])} runs, {tipped} tipped; report: "
        f"{paths.rel(os.path.abspath(args.out))} (section \"{plant.HEADING[3:]}\"); {time.monotonic() - t0:.0f} s"
    )
    return 0


def run(args):
    if args.soak is not None:
        return run_soak(args)
    if args.plant == "mujoco":
        return run_plant(args)
    if args.runs < 1:
        raise UsageError("--runs must be >= 1")
    argv = "./asv reliability" + "".join(" " + shlex.quote(a) for a in sys.argv[2:])
    started = datetime.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    t0 = time.monotonic()
    if args.no_build or os.environ.get("ASV_UP_NO_BUILD") == "1":
        env = runs.quick_env()
    else:
        env = setup_env.ensure()
    child = env.child_env()
    work = OUT_DIR
    os.makedirs(os.path.join(work, "logs"), exist_ok=True)
    metrics = Metrics(child)
    try:
        results_sim = run_matrix(args, child, metrics, work)
        results_can = None
        if not args.no_can:  # the CAN kinds on the leg bus, in process: one leg per kind with --quick
            from ..reliability import can_faults

            legs = (3,) if args.quick else (1, 2, 3, 4, 5, 6)
            results_can = can_faults.run_matrix(
                os.path.join(paths.BIN, "asv_sim"),
                os.path.join(work, "can"),
                legs=legs,
                progress=lambda r: print(
                    f"  leg bus {r['kind']} {r['gait']} leg {r.get('leg')}: "
                    + ("ok" if not r["miss"] else "MISS " + "; ".join(r["miss"])),
                    flush=True,
                ),
            )
        results_rt, fuzz, results_can_set, hostile_res = None, None, None, None
        if not args.no_realtime:
            results_rt = run_realtime(args, child, metrics, work)
            if results_rt is not None:
                fuzz = run_fuzz(args, child, work)
                hostile_res = hostile.run(args, child, work)  # well-formed hostile input (docs/security.md)
            if not args.no_can:  # the CAN kinds in the process set (lockstep): one leg per kind with --quick
                from ..reliability import can_faults_set

                results_can_set = []
                for leg in (3,) if args.quick else (2, 3):
                    results_can_set += can_faults_set.run_matrix(
                        os.path.join(paths.ROOT, "asv"),
                        os.path.join(work, "can_set"),
                        leg=leg,
                        env=child,
                        progress=lambda r: print(
                            f"  leg bus in the set {r['kind']} leg {r['leg']}: "
                            + ("ok" if not r["miss"] else "MISS " + "; ".join(r["miss"])),
                            flush=True,
                        ),
                    )
    finally:
        metrics.close()
    allr = results_sim + (results_rt or [])
    # the goals per clock: in process (deterministic) and realtime (this machine's timing)
    goals = [("in-process: " + g, ok, m) for g, ok, m in goal_rows(results_sim)]
    if results_can is not None:
        from ..reliability import can_faults

        goals += can_faults.goal_rows(results_can)
    if results_can_set is not None:
        from ..reliability import can_faults_set

        goals += can_faults_set.goal_rows(results_can_set)
    if results_rt:
        goals += [("realtime: " + g, ok, m) for g, ok, m in goal_rows(results_rt)]
    if fuzz and "figures" in fuzz:
        goals.append(
            (
                "fuzzing: no crash",
                not fuzz["crashes"] and fuzz.get("fuzz_exit") == 0,
                f"{fuzz.get('fuzz', {}).get('count')} messages, crashes {len(fuzz['crashes'])}",
            )
        )
    elif fuzz and fuzz.get("error"):
        goals.append(("fuzzing: no crash", False, fuzz["error"]))
    goals += hostile.goal_rows(hostile_res)
    write_json(
        os.path.join(work, "results.json"),
        {
            "sim": results_sim,
            "realtime": results_rt,
            "fuzz": fuzz,
            "hostile": hostile_res,
            "leg_bus": results_can,
            "leg_bus_set": results_can_set,
        },
    )
    write_report(
        args.out,
        args,
        argv,
        started,
        results_sim,
        results_rt,
        fuzz,
        goals,
        time.monotonic() - t0,
        results_can,
        results_can_set,
    )
    missed = [g for g in goals if not g[1]]
    nmiss = sum(1 for r in allr + (results_can or []) + (results_can_set or []) if r["miss"])
    print(
        f"reliability: {len(results_sim)} in-process runs"
        + (f", {len(results_can)} with the leg bus" if results_can is not None else "")
        + (f", {len(results_rt)} realtime runs" if results_rt is not None else ", realtime skipped")
        + (f", fuzz {fuzz.get('fuzz', {}).get('count')} messages" if fuzz and 'figures' in fuzz else "")
        + f"; {nmiss} runs missed a goal; {time.monotonic() - t0:.0f} s"
    )
    for g, ok, m in goals:
        print(f"  {'PASS' if ok else 'MISS'}  {g}: {m}")
    print(
        f"report: {paths.rel(os.path.abspath(args.out))}; scenarios and results.json: {paths.rel(work)}/"
        + ("; logs of missed runs: " + paths.rel(os.path.join(work, 'logs')) + "/" if nmiss else "")
    )
    return 1 if missed else 0
