"""What an atlas holds: its variables with their units and descriptions, its axes, and
the growth rate below which a configuration counts as stable. The atlas and its files
both read them here; the variables' names are the Rust core's."""

from __future__ import annotations

from .._core import CONVERGED_FIELDS, RECORD_FIELDS

#: Units and descriptions of the record's fields, which the Rust core names.
_DESCRIBED: dict[str, tuple[str, str]] = {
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
    "links": ("1", "links of the lumped model the point was computed with"),
    "converged": ("1", "whether the last doubling of the links kept the verdict and lambda_max"),
    "closed_loop_growth": ("1/s", "largest growth rate of the sampled, delayed closed loop: the robot watching the chain"),
    "delay_margin": ("s", "extra latency the closed loop survives (NaN where it does not hold or none was asked)"),
    "input_gain": ("s", "modal input gain from the top of the growing mode it reaches least (inf where none grows)"),
}

#: The atlas's variables: units and descriptions (they become attributes in the files).
VARIABLES: dict[str, tuple[str, str]] = {name: _DESCRIBED[name] for name in RECORD_FIELDS}

#: The variables of an atlas whose links were chosen per configuration (``sweep(converge=True)``).
CONVERGED_VARIABLES: dict[str, tuple[str, str]] = {name: _DESCRIBED[name] for name in CONVERGED_FIELDS}

#: The closed loop's verdicts beside the open loop's, where an atlas has them
#: (``rotchain.control.held_atlas``).
CLOSED_LOOP_VARIABLES: dict[str, tuple[str, str]] = {name: _DESCRIBED[name] for name in ("closed_loop_growth", "delay_margin", "input_gain")}

#: The variables an atlas may have beyond :data:`VARIABLES`, in groups it has whole or not at all.
OPTIONAL_GROUPS: tuple[dict[str, tuple[str, str]], ...] = (CONVERGED_VARIABLES, CLOSED_LOOP_VARIABLES)

#: Every variable an atlas may have, in the order its files list them.
ALL_VARIABLES: tuple[str, ...] = (*VARIABLES, *CONVERGED_VARIABLES, *CLOSED_LOOP_VARIABLES)

#: The grid's axes, in the order of the arrays' dimensions.
AXES: dict[str, str] = {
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
    return _DESCRIBED[name]
