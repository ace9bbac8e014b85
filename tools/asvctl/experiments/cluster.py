"""Sweeps on a Dask `distributed` cluster (`--cluster tcp://HOST:8786`): run specifications (scenario dicts)
go to the workers and result rows come back; binaries do not travel. Every worker runs its own asv_sim
($ASV_SIM on the worker, else build/bin/asv_sim of the asvctl it imports), and the client refuses the
cluster unless every worker's engine reports the client's version (`asv_sim --version`: git version and
binary SHA-256), so a cluster's rows equal a local run's (docs/reproduction.md, "On a cluster")."""

import os

from ..errors import Failure, UsageError
from . import runner

_VERSION = None  # this worker process's engine version (asked once)


def worker_engine_version():
    """Runs on a worker: its engine version and pid."""
    global _VERSION
    if _VERSION is None:
        _VERSION = runner.engine_version()
    return {**_VERSION, "pid": os.getpid()}


def worker_run(scenario):
    """Runs on a worker: one run, with the worker's engine version attached."""
    row = runner.run_scenario(scenario)
    v = worker_engine_version()
    row["worker_engine"] = runner.engine_key(v)
    return row


class ClusterPool:
    def __init__(self, address, version, timeout=30):
        try:
            from distributed import Client  # noqa: PLC0415
        except ImportError as e:
            raise Failure(f"--cluster needs the package distributed (requirements.txt): {e}") from None
        if not isinstance(address, str) and not hasattr(address, "scheduler"):
            raise UsageError(f"--cluster {address!r}: expected an address such as tcp://HOST:8786")
        try:
            self.client = Client(address, timeout=timeout)
        except OSError as e:
            raise Failure(f"--cluster {address}: cannot reach the scheduler: {e}") from None
        self.engine = runner.engine_key(version)
        try:
            versions = self.client.run(worker_engine_version)
        except Exception as e:
            self.close()
            raise Failure(f"--cluster {address}: a worker cannot run asv_sim --version: {e}") from None
        if not versions:
            self.close()
            raise Failure(f"--cluster {address}: the cluster has no workers")
        bad = {w: v for w, v in versions.items() if runner.engine_key(v) != self.engine}
        if bad:
            self.close()
            lines = "; ".join(f"{w}: {runner.engine_key(v)} ({v['binary']})" for w, v in sorted(bad.items()))
            raise Failure(
                f"--cluster {address}: refused: the client's engine is {self.engine} but {len(bad)} of "
                f"{len(versions)} workers report another: {lines} (build the same commit on every worker)"
            )
        self.workers = {w: v["pid"] for w, v in versions.items()}

    def run(self, by_key):
        """(key, row) as the runs finish."""
        from distributed import as_completed  # noqa: PLC0415

        keys = list(by_key)
        futures = self.client.map(worker_run, [by_key[k] for k in keys], key=[f"asv-run-{k}" for k in keys], pure=False)
        index = {f.key: k for f, k in zip(futures, keys, strict=True)}
        for f in as_completed(futures):
            row = f.result()
            if row.get("worker_engine") != self.engine:  # a worker replaced after the check
                raise Failure(f"a run came back from engine {row.get('worker_engine')}, not {self.engine}")
            del row["worker_engine"]
            yield index[f.key], row

    def close(self):
        try:
            self.client.close()
        except Exception:
            pass
