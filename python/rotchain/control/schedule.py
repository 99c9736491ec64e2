"""A gain schedule: loops designed at configurations along a path through the cube, each
taking over at its time, the estimate carried from one to the next, and the loops checked
between their configurations, not only at them (``docs/control.md``).

Each loop is the default one (:func:`~rotchain.control.lqr.design` and
:func:`~rotchain.control.kalman.kalman`) of the model at its configuration. When loop
``k + 1`` takes over, its estimate is loop ``k``'s lifted to the full state and projected
on loop ``k + 1``'s slow modes, ``r' = P_{k+1} L_k r``, and the commands on their way go
on; the markers' reference moves with the path (the steady markers of each sample,
linear between them). A loop is checked frozen on the plants of the samples it holds and
on those halfway between them: a schedule is as dense as the plant's change lets one loop
hold the next samples' plants.
"""

from __future__ import annotations

import base64
import binascii
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._checks import non_negative
from .._core import ConvergenceError
from ..lumped.model import LumpedModel
from ..stability.atlas_variables import STABILITY_TOLERANCE
from .export import system
from .feedback import Loop
from .kalman import DISTURBANCE, kalman
from .lqr import Weights, design
from .plant import Plant
from .sampled import Sampling
from .sensing import Markers, on_links

#: The version of the schedule's record in a plan file: 2 keeps each matrix as its
#: little-endian float64 bytes in base64 (:func:`encoded`), 1 (still read) as lists.
RECORD_VERSION = 2
READABLE_RECORDS = (1, 2)
#: The most (a share) a loop may amplify the chain's deviation over its dwell, on its own
#: plant or on another it holds (``growth x dwell``):
#: lightly damped modes that no loop acts on may grow slowly there, and do for the dwell
#: alone.
BETWEEN = 0.01
#: The largest growth rate (1/s) of the last loop, which holds the goal for good, that
#: counts as held: the full plant's check is uncertain by about 1e-5 1/s, its stiff axial
#: modes' real parts unresolved in double precision (``docs/control.md``).
RESOLVED = 1e-4
#: The largest move of any node (m) between the configurations of consecutive loops of a
#: schedule along a path.
STEP = 2e-3
#: The largest relative change of the rotation speed between consecutive loops: their
#: plants change with it more than with the shape (a loop designed at one speed loses
#: the plant at 30 % faster, measured at the slowest rotation).
OMEGA_STEP = 0.01
#: A vector's components turned half a turn about the axis.
HALF_TURN = np.array([-1.0, -1.0, 1.0])


