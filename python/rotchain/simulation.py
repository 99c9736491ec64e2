"""Time-domain simulation of the lumped chain driven by the robot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .manipulator import end_effector
from .stability import LumpedModel


@dataclass(frozen=True, eq=False)
class Simulation:
    """A simulated execution, sampled in time.

    Attributes
    ----------
    t : numpy.ndarray
        Times (s).
    positions : numpy.ndarray, shape (frames, links + 1, 3)
        Node positions in the inertial frame (m).
    rotating : numpy.ndarray, shape (frames, links + 1, 3)
        The same in the frame turning with the robot (at its angle ``theta(t)``), in which
        the start configuration lies in the ``x z`` plane with its top at ``x`` = signed
        ``r``.
    crossings, lobes : numpy.ndarray of int
        Sign changes of the nodes' ``x`` (the axis crossings) and of its differences (the
        half-waves), in the rotating frame, at each time.
    energy : numpy.ndarray
        Mechanical energy of the moving nodes and links (J); with the top at rest and no air
        it is conserved, which measures the integration error.
    max_stretch : numpy.ndarray
        Largest relative stretch of a link (the constraint drift of the stiff links).
    distance : numpy.ndarray or None
        For a planned trajectory (one that carries the configuration along it, as a
        :class:`~rotchain.Plan`'s does): the largest distance of a node from where the plan
        puts it (m), the planned configuration's steady shape with air and its top where the
        robot holds it; None otherwise.
    dt : float
        Integration step (s).
    """

    t: np.ndarray
    positions: np.ndarray
    rotating: np.ndarray
    crossings: np.ndarray
    lobes: np.ndarray
    energy: np.ndarray
    max_stretch: np.ndarray
    distance: np.ndarray | None
    dt: float


def _sign_changes(a: np.ndarray) -> np.ndarray:
    """Sign changes along the last axis (a node exactly on the axis counts for neither side)."""
    return np.count_nonzero(a[..., 1:] * a[..., :-1] < 0, axis=-1)


def simulate(model: LumpedModel, start, trajectory, duration=None, output_dt=0.01, dt=None) -> Simulation:
    """Simulates the ``model`` chain in the inertial frame while the robot executes
    ``trajectory`` (the timed controls of :meth:`Manipulator.time_parameterise`, or a
    plan's), from the steady shape of ``start`` (``(Lbar, Tbar, c)`` or a Configuration)
    turning rigidly at its rotation speed: with air, the equilibrium with air, where drag
    makes the chain trail out of its plane.

    The bottom node is fixed, the top follows the end-effector path
    ``(r cos(theta), r sin(theta), h)``, ``r`` signed as in the start configuration (its
    top at ``x = r`` in its own plane); gravity, the stiff links and (unless the
    model has none) the air act on the rest. Velocity Verlet with a step below the links'
    stability limit; ``duration`` defaults to the trajectory's, samples every
    ``output_dt`` seconds. A trajectory with the planned configuration along it (columns
    ``Lbar``, ``Tbar``, ``c``) also gives the distance from the plan.
    """
    if hasattr(start, "Lbar"):
        start = (start.Lbar, start.Tbar, start.c)
    ee = end_effector(trajectory)
    if duration is None:
        duration = float(ee["t"][-1])
    omega = float(trajectory["omega"][0])
    q = model.chain.configuration(*start)
    if abs(omega - q.omega) > 1e-9 * q.omega:
        raise ValueError(f"the trajectory starts at omega = {omega} rad/s, the start configuration turns at {q.omega} rad/s")
    # The lumped chain whose top is where the robot holds it: the continuous controls put
    # the lumped top a discretisation error away, and a jump there would ring the links.
    r0, h0 = float(trajectory["r"][0]), float(trajectory["h"][0])
    if r0 * q.r < 0:
        raise ValueError(f"the trajectory starts at signed r = {r0} m, the start configuration's top is at r = {q.r} m, on the other side")
    x0 = np.ascontiguousarray(model.steady_shape(*start, r=r0, h=h0))
    v0 = np.stack([-omega * x0[:, 1], omega * x0[:, 0], np.zeros(len(x0))], axis=1)
    # The frame turning with the configuration: at angle theta(t) (theta' = omega), the top
    # at x = signed r in it. Past the trajectory's end the robot holds its last controls.
    t_drive, theta = ee["t"], ee["theta"]
    w_t = np.asarray(trajectory["omega"], dtype=float)
    r_t, h_t = np.asarray(trajectory["r"], dtype=float), np.asarray(trajectory["h"], dtype=float)
    if duration > t_drive[-1]:
        extra = np.array([t_drive[-1] + max(duration - t_drive[-1], output_dt) + output_dt])
        theta = np.append(theta, theta[-1] + w_t[-1] * (extra[0] - t_drive[-1]))
        r_t, h_t, w_t = np.append(r_t, r_t[-1]), np.append(h_t, h_t[-1]), np.append(w_t, w_t[-1])
        t_drive = np.append(t_drive, extra)
    drive = [np.ascontiguousarray(a, dtype=np.float64) for a in (t_drive, r_t, theta, w_t, h_t)]
    out = model._core.simulate(x0, v0, drive, float(duration), float(output_dt), dt)
    th = out["theta"]
    p = out["positions"]
    cos, sin = np.cos(-th)[:, None], np.sin(-th)[:, None]
    rotating = np.stack([p[..., 0] * cos - p[..., 1] * sin, p[..., 0] * sin + p[..., 1] * cos, p[..., 2]], axis=-1)
    distance = None
    if all(k in trajectory for k in ("Lbar", "Tbar", "c")):
        # Past the trajectory's end the plan holds its last configuration.
        planned = np.stack([np.interp(out["t"], trajectory["t"], np.asarray(trajectory[k], dtype=float)) for k in ("Lbar", "Tbar", "c")], axis=1)
        tops = np.stack([np.interp(out["t"], t_drive, r_t), np.interp(out["t"], t_drive, h_t)], axis=1)
        shapes = model._core.steady_shapes(np.ascontiguousarray(planned), np.ascontiguousarray(tops))
        distance = np.linalg.norm(rotating - shapes, axis=2).max(axis=1)
    rho = rotating[:, 1:, 0]
    return Simulation(
        t=out["t"],
        positions=p,
        rotating=rotating,
        crossings=_sign_changes(rho),
        lobes=_sign_changes(np.diff(rotating[..., 0], axis=1)),
        energy=out["energy"],
        max_stretch=out["max_stretch"],
        distance=distance,
        dt=out["dt"],
    )
