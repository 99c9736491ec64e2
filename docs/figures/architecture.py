"""Draws docs/figures/architecture.svg: the stages as floors, bottom to top, each with its
Rust and its Python folder and what it hands up, every floor using only those below it.

    python docs/figures/architecture.py

The drawing is plain SVG text built from ``FLOORS`` below; the tests check that it is the
one this script writes and that its folders are the repository's.
"""

from __future__ import annotations

import pathlib
from html import escape

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = HERE / "architecture.svg"

#: The floors from the top down: a name, the Rust folders, the Python folders and what
#: the floor makes. The stages stand between the face
#: (bindings, command line) and the ground (numerics, checks) that every stage may use.
FLOORS = [
    ("Command line", [], ["rotchain/cli/"], "rotchain atlas | plan | modes | simulate | arm | control | show"),
    ("3-D view", [], ["rotchain/view/"], "Scene: pages for the browser, stills"),
    ("Figures", [], ["rotchain/plots/"], "a module per stage, one house style"),
    ("Bindings", ["src/python/"], ["rotchain/_core.pyi"], "rotchain._core, cut by stage"),
    ("Planning", ["src/planning/"], ["rotchain/planning/"], "Plan: legs, graph, search, routes"),
    ("Control", ["src/control/"], ["rotchain/control/"], "Plant, Controller, Estimator, Loop, hold, its file"),
    ("Simulation", ["src/simulation/"], ["rotchain/simulation/"], "Simulation, Ensemble, verdicts, robustness"),
    ("Robot", ["src/robot/"], ["rotchain/robot/"], "Manipulator, Trajectory, Arm, JointTrajectory"),
    ("Stability and atlas", ["src/stability/"], ["rotchain/stability/"], "lambda_max, Atlas"),
    ("Lumped model", ["src/lumped/"], ["rotchain/lumped/"], "LumpedModel, Air, JointFriction"),
    ("Kinematics", ["src/kinematics/"], ["rotchain/kinematics/"], "Chain, Configuration"),
    ("Ground", ["src/numerics/"], ["rotchain/_checks.py"], "integrators, the error, the names, the checks"),
]

WIDTH, ROW_H, TOP = 1180, 44, 76
COLUMNS = (30, 230, 480, 730)
FONT = 'font-family="DejaVu Sans, Arial, sans-serif"'


def folders() -> list[str]:
    """Every folder and file the drawing names, as a path from the repository's root."""
    named = [p for _, rust, python, _ in FLOORS for p in (*rust, *python)]
    return [p if p.startswith("src/") else "python/" + p for p in named]


def _text(x: float, y: float, s: str, size: int = 13, weight: str = "normal", fill: str = "black") -> str:
    return f'<text x="{x:.0f}" y="{y:.0f}" {FONT} font-size="{size}" font-weight="{weight}" fill="{fill}">{escape(s)}</text>'


def _floor(i: int, name: str, rust: list[str], python: list[str], makes: str) -> list[str]:
    y = TOP + i * ROW_H
    stage = not (i < 4 or name == "Ground")
    fill, stroke = ("#eef3fa", "#35608f") if stage else ("#f6f6f6", "#888888")
    out = [f'<rect x="20" y="{y}" width="{WIDTH - 40}" height="{ROW_H - 8}" rx="6" fill="{fill}" stroke="{stroke}"/>']
    cells = (name, "  ".join(rust) or "—", "  ".join(python) or "—", makes)
    for k, (x, cell) in enumerate(zip(COLUMNS, cells)):
        out.append(_text(x, y + 23, cell, 14 if k == 0 else 13, "bold" if k in (0, 3) else "normal"))
    return out


def svg() -> str:
    """The drawing, as SVG text."""
    height = TOP + len(FLOORS) * ROW_H + 20
    body = [_text(COLUMNS[0], 28, "The stages, bottom to top: each floor uses only the floors below it", 15, "bold")]
    body += [_text(x, 58, head, 14, "bold", "#35608f") for x, head in zip(COLUMNS, ("floor", "Rust", "Python", "what it makes"))]
    for i, floor in enumerate(FLOORS):
        body += _floor(i, *floor)
    head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}">\n'
            f'<rect width="{WIDTH}" height="{height}" fill="white"/>\n')
    return head + "\n".join(body) + "\n</svg>\n"


if __name__ == "__main__":
    missing = [p for p in folders() if not (ROOT / p).exists()]
    if missing:
        raise SystemExit(f"the drawing names what the repository does not hold: {missing}")
    OUT.write_text(svg())
    print(f"wrote {OUT}")
