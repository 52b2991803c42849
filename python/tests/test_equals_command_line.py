"""Every number of the bindings equals the command line's (`cargo xtask`), bit for bit."""

import json

import numpy as np
import pytest

import octoarm
from conftest import SCENARIOS

# Two targets on a coarse arm, simulated 1 s each at the stable Δt of N = 20.
SMALL_REACH = """
[arm]
elements = 20
[task]
kind = "reach"
targets = [[0.12, 0.14], [0.16, 0.06]]
switch_times = [0.0, 1.0]
[simulation]
dt = 1.0e-4
final_time = 2.0
record_fps = 50.0
"""

# What differs between two runs of one scenario: wall times.
TIMES = {"seconds", "optimization_seconds", "simulation_seconds", "output_seconds", "replan_seconds"}


def without_times(value):
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items() if k not in TIMES}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def activations(solution_summary):
    return np.array([solution_summary["activations"][m] for m in octoarm.MUSCLES])


@pytest.fixture(scope="module")
def paper_reach(tmp_path_factory, xtask):
    out = tmp_path_factory.mktemp("reach")
    xtask("reach", "--statics-only", "--scenario", str(SCENARIOS / "reach.toml"), "--out", str(out), "--quiet")
    return json.loads((out / "summary.json").read_text())


@pytest.fixture(scope="module")
def small_reach(tmp_path_factory, xtask):
    out = tmp_path_factory.mktemp("small")
    scenario = out / "small.toml"
    scenario.write_text(SMALL_REACH)
    xtask("reach", "--scenario", str(scenario), "--out", str(out / "out"), "--quiet")
    return scenario, out / "out"


def test_optimize_reach_on_the_papers_targets_equals_xtask_reach_statics_only(paper_reach):
    arm = octoarm.Arm()
    assert len(paper_reach["solutions"]) == len(octoarm.PAPER_TARGETS)
    for target, expected in zip(octoarm.PAPER_TARGETS, paper_reach["solutions"]):
        sol = octoarm.optimize_reach(arm, target)
        assert tuple(expected["target"]) == target
        np.testing.assert_array_equal(sol.activations, activations(expected))
        np.testing.assert_array_equal(sol.equilibrium.tip, expected["static_tip"])
        assert sol.tip_error == expected["static_tip_error"]
        assert sol.cost == expected["cost"]
        assert sol.iterations == expected["optimizer"]["iterations"]
        assert sol.converged and expected["optimizer"]["converged"]
        assert sol.kkt_residual == expected["optimizer"]["kkt_residual"]


def test_simulate_equals_the_command_lines_simulation_bit_for_bit(small_reach):
    _, out = small_reach
    summary = json.loads((out / "summary.json").read_text())
    shapes = np.load(out / "shapes.npz")
    arm = octoarm.Arm(elements=20)
    rec = octoarm.simulate(
        arm,
        [activations(s) for s in summary["solutions"]],
        switch_times=(0.0, 1.0),
        final_time=2.0,
        dt=1e-4,
        record_fps=50.0,
    )
    np.testing.assert_array_equal(rec.time, shapes["time"])
    np.testing.assert_array_equal(rec.position_collection, shapes["position_history"])
    assert rec.steps == summary["simulation"]["steps"]
    tip_before_switch = summary["simulation"]["tip_before_switch"]
    np.testing.assert_array_equal(rec.tip[-1, :2], tip_before_switch[-1])


def test_run_scenario_equals_summary_json_and_writes_the_same_files(small_reach, tmp_path):
    scenario, out = small_reach
    expected = json.loads((out / "summary.json").read_text())
    summary = octoarm.run_scenario(scenario, out=tmp_path)
    assert without_times(summary) == without_times(expected)
    written = json.loads((tmp_path / "summary.json").read_text())
    assert without_times(written) == without_times(expected)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(p.name for p in out.iterdir())
    np.testing.assert_array_equal(
        np.load(tmp_path / "shapes.npz")["position_history"], np.load(out / "shapes.npz")["position_history"]
    )
    # TOML text runs the same, with no files.
    from_text = octoarm.run_scenario(SMALL_REACH)
    assert without_times(from_text) == without_times(expected)


def test_run_scenario_statics_only_equals_the_paper_reach(paper_reach):
    summary = octoarm.run_scenario(SCENARIOS / "reach.toml", statics_only=True)
    assert without_times(summary) == without_times(paper_reach)
    assert "simulation" not in summary


def test_optimize_grasp_equals_xtask_grasp_statics_only(tmp_path, xtask):
    scenario = tmp_path / "grasp.toml"
    scenario.write_text(
        "[arm]\nelements = 30\n[task]\nkind = \"grasp\"\nobject_center = [0.12, 0.12]\n"
        "object_radius = 0.02\nmu_grasp = 1.0e5\ngrasp_from = 0.4\n"
    )
    xtask("grasp", "--statics-only", "--scenario", str(scenario), "--out", str(tmp_path / "out"), "--quiet")
    expected = json.loads((tmp_path / "out" / "summary.json").read_text())["solutions"][0]
    sol = octoarm.optimize_grasp(octoarm.Arm(elements=30), (0.12, 0.12), 0.02)
    np.testing.assert_array_equal(sol.activations, activations(expected))
    np.testing.assert_array_equal(sol.equilibrium.tip, expected["static_tip"])
    assert sol.cost == expected["cost"]
    for key in ("contact_fraction", "max_penetration", "wrap_angle"):
        assert getattr(sol, key) == expected[key], key


# A short track on a coarse arm: one and a half laps of 1 s, re-planned 10 times a second.
SMALL_TRACK = """
[arm]
elements = 20
[task]
kind = "track"
center = [0.10, 0.10]
radius = 0.02
period = 1.0
replan_rate = 10.0
lead = 0.2
[simulation]
dt = 1.0e-4
final_time = 1.5
record_fps = 50.0
"""


def test_run_scenario_on_a_track_equals_xtask_track_and_writes_the_same_files(tmp_path, xtask):
    scenario = tmp_path / "track.toml"
    scenario.write_text(SMALL_TRACK)
    out = tmp_path / "cli"
    xtask("track", "--scenario", str(scenario), "--out", str(out), "--quiet")
    expected = json.loads((out / "summary.json").read_text())
    mine = tmp_path / "py"
    summary = octoarm.run_scenario(scenario, out=mine)
    assert without_times(summary) == without_times(expected)
    assert sorted(p.name for p in mine.iterdir()) == sorted(p.name for p in out.iterdir())
    for name in (p.name for p in out.iterdir() if p.suffix == ".csv"):
        assert (mine / name).read_text() == (out / name).read_text(), name
