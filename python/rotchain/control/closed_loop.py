"""The loop closed in the time-domain simulator: the chain held on a configuration by the
controller and estimator of a :class:`~rotchain.control.feedback.Loop`, the markers seen
at every frame with noise, the top moved off its circle by the commanded accelerations
(``docs/control.md``).

The robot turns the top on the circle of the plant's own equilibrium, and the chain
starts on the simulated links' steady shape there, pushed ``start`` m along the plant's
fastest-growing mode; the markers' reference is the design's steady shape, scaled by a
drawn chain's length (:func:`setting`).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._checks import choice, count, positive, thread_count
from ..lumped.friction import JointFriction, core_values
from ..lumped.model import LumpedModel
from ..simulation.simulator import LINK_MODELS
from ..simulation.uncertainty import ModelDraw, Uncertainty
from .controllability import modal_reach
from .export import load, system
from .feedback import Loop
from .kalman import TOP_NOISE
from .lqr import loop_cutoff
from .plant import Plant
from .sampled import Sampling
from .sensing import Markers, on_links

#: The robot's budget for its correction (m/s^2) unless a call says otherwise: commands
#: beyond it are cut to it, and the run says when that first happened.
ACCELERATION = 5.0
#: A marker this far (m) from its steady position: the chain is lost and the run stops.
LOST = 0.05


@dataclass(frozen=True)
class HeldRun:
    """A run with the loop closed: the simulation's frames (``t``, ``theta``,
    ``positions`` ``(frames, N+1, 3)``, inertial), the loop's frames (``frame_t``, the
    top's ``deviation``, its ``rate`` and the ``command`` there, rotating frame), the
    rotation speed ``omega``, the steady shape held (``steady``, rotating frame), when
    the command first passed the robot's limit (``saturated``) and when the chain was lost
    (``lost``), None where neither happened, and the markers' ``arc_length`` (fractions of
    the chain's length)."""

    t: NDArray[np.float64]
    theta: NDArray[np.float64]
    positions: NDArray[np.float64]
    frame_t: NDArray[np.float64]
    deviation: NDArray[np.float64]
    rate: NDArray[np.float64]
    command: NDArray[np.float64]
    omega: float
    steady: NDArray[np.float64]
    saturated: float | None
    lost: float | None
    arc_length: NDArray[np.float64]

    def rotating(self) -> NDArray[np.float64]:
        """The nodes at each frame in the robot's rotating frame ``(frames, N+1, 3)`` (m)."""
        c, s = np.cos(-self.theta), np.sin(-self.theta)
        x, y = self.positions[..., 0], self.positions[..., 1]
        return np.stack([c[:, None] * x - s[:, None] * y, s[:, None] * x + c[:, None] * y, self.positions[..., 2]], axis=-1)

    def node_deviation(self) -> NDArray[np.float64]:
        """The largest node distance from the steady shape at each frame (m), seen in the
        rotating frame."""
        return np.max(np.linalg.norm(self.rotating() - self.steady, axis=-1), axis=1)

    def inertial_correction(self) -> NDArray[np.float64]:
        """The correction's acceleration in the inertial frame at each of the loop's frames
        (m/s^2, ``(frames, 3)`` in the rotating frame's axes), ``u + 2 omega z x delta' +
        omega z x (omega z x delta)`` at the rotation speed then: what adds to the robot's
        own motion."""
        speed = np.gradient(self.theta, self.t) if len(self.t) > 1 else np.full(len(self.t), self.omega)
        w = np.zeros((len(self.frame_t), 3))
        w[:, 2] = np.interp(self.frame_t, self.t, speed)
        return np.asarray(self.command + 2 * np.cross(w, self.rate) + np.cross(w, np.cross(w, self.deviation)), dtype=np.float64)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the run to an ``.npz`` file (:meth:`load` reads it): its arrays by their
        names, ``omega``, and ``saturated`` and ``lost`` (s; NaN where they did not happen)."""
        # By name, as Any: numpy's stubs read any keyword of savez as its allow_pickle.
        arrays: dict[str, Any] = {name: getattr(self, name) for name in _HELD_ARRAYS}
        nan = lambda x: np.float64(np.nan if x is None else x)
        np.savez_compressed(path, **arrays, omega=np.float64(self.omega), saturated=nan(self.saturated), lost=nan(self.lost))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> HeldRun:
        """Reads a run written by :meth:`save` (one written without the markers' arc
        lengths has none)."""
        try:
            with np.load(path, allow_pickle=False) as f:
                d = {key: f[key] for key in f.files}
            when = lambda x: None if np.isnan(x) else float(x)
            return cls(d["t"], d["theta"], d["positions"], d["frame_t"], d["deviation"], d["rate"], d["command"], float(d["omega"]), d["steady"],
                       when(d["saturated"]), when(d["lost"]), d.get("arc_length", np.zeros(0)))
        except (OSError, ValueError, KeyError) as e:
            raise ValueError(f"{str(path)!r} is not a readable closed-loop run: {e}") from None

    def correction(self) -> tuple[float, float]:
        """The top's largest correction: its distance from the robot's own path (m) and
        its acceleration in the inertial frame (m/s^2, :meth:`inertial_correction`)."""
        inertial = self.inertial_correction()
        return float(np.linalg.norm(self.deviation, axis=1).max(initial=0.0)), float(np.linalg.norm(inertial, axis=1).max(initial=0.0))


#: The arrays a HeldRun's file keeps, by name.
_HELD_ARRAYS = ("t", "theta", "positions", "frame_t", "deviation", "rate", "command", "steady", "arc_length")


@dataclass(frozen=True)
class Holder:
    """What holds a configuration in simulation: the ``plant`` designed on, the loop's
    ``sampling`` and ``markers``, its controller and estimator as one discrete ``system``
    ``(A, B, C, D)`` (:func:`~rotchain.control.export.system`), and the ``cutoff`` (1/s)
    below which lie the modes it acts on."""

    plant: Plant
    sampling: Sampling
    markers: Markers
    system: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
    cutoff: float

    @classmethod
    def of(cls, loop: Loop | Holder) -> Holder:
        """The holder of a loop designed in rotchain."""
        if isinstance(loop, Holder):
            return loop
        A, B, C, D = (np.ascontiguousarray(m) for m in system(loop))
        return cls(loop.controller.plant, loop.controller.sampling, loop.estimator.markers, (A, B, C, D), loop.controller.reduced.cutoff)

    @classmethod
    def from_file(cls, path: str | os.PathLike[str]) -> Holder:
        """The holder of a controller file (:func:`~rotchain.control.export.save`): its
        model and configuration rebuilt, its system as the file has it."""
        exported = load(path)
        plant = Plant.at(LumpedModel.from_metadata(exported.model), *exported.configuration)
        sampling = Sampling(exported.rate, exported.latency)
        A, B, C, D = (np.ascontiguousarray(m) for m in (exported.A, exported.B, exported.C, exported.D))
        return cls(plant, sampling, Markers(tuple(float(x) for x in exported.arc_length), exported.noise), (A, B, C, D), loop_cutoff(plant, sampling))


def start_push(holder: Holder, links: int) -> NDArray[np.float64]:
    """The plant's fastest-growing (or least damped) mode on the nodes of ``links``
    links, by arc length, its largest node displacement 1."""
    plant = holder.plant
    mode = modal_reach(plant, slower_than=holder.cutoff)[0]
    shape = np.vstack([np.zeros(3), mode.shape.real, np.zeros(3)])
    s_design = np.linspace(0.0, 1.0, plant.model.links + 1)
    s = np.linspace(0.0, 1.0, links + 1)
    push = np.stack([np.interp(s, s_design, shape[:, k]) for k in range(3)], axis=1)
    return push / np.max(np.linalg.norm(push, axis=1))


def pushed_start(holder: Holder, links: int, steady: NDArray[np.float64], start: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Node positions and velocities (inertial, at t = 0) of the chain of ``links`` links
    on its ``steady`` shape pushed ``start`` m along the plant's growing mode
    (:func:`start_push`), turning rigidly with the plant."""
    start = float(start)
    if not (np.isfinite(start) and start >= 0):
        raise ValueError(f"start = {start} is outside its allowed range [0, inf) m")
    x0 = np.ascontiguousarray(steady + start * start_push(holder, links))
    omega = holder.plant.omega
    return x0, np.ascontiguousarray(np.stack([-omega * x0[:, 1], omega * x0[:, 0], np.zeros(len(x0))], axis=1))


