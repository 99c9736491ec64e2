"""The chain in MuJoCo: an MJCF model of rigid capsules on ball joints, its top held by a
mocap body, and a simulation engine that runs it along a trajectory (the ``mujoco`` extra).

The model matches rotchain's rods: each link a capsule of the chain's diameter with its
mass and the rotational inertia of a thin rod (``m l0^2 / 12`` about its transverse axes),
a ball joint at each node, the bottom joint at the origin, and the top link's tip tied to
the mocap body by an equality constraint (MuJoCo's soft ``connect``; its time constant is
a few steps). As an engine, the air is rotchain's own model of a link (drag and lift at
the airspeed of the rod's middle), applied as an external force on each capsule every
step, so that the two engines differ only in their mechanics and integrators. The MJCF
file written for replay carries MuJoCo's ellipsoid fluid model instead, its blunt and
blunt drag matched to rotchain's air for flow across a link (:func:`fluid_coefficients`);
it drags more along a link, differs at oblique angles and has no lift.

Friction between the links (:class:`~rotchain.JointFriction`) is the ball joints' own
``damping`` and ``frictionloss`` at every joint between two links (the bottom pivot stays
free). MuJoCo's ``frictionloss`` is a constraint on each of a ball joint's three axes, a box
rather than rotchain's round smoothed Coulomb torque. A capsule's spin about its own axis
has almost no inertia, and its joint's damping on that spin makes an explicit integrator
unstable at small damping; with friction the model integrates with ``implicit``, which
takes the joints' damping implicitly, and the Coriolis and centripetal forces' derivatives
with it: ``implicitfast``, which leaves those out, turns a rotating third-mode shape held by
feedback unstable at the default step (docs/control.md). Without friction, RK4.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import optional
from ..kinematics.configuration import Configuration
from ..lumped.model import LumpedModel
from ..lumped.friction import JointFriction, acting
from ..robot.end_effector import trajectory_columns
from .start_state import start_state
from ..robot.trajectory import Trajectory

if TYPE_CHECKING:
    from types import ModuleType

    from .._core import RunRecord

#: MuJoCo's step in the engine by default (s), with its RK4 integrator.
TIMESTEP = 2e-4

#: Time constant of the grip's constraint (s): two default steps, MuJoCo's least for a
#: stable soft constraint; smaller steps keep it, so that they change the integration only.
GRIP = 2 * TIMESTEP


def _mujoco() -> ModuleType:
    return optional("mujoco", "engine='mujoco' and rotchain.mjcf need MuJoCo", "mujoco")


def fluid_coefficients(model: LumpedModel) -> tuple[float, float, float, float, float]:
    """MuJoCo's ellipsoid ``fluidcoef`` (blunt drag, slender drag, angular drag, Kutta
    lift, Magnus lift) for a link of ``model``. MuJoCo's quadratic drag is
    ``rho_air (C_blunt A_v + C_slender (A_max - A_v)) |v| v``, ``A_v`` the area the
    capsule's ellipsoid (semi-axes ``a, a, l0/2 + a``) shows to the flow. The blunt drag
    matches rotchain's ``(c_f + c_n) rho_air d l0 |v| v / 2`` for flow across a link;
    along it the ellipsoid's ends alone already drag more than rotchain's ``c_f``, so the
    slender drag is what is left of that, or none. No lift."""
    air = model.air
    if air is None:
        return (0.0, 0.0, 0.0, 0.0, 0.0)
    d, l0 = model.chain.diameter, model.chain.length / model.links
    a, b = d / 2, l0 / 2 + d / 2
    blunt = 0.5 * (air.c_f + air.c_n) * d * l0 / (np.pi * a * b)
    slender = max(0.0, (0.5 * air.c_f * d * l0 - blunt * np.pi * a * a) / (np.pi * a * (b - a)))
    return (float(blunt), float(slender), 0.0, 0.0, 0.0)


def _joint(i: int, friction: JointFriction | None) -> str:
    """The ball joint at node ``i``: with friction between links, except at the bottom pivot."""
    if friction is None or i == 0:
        return f'<joint name="node{i}" type="ball"/>'
    return f'<joint name="node{i}" type="ball" damping="{friction.damping!r}" frictionloss="{friction.coulomb!r}"/>'


def chain_body(model: LumpedModel, i: int = 1, fluid: str = "", friction: JointFriction | None = None, origin: Sequence[float] = (0.0, 0.0, 0.0)) -> str:
    """The MJCF body of link ``i`` and, nested in it, the links above it: capsules on ball
    joints, the top link's tip the site ``tip``; the bottom link's joint at ``origin`` (m).
    ``fluid`` holds the capsules' fluid attributes, ``friction`` the joints' (none at the
    bottom pivot)."""
    l0 = model.chain.length / model.links
    m = model.chain.density * l0
    a = model.chain.diameter / 2
    tip = f'<site name="tip" pos="0 0 {l0!r}" size="{a!r}"/>' if i == model.links else ""
    child = chain_body(model, i + 1, fluid, friction) if i < model.links else ""
    pos = " ".join(repr(float(x)) for x in origin) if i == 1 else f"0 0 {l0!r}"
    return (
        f'<body name="link{i}" pos="{pos}">{_joint(i - 1, friction)}'
        f'<inertial pos="0 0 {l0 / 2!r}" mass="{m!r}" diaginertia="{m * l0**2 / 12!r} {m * l0**2 / 12!r} {m * a**2 / 2!r}"/>'
        f'<geom type="capsule" fromto="0 0 0 0 0 {l0!r}" size="{a!r}" contype="0" conaffinity="0"{fluid}/>'
        f"{tip}{child}</body>"
    )


#: Mass of the robot's end effector in the engine (kg): so heavy that the chain's pull
#: does not move it off the trajectory within a step.
ROBOT_MASS = 1e3


def _xml(model: LumpedModel, timestep: float, fluid: bool, keys: str = "", driven: bool = False, friction: JointFriction | None = None) -> str:
    """The MJCF document. The robot is a mocap body (``driven`` false: for replay) or a
    heavy body on three slide joints that the engine moves along the trajectory; with
    ``friction``, its joints between links resist, integrated implicitly."""
    chain = model.chain
    sigma = -1.0 if chain.fixed_end == "top" else 1.0
    coef = fluid_coefficients(model)
    attr = f' fluidshape="ellipsoid" fluidcoef="{" ".join(repr(float(c)) for c in coef)}"' if fluid and model.air else ""
    density = model.air.density if (fluid and model.air) else 0.0
    if driven:
        # Gravity compensated, so that the applied force is the trajectory's acceleration.
        robot = (
            f'<body name="robot" pos="0 0 {chain.length!r}" gravcomp="1">'
            + "".join(f'<joint name="robot_{a}" type="slide" axis="{v}"/>' for a, v in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))
            + f'<inertial pos="0 0 0" mass="{ROBOT_MASS!r}" diaginertia="1 1 1"/><site name="grip" size="0.001"/></body>'
        )
    else:
        robot = f'<body name="robot" mocap="true" pos="0 0 {chain.length!r}"><site name="grip" size="0.001"/></body>'
    # Nested bodies: each link hangs from the one below it.
    return (
        '<mujoco model="rotchain">'
        f'<option timestep="{timestep!r}" integrator="{"RK4" if friction is None else "implicit"}" gravity="0 0 {-sigma * chain.g!r}" density="{density!r}" viscosity="0" jacobian="sparse">'
        '<flag energy="enable" contact="disable"/></option>'
        f"<worldbody>{robot}{chain_body(model, 1, attr, friction)}</worldbody>"
        # A stiff grip, critically damped: its time constant a few steps.
        f'<equality><connect site1="tip" site2="grip" solref="{max(GRIP, 2 * timestep)!r} 1" solimp="0.9999 0.9999 0.0001"/></equality>'
        f"{keys}</mujoco>"
    )


def _quat_between(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternions (w, x, y, z) of the shortest rotations taking unit vectors ``a``
    to ``b`` (rows)."""
    w = 1.0 + np.einsum("ij,ij->i", a, b)
    q = np.concatenate([w[:, None], np.cross(a, b)], axis=1)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def _rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rows ``v`` rotated by quaternions ``q``."""
    w, u = q[:, :1], q[:, 1:]
    t = 2 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _qmul(p: NDArray[np.float64], q: NDArray[np.float64]) -> NDArray[np.float64]:
    pw, pv, qw, qv = p[:, :1], p[:, 1:], q[:, :1], q[:, 1:]
    return np.concatenate([pw * qw - np.einsum("ij,ij->i", pv, qv)[:, None], pw * qv + qw * pv + np.cross(pv, qv)], axis=1)


def _conj(q: NDArray[np.float64]) -> NDArray[np.float64]:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def joint_state(x: NDArray[np.float64], v: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Ball-joint positions (quaternions, ``4 N``) and velocities (``3 N``) of the capsule
    chain whose nodes are at ``x`` with velocities ``v`` (arrays ``(N + 1, 3)``, m, m/s):
    each link turned from its parent's direction by the shortest rotation, spinning about
    no axis of its own."""
    links = x.shape[0] - 1
    e = np.diff(x, axis=0)
    l0 = np.linalg.norm(e, axis=1, keepdims=True)
    e = e / l0
    parent = np.vstack([[0.0, 0.0, 1.0], e[:-1]])
    world = np.zeros((links, 4))
    local = np.zeros((links, 4))
    frame = np.array([[1.0, 0.0, 0.0, 0.0]])
    for i in range(links):
        turn = _quat_between(parent[i : i + 1], e[i : i + 1])
        new = _qmul(turn, frame)
        local[i] = _qmul(_conj(frame), new)[0]
        world[i] = new[0]
        frame = new
    omega = np.cross(e, np.diff(v, axis=0)) / l0
    relative = omega - np.vstack([[0.0, 0.0, 0.0], omega[:-1]])
    qvel = _rotate(_conj(world), relative)
    return local.ravel(), qvel.ravel()


