"""Type stubs of the compiled extension ``rotchain._core`` (the PyO3 bindings in ``src/python``).

Arrays passed in are float64 numpy arrays (1-D ones contiguous); the dicts that come back
are described by the TypedDicts below, which exist for the type checker only."""

from collections.abc import Sequence
from typing import Any, TypedDict, final, type_check_only

from typing_extensions import Self

import numpy as np
from numpy.typing import NDArray

@type_check_only
class LegChecks(TypedDict):
    """The planner's leg checks (``check_legs``), one entry per leg."""

    outcome: list[str]
    end: NDArray[np.float64]
    max_lambda: NDArray[np.float64]
    configurations: NDArray[np.int64]
    lag_gain: NDArray[np.float64]
    transient_gain: NDArray[np.float64]
    slowest: NDArray[np.float64]
    t: list[NDArray[np.float64]]
    branch: list[NDArray[np.float64]]
    lambda_along: list[NDArray[np.float64]]

__version__: str
OUTCOMES: tuple[str, ...]
EIGENSOLVERS: tuple[str, ...]
MASSES: tuple[str, ...]
LINK_MODELS: tuple[str, ...]
FIXED_ENDS: tuple[str, ...]
RECORD_FIELDS: tuple[str, ...]
CONVERGED_FIELDS: tuple[str, ...]
PAPER_STIFFNESS: float
PAPER_CHAIN: dict[str, float]
PAPER_AIR: dict[str, float]
STRUCTURED_FROM_LINKS: int
MAX_THREADS: int
JOINT_SMOOTHING: float

class ConvergenceError(RuntimeError):
    """A numerical method of rotchain did not converge; the message says which and where."""

@type_check_only
class PlantRecord(TypedDict):
    """The chain as a plant (``LumpedModel.plant``): ``a``, ``b``, its equilibrium's positions and omega."""

    a: NDArray[np.float64]
    b: NDArray[np.float64]
    positions: NDArray[np.float64]
    omega: float

@type_check_only
class RunPlantRecord(TypedDict):
    """The plant along a run at one time (``LumpedModel.run_plants``): ``a``, ``b``, the run's rotating-frame positions and velocities, tensions and omega."""

    t: float
    a: NDArray[np.float64]
    b: NDArray[np.float64]
    positions: NDArray[np.float64]
    velocities: NDArray[np.float64]
    tensions: NDArray[np.float64]
    omega: float

@type_check_only
class ConfigurationRecord(TypedDict):
    omega: float
    T: float
    r: float
    h: float
    crossings: int
    lobes: int
    max_tension: float
    s: NDArray[np.float64]
    rho: NDArray[np.float64]
    z: NDArray[np.float64]
    tension: NDArray[np.float64]

@type_check_only
class EquilibriumRecord(TypedDict):
    positions: NDArray[np.float64]
    tensions: NDArray[np.float64]
    mass: float
    rest_length: float
    omega: float
    residual: float

@type_check_only
class RunRecord(TypedDict):
    t: NDArray[np.float64]
    theta: NDArray[np.float64]
    positions: NDArray[np.float64]
    energy: NDArray[np.float64]
    max_stretch: NDArray[np.float64]
    dt: float
    steps: int
    taut: NDArray[np.float64]

@type_check_only
class EnsembleRecord(RunRecord):
    timing: float

_Floats = NDArray[np.float64]

@final
class Chain:
    def __new__(cls, length: float, density: float, diameter: float, g: float, fixed_end: str) -> Self: ...
    def lbar(self, omega: float) -> float: ...
    def forward(self, lbar: _Floats, tbar: _Floats, c: _Floats, rtol: float, atol: float, threads: int | None = None) -> dict[str, NDArray[Any]]: ...
    def fold_determinant(self, lbar: _Floats, tbar: _Floats, c: _Floats, rtol: float, atol: float, threads: int | None = None) -> _Floats: ...
    def configuration(self, lbar: float, tbar: float, c: float, n_points: int, rtol: float, atol: float) -> ConfigurationRecord: ...
    def shoot(
        self, r: float, omega: float, c: float, tbar_min: float, tbar_max: float, n_scan: int, rtol: float, atol: float
    ) -> tuple[float, list[float]]: ...
    def solve_controls(
        self,
        r: float,
        omega: float,
        h: float,
        tbar_min: float,
        tbar_max: float,
        c_min: float,
        c_max: float,
        n_tbar: int,
        n_c: int,
        rtol: float,
        atol: float,
    ) -> list[tuple[float, float, float]]: ...
    def follow(
        self,
        lbar: float,
        tbar: float,
        c: float,
        waypoints: Sequence[tuple[float, ...]],
        max_step: float,
        tbar_max: float,
        rtol: float,
        atol: float,
    ) -> tuple[list[float], list[float], list[float], list[float], str]: ...

