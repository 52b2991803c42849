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


def test_four_concurrent_optimize_reach_equal_the_sequential_ones():
    arm = octoarm.Arm()
    parts = chunks(TARGETS, 4)
    sequential = [reach_all(arm, p) for p in parts]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(lambda p: reach_all(arm, p), parts))
    for a, b in zip(sequential, threaded):
        for s, t in zip(a, b):
            np.testing.assert_array_equal(s.activations, t.activations)
            assert s.cost == t.cost and s.iterations == t.iterations


@pytest.mark.skipif(
    (os.cpu_count() or 1) < 2 or os.getloadavg()[0] > 2 * (os.cpu_count() or 1),
    reason="needs two cores not oversubscribed (the load average says others are busy)",
)
def test_four_concurrent_optimize_reach_take_less_wall_time_than_sequential():
    arm = octoarm.Arm()
    parts = chunks(TARGETS, 4)
    reach_all(arm, TARGETS[:2])  # warm caches
    ratios = []
    for _ in range(3):
        clock = time.perf_counter()
        for p in parts:
            reach_all(arm, p)
        seq_s = time.perf_counter() - clock
        clock = time.perf_counter()
        with ThreadPoolExecutor(max_workers=4) as pool:
            list(pool.map(lambda p: reach_all(arm, p), parts))
        ratios.append((time.perf_counter() - clock) / seq_s)
    # Observed 0.81–0.83 in CI's run (each call is only ~2 ms); sequential would be 1.
    assert min(ratios) < 0.9, f"4 threads took {min(ratios):.2f}× the sequential wall time"


SMALL_REACH = """
[arm]
elements = 20
[task]
kind = "reach"
targets = [[0.12, 0.14]]
[simulation]
final_time = 3.0
"""

def reset(env):
    env.reset()
    return env


LONG_CALLS = {
    "simulate": lambda arm: octoarm.simulate(arm, np.full((3, arm.elements), 0.1), final_time=0.3, record_fps=10.0),
    "optimize_reach": lambda arm: octoarm.optimize_reach(arm, (0.12, 0.14), method="forward-backward", max_iterations=3000),
    "run_scenario": lambda arm: octoarm.run_scenario(SMALL_REACH),
    "ArmEnvironment.step": lambda arm: reset(octoarm.ArmEnvironment(1.0, arm=arm)).step(0.0, np.full((3, arm.elements), 0.1), n_steps=100_000),
}


@pytest.mark.parametrize("name", sorted(LONG_CALLS))
def test_python_runs_while_a_rust_call_computes(name):
    # A long call in one thread; the main thread's Python loop must keep going meanwhile,
    # which it cannot while the call holds the GIL. Load on the machine slows both alike.
    arm = octoarm.Arm()
    done = threading.Event()
    failure = []

    def work():
        try:
            LONG_CALLS[name](arm)
        except BaseException as e:  # noqa: BLE001 - reported by the main thread
            failure.append(e)
        finally:
            done.set()

    worker = threading.Thread(target=work)
    ticks = 0
    worker.start()
    clock = time.perf_counter()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    wall = time.perf_counter() - clock
    worker.join()
    assert not failure, failure
    assert ticks > 10 and ticks > 0.1 * wall / 0.001, f"{ticks} ticks in {wall:.3f} s"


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