def mjcf(
    model: LumpedModel,
    trajectory: Trajectory | None = None,
    start: Configuration | Sequence[float] | None = None,
    timestep: float = TIMESTEP,
    every: float = 0.02,
    path: str | os.PathLike[str] | None = None,
    friction: JointFriction | None = None,
) -> str:
    """The chain of ``model`` as an MJCF document: ``model.links`` capsules on ball joints,
    the top tied to the mocap body ``robot``, MuJoCo's ellipsoid air (see the module's
    notes), RK4 at ``timestep`` s. With a ``trajectory`` (a :class:`~rotchain.Trajectory`), keyframes
    ``every`` seconds carry the robot's position ``mpos`` at their ``time``, the first also
    the chain's start state on the steady shape of ``start`` (a Configuration or
    ``(Lbar, Tbar, c)``, by default the one with the trajectory's first controls nearest
    to straight). With ``friction`` (a :class:`~rotchain.JointFriction`), the joints
    between links carry its damping and friction loss, integrated by ``implicit``.
    With ``path``, also writes it there. Load it with
    ``mujoco.MjModel.from_xml_string`` (or ``from_xml_path``).

    >>> import rotchain
    >>> xml = mjcf(rotchain.LumpedModel(rotchain.Chain(), links=4))
    >>> xml.count('type="ball"'), 'mocap="true"' in xml
    (4, True)
    """
    if not (np.isfinite(timestep) and 0 < timestep <= 0.01):
        raise ValueError(f"timestep = {timestep} is outside its allowed range (0, 0.01] s")
    if not (np.isfinite(every) and every > 0):
        raise ValueError(f"every = {every} is outside its allowed range (0, inf) s")
    keys = ""
    if trajectory is not None:
        trajectory = Trajectory.of(trajectory)
        columns = trajectory_columns(trajectory)
        if start is None:
            r, omega, h = (float(trajectory[k][0]) for k in ("r", "omega", "h"))
            found = model.chain.solve_controls(abs(r), omega, h)
            same_side = [q for q in found if q.r * r > 0] or found
            if not same_side:
                raise ValueError("the trajectory's first controls admit no steady configuration to start from; give start")
            start = min(same_side, key=lambda q: q.lobes)
        x0, v0 = start_state(model, start, trajectory, "rods")
        qpos, qvel = joint_state(x0, v0)
        times = np.arange(0.0, float(columns[0][-1]) + 1e-9, every)
        tops = _core.sample_trajectory(columns, np.ascontiguousarray(times))[0]
        fmt = lambda a: " ".join(repr(float(c)) for c in a)  # noqa: E731
        rows = [f'<key name="start" time="0" qpos="{fmt(qpos)}" qvel="{fmt(qvel)}" mpos="{fmt(tops[0])}"/>']
        rows += [f'<key time="{float(t)!r}" mpos="{fmt(p)}"/>' for t, p in zip(times[1:], tops[1:])]
        keys = f"<keyframe>{''.join(rows)}</keyframe>"
    xml = _xml(model, float(timestep), fluid=True, keys=keys, friction=acting(model.friction if friction is None else friction))
    if path is not None:
        with open(path, "w") as fh:
            fh.write(xml)
    return xml


