"""The scenes of what rotchain writes: a simulation, a closed-loop run, a plan's replay
(the steady shapes it leads the chain through), with the arm of a joint trajectory; and
which of these a file holds."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from dataclasses import replace
from typing import Union

import numpy as np
from numpy.typing import NDArray

from .._checks import choice, count
from ..control.closed_loop import HeldRun
from ..control.sensing import on_links
from ..kinematics.chain import Chain
from ..planning.plans import Plan
from ..robot.arm.arm import Arm
from ..robot.arm.export import Exported, joint_trajectory_of, read_joint_trajectory
from ..robot.arm.joint_trajectory import JointTrajectory
from ..simulation.planar_modes import planar_modes
from ..simulation.ensemble import Ensemble
from ..simulation.simulator import Simulation
from ..stability.atlas import Atlas
from .scene import COLOURS, FPS, MAX_FRAMES, Scene, Track, side_by_side, thinned
from .tension import link_tensions

#: What a view is made of.
Run = Union[Simulation, HeldRun, Plan]
#: The links a plan's steady shapes are drawn with.
PLAN_LINKS = 40


def scene(runs: Run | Ensemble | Sequence[Run] | JointTrajectory | Exported, *, chain: Chain | None = None, colour: str = "tension", joints: JointTrajectory | Exported | None = None,
          fps: float = FPS, max_frames: int = MAX_FRAMES, side: bool = False) -> Scene:
    """The scene of one run or several of the same times (an ensemble's kept frames, or a
    list), overlaid or, with ``side``, side by side: simulations, closed-loop runs or
    plans, their chains coloured by ``colour`` (a key of
    :data:`~rotchain.view.scene.COLOURS`; ``distance`` needs a closed-loop run's steady
    shape), the tensions read with ``chain`` (by default a plan's own, an ensemble's drawn
    chains, else the paper's); with the arm of ``joints``; thinned to ``fps`` frames a
    second and at most ``max_frames``. A joint trajectory alone is the arm without a chain.

    >>> import rotchain
    >>> q = rotchain.Chain().configuration(3.0, 2.0, 0.3)
    >>> hold = rotchain.Manipulator().time_parameterise([q.controls] * 2, hold=[1.0, 0.0])
    >>> sim = rotchain.simulate(rotchain.LumpedModel(rotchain.Chain(), links=10), q, hold, output_dt=0.01)
    >>> s = scene(sim)
    >>> len(s.t), s.step, s.tracks[0].nodes.shape, s.captions()[0].split(" · ")[1]
    (26, 4, (26, 11, 3), '0 crossings, 1 lobes')
    """
    choice("colour", colour, tuple(COLOURS))
    count("max_frames", max_frames, 1)
    if isinstance(runs, (JointTrajectory, Exported)):
        return _arm_alone(runs, joints, fps, max_frames)
    chains, runs = _runs(runs, chain)
    t = _times(runs[0], fps)
    keep, step = thinned(t, fps, max_frames)
    tracks = tuple(_track(run, t, keep, c, colour, f"run {k + 1}" if len(runs) > 1 else "chain") for k, (run, c) in enumerate(zip(runs, chains)))
    arm = None if joints is None else arm_origins(joints, t[keep])
    return Scene(t[keep], side_by_side(tracks) if side else tracks, colour, arm, step, len(t))


def _arm_alone(trajectory: JointTrajectory | Exported, joints: JointTrajectory | Exported | None, fps: float, max_frames: int) -> Scene:
    """The arm following a joint trajectory with no run beside it, at ``fps``."""
    if joints is not None:
        raise ValueError("a joint trajectory is shown alone or as the joints of a run, not both")
    t = _grid(trajectory.t, fps)
    keep, step = thinned(t, fps, max_frames)
    return Scene(t[keep], (), "tension", arm_origins(trajectory, t[keep]), step, len(t))


def _runs(runs: Run | Ensemble | Sequence[Run], chain: Chain | None) -> tuple[list[Chain], list[Run]]:
    """The runs to show, each with the chain its tensions are read with: an ensemble's
    kept simulations with the chains they drew."""
    if isinstance(runs, Ensemble):
        kept = [r for r in runs.runs if r.simulation is not None]
        if not kept:
            raise ValueError("the ensemble kept no frames of its runs: simulate it with frames=True")
        nominal, sims = chain or Chain(), [r.simulation for r in kept if r.simulation is not None]
        # Each run's timing stretches its windows: the runs are shown frame by frame over
        # the frames they all have, at the first run's times.
        n = min(len(sim.t) for sim in sims)
        t = sims[0].t[:n]
        cut = [replace(sim, t=t, positions=sim.positions[:n], crossings=sim.crossings[:n], lobes=sim.lobes[:n]) for sim in sims]
        return [r.chain(nominal) for r in kept], list(cut)
    listed = list(runs) if isinstance(runs, Sequence) else [runs]
    if not listed:
        raise ValueError("a view needs at least one run")
    return [chain or Chain()] * len(listed), listed


def _times(run: Run, fps: float) -> NDArray[np.float64]:
    """The run's frame times: its own, or for a plan its trajectory's span at ``fps``."""
    if not isinstance(run, Plan):
        return np.asarray(run.t, dtype=np.float64)
    if run.trajectory is None or not run.found:
        raise ValueError("the plan holds no trajectory to replay")
    return _grid(run.trajectory["t"], fps)


def _grid(t: NDArray[np.float64], fps: float) -> NDArray[np.float64]:
    """Times from the first of ``t`` to its last at ``fps`` a second, or nearly."""
    return np.linspace(t[0], t[-1], max(2, int(np.ceil((t[-1] - t[0]) * fps)) + 1))


def _track(run: Run, t: NDArray[np.float64], keep: NDArray[np.int64], chain: Chain, colour: str, name: str) -> Track:
    if isinstance(run, Plan):
        return plan_track(run, t[keep], colour, name)
    if len(run.t) != len(t) or not np.allclose(run.t, t):
        raise ValueError(f"the runs of a view must share their frame times: {len(run.t)} frames against {len(t)}")
    if isinstance(run, HeldRun):
        return held_track(run, keep, chain, colour, name)
    if colour == "distance":
        raise ValueError("colour = 'distance' needs a steady shape per frame, which a simulation does not keep; colour it by 'tension'")
    return Track(name, run.positions[keep], node_values(link_tensions(run.t, run.positions, chain, keep)), None,
                 run.crossings[keep], run.lobes[keep])


def node_values(per_link: NDArray[np.float64]) -> NDArray[np.float64]:
    """Link values at the nodes: the mean of the two links at each inner node, the end
    links' own at the ends."""
    inner = 0.5 * (per_link[:, 1:] + per_link[:, :-1])
    return np.concatenate([per_link[:, :1], inner, per_link[:, -1:]], axis=1)


def held_track(run: HeldRun, keep: NDArray[np.int64], chain: Chain, colour: str, name: str) -> Track:
    """A closed-loop run's track, its markers where the robot sees them."""
    nodes = run.positions[keep]
    if colour == "distance":
        value = 1e3 * np.linalg.norm(run.rotating()[keep] - run.steady, axis=-1)
    else:
        value = node_values(link_tensions(run.t, run.positions, chain, keep))
    markers = np.stack([on_links(run.arc_length, x) for x in nodes]) if len(run.arc_length) else None
    modes = planar_modes(nodes)
    return Track(name, nodes, value, markers, modes.crossings, modes.lobes)


def plan_track(plan: Plan, t: NDArray[np.float64], colour: str, name: str) -> Track:
    """The plan's steady shapes at the times ``t``, coloured by their tension; NaN on
    its dynamic legs, where it fixes no shape."""
    if colour != "tension":
        raise ValueError("a plan's replay shows its steady shapes, at no distance from themselves: colour it by 'tension'")
    assert plan.trajectory is not None and plan.model is not None
    tr, chain = plan.trajectory, Chain(**plan.model["chain"])
    column = lambda key: np.interp(t, tr["t"], tr[key])  # noqa: E731
    Lbar, Tbar, c, theta = column("Lbar"), column("Tbar"), column("c"), _angle(tr["t"], tr["omega"], t)
    dynamic = column("dynamic") > 0 if "dynamic" in tr else np.zeros(len(t), dtype=bool)
    s = np.linspace(0.0, chain.length, PLAN_LINKS + 1)
    nodes, value = np.full((len(t), PLAN_LINKS + 1, 3), np.nan), np.full((len(t), PLAN_LINKS + 1), np.nan)
    crossings, lobes = np.full(len(t), -1), np.full(len(t), -1)
    for k in np.flatnonzero(~dynamic):
        q = chain.configuration(Lbar[k], Tbar[k], c[k])
        rho = np.interp(s, q.s, q.rho)
        nodes[k] = np.stack([rho * np.cos(theta[k]), rho * np.sin(theta[k]), np.interp(s, q.s, q.z)], axis=1)
        value[k], crossings[k], lobes[k] = np.interp(s, q.s, q.tension), q.crossings, q.lobes
    arc = (plan.feedback or {}).get("markers", {}).get("arc_length", [])
    markers = np.stack([on_links(np.asarray(arc), x) for x in nodes]) if len(arc) else None
    return Track(name, nodes, value, markers, crossings, lobes)


def _angle(tt: NDArray[np.float64], omega: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The angle turned at ``t`` with ``omega`` linear between its samples at ``tt``."""
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(tt))])
    k = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 2)
    span, since = tt[k + 1] - tt[k], t - tt[k]
    slope = np.divide(omega[k + 1] - omega[k], span, out=np.zeros_like(span), where=span > 0)
    return np.asarray(theta[k] + omega[k] * since + 0.5 * slope * since**2, dtype=np.float64)


def arm_origins(joints: JointTrajectory | Exported, t: NDArray[np.float64]) -> NDArray[np.float64]:
    """The VS-060's joint origins at the times ``t`` (``(frames, 8, 3)``, m, from the
    chain's fixed end) along the joint trajectory ``joints`` (held at its ends)."""
    if len(joints.joint_names) != 6:
        raise ValueError(f"the joint trajectory moves {len(joints.joint_names)} joints; the VS-060 that draws it has 6")
    arm = Arm.vs060(tool=tuple(float(x) for x in joints.tool))
    q = np.stack([np.interp(t, joints.t, joints.positions[:, j]) for j in range(6)], axis=1)
    return np.stack([arm.joint_origins(row) for row in q]) - np.asarray(joints.fixed_end)


def read(path: str | os.PathLike[str]) -> Simulation | HeldRun | Plan | Exported | Atlas:
    """What the file at ``path`` holds: a simulation or a closed-loop run (``.npz``), a
    plan or a joint trajectory (``.json``, a joint trajectory also ``.csv``), an atlas
    (``.h5``, ``.nc``, or ``.npz``); a ValueError naming what it is not."""
    name, suffix = str(path), os.path.splitext(str(path))[1].lower()
    if not os.path.isfile(name):
        raise ValueError(f"{name!r} does not exist")
    if suffix in (".h5", ".nc"):
        return Atlas.load(name)
    if suffix == ".csv":
        return read_joint_trajectory(name)
    if suffix == ".json":
        return _read_json(name)
    if suffix == ".npz":
        return _read_npz(name)
    raise ValueError(f"{name!r} is no simulation, closed-loop run, plan, joint trajectory or atlas: rotchain writes those as .npz, .json, .csv, .h5 or .nc")


def _read_json(name: str) -> Plan | Exported:
    try:
        with open(name) as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as e:
        raise ValueError(f"{name!r} is not readable JSON: {e}") from None
    if isinstance(doc, dict) and "joint_names" in doc:
        return joint_trajectory_of(doc)
    if isinstance(doc, dict) and "waypoints" in doc:
        return Plan.from_document(doc, name)
    raise ValueError(f"{name!r} is neither a plan nor a joint trajectory (a JSON file of rotchain's plan or arm commands)")


def _read_npz(name: str) -> Simulation | HeldRun | Atlas:
    try:
        with np.load(name, allow_pickle=False) as f:
            keys = set(f.files)
    except (OSError, ValueError) as e:
        raise ValueError(f"{name!r} is not a readable .npz file: {e}") from None
    if "frame_t" in keys:
        return HeldRun.load(name)
    if "lobes" in keys:
        return Simulation.load(name)
    if "__metadata__" in keys:
        return Atlas.load(name)
    raise ValueError(f"{name!r} is neither a simulation, a closed-loop run nor an atlas (its arrays: {', '.join(sorted(keys)) or 'none'})")