def setting(holder: Holder, model: LumpedModel | None, draw: ModelDraw | None, link_model: str) -> tuple[LumpedModel, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The simulated model, its steady shape with its top where the robot holds it, that
    top ``(r, h)``, and the markers' reference: the design's steady shape, scaled by the
    drawn chain's length (what the robot knows of the chain is the nominal model and the
    length it measured)."""
    plant = holder.plant
    if model is not None and draw is not None:
        raise ValueError("give model (another link count of the design's chain) or draw (a model drawn from an uncertainty), not both")
    design_top = plant.positions[-1]
    scale = 1.0 if draw is None else draw.length_factor
    top = np.array([[design_top[0] * scale, design_top[2] * scale]])
    simulated = draw.model if draw is not None else (plant.model if model is None else model)
    q = plant.held()
    if draw is not None:
        c = draw.counterpart(plant.model.chain.configuration(*q))
        q = (c.Lbar, c.Tbar, c.c)
    rods = link_model == "rods"
    steady = np.ascontiguousarray(simulated._core.steady_shapes(np.array([q]), top, rods)[0])
    design = plant.model._core.steady_shapes(np.array([plant.held()]), np.array([[design_top[0], design_top[2]]]), rods)[0]
    reference = on_links(holder.markers.positions, design * scale)
    return simulated, steady, top[0], reference


def hold(loop: Loop | Holder, duration: float = 10.0, *, model: LumpedModel | None = None, draw: ModelDraw | None = None, link_model: str = "rods",
         start: float = 1e-3, output_dt: float = 0.02, seed: int = 0, acceleration: float = ACCELERATION, lost: float = LOST,
         friction: JointFriction | None = None, noise: float | None = None) -> HeldRun:
    """Simulates ``duration`` s of the chain held by ``loop`` from a start ``start`` m
    along its growing mode: the design's model, or ``model`` (the same chain at another
    link count), or the model of ``draw`` (drawn from an uncertainty, its friction added
    to ``friction``); the markers seen with ``noise`` m (by default what the estimator
    assumes), the correction cut to ``acceleration`` m/s^2.

    >>> import rotchain
    >>> from rotchain.control.plant import Plant
    >>> from rotchain.control.lqr import design
    >>> from rotchain.control.kalman import kalman
    >>> plant = Plant.at(rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods"), 11.0, 1.0, 0.6)
    >>> c = design(plant)
    >>> run = hold(Loop(c, kalman(plant, sampling=c.sampling)), duration=2.0)
    >>> run.lost is None and bool(run.node_deviation()[-1] < 1e-3)
    True
    """
    holder = Holder.of(loop)
    plant, sampling, markers = holder.plant, holder.sampling, holder.markers
    choice("link_model", link_model, LINK_MODELS)
    duration, output_dt = positive("duration", duration), positive("output_dt", output_dt)
    simulated, steady, top, reference = setting(holder, model, draw, link_model)
    friction = draw.friction_with(friction) if draw is not None else friction
    x0, v0 = pushed_start(holder, simulated.links, steady, start)
    omega = plant.omega
    zero = np.zeros(2)
    columns = [np.array([0.0, duration]), np.full(2, top[0]), zero, np.array([0.0, omega * duration]), np.full(2, omega), np.full(2, top[1]), zero]
    sensed = (markers.noise, TOP_NOISE) if noise is None else (float(noise), float(noise))
    out = simulated._core.simulate_closed(x0, v0, columns, duration, output_dt, link_model, [holder.system], [0.0], [], sampling.rate, sampling.latency,
                                          list(markers.positions), sensed[0], sensed[1], int(seed), [0.0], reference[None], float(acceleration), positive("lost", lost), friction=core_values(friction))
    when = lambda x: None if np.isnan(x) else float(x)
    return HeldRun(out["t"], out["theta"], out["positions"], out["frame_t"], out["deviation"], out["rate"], out["command"], omega, steady,
                   when(out["saturated"]), when(out["lost"]), np.array(markers.positions))


#: A run holds its shape when, over its last second, no node is further than this (m) from
#: the steady shape held.
WITHIN = 1e-3


def held(run: HeldRun, within: float = WITHIN) -> bool:
    """Whether ``run`` kept the chain: not lost, and within ``within`` m of the steady
    shape over its last second."""
    frames = max(1, int(round(1.0 / (run.t[1] - run.t[0])))) if len(run.t) > 1 else 1
    return run.lost is None and bool(run.node_deviation()[-frames:].max() < within)


def hold_ensemble(loop: Loop | Holder, runs: int = 20, uncertainty: Uncertainty = Uncertainty(), duration: float = 60.0, *, seed: int = 0,
                  threads: int | None = None, **options: Any) -> list[HeldRun]:
    """``runs`` holds of ``duration`` s, run ``k`` on the model drawn from ``uncertainty``
    by ``seed`` and ``k`` (its marker noise from the same), in parallel on ``threads``
    (all cores by default); ``options`` as :func:`hold` takes them."""
    runs, holder = count("runs", runs, 1), Holder.of(loop)
    model = holder.plant.model
    draws = [uncertainty.draw(model, seed, k) for k in range(runs)]
    with ThreadPoolExecutor(max_workers=thread_count(threads) or os.cpu_count()) as pool:
        return list(pool.map(lambda k: hold(holder, duration, draw=draws[k], seed=seed + k, **options), range(runs)))