def run(
    model: LumpedModel,
    x0: ArrayLike,
    v0: ArrayLike,
    columns: Sequence[NDArray[np.float64]],
    duration: float,
    output_dt: float,
    timestep: float | None = None,
    friction: JointFriction | None = None,
) -> RunRecord:
    """Simulates in MuJoCo from nodes ``x0``, ``v0`` along the trajectory's seven columns, with
    rotchain's air and ``friction`` between the links; the same record as rotchain's engine."""
    dt = TIMESTEP if timestep is None else float(timestep)
    if not (np.isfinite(dt) and 0 < dt <= 0.01):
        raise ValueError(f"dt = {dt} is outside its allowed range (0, 0.01] for MuJoCo")
    steps = int(np.ceil(duration / dt - 1e-9))
    every = max(1, int(round(output_dt / dt)))
    frames = np.arange(0, steps + 1, every)
    times = np.ascontiguousarray(np.arange(steps + 1) * dt)
    top, top_velocity, theta = _core.sample_trajectory(columns, times)
    positions, energy, max_stretch = driven(model, x0, v0, replayed(top, top_velocity, dt), steps, dt, every, friction)
    return {
        "t": frames.astype(np.float64) * dt,
        "theta": theta[frames],
        "positions": np.array(positions),
        "energy": np.array(energy),
        "max_stretch": np.array(max_stretch),
        "dt": dt,
        "steps": steps,
        # MuJoCo's soft constraints let the links stretch; it never stops for a taut chain.
        "taut": np.full(3, np.nan),
    }


