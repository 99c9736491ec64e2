"""The command line: ``rotchain shapes`` (and ``python -m rotchain shapes``)."""

from __future__ import annotations

import argparse
import sys

from . import __version__, plots
from ._core import ConvergenceError
from .chain import PAPER_STIFFNESS, Chain
from .modes import first_modes


def _chain_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("chain (defaults: the paper's chain)")
    g.add_argument("--length", type=float, default=0.5, help="chain length L (m)")
    g.add_argument("--density", type=float, default=0.0554054, help="linear density mu (kg/m)")
    g.add_argument("--diameter", type=float, default=0.002, help="diameter d (m)")
    g.add_argument("--g", type=float, default=9.81, help="gravity g (m/s^2)")
    g.add_argument("--fixed-end", choices=("bottom", "top"), default="bottom", help="which end is fixed on the axis")


def _chain(args) -> Chain:
    return Chain(args.length, args.density, args.diameter, args.g, args.fixed_end)


def _table(rows, header) -> str:
    cells = [header] + [[str(x) for x in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    line = lambda r: "  ".join(x.rjust(w) for x, w in zip(r, widths))  # noqa: E731
    return "\n".join([line(cells[0]), line(["-" * w for w in widths])] + [line(r) for r in cells[1:]])


def _shapes(args) -> int:
    chain = _chain(args)
    configs = first_modes(chain, modes=args.modes, Tbar=args.Tbar, c=args.c, Lbar_max=args.Lbar_max)
    lumped = [chain.lumped(q.Lbar, q.Tbar, q.c, links=args.links, stiffness=PAPER_STIFFNESS) for q in configs]
    rows = [
        [
            q.crossings,
            q.lobes,
            f"{q.Lbar:.3f}",
            f"{q.Tbar:.3f}",
            f"{q.c:.3f}",
            f"{q.omega:.3f}",
            f"{q.T * 1e3:.3f}",
            f"{q.r * 1e3:.3f}",
            f"{q.h * 1e3:.3f}",
            f"{q.max_tension:.4f}",
            f"{eq.r * 1e3:.3f}",
            f"{eq.h * 1e3:.3f}",
        ]
        for q, eq in zip(configs, lumped)
    ]
    header = ["crossings", "lobes", "Lbar", "Tbar", "c", "omega[rad/s]", "T[mN]", "r[mm]", "h[mm]", "Fmax[N]",
              f"r_N{args.links}[mm]", f"h_N{args.links}[mm]"]
    print(f"{chain!r}\nfirst rotation modes at Tbar = {args.Tbar}, c = {args.c} (middle of each mode's Lbar interval):\n")
    print(_table(rows, header))
    if len(configs) < args.modes:
        print(f"\nonly {len(configs)} of {args.modes} modes occur for Lbar <= {args.Lbar_max}")
    plots.shapes(configs, args.output, lumped=lumped, title=f"First rotation modes, Tbar = {args.Tbar}, c = {args.c}")
    print(f"\nfigure of the shapes: {args.output}")
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="rotchain", description="Rotating chain with bottom end fixed: shapes, stability, planning.")
    p.add_argument("--version", action="version", version=f"rotchain {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("shapes", help="table and figure of the first rotation modes")
    _chain_options(s)
    s.add_argument("--modes", type=int, default=4, help="how many modes (crossings 0, 1, ...)")
    s.add_argument("--Tbar", type=float, default=1.0, help="dimensionless bottom tension of the shapes")
    s.add_argument("--c", type=float, default=0.6, help="bottom slope rho'(0) of the shapes, in (0, 1)")
    s.add_argument("--Lbar-max", type=float, default=40.0, help="largest Lbar scanned for modes")
    s.add_argument("--links", type=int, default=10, help="links of the lumped model drawn beside the shapes")
    s.add_argument("-o", "--output", default="shapes.png", help="PNG file for the figure")
    s.set_defaults(run=_shapes)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, ConvergenceError) as e:
        print(f"rotchain {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