@dataclass(frozen=True)
class GainSchedule:
    """Discrete controllers ``(A, B, C, D)`` (:func:`~rotchain.control.export.system`)
    designed at ``configurations`` (rows ``(Lbar, Tbar, c)``) of ``model``, controller
    ``k`` taking over at ``starts[k]`` (s; before the first, the robot follows its
    controls alone); ``transfers[k]`` maps controller ``k``'s state
    onto controller ``k + 1``'s; ``reference`` the markers' steady positions at each
    sample of the path with the top at the chain's controls (``(samples, markers, 3)``,
    m, the robot's frame) at the times ``reference_t``; the loops' ``sampling`` and
    ``markers``; ``growth`` each loop's largest growth rate at its own configuration and
    ``between`` each loop's largest on the other plants it holds, those of the samples
    after its own and halfway between them (1/s; the last NaN); ``half_turn`` whether the shapes are held
    turned half a turn about the axis (:meth:`turned`). Where the chain is stable alone and the
    loop would not hold it, the loop only watches (its estimator runs, it commands
    nothing) and its growth rates are the open loop's."""

    model: LumpedModel
    configurations: NDArray[np.float64]
    starts: NDArray[np.float64]
    systems: list[tuple[NDArray[np.float64], ...]]
    transfers: list[NDArray[np.float64]]
    reference_t: NDArray[np.float64]
    reference: NDArray[np.float64]
    sampling: Sampling
    markers: Markers
    growth: NDArray[np.float64]
    between: NDArray[np.float64]
    half_turn: bool = False

    @property
    def held(self) -> bool:
        """Whether every loop holds, over its dwell, its own plant and the others it holds
        (:data:`BETWEEN`), and the last its own for good (:data:`RESOLVED`)."""
        return not self.failing().any() and bool(self.growth[-1] <= RESOLVED)

    def loop_samples(self) -> NDArray[np.int64]:
        """The sample (of ``reference_t``) at which each loop was designed: the first, then
        the first sample after each loop's start, which lies halfway between two samples'
        times."""
        return np.concatenate([[0], np.searchsorted(self.reference_t, self.starts[1:], side="right")]).astype(np.int64)

    def failing(self) -> NDArray[np.bool_]:
        """For each loop but the last, whether it lets its own plant or another it holds
        grow the chain's deviation by more than :data:`BETWEEN` over its dwell."""
        dwell = np.diff(self.starts)
        return np.asarray(np.maximum(self.growth[:-1], self.between[:-1]) * dwell > BETWEEN)

    def turned(self) -> GainSchedule:
        """The same loops for the shapes turned half a turn about the axis, in the robot's
        frame (turned back if they were): for a robot that holds a configuration's top at
        ``-r`` (a configuration's ``r`` is signed by its shape; a history of controls may
        hold the top on the other side). Each frame's and command's ``x`` and ``y`` change
        sign."""
        measured = np.tile(HALF_TURN, len(self.markers.positions) + 1)
        systems: list[tuple[NDArray[np.float64], ...]] = [(A, B * measured, HALF_TURN[:, None] * C, HALF_TURN[:, None] * D * measured) for A, B, C, D in self.systems]
        return replace(self, systems=systems, reference=self.reference * HALF_TURN, half_turn=not self.half_turn)

    def shifted(self, dt: float) -> GainSchedule:
        """The same loops ``dt`` seconds later: for a schedule designed from a leg's own
        start, run after what comes before it (``dt`` finite, ``>= 0``)."""
        dt = non_negative("dt", dt)
        return replace(self, starts=self.starts + dt, reference_t=self.reference_t + dt)

    def followed_by(self, then: GainSchedule, let_go: float | None = None) -> GainSchedule:
        """These loops, then ``then``'s from its first start, its estimate starting from
        nothing, as when it closes alone; with ``let_go`` (s), no loop from then until
        ``then`` starts. The shapes are judged as ``then`` holds them (its ``half_turn``).

        >>> import rotchain
        >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
        >>> a, b = gain_schedule(model, [(11.0, 1.0, 0.6)], [0.0]), gain_schedule(model, [(11.0, 1.05, 0.6)], [0.0])
        >>> ab = a.followed_by(b.shifted(2.0), let_go=1.0)
        >>> ab.starts.tolist(), len(ab.transfers)
        ([0.0, 1.0, 2.0], 2)
        """
        after = self.starts[-1] if let_go is None else float(let_go)
        if not (self.starts[-1] <= after < then.starts[0]) or (let_go is not None and after == self.starts[-1]):
            raise ValueError(f"then starts at {then.starts[0]:g} s and let_go = {let_go}: each must come after this schedule's last loop starts "
                             f"({self.starts[-1]:g} s), let_go before then")
        last, following = self.systems[-1][0].shape[0], then.systems[0][0].shape[0]
        if let_go is None:
            rows, starts, systems, joins = np.empty((0, 3)), [], [], [np.zeros((following, last))]
        else:
            # A controller of one idle state that commands nothing holds the gap.
            measured = 3 * len(self.markers.positions) + 3
            idle = (np.zeros((1, 1)), np.zeros((1, measured)), np.zeros((3, 1)), np.zeros((3, measured)))
            rows, starts, systems, joins = self.configurations[-1:], [float(let_go)], [idle], [np.zeros((1, last)), np.zeros((following, 1))]
        unchecked = [np.nan] * len(systems)
        # From then's first reference sample on, the markers' reference is then's.
        kept = self.reference_t < then.reference_t[0]
        return GainSchedule(self.model, np.vstack([self.configurations, rows, then.configurations]), np.concatenate([self.starts, starts, then.starts]),
                            [*self.systems, *systems, *then.systems], [*self.transfers, *joins, *then.transfers],
                            np.concatenate([self.reference_t[kept], then.reference_t]), np.concatenate([self.reference[kept], then.reference]), self.sampling, self.markers,
                            np.concatenate([self.growth, unchecked, then.growth]), np.concatenate([self.between, unchecked, then.between]), then.half_turn)

    def to_record(self) -> dict[str, Any]:
        """The schedule as plain lists, for a plan's JSON file (``docs/planning.md``)."""
        return {
            "version": RECORD_VERSION, "model": self.model.to_metadata(),
            "rate": self.sampling.rate, "latency": self.sampling.latency,
            "markers": {"arc_length": list(self.markers.positions), "noise": self.markers.noise},
            "configurations": self.configurations.tolist(), "starts": self.starts.tolist(),
            "controllers": [{name: encoded(m) for name, m in zip("ABCD", s)} for s in self.systems],
            "transfers": [encoded(m) for m in self.transfers],
            "reference_t": self.reference_t.tolist(), "reference": self.reference.tolist(),
            "growth": self.growth.tolist(), "between": [None if np.isnan(x) else x for x in self.between.tolist()],
            "half_turn": self.half_turn,
        }

    @classmethod
    def from_record(cls, record: Mapping[str, Any], model: Mapping[str, Any] | None = None) -> GainSchedule:
        """The schedule of a plan file's record, checked: a ValueError names what does not
        fit (its chain or links against the plan's ``model``, its sensing, or a controller's
        size), or what is missing."""
        try:
            return _from_record(record, model)
        except (KeyError, TypeError, IndexError) as e:
            raise ValueError(f"the plan's gain schedule is incomplete or truncated: {type(e).__name__} {e}") from None


