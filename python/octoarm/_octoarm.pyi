"""Type stubs of the extension module (crates/octoarm-py); the public API is octoarm's."""

from os import PathLike
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

class Arm:
    """The tapered planar Cosserat arm (Table I) and its muscles' maximum stresses
    (Table II), SI units."""

    def __init__(
        self,
        elements: int = 100,
        length: float = 0.2,
        radius_base: float = 0.012,
        radius_tip: float = 0.0012,
        youngs_modulus: float = 1e4,
        shear_modulus: float = 40e3 / 9,
        density: float = 1050.0,
        lm_max_stress: float = 19890.0,
        tm_max_stress: float = 13260.0,
    ) -> None: ...
    @property
    def elements(self) -> int:
        """Number of elements N."""
    @property
    def length(self) -> float:
        """Rest length L0, m."""
    @property
    def radius_base(self) -> float:
        """Radius at the base, m."""
    @property
    def radius_tip(self) -> float:
        """Radius at the tip, m."""
    @property
    def youngs_modulus(self) -> float:
        """Young's modulus E, Pa."""
    @property
    def shear_modulus(self) -> float:
        """Shear modulus G, Pa."""
    @property
    def density(self) -> float:
        """Density, kg/m³."""
    @property
    def lm_max_stress(self) -> float:
        """Maximum stress of the longitudinal muscles, Pa."""
    @property
    def tm_max_stress(self) -> float:
        """Maximum stress of the transverse muscle, Pa."""
    @property
    def s(self) -> np.ndarray:
        """Element midpoints' arc length, m, shape (N,)."""
    @property
    def s_nodes(self) -> np.ndarray:
        """Nodes' arc length, m, shape (N + 1,)."""
    @property
    def radius_nodes(self) -> np.ndarray:
        """Radius at each node, m, shape (N + 1,)."""
    @property
    def radius_elements(self) -> np.ndarray:
        """Radius at each element midpoint, m, shape (N,)."""
    def stable_time_step(self) -> float:
        """The largest stable simulation time step, s."""

class ArmEnvironment:
    def __init__(
        self,
        final_time: float,
        time_step: float = 1e-5,
        recording_fps: float = 30.0,
        arm: Optional[Arm] = None,
        damping_rate: float = 6.0,
        allow_unstable_time_step: bool = False,
    ) -> None: ...
    def reset(self) -> Tuple[int, Dict[str, np.ndarray]]: ...
    def step(
        self, time: float, activations: np.ndarray, n_steps: int = 1
    ) -> Tuple[float, Dict[str, np.ndarray], bool]: ...
    @property
    def error(self) -> Optional[str]: ...
    @property
    def arm(self) -> Arm: ...
    @property
    def time_step(self) -> float: ...
    @property
    def stable_time_step(self) -> float: ...
    def _recording(self) -> Dict[str, Any]: ...

def solve_statics(
    arm: Arm, lm_top: Any = None, lm_bottom: Any = None, tm: Any = None
) -> Dict[str, Any]: ...
def optimize_reach(
    arm: Arm,
    target: Sequence[float],
    mu_tip: float = 1e5,
    method: str = "projected-newton",
    tolerance: float = 1e-8,
    max_iterations: Optional[int] = None,
) -> Dict[str, Any]: ...
def optimize_grasp(
    arm: Arm,
    center: Sequence[float],
    radius: float,
    mu_grasp: float = 1e5,
    grasp_from: float = 0.4,
    method: str = "projected-newton",
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
) -> Dict[str, Any]: ...
def simulate(
    arm: Arm,
    activations: Any,
    switch_times: Sequence[float] = ...,
    final_time: float = 6.0,
    dt: float = 1e-5,
    damping_rate: float = 6.0,
    record_fps: float = 100.0,
    obstacle: Optional[Dict[str, Any]] = None,
) -> Dict[str, Any]: ...
def save_shapes_npz(
    path: Union[str, PathLike], arm: Arm, time: np.ndarray, position_collection: np.ndarray
) -> None: ...
def run_scenario(
    path_or_toml: Union[str, PathLike], out: Optional[Union[str, PathLike]] = None, statics_only: bool = False
) -> str: ...