class Capsules:
    """The chain's nodes in MuJoCo's data ``d``: the links' bodies and the top link's tip."""

    def __init__(self, m: Any, d: Any, links: int) -> None:
        self.d = d
        self.bodies = np.array([m.body(f"link{i}").id for i in range(1, links + 1)])
        self.tip = m.site("tip").id

    def nodes(self) -> NDArray[np.float64]:
        """Node positions ``(links + 1, 3)`` (m)."""
        return np.vstack([self.d.xpos[self.bodies], self.d.site_xpos[self.tip][None]])

    def velocities(self) -> NDArray[np.float64]:
        """Node velocities ``(links + 1, 3)`` (m/s)."""
        d, bodies = self.d, self.bodies
        # cvel is (angular, linear) at the subtree centre of mass of the chain's root.
        c = d.subtree_com[bodies[0]]
        w, lin = d.cvel[bodies, :3], d.cvel[bodies, 3:]
        base = lin + np.cross(w, d.xpos[bodies] - c)
        end = lin[-1] + np.cross(w[-1], d.site_xpos[self.tip] - c)
        return np.vstack([base, end[None]])


def driven(model: LumpedModel, x0: ArrayLike, v0: ArrayLike, robot: Robot, steps: int, dt: float, every: int,
           friction: JointFriction | None = None) -> tuple[list[NDArray[np.float64]], list[float], list[float]]:
    """``steps`` MuJoCo steps of ``dt`` from nodes ``x0``, ``v0``, the robot where ``robot``
    puts it at every step, with rotchain's air and ``friction`` between the links: the
    nodes, the chain's energy and the grip's stretch every ``every`` steps."""
    mujoco = _mujoco()
    m = mujoco.MjModel.from_xml_string(_xml(model, dt, fluid=False, driven=True, friction=acting(model.friction if friction is None else friction)))
    return _integrate(mujoco, m, model, joint_state(np.asarray(x0), np.asarray(v0)), robot, steps, dt, every)