def encoded(m: ArrayLike) -> dict[str, Any]:
    """A matrix as a plan file keeps it: ``{"shape": [rows, columns], "float64": ...}``,
    its entries row by row as little-endian float64 bytes in base64 (half the size of
    decimal lists, and exact)."""
    a = np.ascontiguousarray(m, dtype="<f8")
    return {"shape": list(a.shape), "float64": base64.b64encode(a.tobytes()).decode("ascii")}


def decoded(value: Any) -> NDArray[np.float64]:
    """The matrix of :func:`encoded` (or of a version 1 record's nested lists)."""
    if not isinstance(value, Mapping):
        return np.asarray(value, dtype=np.float64)
    try:
        raw = base64.b64decode(value["float64"], validate=True)
    except binascii.Error as e:
        raise ValueError(f"a matrix of the gain schedule is not base64: {e}") from None
    shape = tuple(int(n) for n in value["shape"])
    if len(raw) != 8 * int(np.prod(shape)):
        raise ValueError(f"a matrix of the gain schedule has {len(raw) // 8} entries, not the {int(np.prod(shape))} of its shape {shape}")
    return np.frombuffer(raw, dtype="<f8").reshape(shape).astype(np.float64)


def _from_record(record: Mapping[str, Any], plan_model: Mapping[str, Any] | None) -> GainSchedule:
    if record.get("version") not in READABLE_RECORDS:
        raise ValueError(f"the plan's gain schedule is of version {record.get('version')!r}, not one of {READABLE_RECORDS}")
    m = record["model"]
    if plan_model is not None and m["chain"] != plan_model["chain"]:
        raise ValueError(f"the gain schedule was designed for the chain {m['chain']}, the plan's is {plan_model['chain']}")
    model = LumpedModel.from_metadata(m)
    sampling, markers = Sampling(float(record["rate"]), float(record["latency"])), Markers(tuple(float(s) for s in record["markers"]["arc_length"]), float(record["markers"]["noise"]))
    systems = [tuple(decoded(c[name]) for name in "ABCD") for c in record["controllers"]]
    configurations, starts = np.asarray(record["configurations"], dtype=np.float64), np.asarray(record["starts"], dtype=np.float64)
    reference = np.asarray(record["reference"], dtype=np.float64)
    schedule = GainSchedule(model, configurations, starts, systems, [decoded(t) for t in record["transfers"]],
                            np.asarray(record["reference_t"], dtype=np.float64), reference, sampling, markers,
                            np.asarray(record["growth"], dtype=np.float64), np.array([np.nan if x is None else x for x in record["between"]], dtype=np.float64),
                            bool(record.get("half_turn", False)))
    _check_schedule(schedule)
    return schedule


