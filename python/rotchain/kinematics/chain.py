"""The chain: forward and inverse kinematics of its steady rotation."""

from __future__ import annotations

from typing import TypedDict, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import count, thread_count
from .configuration import Configuration



class Forward(TypedDict):
    """The forward map on arrays (:meth:`Chain.forward`), each of the configurations' shape."""

    r: NDArray[np.float64]
    omega: NDArray[np.float64]
    h: NDArray[np.float64]
    T: NDArray[np.float64]
    max_tension: NDArray[np.float64]
    crossings: NDArray[np.int64]
    lobes: NDArray[np.int64]


def _points(
    Lbar: ArrayLike, Tbar: ArrayLike, c: ArrayLike, threads: int | None
) -> tuple[tuple[int, ...], tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], int | None]:
    """The broadcast shape of ``Lbar, Tbar, c``, the three flattened, and the checked thread count."""
    try:
        arrays = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64) for a in (Lbar, Tbar, c)))
    except ValueError:
        shapes = ", ".join(str(np.shape(a)) for a in (Lbar, Tbar, c))
        raise ValueError(f"Lbar, Tbar, c do not broadcast together: shapes {shapes}") from None
    L, T, C = (np.ascontiguousarray(a).ravel() for a in arrays)
    return arrays[0].shape, (L, T, C), thread_count(threads)