@final
class LumpedModel:
    def __new__(
        cls,
        chain: Chain,
        links: int,
        stiffness: float,
        air: tuple[float, float, float] | None = None,
        with_air: bool = False,
        mass: str = "points",
        friction: tuple[float, float, float] | None = None,
    ) -> Self: ...
    def equilibrium(self, lbar: float, tbar: float, c: float) -> EquilibriumRecord: ...
    def air_equilibrium(self, lbar: float, tbar: float, c: float) -> EquilibriumRecord: ...
    def plant(self, lbar: float, tbar: float, c: float) -> PlantRecord: ...
    def run_plants(
        self, x0: _Floats, v0: _Floats, trajectory: Sequence[_Floats], times: Sequence[float], rtol: float = ..., atol: float = ..., friction: tuple[float, float, float] | None = ...
    ) -> list[RunPlantRecord]: ...
    def simulate_closed(
        self,
        x0: _Floats,
        v0: _Floats,
        trajectory: Sequence[_Floats],
        duration: float,
        output_dt: float,
        link_model: str,
        controllers: Sequence[tuple[_Floats, _Floats, _Floats, _Floats]],
        starts: Sequence[float],
        transfers: Sequence[_Floats],
        rate: float,
        latency: float,
        arc_length: Sequence[float],
        noise: float,
        top_noise: float,
        seed: int,
        steady_t: Sequence[float],
        steady: _Floats,
        acceleration: float,
        lost: float,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        friction: tuple[float, float, float] | None = None,
    ) -> dict[str, Any]: ...
    def held_sweep(
        self,
        configurations: _Floats,
        rate: float,
        latency: float,
        weights: tuple[float, float, float, float],
        arc_length: Sequence[float],
        noise: tuple[float, float, float],
        check: str,
        margin: tuple[float, float] | None = None,
        threads: int | None = None,
    ) -> dict[str, Any]: ...
    def jacobian(self, lbar: float, tbar: float, c: float) -> _Floats: ...
    def eigenvalues(self, lbar: float, tbar: float, c: float) -> NDArray[np.complex128]: ...
    def lambda_max(self, lbar: float, tbar: float, c: float, eigensolver: str) -> float: ...
    def simulate(
        self,
        x0: _Floats,
        v0: _Floats,
        trajectory: Sequence[_Floats],
        duration: float,
        output_dt: float,
        link_model: str,
        dt: float | None = None,
        rtol: float = 1e-6,
        atol: float = 1e-8,
        windows: Sequence[tuple[float, float]] | None = None,
        friction: tuple[float, float, float] | None = None,
    ) -> RunRecord: ...
    def rod_air(self, x: _Floats, v: _Floats) -> _Floats: ...
    def steady_shapes(self, configurations: _Floats, tops: _Floats, rods: bool = False) -> _Floats: ...
    def check_legs(
        self,
        starts: _Floats,
        targets: _Floats,
        eigensolver: str,
        max_step: float,
        tbar_max: float,
        rtol: float,
        atol: float,
        give_up_above: float,
        threads: int | None = None,
    ) -> LegChecks: ...
    def sweep(self, lbar: _Floats, tbar: _Floats, c: _Floats, eigensolver: str, rtol: float, atol: float, threads: int | None = None) -> dict[str, NDArray[Any]]: ...
    def converged_sweep(
        self,
        lbar: _Floats,
        tbar: _Floats,
        c: _Floats,
        eigensolver: str,
        rtol: float,
        atol: float,
        min_links: int,
        max_links: int,
        lambda_rtol: float,
        lambda_atol: float,
        stable_below: float,
        threads: int | None = None,
    ) -> dict[str, NDArray[Any]]: ...

#: One run of an ensemble: its model, start positions and velocities, trajectory columns,
#: length (s), friction ``(damping, coulomb, smoothing)`` or None, and index.
_EnsembleCase = tuple["LumpedModel", _Floats, _Floats, Sequence[_Floats], float, "tuple[float, float, float] | None", int]

def ensemble(
    cases: Sequence[_EnsembleCase],
    output_dt: float,
    link_model: str,
    seed: int,
    velocity: float,
    timing: float,
    controls: float,
    knots: float,
    rtol: float = 1e-6,
    atol: float = 1e-8,
    windows: Sequence[tuple[float, float]] | None = None,
    threads: int | None = None,
) -> list[EnsembleRecord]: ...
def sample_trajectory(columns: Sequence[_Floats], times: _Floats) -> tuple[_Floats, _Floats, _Floats]: ...