def _check_schedule(s: GainSchedule) -> None:
    """Refuses a schedule whose parts do not fit one another, naming the part."""
    n, markers = len(s.systems), len(s.markers.positions)
    if n == 0 or s.configurations.shape != (n, 3) or s.starts.shape != (n,) or len(s.transfers) != n - 1:
        raise ValueError(f"the gain schedule's {n} controllers do not match its {len(s.configurations)} configurations, {len(s.starts)} starts and {len(s.transfers)} transfers")
    measured = 3 * markers + 3
    for k, (A, B, C, D) in enumerate(s.systems):
        if A.shape[0] != A.shape[1] or B.shape != (A.shape[0], measured) or C.shape != (3, A.shape[0]) or D.shape != (3, measured):
            raise ValueError(f"controller {k} of the gain schedule does not fit its {markers} markers: A {A.shape}, B {B.shape}, C {C.shape}, D {D.shape}")
    if s.reference.shape != (len(s.reference_t), markers, 3):
        raise ValueError(f"the gain schedule's reference has shape {s.reference.shape}, not ({len(s.reference_t)}, {markers}, 3)")


def gain_schedule(model: LumpedModel, configurations: ArrayLike, times: ArrayLike, sampling: Sampling = Sampling(), markers: Markers = Markers.even(),
                  weights: Weights = Weights(), disturbance: float = DISTURBANCE, designed: dict[tuple[float, ...], Designed] | None = None) -> GainSchedule:
    """The loops of ``model`` along ``configurations`` (rows ``(Lbar, Tbar, c)``, the
    samples of a path), which it reaches at ``times`` (s, ascending from 0 on), the loop
    closed at the first. A loop designed at a sample holds the samples after it while it
    holds their plants and the plants halfway between them over its whole dwell
    (:func:`_spans`); the next is designed at the first sample it does not hold, and
    takes over halfway between that sample's time and the previous one's. The last sample
    has its own loop. The markers' reference is every sample's steady shape. ``designed``
    keeps the loops designed, by configuration, for the next call on the same model and
    design. :class:`Unschedulable` (a :class:`~rotchain.ConvergenceError`) names the
    configuration where the model's equilibrium does not converge, at a loop or halfway
    between two.

    >>> import rotchain
    >>> model = rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods")
    >>> s = gain_schedule(model, [(11.0, 1.0, 0.6), (11.0, 1.05, 0.6)], [0.0, 1.0])
    >>> s.held, s.starts.tolist(), [m.shape for m in s.transfers] == [(s.systems[1][0].shape[0], s.systems[0][0].shape[0])]
    (True, [0.0, 0.5], True)
    """
    q = np.atleast_2d(np.asarray(configurations, dtype=np.float64))
    t = np.asarray(times, dtype=np.float64)
    if q.shape[1] != 3 or len(t) != len(q) or not t[0] >= 0 or np.any(np.diff(t) <= 0):
        raise ValueError(f"times = {t.tolist()} must be ascending times from 0 s on, one per configuration ({len(q)})")
    cache = {} if designed is None else designed
    spans = _spans(model, q, t, lambda row: _designed(model, row, sampling, markers, weights, disturbance, cache))
    at = [d for _, d, _ in spans]
    systems = [system(d.loop, acting=not d.watching) for d in at]
    transfers = [_transfer(a.loop, b.loop, s[0].shape[0] - a.loop.estimator.Phi.shape[0]) for a, b, s in zip(at[:-1], at[1:], systems)]
    # The robot holds the top at the chain's controls, a discretisation error from the
    # lumped equilibrium's own top: the markers' reference is the shape with the top there.
    shapes, _ = model.shapes_at_controls(q)
    if np.isnan(shapes).any():
        raise ValueError(f"no steady shape at {q[np.isnan(shapes).any(axis=(1, 2))][0]}: the model's equilibrium does not converge there")
    reference = np.stack([on_links(markers.positions, x) for x in shapes])
    first = np.array([a for a, _, _ in spans])
    starts = np.concatenate([t[:1], 0.5 * (t[first[1:] - 1] + t[first[1:]])])
    return GainSchedule(model, q[first], starts, systems, transfers, t, reference, sampling, markers, np.array([d.growth for d in at]),
                        np.array([b for _, _, b in spans]))


