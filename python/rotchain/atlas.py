"""The stability atlas: what the sweep records on a grid over the cube, and queries on it."""

from __future__ import annotations

import numpy as np

#: The atlas's variables: units and descriptions (they become attributes in the files).
VARIABLES = {
    "lambda_max": ("1/s", "largest real part of the eigenvalues of the lumped model's Jacobian"),
    "crossings": ("1", "axis crossings of the continuous shape (the paper's mode number)"),
    "lobes": ("1", "half-waves of the continuous shape"),
    "r": ("m", "signed attachment radius of the continuous shape"),
    "h": ("m", "height of the top end above the fixed end, continuous shape"),
    "r_discrete": ("m", "signed attachment radius of the lumped equilibrium"),
    "h_discrete": ("m", "height of the top node of the lumped equilibrium"),
    "omega": ("rad/s", "rotation speed"),
    "T": ("N", "vertical force at the fixed end"),
    "max_tension": ("N", "largest tension along the continuous shape"),
}

#: The variables of an atlas whose links were chosen per point (``sweep(converge=True)``).
CONVERGED_VARIABLES = {
    "links": ("1", "links of the lumped model the point was computed with"),
    "converged": ("1", "whether the last doubling of the links kept the verdict and lambda_max"),
}

#: The grid's axes, in the order of the arrays' dimensions.
AXES = {
    "Lbar": "L omega^2 / g, dimensionless rotation speed",
    "Tbar": "T omega^2 / (mu g^2), dimensionless bottom tension",
    "c": "rho'(0), slope of the chain at the fixed end",
}

#: Growth rate (1/s) at or below which a configuration counts as stable. It absorbs the
#: round-off of the eigenvalues (below 1e-9 1/s) without air, where a stable spectrum lies
#: on the imaginary axis; 1e-6 1/s is an e-folding time of eleven days.
STABILITY_TOLERANCE = 1e-6


def described(name: str) -> tuple[str, str]:
    """Units and description of an atlas variable."""
    return VARIABLES[name] if name in VARIABLES else CONVERGED_VARIABLES[name]


class Atlas:
    """Stability and kinematics of the chain on a grid over the cube ``(Lbar, Tbar, c)``.

    Made by :func:`rotchain.sweep`, read by :meth:`load`. Each variable of
    :data:`VARIABLES` is an attribute, an array of shape ``(len(Lbar), len(Tbar), len(c))``;
    so are ``links`` and ``converged`` (:data:`CONVERGED_VARIABLES`) when the links were
    chosen per point, and None otherwise. ``metadata`` says how it was made (chain, air,
    links, stiffness, tolerances, rotchain version, date, the convergence check).
    """

    def __init__(self, Lbar, Tbar, c, data: dict, metadata: dict):
        self.Lbar, self.Tbar, self.c = (np.asarray(a, dtype=np.float64) for a in (Lbar, Tbar, c))
        shape = (self.Lbar.size, self.Tbar.size, self.c.size)
        missing = set(VARIABLES) - set(data)
        if missing:
            raise ValueError(f"atlas data lacks {sorted(missing)}")
        if (set(CONVERGED_VARIABLES) & set(data)) not in (set(), set(CONVERGED_VARIABLES)):
            raise ValueError(f"atlas data has only some of {sorted(CONVERGED_VARIABLES)}")
        for name in (*VARIABLES, *CONVERGED_VARIABLES):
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
        return self.lambda_max.shape

    @property
    def data(self) -> dict[str, np.ndarray]:
        """The variables, by name."""
        return {name: getattr(self, name) for name in (*VARIABLES, *CONVERGED_VARIABLES) if getattr(self, name) is not None}

    @property
    def stable(self) -> np.ndarray:
        """Boolean mask of the stable configurations, ``lambda_max <= STABILITY_TOLERANCE``."""
        return self.lambda_max <= self.metadata.get("stability_tolerance", STABILITY_TOLERANCE)

    def feasible(self, robot) -> np.ndarray:
        """Boolean mask of the configurations whose controls ``robot`` accepts: a
        :class:`~rotchain.Manipulator`, or a callable ``robot(r, omega, h)`` on arrays
        (attachment radius ``abs(r)`` in m, rotation speed in rad/s, height in m)."""
        check = robot.feasible if hasattr(robot, "feasible") else robot
        mask = np.asarray(check(np.abs(self.r), self.omega, self.h), dtype=bool)
        if mask.shape != self.shape:
            raise ValueError(f"robot returned shape {mask.shape}, expected {self.shape}")
        return mask

    def point(self, index) -> tuple[float, float, float]:
        """The cube point ``(Lbar, Tbar, c)`` at a grid index ``(i, j, k)``."""
        i, j, k = index
        return float(self.Lbar[i]), float(self.Tbar[j]), float(self.c[k])

    def nearest(self, r, omega, h, mask=None) -> tuple[int, int, int]:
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
        return tuple(int(i) for i in np.unravel_index(flat, self.shape))

    def slice(self, **where) -> dict[str, np.ndarray]:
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
        conv = m.get("converge")
        links = f"{m['links']} links" if not conv else f"links doubled per point from {conv.get('min_links', m['links'])} up to {conv['max_links']}"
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
        lines.append(f"stable: {stable.mean():.1%} of the grid")
        for k in np.unique(self.crossings):
            mode = self.crossings == k
            lines.append(f"  crossings {k}: {mode.sum():7d} configurations, {stable[mode].mean():6.1%} stable")
        if self.links is not None:
            counts = ", ".join(f"{n}: {np.mean(self.links == n):.1%}" for n in np.unique(self.links))
            unconverged = int(np.count_nonzero(~self.converged))
            lines.append(f"links per point ({counts}); not converged at {conv['max_links']} links: {unconverged} points "
                         f"({unconverged / self.converged.size:.2%} of the grid)")
        conv = m.get("convergence")
        if conv:
            lines.append(
                f"convergence: {conv['sample']} points recomputed with {conv['links']} links: "
                f"verdict changed at {conv['verdict_changed']:.1%}, median |change of lambda_max| "
                f"{conv['median_change']:.2e} 1/s"
            )
        return "\n".join(lines)

    def to_xarray(self):
        """The atlas as an ``xarray.Dataset`` (needs xarray)."""
        import xarray as xr

        dims = tuple(AXES)
        data_vars = {
            name: (dims, arr, {"units": described(name)[0], "long_name": described(name)[1]}) for name, arr in self.data.items()
        }
        coords = {axis: (axis, getattr(self, axis), {"units": "1", "long_name": AXES[axis]}) for axis in AXES}
        from .storage import flat_metadata

        return xr.Dataset(data_vars, coords=coords, attrs=flat_metadata(self.metadata))

    def save(self, path) -> None:
        """Writes the atlas to ``path``: HDF5 (netCDF-4 compatible) for ``.h5``/``.nc``, or
        numpy's ``.npz``. The file appears whole or not at all."""
        from .storage import save

        save(self, path)

    @classmethod
    def load(cls, path) -> Atlas:
        """Reads an atlas written by :meth:`save`."""
        from .storage import load

        return load(path)
