"""Running the runs of an experiment: one build/bin/asv_sim process per run with --metrics (the metrics
sink computes the run's figures inside the engine; no per-tick trace), N in parallel, a result cache keyed
by the scenario's hash and the engine version, a progress bar; or the same on a Dask cluster (cluster.py).

A run is described by a scenario dict (docs/scenarios.md). Its key is the SHA-256 of its canonical JSON
(sorted keys, no spaces), which is also the text handed to asv_sim, so the key is the scenario hash that
asv_sim itself records. The engine version is what `asv_sim --version` prints: the git version and the
binary's SHA-256 (docs/reproduction.md, "The cache")."""

import concurrent.futures
import hashlib
import json
import os
import socket
import sqlite3
import subprocess
import sys
import tempfile
import threading
import time

from .. import paths
from ..errors import Failure, Interrupted

SIM_ENV = "ASV_SIM"  # another asv_sim binary for this process (a worker of a cluster, a test)
RUN_TIMEOUT_S = 3600.0  # one run of a full sweep is at most ~2 min here; this only stops a hung engine


def sim_binary():
    """The asv_sim this process runs: $ASV_SIM, else build/bin/asv_sim of this checkout."""
    return os.environ.get(SIM_ENV) or paths.binary("asv_sim")


def engine_version(binary=None):
    """{"git": ..., "sha256": ..., "binary": path} from `asv_sim --version` (Failure when it cannot run)."""
    binary = binary or sim_binary()
    if not os.access(binary, os.X_OK):
        raise Failure(f"{paths.rel(binary)} is not an executable asv_sim (run ./asv build)")
    try:
        r = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise Failure(f"{paths.rel(binary)} --version: {e}") from None
    lines = r.stdout.strip().splitlines()
    if r.returncode != 0 or len(lines) < 2 or not lines[1].startswith("sha256 "):
        raise Failure(f"{paths.rel(binary)} --version printed {r.stdout!r} (exit {r.returncode})")
    git = lines[0].split(" ", 1)[1] if " " in lines[0] else lines[0]
    sha = lines[1].split()[1]
    return {"git": git, "sha256": sha, "binary": binary}


def engine_key(version):
    """The cache's name of an engine: git version and binary hash."""
    return f"{version['git']}/{version['sha256']}"


def canonical(scenario):
    return json.dumps(scenario, sort_keys=True, separators=(",", ":"), allow_nan=False)


def scenario_key(scenario):
    return hashlib.sha256(canonical(scenario).encode()).hexdigest()


def run_scenario(scenario, binary=None, timeout=RUN_TIMEOUT_S):
    """One run: the scenario through asv_sim --metrics --metrics-stop; returns the metrics dict plus
    where and how it ran (pid and host of this process, the engine, the wall time). Used locally and on
    the workers of a cluster. Failure when the engine ends without metrics."""
    binary = binary or sim_binary()
    # "_run": how to run it, not part of the scenario file (and so part of the cache key): {"metrics_stop": false}
    # runs to the scenario's end even after the outcome is decided (the wave grid counts the whole run)
    spec = dict(scenario)
    stop = spec.pop("_run", {}).get("metrics_stop", True)
    text = canonical(spec)
    with tempfile.TemporaryDirectory(prefix="asv-exp-") as tmp:
        spath = os.path.join(tmp, "run.json")
        mpath = os.path.join(tmp, "metrics.json")
        with open(spath, "w") as f:
            f.write(text)
        t0 = time.monotonic()
        try:
            r = subprocess.run(
                [binary, spath, "--metrics", mpath, *(["--metrics-stop"] if stop else []), "--quiet"],
                capture_output=True,
                text=True,
                timeout=timeout,
            )
        except subprocess.TimeoutExpired:
            raise Failure(f"asv_sim took more than {timeout:.0f} s on {scenario.get('name', 'a run')}") from None
        wall = time.monotonic() - t0
        # an interrupted engine (Ctrl-C of the sweep reaches its process group) writes the metrics of a run cut
        # short: never a result, so never cached
        if r.returncode == 130 or r.returncode < 0:
            raise Failure(f"asv_sim was interrupted on {scenario.get('name', 'a run')} (exit {r.returncode})")
        if not os.path.exists(mpath):
            raise Failure(
                f"asv_sim wrote no metrics for {scenario.get('name', 'a run')} (exit {r.returncode}): "
                + (r.stderr.strip().splitlines() or ["no message"])[-1]
            )
        with open(mpath) as f:
            metrics = json.load(f)
    metrics["exit"] = r.returncode
    metrics["wall_s"] = round(wall, 3)
    metrics["pid"] = os.getpid()
    metrics["host"] = socket.gethostname()
    return metrics


