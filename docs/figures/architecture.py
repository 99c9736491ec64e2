"""Draws docs/figures/architecture.svg, the stages and their folders on both sides of the
Rust/Python boundary, with the data's way through them.

    python docs/figures/architecture.py

The drawing is plain SVG text built from ``STAGES`` and ``SHARED`` below; the tests check
that it is the one this script writes and that its folders are the repository's.
"""

from __future__ import annotations

import pathlib
from html import escape

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
OUT = HERE / "architecture.svg"

#: Each stage: its name, its Rust folder (None: Python only), its Python folder, what it makes (the data
#: handed to the next stage) and the page of the docs that explains it.
STAGES = [
    ("Kinematics", "src/kinematics/", "rotchain/kinematics/", ["Chain", "Configuration"], "kinematics.md"),
    ("Stability and atlas", "src/stability/", "rotchain/stability/", ["LumpedModel", "Atlas"], "stability.md"),
    ("Planning", "src/planning/", "rotchain/planning/", ["Plan"], "planning.md"),
    ("Simulation", "src/simulation/", "rotchain/simulation/", ["Trajectory", "Simulation"], "simulation.md"),
    ("Robot arm", None, "rotchain/arm/", ["Arm", "JointTrajectory"], "arm.md"),
]
#: Rooms every stage may use: the numerics and the bindings on the Rust side, the robot,
#: the figures and the command line on the Python side.
SHARED = [
    ("Rust, shared", ["src/numerics/", "src/python/"]),
    ("Python, shared", ["rotchain/manipulator.py", "rotchain/plots.py", "rotchain/cli.py"]),
]

WIDTH, BOX_W, BOX_H, GAP, TOP = 1320, 220, 150, 40, 60
FONT = 'font-family="DejaVu Sans, Arial, sans-serif"'


def folders() -> list[str]:
    """Every folder and file the drawing names, as a path from the repository's root."""
    named = [path for stage in STAGES for path in stage[1:3] if path is not None] + [p for _, paths in SHARED for p in paths]
    return [p if p.startswith("src/") else "python/" + p for p in named]


def _text(x: float, y: float, s: str, size: int = 13, weight: str = "normal", anchor: str = "middle") -> str:
    return f'<text x="{x:.0f}" y="{y:.0f}" {FONT} font-size="{size}" font-weight="{weight}" text-anchor="{anchor}">{escape(s)}</text>'


def _stage(i: int, name: str, rust: str | None, python: str, data: list[str]) -> list[str]:
    x = 30 + i * (BOX_W + GAP)
    cx = x + BOX_W / 2
    out = [f'<rect x="{x}" y="{TOP}" width="{BOX_W}" height="{BOX_H}" rx="8" fill="#eef3fa" stroke="#35608f"/>',
           _text(cx, TOP + 24, name, 15, "bold"), _text(cx, TOP + 56, rust or "(Python only)"), _text(cx, TOP + 78, python)]
    out += [_text(cx, TOP + 112 + 18 * k, d, 13, "bold") for k, d in enumerate(data)]
    if i:
        y = TOP + BOX_H / 2
        out.append(f'<line x1="{x - GAP + 4}" y1="{y}" x2="{x - 6}" y2="{y}" stroke="#35608f" stroke-width="2" marker-end="url(#arrow)"/>')
    return out


def _shared(j: int, title: str, paths: list[str]) -> list[str]:
    x, y = 30 + j * (2 * (BOX_W + GAP)), TOP + BOX_H + 60
    w = 2 * BOX_W + GAP
    out = [f'<rect x="{x}" y="{y}" width="{w}" height="90" rx="8" fill="#f6f6f6" stroke="#888"/>', _text(x + w / 2, y + 24, title, 14, "bold")]
    out.append(_text(x + w / 2, y + 56, "   ".join(paths)))
    return out


def svg() -> str:
    """The drawing, as SVG text."""
    height = TOP + BOX_H + 60 + 90 + 30
    body = [_text(WIDTH / 2, 32, "chain → configuration → lumped model → atlas → plan → trajectory → simulation, joint trajectory", 15, "bold")]
    for i, (name, rust, python, data, _) in enumerate(STAGES):
        body += _stage(i, name, rust, python, data)
    for j, (title, paths) in enumerate(SHARED):
        body += _shared(j, title, paths)
    head = (f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" viewBox="0 0 {WIDTH} {height}">\n'
            '<defs><marker id="arrow" markerWidth="10" markerHeight="8" refX="9" refY="4" orient="auto">'
            '<path d="M0,0 L10,4 L0,8 z" fill="#35608f"/></marker></defs>\n'
            f'<rect width="{WIDTH}" height="{height}" fill="white"/>\n')
    return head + "\n".join(body) + "\n</svg>\n"


if __name__ == "__main__":
    missing = [p for p in folders() if not (ROOT / p).exists()]
    if missing:
        raise SystemExit(f"the drawing names what the repository does not hold: {missing}")
    OUT.write_text(svg())
    print(f"wrote {OUT}")
