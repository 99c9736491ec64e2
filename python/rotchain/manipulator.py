"""The robot that holds the chain: its feasible controls, the timing of a control path
within its limits, and the end-effector trajectory it executes."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._checks import positive
from .simulation.trajectory import Trajectory

if TYPE_CHECKING:
    from .arm.arm import Arm

#: A further limit of the robot: which controls ``(abs(r), omega, h)`` (arrays) it accepts.
Constraint = Callable[[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]], ArrayLike]


class EndEffector(TypedDict):
    """The end effector's motion (:func:`end_effector`): its angle ``theta`` (rad) at the
    times ``t`` (s), and ``position``, ``velocity``, ``acceleration`` (rows ``(x, y, z)``
    in m, m/s, m/s^2) in the inertial frame."""

    t: NDArray[np.float64]
    theta: NDArray[np.float64]
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]


@dataclass(frozen=True)
class Manipulator:
    """The robot's feasible controls and dynamic limits (SI units).

    A control ``(r, omega, h)`` is the attachment radius ``abs(r)`` (m), the rotation
    speed (rad/s) and the height of the top end above the fixed end (m). It is feasible when
    ``r_min <= abs(r) <= r_max``, ``h_min <= h <= h_max``, ``0 < omega <= omega_max``, the
    end effector's circular speed ``omega abs(r) <= speed_max`` (m/s) and centripetal
    acceleration ``omega^2 abs(r) <= centripetal_max`` (m/s^2), and every callable in
    ``constraints`` (taking arrays ``abs(r), omega, h``, returning booleans) accepts it.

    ``rates`` and ``accelerations`` bound ``(dr/dt, domega/dt, dh/dt)`` (m/s, rad/s^2, m/s)
    and their derivatives, for :meth:`time_parameterise`.

    >>> robot = Manipulator.paper()
    >>> robot.feasible([0.04, 0.04, 0.003], [4.0, 14.0, 10.0], [0.45, 0.45, 0.47]).tolist()
    [True, False, False]
    """

    r_min: float = 0.0
    r_max: float = np.inf
    h_min: float = -np.inf
    h_max: float = np.inf
    omega_max: float = np.inf
    speed_max: float = np.inf
    centripetal_max: float = np.inf
    rates: tuple[float, float, float] = (0.02, 2.0, 0.02)
    accelerations: tuple[float, float, float] = (0.05, 2.0, 0.05)
    constraints: tuple[Constraint, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        for name in ("r_max", "omega_max", "speed_max", "centripetal_max"):
            positive(name, getattr(self, name), infinite=True)
        if not (0 <= self.r_min < self.r_max):
            raise ValueError(f"r_min = {self.r_min} is outside its allowed range [0, r_max = {self.r_max})")
        if not (self.h_min < self.h_max):
            raise ValueError(f"h_min = {self.h_min} must be below h_max = {self.h_max}")
        for group in ("rates", "accelerations"):
            values = getattr(self, group)
            if len(values) != 3:
                raise ValueError(f"{group} = {values!r} must be three limits (r, omega, h)")
            for name, v in zip(("r", "omega", "h"), values):
                if not (np.isfinite(v) and v > 0):
                    raise ValueError(f"{group} for {name} = {v} is outside its allowed range (0, inf)")
        if not all(callable(c) for c in self.constraints):
            raise ValueError("constraints must be callables (r, omega, h) -> bool array")

    @classmethod
    def paper(cls) -> Manipulator:
        """The estimated limits of the paper's experiment (a Denso VS-060 holding a 0.5 m
        chain): ``abs(r) <= 0.05`` m; above 5 rad/s, ``abs(r) <= 0.35 / (omega - 5) - 0.008``
        m; and no configuration with both ``abs(r) < 5`` mm and ``h < 0.48`` m. The rate
        and acceleration limits are rotchain's defaults for quasi-static manipulation (the
        paper gives none)."""

        def speed_envelope(r: NDArray[np.float64], omega: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.bool_]:
            with np.errstate(divide="ignore"):
                bound = np.where(omega > 5.0, 0.35 / (omega - 5.0) - 0.008, np.inf)
            return r <= bound

        def clear_of_the_base(r: NDArray[np.float64], omega: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.bool_]:
            return ~((r < 0.005) & (h < 0.48))

        return cls(r_max=0.05, constraints=(speed_envelope, clear_of_the_base))

    @classmethod
    def from_arm(cls, arm: Arm, fixed_end: ArrayLike | None = None, r: ArrayLike | None = None, h: ArrayLike | None = None,
                 **limits: Any) -> Manipulator:
        """The feasible controls of a robot arm (a :class:`~rotchain.Arm`): those whose
        steady circle it holds within its joints' limits
        (:func:`rotchain.arm.envelope.envelope`, on the grid of radii ``r`` and heights
        ``h``, m), the chain's fixed end at ``fixed_end`` (m, the arm's base frame; by
        default the placement that leaves the arm the largest margins at controls near the
        paper's estimated bound, :func:`rotchain.arm.placement.best_fixed_end`). Further
        ``limits`` (``rates``, ``accelerations``, ...) as :class:`Manipulator` takes them."""
        from .arm.envelope import CONTROLS, HEIGHTS, RADII, envelope
        from .arm.placement import best_fixed_end

        end = best_fixed_end(arm, CONTROLS) if fixed_end is None else np.asarray(fixed_end, dtype=np.float64)
        e = envelope(arm, end, RADII if r is None else r, HEIGHTS if h is None else h)
        return cls(r_max=float(e.r[-1]), h_min=float(e.h[0]), h_max=float(e.h[-1]), constraints=(e.feasible, *limits.pop("constraints", ())), **limits)

    def feasible(self, r: ArrayLike, omega: ArrayLike, h: ArrayLike) -> NDArray[np.bool_]:
        """Which controls are feasible (arrays broadcast; ``r`` may be signed)."""
        r, omega, h = np.broadcast_arrays(np.abs(np.asarray(r, dtype=float)), np.asarray(omega, dtype=float), np.asarray(h, dtype=float))
        ok = (
            np.isfinite(r) & np.isfinite(omega) & np.isfinite(h)
            & (r >= self.r_min) & (r <= self.r_max)
            & (h >= self.h_min) & (h <= self.h_max)
            & (omega > 0) & (omega <= self.omega_max)
            & (omega * r <= self.speed_max) & (omega**2 * r <= self.centripetal_max)
        )
        for c in self.constraints:
            ok &= np.asarray(c(r, omega, h), dtype=bool)
        return ok

    def _segment_limits(self, a: ArrayLike, b: ArrayLike, speed: float, acceleration: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Rate and acceleration limits of each control on the straight segment ``a -> b``
        whose path parameter is bounded by ``speed`` and ``acceleration``: a bound on
        ``ds/dt`` is one on every control's rate in proportion to its change."""
        step = np.abs(np.asarray(b, dtype=float) - np.asarray(a, dtype=float))
        with np.errstate(invalid="ignore"):  # inf * 0 where a control does not change
            vmax = np.minimum(self.rates, np.where(step > 0, speed * step, np.inf))
            amax = np.minimum(self.accelerations, np.where(step > 0, acceleration * step, np.inf))
        return vmax, amax

    def segment_time(self, a: ArrayLike, b: ArrayLike, speed: float = np.inf, acceleration: float = np.inf) -> float:
        """Time (s) of the time-optimal rest-to-rest motion along the straight control
        segment ``a -> b`` (rows ``(r, omega, h)``, ``r`` signed), with the path parameter ``s`` (0 to
        1) bounded as in :meth:`time_parameterise`'s ``path_limits``. Along a straight line
        the path speed is at most ``min_k vmax_k / |b_k - a_k|`` and its acceleration
        ``min_k amax_k / |b_k - a_k|``, so the profile is bang-(coast)-bang: the closed form
        of what toppra finds.

        >>> robot = Manipulator(rates=(0.01, 1.0, 0.02), accelerations=(0.02, 0.5, 0.05))
        >>> round(robot.segment_time((0.01, 5.0, 0.47), (0.02, 12.0, 0.49)), 3)   # omega limits it
        9.0
        """
        d = np.abs(np.asarray(b, float) - np.asarray(a, float))
        if not np.any(d > 0):
            return 0.0
        vmax, amax = self._segment_limits(a, b, speed, acceleration)
        with np.errstate(divide="ignore"):
            v = np.min(np.where(d > 0, vmax / d, np.inf))
            acc = np.min(np.where(d > 0, amax / d, np.inf))
        return float(2.0 * np.sqrt(1.0 / acc) if v * v / acc >= 1.0 else 1.0 / v + v / acc)

    def time_parameterise(self, waypoints: ArrayLike, hold: ArrayLike = 0.0, dt: float = 0.01, path_limits: ArrayLike | None = None) -> Trajectory:
        """Times the control path through ``waypoints`` (rows ``(r, omega, h)``, ``r`` signed), each
        segment a straight line in control space traversed as fast as :attr:`rates` and
        :attr:`accelerations` allow (time-optimal path parameterisation, by toppra), from
        rest to rest; the robot then holds each waypoint for ``hold`` seconds (a number, or
        one per waypoint; the paper held 5 s at each goal).

        ``path_limits``, one row ``(speed, acceleration)`` per segment, further bounds the
        segment's path parameter ``s`` (0 to 1 along it): ``ds/dt <= speed`` (1/s) and
        ``|d2s/dt2| <= acceleration`` (1/s^2); the planner uses it to keep the chain
        quasi-static.

        Returns a :class:`~rotchain.Trajectory` sampled every ``dt`` seconds: ``t`` (s),
        ``r`` (m), ``omega`` (rad/s), ``h`` (m), their time derivatives ``r_dot``,
        ``omega_dot``, ``h_dot``, and ``waypoint_times`` (when each waypoint is reached).
        """
        import toppra

        toppra.setup_logging("WARNING")
        w, holds, limits = self._checked_path(waypoints, hold, dt, path_limits)
        # Pieces of samples: times, controls, rates.
        pieces = [(np.array([0.0]), w[:1], np.zeros((1, 3)))]
        waypoint_times = [0.0]

        def hold_at(k: int, t0: float) -> float:
            n = int(np.ceil(holds[k] / dt))
            if n:
                ts = t0 + dt * np.arange(1, n + 1)
                pieces.append((ts, np.repeat(w[k : k + 1], n, axis=0), np.zeros((n, 3))))
            return t0 + n * dt

        t0 = hold_at(0, 0.0)
        for k in range(len(w) - 1):
            if not np.allclose(w[k], w[k + 1]):
                local, x, v, duration = self._segment(w, k, limits[k], dt)
                pieces.append((t0 + local, x, v))
                t0 += duration
            waypoint_times.append(t0)
            t0 = hold_at(k + 1, t0)
        t = np.concatenate([p[0] for p in pieces])
        x = np.concatenate([p[1] for p in pieces])
        v = np.concatenate([p[2] for p in pieces])
        return Trajectory(t, x[:, 0], x[:, 1], x[:, 2], r_dot=v[:, 0], omega_dot=v[:, 1], h_dot=v[:, 2], waypoint_times=waypoint_times)

    def _checked_path(
        self, waypoints: ArrayLike, hold: ArrayLike, dt: float, path_limits: ArrayLike | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`time_parameterise`'s waypoints, holds (one per waypoint) and path limits
        (one row per segment), checked."""
        w = np.asarray(waypoints, dtype=np.float64)
        if w.ndim != 2 or w.shape[1] != 3 or len(w) < 2:
            raise ValueError(f"waypoints must be at least two rows of (r, omega, h), got shape {w.shape}")
        bad = np.flatnonzero(~self.feasible(w[:, 0], w[:, 1], w[:, 2]))
        if bad.size:
            raise ValueError(f"waypoint {int(bad[0])} {tuple(w[bad[0]])} is not feasible for this robot")
        holds = np.broadcast_to(np.asarray(hold, dtype=np.float64), (len(w),))
        if np.any(~np.isfinite(holds) | (holds < 0)):
            raise ValueError(f"hold = {hold!r} must be non-negative seconds")
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt} is outside its allowed range (0, inf)")
        segments = len(w) - 1
        limits = np.full((segments, 2), np.inf) if path_limits is None else np.asarray(path_limits, dtype=np.float64)
        if limits.shape != (segments, 2) or np.any(np.isnan(limits) | (limits <= 0)):
            raise ValueError(f"path_limits must be {segments} rows of positive (speed, acceleration), got {limits.tolist()!r}")
        return w, holds, limits

    def _segment(
        self, w: NDArray[np.float64], k: int, path_limits: NDArray[np.float64], dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], float]:
        """The time-optimal rest-to-rest motion (toppra) along the straight segment from
        waypoint ``k`` of ``w`` to the next, within ``path_limits`` ``(speed,
        acceleration)``: its sample times every ``dt`` after its start, the controls and
        their rates there, and its duration."""
        import toppra
        import toppra.algorithm
        import toppra.constraint

        path = toppra.SplineInterpolator([0.0, 1.0], w[k : k + 2])
        vmax, amax = self._segment_limits(w[k], w[k + 1], *path_limits)
        vlim, alim = np.stack([-vmax, vmax], axis=1), np.stack([-amax, amax], axis=1)
        inst = toppra.algorithm.TOPPRA(
            [toppra.constraint.JointVelocityConstraint(vlim), toppra.constraint.JointAccelerationConstraint(alim)],
            path,
            parametrizer="ParametrizeConstAccel",
        )
        traj = inst.compute_trajectory(0.0, 0.0)
        if traj is None:
            raise ValueError(f"no timing of the segment from waypoint {k} to {k + 1} meets the limits")
        n = max(int(np.ceil(traj.duration / dt)), 1)
        local = np.linspace(0.0, traj.duration, n + 1)[1:]
        return local, traj(local), traj(local, 1), traj.duration


def end_effector(trajectory: Trajectory) -> EndEffector:
    """The end-effector motion the robot executes for a timed control ``trajectory``
    (from :meth:`Manipulator.time_parameterise`, or a mapping of its columns,
    :meth:`Trajectory.of <rotchain.Trajectory.of>`): the angle ``theta(t)``, ``theta' = omega``
    (rad), and ``position``, ``velocity``, ``acceleration`` (arrays ``(n, 3)`` in m, m/s,
    m/s^2) of ``x(t) = (r cos(theta), r sin(theta), h)`` in the inertial frame (``r``
    signed: a path through ``r = 0`` takes the end effector through the axis).
    The angle is integrated with the trapezoidal rule on the trajectory's samples (second
    order in their spacing)."""
    trajectory = Trajectory.of(trajectory)
    t, r, omega, h = (trajectory[k] for k in ("t", "r", "omega", "h"))
    r_dot, omega_dot, h_dot = (trajectory[k] for k in ("r_dot", "omega_dot", "h_dot"))
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
    # Second derivatives of r and h from the sampled first derivatives.
    r_ddot, h_ddot = (np.gradient(d, t) for d in (r_dot, h_dot))
    cos, sin = np.cos(theta), np.sin(theta)
    position = np.stack([r * cos, r * sin, h], axis=1)
    velocity = np.stack([r_dot * cos - r * omega * sin, r_dot * sin + r * omega * cos, h_dot], axis=1)
    acc_radial = r_ddot - r * omega**2
    acc_tangential = 2 * r_dot * omega + r * omega_dot
    acceleration = np.stack([acc_radial * cos - acc_tangential * sin, acc_radial * sin + acc_tangential * cos, h_ddot], axis=1)
    return {"t": t, "theta": theta, "position": position, "velocity": velocity, "acceleration": acceleration}
