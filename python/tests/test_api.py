"""Shapes and layouts of every result, pickling, and the statics against the command line."""

import json
import pickle

import numpy as np
import pytest

import octoarm


@pytest.fixture(scope="module")
def arm():
    return octoarm.Arm(elements=24)


def test_arm_defaults_are_the_paper_and_its_grids_are_midpoints_and_nodes():
    arm = octoarm.Arm()
    assert (arm.elements, arm.length, arm.radius_base, arm.radius_tip) == (100, 0.2, 0.012, 0.0012)
    assert (arm.youngs_modulus, arm.shear_modulus, arm.density) == (1e4, 40e3 / 9, 1050.0)
    assert (arm.lm_max_stress, arm.tm_max_stress) == (19890.0, 13260.0)
    assert arm.s.shape == (100,) and arm.s_nodes.shape == (101,)
    assert arm.s_nodes[0] == 0.0 and np.isclose(arm.s_nodes[-1], 0.2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(arm.s, 0.5 * (arm.s_nodes[1:] + arm.s_nodes[:-1]), rtol=0, atol=1e-15)


def test_statics_layout_is_pyelasticas_dim_by_node(arm):
    eq = octoarm.solve_statics(arm, lm_top=0.3, tm=np.linspace(0, 0.5, 24))
    n = arm.elements
    assert eq.position.shape == (2, n + 1) and eq.angle.shape == (n + 1,)
    assert eq.strains.shape == (3, n) and eq.tip.shape == (3,)
    assert all(a.dtype == np.float64 for a in (eq.position, eq.angle, eq.strains, eq.tip))
    np.testing.assert_array_equal(eq.position[:, 0], [0.0, 0.0])
    np.testing.assert_array_equal(eq.tip, [eq.position[0, -1], eq.position[1, -1], eq.angle[-1]])
    # The curvature row is the discrete derivative of the node angles: κ_j = (θ_{j+1} − θ_j)/ℓ.
    ell = arm.length / n
    np.testing.assert_allclose(eq.strains[2], np.diff(eq.angle) / ell, rtol=1e-12, atol=1e-9)
    # Stretch and shear rows: (ν1, ν2) = R(θ̄)ᵀ (r_{j+1} − r_j)/ℓ with θ̄ the mean of the two node angles.
    mid = 0.5 * (eq.angle[1:] + eq.angle[:-1])
    dx, dy = np.diff(eq.position, axis=1) / ell
    np.testing.assert_allclose(eq.strains[0], np.cos(mid) * dx + np.sin(mid) * dy, rtol=0, atol=1e-12)
    np.testing.assert_allclose(eq.strains[1], -np.sin(mid) * dx + np.cos(mid) * dy, rtol=0, atol=1e-12)
    assert eq.max_residual < 1e-10


def test_statics_equal_the_command_lines_bit_for_bit(tmp_path, xtask):
    lm_top = np.linspace(0.0, 0.4, 24)
    toml = (
        "[arm]\nelements = 24\n[task]\nkind = \"statics\"\n[activations]\n"
        f"lm_top = [{', '.join(repr(float(v)) for v in lm_top)}]\nlm_bottom = 0.0\ntm = 0.2\n"
    )
    scenario = tmp_path / "statics.toml"
    scenario.write_text(toml)
    xtask("statics", "--scenario", str(scenario), "--out", str(tmp_path / "out"), "--quiet")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    eq = octoarm.solve_statics(octoarm.Arm(elements=24), lm_top, 0.0, 0.2)
    nodes = np.array(summary["nodes"])
    np.testing.assert_array_equal(eq.position, nodes[:, :2].T)
    np.testing.assert_array_equal(eq.angle, nodes[:, 2])
    np.testing.assert_array_equal(eq.tip, summary["tip"])
    assert eq.max_residual == summary["max_residual"]


def test_recording_layout_and_save_npz_read_back_with_numpy(arm, tmp_path):
    a = np.zeros((3, arm.elements))
    a[0] = 0.2
    rec = octoarm.simulate(arm, a, final_time=0.2, dt=1e-4, record_fps=50.0)
    n_t = len(rec.time)
    assert n_t == 11 and rec.time[0] == 0.0 and np.isclose(rec.time[-1], 0.2)
    assert rec.position_collection.shape == (n_t, 3, arm.elements + 1)
    np.testing.assert_array_equal(rec.position_collection[:, 2], 0.0)
    assert rec.tip.shape == (n_t, 3)
    np.testing.assert_array_equal(rec.tip[:, 0], rec.position_collection[:, 0, -1])
    assert set(rec.energy) == {"total", "kinetic", "potential"}
    np.testing.assert_allclose(rec.energy["total"], rec.energy["kinetic"] + rec.energy["potential"], rtol=1e-14)
    path = tmp_path / "shapes.npz"
    rec.save_npz(path)
    d = np.load(path)
    assert set(d.files) == {"time", "position_collection", "radius_collection", "position_history", "radius_history"}
    np.testing.assert_array_equal(d["time"], rec.time)
    np.testing.assert_array_equal(d["position_collection"][0], rec.position_collection)
    np.testing.assert_array_equal(d["position_history"], rec.position_collection)
    np.testing.assert_array_equal(d["radius_collection"][0, -1], arm.radius_nodes)
    np.testing.assert_array_equal(d["radius_history"][0], arm.radius_elements)
    assert [p.name for p in tmp_path.iterdir()] == ["shapes.npz"], "no temporary file left behind"


def test_arm_solution_recording_pickle_round_trip(arm):
    assert pickle.loads(pickle.dumps(arm)) == arm
    assert pickle.loads(pickle.dumps(octoarm.Arm(elements=7, density=900.0))) != arm
    sol = octoarm.optimize_reach(arm, (0.12, 0.1))
    back = pickle.loads(pickle.dumps(sol))
    np.testing.assert_array_equal(back.activations, sol.activations)
    np.testing.assert_array_equal(back.equilibrium.position, sol.equilibrium.position)
    assert (back.cost, back.tip_error, back.target) == (sol.cost, sol.tip_error, sol.target)
    rec = octoarm.simulate(arm, sol.activations, final_time=0.05, dt=1e-4)
    back = pickle.loads(pickle.dumps(rec))
    np.testing.assert_array_equal(back.position_collection, rec.position_collection)
    assert back.arm == arm


def test_an_unreachable_target_is_a_solution_with_its_tip_error(arm):
    sol = octoarm.optimize_reach(arm, (0.3, 0.0))
    assert sol.tip_error > 0.05, "an arm of 0.2 m cannot reach 0.3 m"
    np.testing.assert_allclose(
        sol.tip_error, np.hypot(0.3 - sol.equilibrium.tip[0], sol.equilibrium.tip[1]), rtol=1e-15
    )
