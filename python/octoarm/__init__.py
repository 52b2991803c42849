"""octoarm: the muscle-actuated octopus arm of Chang et al., "Controlling a CyberOctopus
Soft Arm with Muscle-like Actuation" (CDC 2021), from Python.

The numbers come from the Rust library that ``cargo xtask`` runs (the extension module
``octoarm._octoarm``): the pointwise statics (Proposition 3), the optimal constant
activations of eq. (14) with the exact adjoint, and the damped Hamiltonian simulation of
eq. (3) that settles on the statics (Proposition 2). SI units throughout; arrays are
float64 numpy arrays in PyElastica's layout (``(dim, n)`` per time, time first in
histories). Activations are ``(3, N)`` arrays whose rows are the muscles LM_t (top
longitudinal), LM_b (bottom longitudinal) and TM (transverse), each value in [0, 1].

Bad input raises ``ValueError`` (``TypeError`` for a wrong type) naming the argument, its
value and what is allowed. Every computing call releases the GIL, so a
``ThreadPoolExecutor`` runs calls in parallel; ``Arm``, ``Equilibrium``, ``Solution`` and
``Recording`` pickle, so ``multiprocessing`` and Dask work.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _octoarm
from ._octoarm import Arm

__all__ = [
    "Arm",
    "ArmEnvironment",
    "Equilibrium",
    "Recording",
    "Solution",
    "MUSCLES",
    "PAPER_TARGETS",
    "optimize_grasp",
    "optimize_reach",
    "run_scenario",
    "simulate",
    "solve_statics",
]

#: The rows of every activations array.
MUSCLES: Tuple[str, str, str] = ("lm_top", "lm_bottom", "tm")

#: The paper's reach targets (Sec. V-B.1), m.
PAPER_TARGETS: Tuple[Tuple[float, float], ...] = ((0.12, 0.14), (0.16, 0.06), (0.02, -0.02))


@dataclass(eq=False)
class Equilibrium:
    """The static arm: every element at ``P(w; u) = 0``.

    position: (2, N + 1) node positions x, y, m (base first).
    angle: (N + 1,) node angles θ, rad.
    strains: (3, N) element strains ν1 (stretch), ν2 (shear), κ (curvature, 1/m).
    tip: (3,) tip pose x (m), y (m), θ (rad).
    max_residual: largest |P| component over the elements (N or N·m).
    indefinite_elements: elements where Q is not positive definite.
    newton_iterations: Newton iterations summed over the elements.
    """

    position: np.ndarray
    angle: np.ndarray
    strains: np.ndarray
    tip: np.ndarray
    max_residual: float
    indefinite_elements: List[int]
    newton_iterations: int


@dataclass(eq=False)
class Solution:
    """Optimal constant activations for a task and their static arm.

    activations: (3, N), rows LM_t, LM_b, TM, in [0, 1].
    equilibrium: the static arm they hold.
    cost: J and its parts ``{"total", "activation", "task"}``, m.
    tip_error: distance from the static tip to the target, m (reach; else None).
    target: the target (x, y), m (reach; else None).
    iterations, evaluations, starts: the optimiser's counts; converged: whether the KKT
    residual ``kkt_residual`` met the tolerance; seconds: its wall time, s; method.
    contact_fraction, max_penetration (m), wrap_angle (rad): grasp only (else None).
    """

    activations: np.ndarray
    equilibrium: Equilibrium
    cost: Dict[str, float]
    iterations: int
    evaluations: int
    starts: int
    converged: bool
    kkt_residual: float
    seconds: float
    method: str
    tip_error: Optional[float] = None
    target: Optional[Tuple[float, float]] = None
    contact_fraction: Optional[float] = None
    max_penetration: Optional[float] = None
    wrap_angle: Optional[float] = None


@dataclass(eq=False)
class Recording:
    """A simulated run, sampled ``record_fps`` times per simulated second.

    time: (n_t,) sample times, s.
    position_collection: (n_t, 3, N + 1) node positions x, y, z (z = 0), m.
    tip: (n_t, 3) tip pose x (m), y (m), θ (rad).
    energy: ``{"total", "kinetic", "potential"}``, each (n_t,), J.
    steps: steps taken; seconds: wall time of the stepping, s;
    stable_time_step: the largest stable Δt estimated for the arm, s.
    arm: the arm simulated.
    """

    time: np.ndarray
    position_collection: np.ndarray
    tip: np.ndarray
    energy: Dict[str, np.ndarray]
    steps: int
    seconds: float
    stable_time_step: float
    arm: Arm

    def save_npz(self, path: Union[str, os.PathLike]) -> None:
        """Writes ``path`` as the command line's ``shapes.npz``: ``time`` (n_t,),
        ``position_collection`` (1, n_t, 3, N + 1) and ``radius_collection``
        (1, n_t, N + 1) (PyElastica's layout for one rod), ``position_history``
        (n_t, 3, N + 1) and ``radius_history`` (n_t, N) (the Blender converter's keys).
        Written atomically: a failed write leaves no partial file."""
        _octoarm.save_shapes_npz(os.fspath(path), self.arm, self.time, self.position_collection)


def _equilibrium(d: Dict[str, Any]) -> Equilibrium:
    return Equilibrium(**d)


def _solution(d: Dict[str, Any]) -> Solution:
    d["equilibrium"] = _equilibrium(d["equilibrium"])
    if d.get("target") is not None:
        d["target"] = tuple(d["target"])
    return Solution(**d)


ActivationProfile = Union[float, Sequence[float], np.ndarray]


def solve_statics(
    arm: Arm,
    lm_top: ActivationProfile = 0.0,
    lm_bottom: ActivationProfile = 0.0,
    tm: ActivationProfile = 0.0,
) -> Equilibrium:
    """The static equilibrium of ``arm`` for constant activations (Proposition 3).

    Each activation is a number (every element) or an (N,) array, in [0, 1].
    """
    return _equilibrium(_octoarm.solve_statics(arm, lm_top, lm_bottom, tm))


def optimize_reach(
    arm: Arm,
    target: Sequence[float],
    mu_tip: float = 1e5,
    method: str = "projected-newton",
    tolerance: float = 1e-8,
    max_iterations: Optional[int] = None,
) -> Solution:
    """The optimal constant activations that bring the tip of ``arm`` to ``target``
    (x, y in m): minimises ``J = ½ Σ ℓ Σ α² + μ_tip ½ |r* − r_N|²`` (eq. (14)) over
    ``0 ≤ α ≤ 1``, as ``cargo xtask reach --statics-only`` does.

    mu_tip: 1/m. method: ``"projected-newton"`` or ``"forward-backward"`` (the paper's
    Algorithm 1). tolerance: on the KKT residual (dimensionless). max_iterations: None
    for the method's own budget (200 Newton, 100,000 forward-backward).
    A target out of reach gives a Solution with its ``tip_error``, not an exception.
    """
    return _solution(
        _octoarm.optimize_reach(arm, target, mu_tip, method, tolerance, max_iterations)
    )


def optimize_grasp(
    arm: Arm,
    center: Sequence[float],
    radius: float,
    mu_grasp: float = 1e5,
    grasp_from: float = 0.4,
    method: str = "projected-newton",
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
) -> Solution:
    """The optimal constant activations that wrap the distal arm
    (``s ≥ grasp_from · L0``) around the disc at ``center`` (x, y in m) of ``radius`` (m)
    (Sec. V-B.2): pull weight ``mu_grasp`` (1/m), the object as a penalty. The Solution
    carries ``contact_fraction``, ``max_penetration`` (m) and ``wrap_angle`` (rad).
    ``tolerance`` and ``max_iterations`` default to the grasp's own for projected Newton
    (KKT 1e-6, 400 iterations per continuation stage; as ``cargo xtask grasp``), else the
    method's.
    """
    return _solution(
        _octoarm.optimize_grasp(
            arm, center, radius, mu_grasp, grasp_from, method, tolerance, max_iterations
        )
    )


def simulate(
    arm: Arm,
    activations: Union[np.ndarray, Sequence[np.ndarray]],
    switch_times: Sequence[float] = (0.0,),
    final_time: float = 6.0,
    dt: float = 1e-5,
    damping_rate: float = 6.0,
    record_fps: float = 100.0,
    obstacle: Optional[Dict[str, Any]] = None,
) -> Recording:
    """The damped Hamiltonian arm (eq. (3)) from rest under constant activations.

    activations: a (3, N) array, or a list of them, one per entry of ``switch_times``
    (s: from 0, strictly increasing, below ``final_time``). final_time, dt: s (dt at most
    the arm's stability limit, ``arm.stable_time_step()``). damping_rate: mass-proportional
    damping, 1/s. record_fps: samples per simulated second. obstacle: None, or
    ``{"center": (x, y), "radius": r, "stiffness": k}`` (m, m, N/m² per unit length of
    arm; stiffness defaults to 1e4), a rigid disc pushing back through a penalty.
    A diverging run raises FloatingPointError.
    """
    d = _octoarm.simulate(
        arm,
        activations,
        [float(t) for t in switch_times],
        final_time,
        dt,
        damping_rate,
        record_fps,
        obstacle,
    )
    return Recording(arm=arm, **d)


def run_scenario(
    path_or_toml: Union[str, os.PathLike],
    out: Optional[Union[str, os.PathLike]] = None,
    statics_only: bool = False,
) -> Dict[str, Any]:
    """Runs a scenario (a TOML file, or TOML text; see docs/scenarios.md) as
    ``cargo xtask <kind>`` does and returns its ``summary.json`` as a dict; with ``out``,
    writes every file the command line writes there. ``statics_only`` is
    ``--statics-only`` (reach and grasp: no simulation)."""
    text = _octoarm.run_scenario(
        path_or_toml, None if out is None else os.fspath(out), statics_only
    )
    return json.loads(text)


class ArmEnvironment(_octoarm.ArmEnvironment):
    """COOMM's environment shape on the octoarm simulation.

    ``ArmEnvironment(final_time, time_step=1e-5, recording_fps=30, arm=None,
    damping_rate=6.0)``; ``reset()`` returns ``(total_steps, state)``;
    ``step(time, activations, n_steps=1)`` holds the (3, N) activations for ``n_steps``
    steps inside Rust and returns ``(time, state, done)``; ``done`` is true once the
    state is not finite (the reason in ``error``). ``state`` is a dict of numpy arrays:
    ``position`` (2, N + 1) m, ``velocity`` (2, N + 1) m/s, ``angle`` (N + 1,) rad,
    ``angular_velocity`` (N + 1,) rad/s. ``recording()`` is what was sampled at
    ``recording_fps`` since ``reset()``.
    """

    def recording(self) -> Recording:
        """The samples since ``reset()``, as a Recording."""
        return Recording(arm=self.arm, **self._recording())
