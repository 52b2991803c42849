"""ArmEnvironment: COOMM's reset/step shape over the same simulation as `simulate`."""

import numpy as np
import pytest

import octoarm

N = 20
DT = 1e-4


@pytest.fixture(scope="module")
def arm():
    return octoarm.Arm(elements=N)


def test_reset_gives_the_rest_state_and_the_step_count(arm):
    env = octoarm.ArmEnvironment(0.5, time_step=DT, arm=arm)
    total, state = env.reset()
    assert total == 5000
    assert set(state) == {"position", "velocity", "angle", "angular_velocity"}
    assert state["position"].shape == (2, N + 1) and state["velocity"].shape == (2, N + 1)
    assert state["angle"].shape == (N + 1,) and state["angular_velocity"].shape == (N + 1,)
    np.testing.assert_array_equal(state["position"][0], arm.s_nodes)
    np.testing.assert_array_equal(state["position"][1], 0.0)
    np.testing.assert_array_equal(state["velocity"], 0.0)


def test_stepping_equals_simulate_bit_for_bit_however_the_steps_are_grouped(arm):
    a = np.zeros((3, N))
    a[0], a[2] = 0.3, 0.1
    rec = octoarm.simulate(arm, a, final_time=0.3, dt=DT, record_fps=10.0)
    for n_steps in (1, 7, 1000):
        env = octoarm.ArmEnvironment(0.3, time_step=DT, recording_fps=10.0, arm=arm)
        total, _ = env.reset()
        t, steps = 0.0, 0
        while steps < total:
            k = min(n_steps, total - steps)
            t, state, done = env.step(t, a, n_steps=k)
            steps += k
            assert not done
        assert np.isclose(t, 0.3, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(state["position"], rec.position_collection[-1, :2])
        np.testing.assert_array_equal(state["angle"][-1], rec.tip[-1, 2])
        recorded = env.recording()
        np.testing.assert_array_equal(recorded.position_collection, rec.position_collection)
        np.testing.assert_array_equal(recorded.energy["total"], rec.energy["total"])


def test_a_feedback_law_changes_activations_while_the_arm_moves(arm):
    # Bend up (LM_t) until the tip rises above 5 cm, then bend down (LM_b).
    env = octoarm.ArmEnvironment(1.0, time_step=DT, arm=arm)
    total, state = env.reset()
    up, down = np.zeros((3, N)), np.zeros((3, N))
    up[0], down[1] = 0.4, 0.4
    t, switched = 0.0, None
    for _ in range(total // 100):
        law = down if switched is not None else up
        t, state, done = env.step(t, law, n_steps=100)
        if switched is None and state["position"][1, -1] > 0.05:
            switched = t
    assert switched is not None and not done
    assert state["position"][1, -1] < 0.0, "the tip went down after the switch"


def test_a_diverging_state_ends_the_episode_with_its_reason(arm):
    # The stability estimate is a bound: 50 times it diverges within a few hundred steps.
    env = octoarm.ArmEnvironment(1.0, time_step=50 * arm.stable_time_step(), arm=arm, allow_unstable_time_step=True)
    total, _ = env.reset()
    a = np.full((3, N), 0.5)
    t, done = 0.0, False
    for _ in range(200):
        t, state, done = env.step(t, a, n_steps=50)
        if done:
            break
    assert done and "diverged" in env.error
    assert env.error is not None
    t2, _, still_done = env.step(t, a)
    assert still_done and t2 == t, "a diverged episode stays done and does not step"
