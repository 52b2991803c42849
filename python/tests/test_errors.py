"""Bad input raises ValueError (TypeError for a wrong type) naming the argument, its value
and what is allowed; never pyo3's PanicException (a BaseException, which pytest.raises(
ValueError) would not catch)."""

import numpy as np
import pytest

import octoarm

N = 12


@pytest.fixture(scope="module")
def arm():
    return octoarm.Arm(elements=N)


def good():
    return np.full((3, N), 0.1)


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda arm: octoarm.solve_statics(arm, lm_top=1.5), ["`lm_top`", "1.5", "[0, 1]"]),
        (lambda arm: octoarm.solve_statics(arm, tm=np.full(N, np.nan)), ["`tm[0]`", "NaN", "[0, 1]"]),
        (lambda arm: octoarm.solve_statics(arm, lm_bottom=np.zeros(N + 1)), ["`lm_bottom`", f"({N + 1},)", f"({N},)"]),
        (lambda arm: octoarm.optimize_reach(arm, (np.nan, 0.1)), ["`target.x`", "NaN", "finite"]),
        (lambda arm: octoarm.optimize_reach(arm, (0.1, 0.1, 0.0)), ["`target`", "(3,)", "(x, y)"]),
        (lambda arm: octoarm.optimize_reach(arm, (0.0, 0.0)), ["`target`", "base"]),
        (lambda arm: octoarm.optimize_reach(arm, (0.1, 0.1), method="lbfgs"), ["`method`", "lbfgs", "projected-newton"]),
        (lambda arm: octoarm.optimize_reach(arm, (0.1, 0.1), tolerance=2.0), ["`tolerance`", "2", "< 1"]),
        (lambda arm: octoarm.optimize_reach(arm, (0.1, 0.1), max_iterations=0), ["`max_iterations`", "0"]),
        (lambda arm: octoarm.optimize_grasp(arm, (0.12, 0.12), -0.02), ["`radius`", "-0.02", "> 0"]),
        (lambda arm: octoarm.simulate(arm, good(), dt=-1e-5), ["`dt`", "-0.00001", "> 0"]),
        (lambda arm: octoarm.simulate(arm, good(), dt=1e-2, final_time=1.0), ["`dt`", "stability limit"]),
        (lambda arm: octoarm.simulate(arm, good().T), ["`activations`", f"({N}, 3)", f"(3, {N})"]),
        (lambda arm: octoarm.simulate(arm, 1.5 * np.ones((3, N))), ["`activations[0, 0]`", "1.5", "[0, 1]"]),
        (lambda arm: octoarm.simulate(arm, [good(), good()]), ["`switch_times`", "2 times"]),
        (lambda arm: octoarm.simulate(arm, [good(), good()], switch_times=(0.0, 7.0)), ["`switch_times`", "final_time"]),
        (lambda arm: octoarm.simulate(arm, good(), damping_rate=-1.0), ["`damping_rate`", "-1", "≥ 0"]),
        (lambda arm: octoarm.simulate(arm, good(), record_fps=1e9, final_time=100.0), ["`record_fps`", "GiB"]),
        (lambda arm: octoarm.simulate(arm, good(), obstacle={"center": (0.1, 0.1), "radius": 0.0}), ["`obstacle.radius`", "0", "> 0"]),
        (lambda arm: octoarm.Arm(length=-0.2), ["`length`", "-0.2", "> 0"]),
        (lambda arm: octoarm.Arm(elements=1), ["`elements`", "1", "2"]),
        (lambda arm: octoarm.Arm(radius_tip=0.1), ["`radius_tip`", "0.1", "radius_base"]),
        (lambda arm: octoarm.Arm(density=float("nan")), ["`density`", "NaN"]),
        (lambda arm: octoarm.ArmEnvironment(1.0, time_step=1e-2), ["`time_step`", "stability limit"]),
        (lambda arm: octoarm.ArmEnvironment(-1.0), ["`final_time`", "-1"]),
        (lambda arm: octoarm.run_scenario("[arm]\nlength = -0.2\n"), ["`arm.length`", "-0.2", "> 0"]),
        (lambda arm: octoarm.run_scenario("no-such-file.toml"), ["`path_or_toml`", "no-such-file.toml"]),
    ],
)
def test_bad_input_raises_value_error_naming_the_argument(arm, call, words):
    with pytest.raises(ValueError) as err:
        call(arm)
    message = str(err.value)
    for w in words:
        assert w in message, f"{w!r} not in {message!r}"


@pytest.mark.parametrize(
    "call, words",
    [
        (lambda arm: octoarm.solve_statics(arm, lm_top="high"), ["`lm_top`", "str"]),
        (lambda arm: octoarm.simulate(arm, good(), obstacle=3), ["`obstacle`", "int"]),
        (lambda arm: octoarm.solve_statics("arm"), []),
    ],
)
def test_wrong_types_raise_type_error(arm, call, words):
    with pytest.raises(TypeError) as err:
        call(arm)
    for w in words:
        assert w in str(err.value)


def test_environment_steps_need_a_reset_and_valid_activations(arm):
    env = octoarm.ArmEnvironment(0.1, time_step=1e-4, arm=arm)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0.0, good())
    env.reset()
    with pytest.raises(ValueError, match="`activations`"):
        env.step(0.0, np.zeros((3, N + 1)))
    with pytest.raises(ValueError, match="`n_steps`"):
        env.step(0.0, good(), n_steps=0)