#: The robot's motion at step ``k``, given a way to read the chain's nodes then:
#: position, velocity and the force that gives its acceleration over the step.
Robot = Callable[[int, Callable[[], NDArray[np.float64]]], tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]]


def replayed(top: NDArray[np.float64], top_velocity: NDArray[np.float64], dt: float) -> Robot:
    """The robot exactly on its trajectory's samples ``top``, ``top_velocity`` at every step."""
    # The robot's acceleration over each step, from its velocities at the step's ends.
    push = ROBOT_MASS * np.diff(top_velocity, axis=0, append=top_velocity[-1:]) / dt
    return lambda k, nodes: (top[k], top_velocity[k], push[k])


def _integrate(
    mujoco: Any,
    m: Any,
    model: LumpedModel,
    start: tuple[NDArray[np.float64], NDArray[np.float64]],
    robot: Robot,
    steps: int,
    dt: float,
    every: int,
) -> tuple[list[NDArray[np.float64]], list[float], list[float]]:
    """MuJoCo's ``steps`` steps of ``dt`` from the chain's joint state ``start``, the robot
    where ``robot`` puts it at every step: the nodes, the energy of the chain and the grip's
    stretch every ``every`` steps."""
    d = mujoco.MjData(m)
    qpos, qvel = start
    home = np.array([0.0, 0.0, model.chain.length])
    chain = Capsules(m, d, model.links)
    l0 = model.chain.length / model.links
    positions, energy, max_stretch = [], [], []
    d.qpos[3:], d.qvel[3:] = qpos, qvel

    def nodes() -> NDArray[np.float64]:
        mujoco.mj_kinematics(m, d)
        return chain.nodes()

    for k in range(steps + 1):
        # The robot where it is meant to be at every step; the chain's state carries on.
        top, velocity, push = robot(k, nodes)
        d.qpos[:3], d.qvel[:3] = top - home, velocity
        # mj_step leaves the derived quantities of the state it started from: bring them
        # up to date, fully where a sample is due.
        if k % every == 0:
            mujoco.mj_forward(m, d)
            positions.append(chain.nodes())
            energy.append(float(d.energy.sum() - 0.5 * ROBOT_MASS * velocity @ velocity))
            max_stretch.append(float(np.linalg.norm(d.site_xpos[chain.tip] - top) / l0))
        elif model.air is not None:
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            mujoco.mj_comVel(m, d)
        if k == steps:
            break
        if model.air is not None:
            d.xfrc_applied[chain.bodies, :3] = model._core.rod_air(chain.nodes(), chain.velocities())
        d.qfrc_applied[:3] = push
        mujoco.mj_step(m, d)
        if not np.all(np.isfinite(d.qpos)):
            raise _core.ConvergenceError(f"did not converge: the MuJoCo simulation blew up at t = {d.time} s")
    return positions, energy, max_stretch