def _spans(model: LumpedModel, q: NDArray[np.float64], t: NDArray[np.float64], designed_at: Callable[[NDArray[np.float64]], Designed]) -> list[tuple[int, Designed, float]]:
    """The loops along the samples ``q`` at times ``t``: each loop's first sample, the
    loop designed there, and its largest growth rate (1/s) on the plants it holds besides
    its own (NaN for the last loop, which holds the goal for good). A loop holds the next
    sample while its growth rate on that sample's plant and on the plant halfway to the
    one after, times the loop's dwell up to that halfway point, stays within
    :data:`BETWEEN`: one loop per sample where the plant changes fast, fewer where it
    changes slowly. A loop only watching holds only samples where the chain does not grow
    faster than it may over the dwell either."""
    spans: list[tuple[int, Designed, float]] = []
    n, a = len(q), 0
    while a < n - 1:
        d = designed_at(q[a])
        begin = t[0] if a == 0 else 0.5 * (t[a - 1] + t[a])
        worst, b = d.between(model, 0.5 * (q[a] + q[a + 1])), a
        while b + 2 < n:
            try:
                further = max(d.between(model, q[b + 1]), d.between(model, 0.5 * (q[b + 1] + q[b + 2])))
            except Unschedulable:
                break
            if max(d.growth, worst, further) * (0.5 * (t[b + 1] + t[b + 2]) - begin) > BETWEEN:
                break
            worst, b = max(worst, further), b + 1
        spans.append((a, d, worst))
        a = b + 1
    return [*spans, (n - 1, designed_at(q[n - 1]), np.nan)]


@dataclass(frozen=True)
class Designed:
    """The loop at a configuration, its growth rate there (1/s), and whether it only
    watches: where the chain holds itself and the loop would not, its estimator runs and
    it commands nothing, and its growth rates are the open loop's."""

    loop: Loop
    growth: float
    watching: bool

    def between(self, model: LumpedModel, configuration: NDArray[np.float64]) -> float:
        """The growth rate (1/s) with this loop on the plant at ``configuration``."""
        if self.watching:
            return model.lambda_max(*configuration)
        return self.loop.growth(plant=_plant(model, configuration))


class Unschedulable(ConvergenceError):
    """No loop of a schedule can be designed or checked at ``configuration``: the model's
    equilibrium with air does not converge there."""

    def __init__(self, configuration: NDArray[np.float64], cause: ConvergenceError) -> None:
        super().__init__(f"no loop at {tuple(float(x) for x in configuration)}: {cause}")
        self.configuration = configuration


def _plant(model: LumpedModel, q: NDArray[np.float64]) -> Plant:
    """The plant at ``q``; :class:`Unschedulable` where its equilibrium does not converge."""
    try:
        return Plant.at(model, *q)
    except ConvergenceError as e:
        raise Unschedulable(q, e) from None


def _designed(model: LumpedModel, q: NDArray[np.float64], sampling: Sampling, markers: Markers, weights: Weights, disturbance: float,
              cache: dict[tuple[float, ...], Designed]) -> Designed:
    """The loop at ``q``, from ``cache`` or designed there and kept in it."""
    key = tuple(float(x) for x in q)
    if key not in cache:
        plant = _plant(model, q)
        loop = Loop(design(plant, weights, sampling), kalman(plant, markers, sampling, disturbance))
        growth, alone = loop.growth(), model.lambda_max(*q)
        watching = alone <= STABILITY_TOLERANCE and growth > STABILITY_TOLERANCE
        cache[key] = Designed(loop, alone if watching else growth, watching)
    return cache[key]


def _transfer(a: Loop, b: Loop, width: int) -> NDArray[np.float64]:
    """The map of loop ``a``'s controller state onto loop ``b``'s: the estimate through the
    full state, the ``width`` commands on their way as they are."""
    ea, eb = a.estimator, b.estimator
    ka, kb = ea.Phi.shape[0], eb.Phi.shape[0]
    T = np.zeros((kb + width, ka + width))
    T[:kb, :ka] = eb.reduced.project @ ea.reduced.lift
    T[kb:, ka:] = np.eye(width)
    return T


def schedule_systems(schedule: GainSchedule) -> Sequence[tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]:
    """The controllers as the core takes them: contiguous arrays."""
    c = np.ascontiguousarray
    return [(c(A), c(B), c(C), c(D)) for A, B, C, D in schedule.systems]
