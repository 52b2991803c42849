"""The optimal reach over a grid of targets with Dask: the same code runs on the two
workers of a LocalCluster here and on a Slurm cluster with dask-jobqueue (see
docs/python.md). Arm and Solution pickle, so each target is a task of its own.

    pip install ./python "dask[distributed]" && python python/examples/dask_sweep.py
"""

import numpy as np
from dask.distributed import Client, LocalCluster

import octoarm


def main():
    arm = octoarm.Arm()
    xs, ys = np.linspace(0.02, 0.18, 9), np.linspace(-0.08, 0.16, 9)
    targets = [(float(x), float(y)) for y in ys for x in xs]
    # On Slurm instead: from dask_jobqueue import SLURMCluster
    #   cluster = SLURMCluster(cores=4, memory="4GB", walltime="00:30:00"); cluster.scale(jobs=8)
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        futures = client.map(octoarm.optimize_reach, [arm] * len(targets), targets)
        solutions = client.gather(futures)
    errors = np.array([s.tip_error for s in solutions]).reshape(len(ys), len(xs))
    reachable = errors < 1e-3
    print(f"{reachable.sum()} of {errors.size} targets within 1 mm")
    for y, row in zip(ys[::-1], reachable[::-1]):
        print(f"y = {y:+.3f} m  " + "".join("#" if r else "." for r in row))


if __name__ == "__main__":
    main()
