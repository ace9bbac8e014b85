"""Runs inside a private network namespace (tests/e2e/test_experiment.py): a Dask LocalCluster with two
worker processes, then a turning sweep on it through `--cluster ADDRESS`'s code path; prints one JSON
object: the workers' pids, the rows (with the pid of the process that ran each), and for a second cluster
whose workers run another asv_sim (a copy with a byte appended: same git version, another SHA-256) the
refusal message.

    experiment_cluster.py CACHE_DIR OTHER_ASV_SIM SPEEDS HEADINGS
"""

import json
import os
import sys

from asvctl.errors import Failure
from asvctl.experiments import experiments, runner
from distributed import Client, LocalCluster
from distributed.diagnostics.plugin import WorkerPlugin


class OtherEngine(WorkerPlugin):
    """Points the worker's ASV_SIM at another binary before it is asked for its engine version."""

    def __init__(self, binary):
        self.binary = binary

    def setup(self, worker):
        os.environ[runner.SIM_ENV] = self.binary


def cluster():
    return LocalCluster(n_workers=2, processes=True, threads_per_worker=1, dashboard_address=None)


def main():
    cache_dir, other, speeds, headings = sys.argv[1:5]
    speeds = [float(x) for x in speeds.split(",")]
    headings = [float(x) for x in headings.split(",")]
    out = {"client_pid": os.getpid()}
    with cluster() as c, Client(c) as client:
        out["worker_pids"] = sorted(client.run(os.getpid).values())
        table = experiments.turning(
            working_volume="constrained",
            speeds=speeds,
            headings=headings,
            cluster=c.scheduler_address,
            cache=os.path.join(cache_dir, "cluster.sqlite"),
            stills=False,
        )
        out["executed"] = table.attrs["executed"]
        out["rows"] = runner.Cache(os.path.join(cache_dir, "cluster.sqlite")).all_rows()  # the metrics, exact
        out["pids"] = sorted({r["pid"] for r in out["rows"]})
    with cluster() as c, Client(c) as client:
        client.register_plugin(OtherEngine(other))
        try:
            experiments.turning(
                working_volume="constrained",
                speeds=speeds,
                headings=headings,
                cluster=c.scheduler_address,
                cache=os.path.join(cache_dir, "other.sqlite"),
                stills=False,
            )
            out["refused"] = None
        except Failure as e:
            out["refused"] = str(e)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
