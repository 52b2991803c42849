"""The GIL is released during the Rust calls, so threads run them in parallel; and a Dask
sweep over targets (pickled Arm and Solutions) equals the sequential one."""

import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import octoarm

# Eight reaches per call on the paper's arm: long enough to time, short enough for CI.
TARGETS = [(0.10 + 0.01 * i, 0.02 + 0.015 * j) for i in range(4) for j in range(8)]


def reach_all(arm, targets):
    return [octoarm.optimize_reach(arm, t) for t in targets]


def chunks(items, k):
    return [items[i::k] for i in range(k)]


def test_four_concurrent_optimize_reach_equal_the_sequential_and_take_less_wall_time():
    arm = octoarm.Arm()
    parts = chunks(TARGETS, 4)
    reach_all(arm, TARGETS[:2])  # warm caches
    best = None
    for _ in range(5):  # the machine is shared: the best of five
        clock = time.perf_counter()
        sequential = [reach_all(arm, p) for p in parts]
        seq_s = time.perf_counter() - clock
        clock = time.perf_counter()
        with ThreadPoolExecutor(max_workers=4) as pool:
            threaded = list(pool.map(lambda p: reach_all(arm, p), parts))
        thr_s = time.perf_counter() - clock
        for a, b in zip(sequential, threaded):
            for s, t in zip(a, b):
                np.testing.assert_array_equal(s.activations, t.activations)
                assert s.cost == t.cost
        best = min(best or thr_s / seq_s, thr_s / seq_s)
        if best < 0.8:
            break
    if (os.cpu_count() or 1) >= 2:
        assert best < 0.8, f"4 threads took {best:.2f}× the sequential wall time on {os.cpu_count()} cores"


def test_python_runs_while_a_rust_call_computes():
    # A long simulation in one thread; the main thread's Python loop must keep going
    # meanwhile, which it cannot while the GIL is held.
    arm = octoarm.Arm()
    a = np.full((3, arm.elements), 0.1)
    done = threading.Event()
    worker = threading.Thread(
        target=lambda: (octoarm.simulate(arm, a, final_time=0.3, record_fps=10.0), done.set())
    )
    ticks = 0
    worker.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    assert ticks > 20, f"the main thread ran {ticks} times during the simulation"


def test_dask_sweep_equals_the_sequential_one():
    distributed = pytest.importorskip("dask.distributed")
    arm = octoarm.Arm(elements=40)
    targets = TARGETS[::3]
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            futures = client.map(octoarm.optimize_reach, [arm] * len(targets), targets)
            swept = client.gather(futures)
    for t, s in zip(targets, swept):
        expected = octoarm.optimize_reach(arm, t)
        np.testing.assert_array_equal(s.activations, expected.activations)
        assert s.tip_error == expected.tip_error and s.target == tuple(t)