class Cache:
    """Rows by (engine, scenario key) in an SQLite file (out/experiments/cache.sqlite by default). Only
    the client writes it, so a cluster needs no shared disk."""

    def __init__(self, path):
        self.path = path
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        self._db = sqlite3.connect(path, check_same_thread=False)
        self._db.execute("CREATE TABLE IF NOT EXISTS runs (engine TEXT, key TEXT, row TEXT, PRIMARY KEY (engine, key))")
        self._db.commit()
        self._lock = threading.Lock()

    def get(self, engine, key):
        with self._lock:
            r = self._db.execute("SELECT row FROM runs WHERE engine = ? AND key = ?", (engine, key)).fetchone()
        return json.loads(r[0]) if r else None

    def put(self, engine, key, row):
        with self._lock:
            self._db.execute("INSERT OR REPLACE INTO runs VALUES (?, ?, ?)", (engine, key, json.dumps(row)))
            self._db.commit()

    def all_rows(self):
        with self._lock:
            return [json.loads(r[0]) for r in self._db.execute("SELECT row FROM runs ORDER BY key")]

    def close(self):
        self._db.close()


def default_cache_path():
    return os.path.join(paths.OUT, "experiments", "cache.sqlite")


class Progress:
    """A progress bar on stderr (a line per 10 % when stderr is not a terminal)."""

    def __init__(self, total, what, quiet=False):
        self.total, self.what, self.quiet = total, what, quiet
        self.done = self.cached = 0
        self.t0 = time.monotonic()
        self.tty = sys.stderr.isatty()
        self._last_decile = -1
        self._lock = threading.Lock()

    def step(self, cached=False):
        with self._lock:
            self.done += 1
            self.cached += cached
            self._show()

    def _show(self):
        if self.quiet or self.total == 0:
            return
        frac = self.done / self.total
        ran = self.done - self.cached
        el = time.monotonic() - self.t0
        left = (self.total - self.done) * el / ran if ran else 0.0
        text = f"{self.what}: {self.done}/{self.total} runs ({self.cached} cached), {el:.0f} s, ~{left:.0f} s left"
        if self.tty:
            bar = "#" * int(30 * frac)
            sys.stderr.write(f"\r[{bar:<30}] {text}  ")
            if self.done == self.total:
                sys.stderr.write("\n")
            sys.stderr.flush()
        elif int(10 * frac) != self._last_decile:
            self._last_decile = int(10 * frac)
            print(f"asv: {text}", file=sys.stderr, flush=True)


class Runner:
    """Runs lists of scenarios with the cache: locally (jobs processes) or on a cluster (address).

    stats: how many runs were executed and how many came from the cache, over the runner's life."""

    def __init__(self, jobs=None, cache_path=None, cluster=None, quiet=False, use_cache=True):
        self.jobs = max(1, int(jobs or os.cpu_count() or 1))
        self.quiet = quiet
        self.version = engine_version()
        self.engine = engine_key(self.version)
        self.cache = Cache(cache_path or default_cache_path()) if use_cache else None
        self.cluster = None
        if cluster:
            from .cluster import ClusterPool  # noqa: PLC0415 (distributed only when asked for)

            self.cluster = ClusterPool(cluster, self.version)
        self.executed = 0
        self.cached = 0
        self._stat = self._binary_stat()

    def _binary_stat(self):
        st = os.stat(self.version["binary"])
        return (st.st_size, st.st_mtime_ns, st.st_ino)

    def _check_binary(self):
        """A rebuild during a sweep would file new rows under the old version: refuse."""
        if not self.cluster and self._binary_stat() != self._stat:
            raise Failure(
                f"{paths.rel(self.version['binary'])} changed during the sweep (rebuilt?); its rows are not cached: "
                "run the experiment again"
            )

    def close(self):
        if self.cluster:
            self.cluster.close()
        if self.cache:
            self.cache.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def run(self, scenarios, what="runs"):
        """Rows (metrics dicts) in the order of `scenarios`; each row has 'key' and 'engine'."""
        keys = [scenario_key(s) for s in scenarios]
        rows = [None] * len(scenarios)
        todo = {}
        progress = Progress(len(scenarios), what, self.quiet)
        for i, k in enumerate(keys):
            hit = self.cache.get(self.engine, k) if self.cache else None
            if hit is not None:
                rows[i] = hit
                self.cached += 1
                progress.step(cached=True)
            else:
                todo.setdefault(k, []).append(i)
        if todo:
            first = {k: scenarios[idx[0]] for k, idx in todo.items()}
            for k, row in self._execute(first, progress):
                self._check_binary()
                row["key"] = k
                row["engine"] = self.engine
                if self.cache:
                    self.cache.put(self.engine, k, row)
                self.executed += 1
                for i in todo[k]:
                    rows[i] = row
        return rows

    def _execute(self, by_key, progress):
        if self.cluster:
            for k, row in self.cluster.run(by_key):
                progress.step()
                yield k, row
            return
        yield from run_threaded(by_key, progress, self.jobs, run_scenario)


def run_threaded(by_key, progress, jobs, run_one):
    """(key, row) of run_one(spec) for every {key: spec}, as they finish, on `jobs` threads (each waits on one
    asv_sim); Ctrl-C cancels what has not started and raises Interrupted."""
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=jobs)
    futures = {pool.submit(run_one, s): k for k, s in by_key.items()}
    try:
        for f in concurrent.futures.as_completed(futures):
            row = f.result()
            progress.step()
            yield futures[f], row
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        raise Interrupted("interrupted") from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
