"""The closed-loop atlas: over an atlas's grid, what the robot watching the chain can hold.

At each configuration the default loop (:func:`~rotchain.control.lqr.design` and
:func:`~rotchain.control.kalman.kalman` on its markers) is designed and its sampled,
delayed spectrum checked, in the Rust core (``src/control/held_atlas.rs``, the same
algorithms on the same reductions, with a doubling Riccati solver); with ``margins``,
also the extra latency each held configuration survives. The verdicts join the atlas as
its variables ``closed_loop_growth`` (1/s), ``delay_margin`` (s) and ``input_gain`` (s,
the modal input gain of the growing mode the top reaches least,
:mod:`~rotchain.control.controllability`)
(:meth:`~rotchain.Atlas.with_closed_loop`), beside the open-loop ``lambda_max``, and
``Atlas.held`` beside ``Atlas.stable``; they are saved with it in its own files.

The loops are designed on a lumped model of ``links`` links (10 by default), whatever
links the atlas's own verdicts took, and checked on its modes below the estimator's
cutoff or four Nyquist frequencies, the stiff links' axial modes above them quasi-static
(``check="reduced"``; ``"full"`` checks every mode, whose fastest real parts rounding
leaves uncertain by about 1e-5 1/s). How far these verdicts agree with those on 20 links
and the full plant is measured in ``docs/control.md``.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from tqdm.auto import tqdm

from .._checks import count, thread_count
from ..lumped.model import LumpedModel
from ..stability.atlas import Atlas
from .kalman import DISTURBANCE, TOP_NOISE
from .lqr import Weights
from .sampled import Sampling
from .sensing import Markers

#: The links of the models the loops are designed and checked on, unless a call says otherwise.
LINKS = 10
#: The longest extra latency (s) a margin looks for, and its resolution.
LONGEST, RESOLUTION = 0.05, 0.0015
#: How the loop is checked: on the reduced plant or on every mode.
CHECKS = ("reduced", "full")
#: Configurations per call to the core: the progress bar's step.
_CHUNK = 256


def held_atlas(atlas: Atlas, links: int = LINKS, sampling: Sampling = Sampling(), markers: Markers = Markers.even(), weights: Weights = Weights(),
               disturbance: float = DISTURBANCE, margins: bool = False, check: str = "reduced", threads: int | None = None, progress: bool = True) -> Atlas:
    """``atlas`` with the loop's verdicts at every configuration of its grid, designed on
    its model at ``links`` links; with ``margins``, also the extra latency each held
    configuration survives (to 1.5 ms, up to 50 ms), about four times the cost. NaN where
    no loop could be designed (a growing mode out of the top's reach, an equilibrium or a
    Riccati equation that does not converge); ``metadata["closed_loop"]`` says how the
    loops were made and how many failed.

    >>> import rotchain
    >>> open_loop = rotchain.sweep(rotchain.LumpedModel(rotchain.Chain(), links=10, mass="rods"), [11.0], [1.0], [0.6], progress=False)
    >>> both = held_atlas(open_loop, progress=False)
    >>> bool(open_loop.stable[0, 0, 0]), bool(both.held[0, 0, 0])
    (False, True)
    """
    if check not in CHECKS:
        raise ValueError(f"check = {check!r} is not one of {CHECKS}")
    model = LumpedModel.from_metadata(atlas.metadata).with_links(count("links", links, 2))
    L, T, C = np.meshgrid(atlas.Lbar, atlas.Tbar, atlas.c, indexing="ij")
    configurations = np.column_stack([L.ravel(), T.ravel(), C.ravel()])
    start = time.perf_counter()
    parts, threads = [], thread_count(threads)
    with tqdm(total=len(configurations), disable=not progress, desc="closed-loop atlas", unit="configuration") as bar:
        for chunk in np.array_split(configurations, max(1, -(-len(configurations) // _CHUNK))):
            parts.append(model._core.held_sweep(chunk, sampling.rate, sampling.latency, weights.values, list(markers.positions),
                                                (markers.noise, TOP_NOISE, disturbance), check, (LONGEST, RESOLUTION) if margins else None, threads))
            bar.update(len(chunk))
    growth, margin, gain = (np.concatenate([p[k] for p in parts]).reshape(atlas.shape) for k in ("growth", "margin", "input_gain"))
    failures = [f for p in parts for f in p["failures"] if f]
    return atlas.with_closed_loop(growth, margin, gain, _record(model, sampling, markers, weights, disturbance, check, margins, failures, time.perf_counter() - start))


def loop_settings(record: dict[str, Any]) -> tuple[Sampling, Markers, Weights, float]:
    """The sampling, markers, weights and disturbance (m/s^2) of the loops whose record
    (``metadata["closed_loop"]`` of a closed-loop atlas) is ``record``."""
    w = record["weights"]
    return (Sampling(record["rate"], record["latency"]), Markers(tuple(record["markers"]), record["noise"]), Weights(w["node"], w["top"], w["acceleration"], w.get("vertical")),
            float(record["disturbance"]))


def _record(model: LumpedModel, sampling: Sampling, markers: Markers, weights: Weights, disturbance: float, check: str, margins: bool,
            failures: list[str], seconds: float) -> dict[str, Any]:
    """How the loops were made, for the atlas's metadata."""
    return {"links": model.links, "mass": model.mass, "rate": sampling.rate, "latency": sampling.latency, "markers": list(markers.positions),
            "noise": markers.noise, "top_noise": TOP_NOISE, "disturbance": disturbance, "weights": {"node": weights.node, "top": weights.top, "acceleration": weights.acceleration, "vertical": weights.vertical},
            "check": check, "margins": {"longest": LONGEST, "resolution": RESOLUTION} if margins else None, "failed": len(failures),
            "first_failure": failures[0] if failures else None, "seconds": seconds}
