"""A controller others can run: the loop's controller and estimator as one discrete-time
linear system from what is measured to what is commanded, in a JSON file with a version
(``docs/control.md`` gives the schema).

    xi_{k+1} = A xi_k + B y_k,    u_k = C xi_k + D y_k

``y_k`` is the frame of sample ``k``: each marker's deviation from its steady position,
then the top's deviation, all in the rotating frame (m); ``u_k`` the top's commanded
acceleration in that frame (m/s^2), to act ``latency`` s after the frame and be held
for one period. ``xi`` is the controller's own state: its estimate of the chain and the
commands it has sent that have not yet acted. Nothing in the file needs rotchain.
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..lumped.model import LumpedModel
from .feedback import Loop
from .sensing import on_links

FORMAT = "rotchain-controller"
FORMAT_VERSION = 1

#: What the file says of its frame and signals, in words, for a reader without rotchain.
FRAME = ("rotating with the chain at omega about the vertical axis through the fixed end: z up, x in the plane of the "
         "drag-free steady shape, the steady top at (r, 0, h); a point p of this frame is R_z(theta) p in the inertial frame, "
         "theta the robot's angle along its circle")
SIGNALS = {
    "y": "per marker its position minus its steady position, then the top's position minus its steady position; "
         "rotating frame, m, 3 values each, in the order of markers.arc_length",
    "u": "the top's commanded acceleration away from its steady point, rotating frame, m/s^2; it acts latency s after "
         "the frame it answers and is held for one period; the robot's tool point is the steady circle plus R_z(theta) "
         "times the double integral of u",
}


@dataclass(frozen=True)
class ExportedController:
    """The file's system and what it belongs to."""

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    rate: float
    latency: float
    arc_length: NDArray[np.float64]
    steady_markers: NDArray[np.float64]
    noise: float
    model: Mapping[str, Any]
    configuration: tuple[float, float, float]

    def step(self, xi: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(xi_{k+1}, u_k)`` from the state and the frame of sample ``k``."""
        return self.A @ xi + self.B @ y, self.C @ xi + self.D @ y

    def check_model(self, model: LumpedModel) -> None:
        """Refuses a model of another chain or link count than the file's."""
        mine = self.model
        theirs = model.to_metadata()
        if mine["links"] != theirs["links"]:
            raise ValueError(f"the controller was designed for {mine['links']} links, the model has {theirs['links']}")
        if mine["chain"] != theirs["chain"]:
            raise ValueError(f"the controller was designed for the chain {mine['chain']}, the model's is {theirs['chain']}")


def system(loop: Loop, acting: bool = True) -> tuple[NDArray[np.float64], ...]:
    """``(A, B, C, D)`` of the loop's controller with its estimator, over ``xi = [estimate,
    commands on their way]``; not ``acting``, the estimator alone, commanding nothing
    (``C = D = 0``), so that a loop switched on later starts from a current estimate."""
    c, e = loop.controller, loop.estimator
    k, width = e.Phi.shape[0], c.gain.shape[1] - c.reduced.A.shape[0]
    K = np.hstack([loop.state_gain(), c.gain[:, c.reduced.A.shape[0]:]])
    buffer = np.zeros((width, width))
    buffer[3:, :-3] = np.eye(width - 3)
    A0 = np.zeros((k + width, k + width))
    A0[:k, :k] = e.Phi - e.gain @ e.C
    A0[:k, k:] = e.Phi_b[:, :width]
    A0[k:, k:] = buffer
    G = np.vstack([e.Gamma, np.eye(width)[:, :3]])
    C = -K
    B = np.vstack([e.gain, np.zeros((width, e.gain.shape[1]))])
    if not acting:
        return A0, B, np.zeros_like(C), np.zeros((3, B.shape[1]))
    return A0 + G @ C, B, C, np.zeros((3, B.shape[1]))


def save(loop: Loop, path: str | os.PathLike[str]) -> None:
    """Writes the loop's controller (:func:`system`) and what it belongs to."""
    A, B, C, D = system(loop)
    plant, markers = loop.controller.plant, loop.estimator.markers
    positions = on_links(markers.positions, plant.positions)
    doc = {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "model": plant.model.to_metadata(),
        "configuration": dict(zip(("Lbar", "Tbar", "c"), plant.held())),
        "omega": plant.omega, "rate": loop.controller.sampling.rate, "latency": loop.controller.sampling.latency,
        "frame": FRAME, "signals": SIGNALS,
        "markers": {"arc_length": list(markers.positions), "steady_positions": positions.tolist(), "noise": markers.noise},
        "A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(),
    }
    with open(path, "w") as fh:
        json.dump(doc, fh)


def load(path: str | os.PathLike[str]) -> ExportedController:
    """Reads a controller written by :func:`save`."""
    try:
        with open(path) as fh:
            doc = json.load(fh)
    except (OSError, ValueError) as e:
        raise ValueError(f"{str(path)!r} is not a readable controller: {e}") from None
    if not isinstance(doc, dict) or doc.get("format") != FORMAT or doc.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{str(path)!r} is not a {FORMAT} file of format version {FORMAT_VERSION}")
    m = {key: np.asarray(doc[key], dtype=np.float64) for key in ("A", "B", "C", "D")}
    q = doc["configuration"]
    return ExportedController(m["A"], m["B"], m["C"], m["D"], float(doc["rate"]), float(doc["latency"]),
                              np.asarray(doc["markers"]["arc_length"]), np.asarray(doc["markers"]["steady_positions"]), float(doc["markers"]["noise"]),
                              doc["model"], (q["Lbar"], q["Tbar"], q["c"]))
