"""Stability of steady configurations from the lumped-mass model."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _core
from .._checks import count
from ..kinematics.chain import Chain
from .equilibrium import LumpedEquilibrium
from .friction import JointFriction, acting

if TYPE_CHECKING:
    from typing_extensions import NotRequired


#: The paper's link stiffness (N/m): stiff enough that the links barely stretch.
PAPER_STIFFNESS: float = _core.PAPER_STIFFNESS

#: Where the Jacobian may be evaluated.
EQUILIBRIA = ("drag-free", "with_air")

#: How each link's mass may sit on the nodes: at its two ends (point masses, the paper's
#: model) or along it as a rigid rod (the consistent mass ``m/6 [[2, 1], [1, 2]]``).
MASSES: tuple[str, ...] = _core.MASSES

#: How ``lambda_max`` may be computed: all eigenvalues of the dense Jacobian
#: (``O(N^3)``), shift-invert Arnoldi on its block-tridiagonal structure (``O(N)``), or
#: ``auto``: dense below 20 links, where it is the faster, structured from 20.
EIGENSOLVERS: tuple[str, ...] = _core.EIGENSOLVERS


@dataclass(frozen=True)
class Air:
    """Still air around the chain (the paper's values by default).

    Attributes
    ----------
    density : float
        Air density ``rho_air`` (kg/m^3).
    c_f : float
        Skin-friction coefficient of a link.
    c_n : float
        Cross-flow coefficient: a link's drag coefficient is ``c_f + c_n sin^3(xi)`` and its
        lift coefficient ``c_n sin^2(xi) cos(xi)``, ``xi`` the angle between the link and
        the airspeed.
    """

    density: float = _core.PAPER_AIR["density"]
    c_f: float = _core.PAPER_AIR["c_f"]
    c_n: float = _core.PAPER_AIR["c_n"]


class ChainMetadata(TypedDict):
    """A :class:`~rotchain.Chain` as plain data: its constructor's arguments."""

    length: float
    density: float
    diameter: float
    g: float
    fixed_end: str


class AirMetadata(TypedDict):
    """An :class:`Air` as plain data: its fields."""

    density: float
    c_f: float
    c_n: float


class ModelMetadata(TypedDict):
    """A :class:`LumpedModel` as plain data (:meth:`LumpedModel.to_metadata`), as an
    atlas's metadata holds it."""

    chain: ChainMetadata
    air: AirMetadata | None
    links: int
    stiffness: float
    equilibrium: str
    eigensolver: str
    mass: str
    friction: NotRequired[list[float]]


class LumpedModel:
    """The chain as ``links`` links joined at nodes by springs, in the frame rotating with it.

    Each link has mass ``m = mu L / links``. With ``mass="points"`` (the paper's model) it
    sits at the link's two ends, half at each, and the air on a link acts on its upper
    node; with ``mass="rods"`` the link is a uniform rigid rod (the consistent mass matrix
    ``m/6 [[2, 1], [1, 2]]`` per link) and the air acts at its middle, half on each end.
    Rods converge in ``links`` somewhat sooner where the robot holds the top
    (``docs/stability.md``). The fixed end and the top (held by the robot) do not move. The
    forces are gravity, the springs (``stiffness`` in N/m, per link), the centrifugal and
    Coriolis forces, unless ``air`` is None the drag and lift of still air, and with a
    ``friction`` (a :class:`~rotchain.JointFriction`) the joints' resistance to the links'
    relative turning: none in the steady whirl, but damping the motions about it, in the
    Jacobian (exactly: it is linear there) and in the model's simulations. With friction
    :meth:`lambda_max` takes the dense eigenvalues, as the links' spins couple them all.

    The Jacobian is evaluated at the drag-free planar equilibrium, as in the paper
    (``equilibrium="drag-free"``), or at the exact equilibrium with air
    (``equilibrium="with_air"``).

    The state is ``[x_1 .. x_{N-1}, xdot_1 .. xdot_{N-1}]`` (positions in m, velocities in
    m/s, three coordinates each); :meth:`jacobian` is the closed-form Jacobian of its
    first-order dynamics at the drag-free equilibrium, and the configuration is
    asymptotically stable when :meth:`lambda_max`, the largest real part of its eigenvalues
    (1/s), is not positive.

    ``eigensolver`` chooses how :meth:`lambda_max` is found: ``"dense"`` computes every
    eigenvalue of the dense Jacobian (``O(N^3)``); ``"structured"`` uses shift-invert
    Arnoldi on its block-tridiagonal structure, at the origin (where every instability
    lives) and at the top of the spectrum (where the least damped stable modes are), which
    costs ``O(N)`` and agrees with the dense values to 1e-6 1/s; ``"auto"`` (the default)
    is dense below 20 links, where that is the faster, and structured from 20.

    >>> model = LumpedModel(Chain(), links=10)
    >>> model.jacobian(3.0, 2.0, 0.3).shape
    (54, 54)
    >>> -1e-3 < model.lambda_max(3.0, 2.0, 0.3) < 0     # air damps a stable bow
    True
    >>> model.lambda_max(12.0, 1.0, 0.5) > 0.1           # this S-shape is unstable
    True
    >>> LumpedModel(Chain(), links=20, mass="rods").lambda_max(12.0, 1.0, 0.5) > 0.1
    True
    """

    chain: Chain
    links: int
    stiffness: float
    air: Air | None
    equilibrium_kind: str
    eigensolver: str
    mass: str

    def __init__(
        self,
        chain: Chain,
        links: int = 10,
        stiffness: float = PAPER_STIFFNESS,
        air: Air | None = Air(),
        equilibrium: str = "drag-free",
        eigensolver: str = "auto",
        mass: str = "points",
        friction: JointFriction | None = None,
    ) -> None:
        if equilibrium not in EQUILIBRIA:
            raise ValueError(f"equilibrium = {equilibrium!r} is not one of {EQUILIBRIA}")
        if eigensolver not in EIGENSOLVERS:
            raise ValueError(f"eigensolver = {eigensolver!r} is not one of {EIGENSOLVERS}")
        if mass not in MASSES:
            raise ValueError(f"mass = {mass!r} is not one of {MASSES}")
        self.mass = mass
        self.chain = chain
        self.links = count("links", links, 2)
        self.stiffness = float(stiffness)
        self.air = air
        self.equilibrium_kind = equilibrium
        self.eigensolver = eigensolver
        self.friction = acting(friction)
        core_air = None if air is None else (float(air.density), float(air.c_f), float(air.c_n))
        core_friction = None if self.friction is None else self.friction.values()
        self._core = _core.LumpedModel(
            chain._core, self.links, self.stiffness, core_air, equilibrium == "with_air", mass, core_friction
        )

    def __repr__(self) -> str:
        return (
            f"LumpedModel({self.chain!r}, links={self.links}, stiffness={self.stiffness}, air={self.air!r}, "
            f"equilibrium={self.equilibrium_kind!r}, eigensolver={self.eigensolver!r}, mass={self.mass!r}"
            + ("" if self.friction is None else f", friction={self.friction!r}") + ")"
        )

    def with_links(self, links: int) -> LumpedModel:
        """The same chain with another number of links: the link stiffness scales with
        their number, so the chain's axial stiffness ``stiffness * length / links`` (N)
        stays as it is, and a convergence study compares the same chain.

        >>> from rotchain import Chain
        >>> LumpedModel(Chain(), links=10, stiffness=1e6).with_links(40).stiffness
        4000000.0
        """
        links = count("links", links, 2)
        return LumpedModel(self.chain, links, self.stiffness * links / self.links, self.air, self.equilibrium_kind, self.eigensolver, self.mass, self.friction)

    def with_friction(self, friction: JointFriction | None) -> LumpedModel:
        """The same chain with ``friction`` between its links (None: none).

        >>> from rotchain import Chain, JointFriction
        >>> LumpedModel(Chain(), links=10).with_friction(JointFriction(damping=1e-6)).friction.damping
        1e-06
        """
        return LumpedModel(self.chain, self.links, self.stiffness, self.air, self.equilibrium_kind, self.eigensolver, self.mass, friction)

    def to_metadata(self) -> ModelMetadata:
        """The model as plain data (JSON-ready): how an atlas's metadata records the model
        it was made with, and what :meth:`from_metadata` rebuilds it from.

        >>> meta = LumpedModel(Chain(), links=20, mass="rods").to_metadata()
        >>> meta["links"], meta["mass"], meta["chain"]["length"], meta["air"]["c_n"]
        (20, 'rods', 0.5, 1.17)
        """
        chain, air = self.chain, self.air
        meta: ModelMetadata = {
            "chain": {"length": chain.length, "density": chain.density, "diameter": chain.diameter, "g": chain.g, "fixed_end": chain.fixed_end},
            "air": None if air is None else {"density": air.density, "c_f": air.c_f, "c_n": air.c_n},
            "links": self.links,
            "stiffness": self.stiffness,
            "equilibrium": self.equilibrium_kind,
            "eigensolver": self.eigensolver,
            "mass": self.mass,
        }
        if self.friction is not None:
            meta["friction"] = list(self.friction.values())
        return meta

    @classmethod
    def from_metadata(cls, metadata: Mapping[str, Any], links: ArrayLike | None = None) -> LumpedModel:
        """The model that ``metadata`` describes: an atlas's metadata, a plan's ``model``, or
        :meth:`to_metadata`'s record (a missing ``equilibrium``, ``eigensolver`` or ``mass``
        is the default's). With ``links`` (a number, or an atlas's links per configuration), the same
        chain with the most of them, as :meth:`with_links` makes it: over an atlas converged
        per configuration, the model converged everywhere on the legs between its configurations.

        >>> model = LumpedModel(Chain(), links=10, stiffness=1e6)
        >>> again = LumpedModel.from_metadata(model.to_metadata())
        >>> repr(again) == repr(model), LumpedModel.from_metadata(model.to_metadata(), links=[[10, 40], [20, 10]]).stiffness
        (True, 4000000.0)
        """
        ch = metadata["chain"]
        air = None if metadata["air"] is None else Air(**metadata["air"])
        model = cls(
            Chain(ch["length"], ch["density"], ch["diameter"], ch["g"], ch["fixed_end"]),
            links=metadata["links"],
            stiffness=metadata["stiffness"],
            air=air,
            equilibrium=metadata.get("equilibrium", "drag-free"),
            eigensolver=metadata.get("eigensolver", "auto"),
            mass=metadata.get("mass", "points"),
            friction=None if metadata.get("friction") is None else JointFriction(*metadata["friction"]),
        )
        return model if links is None else model.with_links(int(np.max(links)))

    def equilibrium(self, Lbar: float, Tbar: float, c: float) -> LumpedEquilibrium:
        """The equilibrium the model is linearised about at ``(Lbar, Tbar, c)``: the
        drag-free one, or with ``equilibrium="with_air"`` the exact one with air, where drag
        makes the chain trail out of its plane (found by Newton's method; its tensions come
        from the stretches, and its residual is at their round-off, about 1e-8 of a node's
        weight).

        The drag-free equilibrium follows the links up from the fixed end (link mass
        ``mu L / links``, link stiffness ``stiffness`` in N/m), its masses at the nodes or
        along rods as the model's ``mass`` says. The stiffness is per link: the chain as a
        whole stretches by about ``links * F / stiffness``. For an axial stiffness ``EA``
        that does not change with the number of links, pass ``stiffness = EA * links /
        length``.

        >>> eq = LumpedModel(Chain(), links=20).equilibrium(17.0, 0.3, 0.4)
        >>> eq.positions.shape, eq.residual < 1e-9
        ((21, 3), True)
        """
        if self.equilibrium_kind == "with_air":
            return LumpedEquilibrium(**self._core.air_equilibrium(float(Lbar), float(Tbar), float(c)))
        return LumpedEquilibrium(**self._core.equilibrium(float(Lbar), float(Tbar), float(c)))

    def steady_shape(self, Lbar: float, Tbar: float, c: float, r: float | None = None, h: float | None = None) -> NDArray[np.float64]:
        """Node positions ``(links + 1, 3)`` (m) of the chain turning steadily at
        ``(Lbar, Tbar, c)``, in the rotating frame, as it really hangs: with air, the
        equilibrium with air (trailing out of its plane), whatever the Jacobian is
        linearised about. With ``r`` (signed) and ``h`` (m), the nearby lumped configuration
        whose top is there instead, where a robot holding the continuous controls puts it.

        >>> model = LumpedModel(Chain(), links=10)
        >>> x = model.steady_shape(3.0, 2.0, 0.3)
        >>> x.shape, bool(abs(x[1:-1, 1]).max() > 1e-6)     # drag pulls it out of its plane
        ((11, 3), True)
        """
        if (r is None) != (h is None):
            raise ValueError("steady_shape takes both r and h, or neither")
        if r is None:
            top = self.equilibrium(Lbar, Tbar, c).positions[-1]
            r, h = top[0], top[2]
        return self._core.steady_shapes(np.array([[Lbar, Tbar, c]], dtype=float), np.array([[r, h]], dtype=float))[0]

    def shapes_at_controls(self, configurations: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The steady shapes at ``configurations`` (rows ``(Lbar, Tbar, c)``) with the top
        where a robot holding the chain's controls puts it, as :meth:`steady_shape` with
        ``r`` and ``h`` (a rod chain's for a model of rod masses), ``(n, N+1, 3)``, NaN
        where the equilibrium does not converge; and those signed controls ``(r, omega,
        h)``, ``(n, 3)``.

        >>> shapes, controls = LumpedModel(Chain(), links=10).shapes_at_controls([(3.0, 2.0, 0.3), (3.5, 2.2, 0.45)])
        >>> shapes.shape, controls.shape
        ((2, 11, 3), (2, 3))
        """
        q = np.ascontiguousarray(np.atleast_2d(np.asarray(configurations, dtype=np.float64)))
        f = self.chain.forward(q[:, 0], q[:, 1], q[:, 2])
        controls = np.column_stack([f["r"], f["omega"], f["h"]])
        return self._halved_shapes(q, np.ascontiguousarray(controls[:, [0, 2]])), controls

    def _halved_shapes(self, q: NDArray[np.float64], tops: NDArray[np.float64]) -> NDArray[np.float64]:
        """The steady shapes, the batch halved around the configurations that do not converge."""
        try:
            return np.asarray(self._core.steady_shapes(q, tops, self.mass == "rods"))
        except _core.ConvergenceError:
            if len(q) == 1:
                return np.full((1, self.links + 1, 3), np.nan)
            h = len(q) // 2
            return np.concatenate([self._halved_shapes(q[:h], tops[:h]), self._halved_shapes(q[h:], tops[h:])])

    def jacobian(self, Lbar: float, Tbar: float, c: float) -> NDArray[np.float64]:
        """The Jacobian ``df/dy`` (shape ``(6 (N-1), 6 (N-1))``) at the equilibrium."""
        return self._core.jacobian(float(Lbar), float(Tbar), float(c))

    def eigenvalues(self, Lbar: float, Tbar: float, c: float) -> NDArray[np.complex128]:
        """Eigenvalues of :meth:`jacobian` (1/s), complex."""
        return self._core.eigenvalues(float(Lbar), float(Tbar), float(c))

    def lambda_max(self, Lbar: float, Tbar: float, c: float) -> float:
        """The largest real part of the eigenvalues (1/s), by the model's ``eigensolver``.

        >>> fine = LumpedModel(Chain(), links=80)
        >>> dense = LumpedModel(Chain(), links=80, eigensolver="dense")
        >>> abs(fine.lambda_max(3.0, 2.0, 0.3) - dense.lambda_max(3.0, 2.0, 0.3)) < 1e-6
        True
        """
        return self._core.lambda_max(float(Lbar), float(Tbar), float(c), self.eigensolver)
