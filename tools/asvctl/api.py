"""A Python API for notebooks (the launcher's package, exported as asvctl.sim, asvctl.read_log and
asvctl.experiment):

    import asvctl
    trace, summary = asvctl.sim("scenarios/ftl_gentle_turn.json")              # pandas DataFrame, dict
    trace, summary = asvctl.sim({"gait": "ftl", "dt": 0.01, "duration": 30,
                                 "commands": [{"t": 0, "speed": 0.5, "heading": 0.05}]}, metrics=True)
    trace, summary = asvctl.sim("scenarios/mission.json", working_volume="full")  # a scenario key changed
    msgs = asvctl.read_log("out/live_mission.lcmlog")                         # {channel: DataFrame}
    table = asvctl.experiment.turning(quick=True)                             # one row per run

sim() runs build/bin/asv_sim (the same engine as ./asv sim) on a file or a scenario dict and returns the
trace (docs/trace_format.md: one row per tick) and the summary of the run's metadata; read_log() decodes an
LCM event log with the generated types; experiment.turning() and experiment.envelope_dt() are the
experiments of docs/reproduction.md (asvctl.experiments.experiments)."""

import json
import os
import subprocess
import tempfile

from .errors import Failure, UsageError


def _scenario_text(path_or_dict, overrides):
    if isinstance(path_or_dict, dict):
        sc = dict(path_or_dict)
    elif isinstance(path_or_dict, (str, os.PathLike)):
        p = os.fspath(path_or_dict)
        if not os.path.isfile(p):
            raise UsageError(f"scenario not found: {p}")
        if not overrides:
            return None, p
        try:
            with open(p) as f:
                sc = json.load(f)
        except (OSError, ValueError) as e:
            raise UsageError(f"{p}: cannot read the scenario: {e}") from None
        sc.setdefault("name", os.path.splitext(os.path.basename(p))[0])
    else:
        raise UsageError(f"sim(): expected a scenario file path or dict, got {type(path_or_dict).__name__}")
    sc.update(overrides)
    return json.dumps(sc, allow_nan=False), None


def sim(path_or_dict, log=None, metrics=False, engine="inproc", timeout=3600, **scenario_keys):
    """Run a scenario (a file path or a dict; keyword arguments other than log/metrics/engine/timeout
    replace keys of the scenario, e.g. working_volume="full", dt=0.005) through build/bin/asv_sim.

    Returns (trace, summary): trace is a pandas DataFrame of the trace CSV (docs/trace_format.md),
    summary the dict of the run's summary (distance, yaw_change, min_margin, ...) plus "complete", "exit"
    and, with metrics=True, "metrics" (the metrics sink's figures, docs/reproduction.md). log=PATH also
    writes an LCM event log there. A scenario error raises UsageError with asv_sim's message."""
    import pandas as pd  # noqa: PLC0415

    from .experiments import runner  # noqa: PLC0415

    binary = runner.sim_binary()
    if not os.access(binary, os.X_OK):
        raise Failure(f"{binary} is missing: run ./asv build")
    text, path = _scenario_text(path_or_dict, scenario_keys)
    with tempfile.TemporaryDirectory(prefix="asv-api-") as tmp:
        if path is None:
            path = os.path.join(tmp, "scenario.json")
            with open(path, "w") as f:
                f.write(text)
        trace = os.path.join(tmp, "trace.csv")
        cmd = [binary, path, "--trace", trace, "--quiet", "--engine", engine]
        if log:
            cmd += ["--log", os.fspath(log)]
        if metrics:
            cmd += ["--metrics", os.path.join(tmp, "metrics.json")]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        if r.returncode == 2:
            raise UsageError(r.stderr.strip() or f"asv_sim refused {path}")
        if not os.path.exists(trace + ".json"):
            raise Failure(f"asv_sim ended with exit {r.returncode} and no trace: {r.stderr.strip()[-500:]}")
        df = pd.read_csv(trace)
        with open(trace + ".json") as f:
            meta = json.load(f)
        summary = dict(meta.get("summary") or {})
        summary["complete"] = bool(meta.get("complete"))
        summary["exit"] = r.returncode
        summary["scenario"] = meta.get("scenario")
        if metrics:
            with open(os.path.join(tmp, "metrics.json")) as f:
                summary["metrics"] = json.load(f)
    return df, summary


def _flatten(prefix, v, out):
    if isinstance(v, list):
        for i, x in enumerate(v):
            _flatten(f"{prefix}_{i}", x, out)
    else:
        out[prefix] = v


def read_log(path, channels=None):
    """An LCM event log's messages by channel: {channel: DataFrame}, one row per message in log order,
    columns _log_utime [us] and the message's fields (arrays flattened as field_0, field_0_1, ...; text
    arrays as strings). Messages that do not decode are left out (count them with ./asv log export).
    channels: only these channel names."""
    import pandas as pd  # noqa: PLC0415

    if not os.path.isfile(path):
        raise UsageError(f"log not found: {path}")
    import lcm  # noqa: PLC0415

    from .lcm_tools import export  # noqa: PLC0415

    rows = {}
    try:
        log = lcm.EventLog(os.fspath(path), "r")
    except (OSError, ValueError) as e:
        raise UsageError(f"{path}: not an LCM event log: {e}") from None
    try:
        for ev in log:
            if channels is not None and ev.channel not in channels:
                continue
            _, fields, err = export.decode_row(ev)
            if fields is None or err or ev.channel == "LCM_SELF_TEST":
                continue
            row = {"_log_utime": ev.timestamp}
            for k, v in fields.items():
                _flatten(k, v, row)
            rows.setdefault(ev.channel, []).append(row)
    finally:
        log.close()
    return {ch: pd.DataFrame(r) for ch, r in sorted(rows.items())}


class _Experiments:
    """asvctl.experiment.turning(...), .envelope_dt(...), .wave_grid(...), .footholds(...): see asvctl.experiments.experiments."""

    @staticmethod
    def turning(**options):
        from .experiments import experiments  # noqa: PLC0415

        return experiments.turning(**options)

    @staticmethod
    def envelope_dt(**options):
        from .experiments import experiments  # noqa: PLC0415

        return experiments.envelope_dt(**options)

    @staticmethod
    def wave_grid(**options):
        from .experiments import experiments  # noqa: PLC0415

        return experiments.wave_grid(**options)

    @staticmethod
    def footholds(**options):
        from .experiments import experiments  # noqa: PLC0415

        return experiments.footholds(**options)


experiment = _Experiments()