class Chain:
    """A chain rotating about the vertical axis with one end fixed on it.

    Parameters
    ----------
    length : float
        Chain length ``L`` (m).
    density : float
        Linear density ``mu`` (kg/m).
    diameter : float
        Diameter ``d`` (m), for the aerodynamic forces.
    g : float
        Gravitational acceleration (m/s^2).
    fixed_end : {"bottom", "top"}
        ``"bottom"``: the bottom end is fixed (drill strings, the paper). ``"top"``: the top
        end is fixed and gravity pulls away from it (ring spinning); heights are then
        measured downwards from the fixed end and configurations need ``Tbar > Lbar``.

    The defaults are the paper's chain.

    Examples
    --------
    >>> chain = Chain()
    >>> q = chain.configuration(Lbar=17.0, Tbar=0.3, c=0.4)
    >>> round(q.omega, 3), q.crossings, q.lobes
    (18.263, 2, 2)
    >>> [round(x, 6) for x in q.controls] == [round(abs(q.r), 6), round(q.omega, 6), round(q.h, 6)]
    True
    """

    length: float
    density: float
    diameter: float
    g: float
    fixed_end: str

    def __init__(
        self,
        length: float = _core.PAPER_CHAIN["length"],
        density: float = _core.PAPER_CHAIN["density"],
        diameter: float = _core.PAPER_CHAIN["diameter"],
        g: float = _core.PAPER_CHAIN["g"],
        fixed_end: str = _core.FIXED_ENDS[0],
    ) -> None:
        self._core = _core.Chain(float(length), float(density), float(diameter), float(g), str(fixed_end))
        self.length = float(length)
        self.density = float(density)
        self.diameter = float(diameter)
        self.g = float(g)
        self.fixed_end = str(fixed_end)

    def __repr__(self) -> str:
        return (
            f"Chain(length={self.length}, density={self.density}, diameter={self.diameter}, "
            f"g={self.g}, fixed_end={self.fixed_end!r})"
        )

    def Lbar(self, omega: float) -> float:
        """``L omega^2 / g`` for a rotation speed ``omega`` (rad/s)."""
        return self._core.lbar(float(omega))

    def slack(self, r: ArrayLike, h: ArrayLike) -> NDArray[np.float64]:
        """The chain's length beyond the top's distance from the fixed end (m), the top at
        radius ``r`` and height ``h`` (m): how far the top may move away before the chain
        is taut.

        >>> round(float(Chain().slack(0.03, 0.48)), 6)
        0.019063
        """
        return np.asarray(self.length - np.hypot(np.asarray(r, dtype=np.float64), np.asarray(h, dtype=np.float64)))

    def configuration(self, Lbar: float, Tbar: float, c: float, n_points: int = 201, rtol: float = 1e-10, atol: float = 1e-12) -> Configuration:
        """The steady configuration at ``(Lbar, Tbar, c)`` of the cube.

        The shape is integrated from the fixed end with adaptive Dormand–Prince 8(5,3) steps (DOP853)
        (relative tolerance ``rtol``, absolute ``atol``) and sampled at ``n_points``
        equally spaced arclengths from its dense output.

        Raises ``ValueError`` for a configuration outside the cube (``Lbar > 0``, ``Tbar > 0``,
        ``0 < c < 1``; ``Tbar > Lbar`` with the top end fixed) and
        ``rotchain.ConvergenceError`` if the integration fails.
        """
        n = count("n_points", n_points, 2)
        d = self._core.configuration(float(Lbar), float(Tbar), float(c), n, float(rtol), float(atol))
        return Configuration(Lbar=float(Lbar), Tbar=float(Tbar), c=float(c), **d)

    def forward(
        self, Lbar: ArrayLike, Tbar: ArrayLike, c: ArrayLike, rtol: float = 1e-10, atol: float = 1e-12, threads: int | None = None
    ) -> Forward:
        """The forward map on arrays, in parallel and without the GIL.

        ``Lbar``, ``Tbar`` and ``c`` broadcast against each other. Returns a dict of arrays
        of the broadcast shape: ``r`` (m, signed), ``omega`` (rad/s), ``h`` (m), ``T`` (N),
        ``crossings``, ``lobes`` (integers) and ``max_tension`` (N). ``threads`` sets the
        number of worker threads (default: all cores).

        >>> out = Chain().forward([5.0, 17.0], 0.3, [[0.2], [0.4]])
        >>> out["r"].shape, out["crossings"].tolist()
        ((2, 2), [[1, 2], [1, 2]])
        """
        shape, flat, threads = _points(Lbar, Tbar, c, threads)
        out = self._core.forward(*flat, float(rtol), float(atol), threads)
        return cast(Forward, {k: v.reshape(shape) for k, v in out.items()})

    def fold_determinant(
        self, Lbar: ArrayLike, Tbar: ArrayLike, c: ArrayLike, rtol: float = 1e-10, atol: float = 1e-12, threads: int | None = None
    ) -> NDArray[np.float64]:
        """``det d(r, h) / d(Tbar, c)`` at fixed ``Lbar`` (m^2), from the variational
        equations, on arrays that broadcast as in :meth:`forward`.

        It vanishes on a fold, where two configurations merge and the continuation
        (:func:`~rotchain.follow`) stops, and changes sign across one. A quasi-static path
        cannot take the chain through a fold, so configurations on either side of a fold
        surface are reached from each other only by a jump (:func:`~rotchain.planning.folds.regions`).

        >>> d = Chain().fold_determinant(8.0, [0.42, 2.94], [0.2, 0.878])
        >>> [bool(x > 0) for x in d]      # the two sides of the fold at Lbar = 8
        [True, False]
        """
        shape, flat, threads = _points(Lbar, Tbar, c, threads)
        return self._core.fold_determinant(*flat, float(rtol), float(atol), threads).reshape(shape)

    def shoot(
        self,
        r: float,
        omega: float,
        c: float,
        Tbar_min: float = 1e-3,
        Tbar_max: float = 21.0,
        n_scan: int = 240,
        n_points: int = 201,
        rtol: float = 1e-10,
        atol: float = 1e-12,
    ) -> list[Configuration]:
        """The paper's shooting method: every configuration with signed attachment radius
        ``r`` (m) at rotation speed ``omega`` (rad/s) and bottom slope ``c``, with ``Tbar``
        in ``[Tbar_min, Tbar_max]``, sorted by ``Tbar``.

        ``Tbar`` is scanned on ``n_scan`` geometric grid points; sign changes and interior
        extrema of the miss distance bracket the roots, which Newton's method polishes.

        >>> chain = Chain()
        >>> q = chain.configuration(10.0, 2.0, 0.5)
        >>> any(abs(p.Tbar - 2.0) < 1e-8 for p in chain.shoot(q.r, q.omega, 0.5))
        True
        """
        n = count("n_scan", n_scan, 3)
        lbar, roots = self._core.shoot(
            float(r), float(omega), float(c), float(Tbar_min), float(Tbar_max), n, float(rtol), float(atol)
        )
        return [self.configuration(lbar, t, c, n_points, rtol, atol) for t in roots]

    def solve_controls(
        self,
        r: float,
        omega: float,
        h: float,
        Tbar_min: float = 1e-3,
        Tbar_max: float = 21.0,
        c_min: float = 1e-3,
        c_max: float = 0.999,
        grid: tuple[int, int] = (64, 48),
        n_points: int = 201,
        rtol: float = 1e-10,
        atol: float = 1e-12,
    ) -> list[Configuration]:
        """Inverse kinematics: every configuration in the box
        ``[Tbar_min, Tbar_max] x [c_min, c_max]`` that the robot controls produce: the top
        end at radius ``abs(r)`` (m) and height ``h`` (m), turning at ``omega`` (rad/s).

        Configurations on either side of the axis (signed ``r`` of both signs) are
        returned, sorted by ``Tbar`` then ``c``. ``grid = (n_Tbar, n_c)`` is the scan that
        finds candidates for Newton's method; finer finds roots closer together.

        >>> chain = Chain()
        >>> q = chain.configuration(17.0, 0.3, 0.4)
        >>> sols = chain.solve_controls(*q.controls)
        >>> any(abs(p.Tbar - 0.3) < 1e-8 and abs(p.c - 0.4) < 1e-8 for p in sols)
        True
        """
        try:
            n_t, n_c = grid
        except (TypeError, ValueError):
            raise ValueError(f"grid = {grid!r} is not a pair (n_Tbar, n_c)") from None
        pts = self._core.solve_controls(
            float(r),
            float(omega),
            float(h),
            float(Tbar_min),
            float(Tbar_max),
            float(c_min),
            float(c_max),
            count("grid[0]", n_t, 3),
            count("grid[1]", n_c, 3),
            float(rtol),
            float(atol),
        )
        return [self.configuration(l, t, cc, n_points, rtol, atol) for l, t, cc in pts]
