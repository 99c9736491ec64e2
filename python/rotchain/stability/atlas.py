"""The stability atlas: what the sweep records on a grid over the cube, and queries on it."""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol, SupportsIndex

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import atlas_files as storage
from .atlas_variables import ALL_VARIABLES, AXES, OPTIONAL_GROUPS, STABILITY_TOLERANCE, VARIABLES, described

if TYPE_CHECKING:
    import xarray

class _Robot(Protocol):
    def feasible(self, r: ArrayLike, omega: ArrayLike, h: ArrayLike) -> NDArray[np.bool_]: ...


class Atlas:
    """Stability and kinematics of the chain on a grid over the cube ``(Lbar, Tbar, c)``.

    Made by :func:`rotchain.sweep`, read by :meth:`load`. Each variable of
    :data:`VARIABLES` is an attribute, an array of shape ``(len(Lbar), len(Tbar), len(c))``;
    so are ``links`` and ``converged`` (:data:`CONVERGED_VARIABLES`) when the links were
    chosen per configuration, and None otherwise, and ``closed_loop_growth``,
    ``delay_margin`` and ``input_gain`` (:data:`CLOSED_LOOP_VARIABLES`) where the closed
    loop's verdicts were added (:meth:`with_closed_loop`). ``metadata`` says how it was made (chain, air, links,
    stiffness, tolerances, rotchain version, date, the convergence check, the loop).
    """

    Lbar: NDArray[np.float64]
    Tbar: NDArray[np.float64]
    c: NDArray[np.float64]
    lambda_max: NDArray[np.float64]
    crossings: NDArray[np.int64]
    lobes: NDArray[np.int64]
    r: NDArray[np.float64]
    h: NDArray[np.float64]
    r_discrete: NDArray[np.float64]
    h_discrete: NDArray[np.float64]
    omega: NDArray[np.float64]
    T: NDArray[np.float64]
    max_tension: NDArray[np.float64]
    links: NDArray[np.int64] | None
    converged: NDArray[np.bool_] | None
    closed_loop_growth: NDArray[np.float64] | None
    delay_margin: NDArray[np.float64] | None
    input_gain: NDArray[np.float64] | None
    metadata: dict[str, Any]

    def __init__(self, Lbar: ArrayLike, Tbar: ArrayLike, c: ArrayLike, data: Mapping[str, ArrayLike], metadata: Mapping[str, Any]) -> None:
        self.Lbar, self.Tbar, self.c = (np.asarray(a, dtype=np.float64) for a in (Lbar, Tbar, c))
        shape = (self.Lbar.size, self.Tbar.size, self.c.size)
        missing = set(VARIABLES) - set(data)
        if missing:
            raise ValueError(f"atlas data lacks {sorted(missing)}")
        for group in OPTIONAL_GROUPS:
            if (set(group) & set(data)) not in (set(), set(group)):
                raise ValueError(f"atlas data has only some of {sorted(group)}")
        for name in ALL_VARIABLES:
            if name not in data:
                setattr(self, name, None)
                continue
            arr = np.asarray(data[name], dtype=bool) if name == "converged" else np.asarray(data[name])
            if arr.shape != shape:
                raise ValueError(f"atlas variable {name} has shape {arr.shape}, expected {shape}")
            setattr(self, name, arr)
        self.metadata = dict(metadata)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Grid points along ``(Lbar, Tbar, c)``."""
        return (self.Lbar.size, self.Tbar.size, self.c.size)

    @property
    def data(self) -> dict[str, NDArray[Any]]:
        """The variables, by name."""
        return {name: getattr(self, name) for name in ALL_VARIABLES if getattr(self, name) is not None}

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Boolean mask of the stable configurations, ``lambda_max <= STABILITY_TOLERANCE``."""
        return self.lambda_max <= self.metadata.get("stability_tolerance", STABILITY_TOLERANCE)

    @property
    def held(self) -> NDArray[np.bool_]:
        """Boolean mask of the configurations the closed loop holds, ``closed_loop_growth <=
        STABILITY_TOLERANCE`` (NaN, where no loop could be designed, is not held); a
        ValueError where the atlas has no closed-loop verdicts."""
        if self.closed_loop_growth is None:
            raise ValueError("this atlas has no closed-loop verdicts: rotchain.control.held_atlas (rotchain control --atlas) adds them")
        with np.errstate(invalid="ignore"):
            return np.asarray(self.closed_loop_growth <= self.metadata.get("stability_tolerance", STABILITY_TOLERANCE))

    def with_closed_loop(self, growth: ArrayLike, margin: ArrayLike, input_gain: ArrayLike, loop: Mapping[str, Any]) -> Atlas:
        """The same atlas with the closed loop's verdicts on the grid: its growth (1/s), its
        delay margin (s) and the input gain (s) of the growing mode the top reaches least,
        and ``loop`` (how it was designed) as ``metadata["closed_loop"]``."""
        verdicts = {"closed_loop_growth": growth, "delay_margin": margin, "input_gain": input_gain}
        data = {**self.data, **{name: np.asarray(v, dtype=np.float64) for name, v in verdicts.items()}}
        return Atlas(self.Lbar, self.Tbar, self.c, data, {**self.metadata, "closed_loop": dict(loop)})

    def feasible(self, robot: _Robot | Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], ArrayLike]) -> NDArray[np.bool_]:
        """Boolean mask of the configurations whose controls ``robot`` accepts: a
        :class:`~rotchain.Manipulator`, or a callable ``robot(r, omega, h)`` on arrays
        (attachment radius ``abs(r)`` in m, rotation speed in rad/s, height in m)."""
        check = robot.feasible if hasattr(robot, "feasible") else robot
        mask = np.asarray(check(np.abs(self.r), self.omega, self.h), dtype=bool)
        if mask.shape != self.shape:
            raise ValueError(f"robot returned shape {mask.shape}, expected {self.shape}")
        return mask

    def configuration(self, index: Sequence[SupportsIndex] | NDArray[np.integer[Any]]) -> tuple[float, float, float]:
        """The configuration ``(Lbar, Tbar, c)`` at a grid index ``(i, j, k)``."""
        i, j, k = index
        return float(self.Lbar[i]), float(self.Tbar[j]), float(self.c[k])

    def nearest(self, r: float, omega: float, h: float, mask: ArrayLike | None = None) -> tuple[int, int, int]:
        """Grid index of the configuration whose controls are nearest to
        ``(abs(r), omega, h)``, optionally among ``mask`` only. Distances are measured in
        chain lengths for ``r`` and ``h`` and relative to ``omega`` for the speed.

        Several configurations share one control (see :meth:`Chain.solve_controls`); this
        is the nearest grid point, not the configuration a manipulation path leads to.
        """
        if not (np.isfinite(omega) and omega > 0):
            raise ValueError(f"omega = {omega} is outside its allowed range (0, inf)")
        if not (np.isfinite(r) and np.isfinite(h)):
            raise ValueError(f"r = {r} and h = {h} must be finite")
        length = float(self.metadata["chain"]["length"])
        d = ((np.abs(self.r) - abs(r)) / length) ** 2 + ((self.omega - omega) / omega) ** 2 + ((self.h - h) / length) ** 2
        if mask is not None:
            d = np.where(mask, d, np.inf)
        flat = int(np.argmin(d))
        if not np.isfinite(d.flat[flat]):
            raise ValueError("no grid configuration in the mask")
        i, j, k = (int(n) for n in np.unravel_index(flat, self.shape))
        return i, j, k

    def slice(self, **where: float) -> dict[str, Any]:
        """The variables on the grid plane nearest to one fixed axis value, e.g.
        ``atlas.slice(Tbar=3.0)``; the dict also holds the two remaining axes and the
        value actually used."""
        if len(where) != 1 or next(iter(where)) not in AXES:
            raise ValueError(f"slice takes one of {list(AXES)}, got {list(where)}")
        (axis, value), = where.items()
        dim = list(AXES).index(axis)
        grid = getattr(self, axis)
        k = int(np.argmin(np.abs(grid - value)))
        out = {name: np.take(arr, k, axis=dim) for name, arr in self.data.items()}
        out["stable"] = np.take(self.stable, k, axis=dim)
        for other in AXES:
            if other != axis:
                out[other] = getattr(self, other)
        out[axis] = float(grid[k])
        return out

    def summary(self) -> str:
        """A few lines for a person: grid, model, stable fraction per mode, convergence."""
        m = self.metadata
        conv = m.get("converge") or {}
        links = f"{m['links']} links" if not conv else f"links doubled per configuration from {conv.get('min_links', m['links'])} up to {conv['max_links']}"
        # Doubled links hold the chain's axial stiffness (LumpedModel.with_links).
        stiffness = f"stiffness {m['stiffness']:g} N/m" + (f" at {m['links']} links, scaled with them" if conv else "")
        lines = [
            f"grid {self.shape[0]} x {self.shape[1]} x {self.shape[2]} = {self.lambda_max.size} configurations: "
            f"Lbar {self.Lbar[0]:g}..{self.Lbar[-1]:g}, Tbar {self.Tbar[0]:g}..{self.Tbar[-1]:g}, c {self.c[0]:g}..{self.c[-1]:g}",
            f"lumped model: {links}, link masses as {m.get('mass', 'points')}, {stiffness}, air {m['air'] if m['air'] else 'none'}, "
            f"linearised about the {m.get('equilibrium', 'drag-free')} equilibrium, lambda_max by the {m.get('eigensolver', 'dense')} eigensolver",
        ]
        if "seconds" in m:
            lines.append(f"time: {m['seconds']:.1f} s on {m['threads']} threads")
        stable = self.stable
        held = self.held if self.closed_loop_growth is not None else None
        lines.append(f"stable: {stable.mean():.1%} of the grid" + ("" if held is None else f", held by the closed loop: {held.mean():.1%}"))
        for k in np.unique(self.crossings):
            mode = self.crossings == k
            lines.append(f"  crossings {k}: {mode.sum():7d} configurations, {stable[mode].mean():6.1%} stable" + ("" if held is None else f", {held[mode].mean():6.1%} held"))
        if self.links is not None and self.converged is not None:
            counts = ", ".join(f"{n}: {np.mean(self.links == n):.1%}" for n in np.unique(self.links))
            unconverged = int(np.count_nonzero(~self.converged))
            lines.append(f"links per configuration ({counts}); not converged at {conv['max_links']} links: {unconverged} configurations "
                         f"({unconverged / self.converged.size:.2%} of the grid)")
        conv = m.get("convergence")
        if conv:
            lines.append(
                f"convergence: {conv['sample']} configurations recomputed with {conv['links']} links: "
                f"verdict changed at {conv['verdict_changed']:.1%}, median |change of lambda_max| "
                f"{conv['median_change']:.2e} 1/s"
            )
        return "\n".join(lines)

    def to_xarray(self) -> xarray.Dataset:
        """The atlas as an ``xarray.Dataset`` (needs xarray)."""
        import xarray as xr

        dims = tuple(AXES)
        data_vars = {
            name: (dims, arr, {"units": described(name)[0], "long_name": described(name)[1]}) for name, arr in self.data.items()
        }
        coords = {axis: (axis, getattr(self, axis), {"units": "1", "long_name": AXES[axis]}) for axis in AXES}
        return xr.Dataset(data_vars, coords=coords, attrs=storage.flat_metadata(self.metadata))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the atlas to ``path``: HDF5 (netCDF-4 compatible) for ``.h5``/``.nc``, or
        numpy's ``.npz``. The file appears whole or not at all."""
        storage.save(self, path)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Atlas:
        """Reads an atlas written by :meth:`save`."""
        return cls(*storage.load(path))
