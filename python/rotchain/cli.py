"""The command line: ``rotchain atlas``, ``rotchain shapes`` (also ``python -m rotchain``)."""

from __future__ import annotations

import argparse
import os
import pathlib
import sys

import numpy as np

from . import __version__, plots
from ._core import ConvergenceError
from .chain import PAPER_STIFFNESS, Chain
from .modes import first_modes
from .stability import Air, LumpedModel
from .sweep import sweep

#: Atlas presets: grid ranges and sizes along (Lbar, Tbar, c), links, convergence sample.
#: "paper" is the paper's sweep at its 10 links (its Tbar axis starts at 0, outside the
#: open cube, so the 50 points here are its spacing from 0.42 on). "default" doubles the
#: links: on 400 random points the median change of lambda_max at a further doubling falls
#: from 5.4e-2 to 1.1e-2 1/s; where Tbar < 2 a quarter of the verdicts still change (5% at
#: 40 links), but 20 links on a 40^3 grid is what a 2-core machine sweeps in two minutes.
PRESETS = {
    "paper": {"Lbar": (1.0, 40.0), "Tbar": (0.42, 21.0), "c": (0.01, 0.999), "grid": (50, 50, 50), "links": 10, "convergence": 500},
    "default": {"Lbar": (1.0, 40.0), "Tbar": (0.42, 21.0), "c": (0.01, 0.999), "grid": (40, 40, 40), "links": 20, "convergence": 1000},
}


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


def _atlas(args) -> int:
    preset = PRESETS[args.preset]
    grid = args.grid or preset["grid"]
    axes = {name: np.linspace(*(getattr(args, name) or preset[name]), n) for name, n in zip(("Lbar", "Tbar", "c"), grid)}
    links = args.links or preset["links"]
    convergence = preset["convergence"] if args.convergence is None else args.convergence
    out = pathlib.Path(args.output)
    if out.suffix.lower() not in (".h5", ".hdf5", ".nc", ".npz"):
        raise ValueError(f"output {args.output!r} must end in .h5, .hdf5, .nc or .npz")
    if not out.parent.is_dir() or not os.access(out.parent, os.W_OK):
        raise ValueError(f"cannot write {args.output!r}: {str(out.parent)!r} is not a writable directory")
    model = LumpedModel(
        _chain(args),
        links=links,
        stiffness=args.stiffness,
        air=None if args.no_air else Air(),
        equilibrium="with_air" if args.air_equilibrium else "drag-free",
    )
    atlas = sweep(model, axes["Lbar"], axes["Tbar"], axes["c"], threads=args.threads, progress=not args.quiet, convergence=convergence)
    atlas.save(out)
    print(f"rotchain atlas, preset {args.preset!r}\n{atlas.summary()}\nwritten: {out}")
    if args.figures:
        paths = [
            plots.stable_region(atlas, os.path.join(args.figures, "stable_region.png")),
            plots.lambda_slices(atlas, os.path.join(args.figures, "lambda_slices.png")),
            plots.stable_shapes(atlas, model.chain, os.path.join(args.figures, "stable_shapes.png")),
        ]
        print("figures: " + ", ".join(paths))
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
    a = sub.add_parser("atlas", help="sweep the cube for stability, write the atlas and its figures")
    _chain_options(a)
    a.add_argument("--preset", choices=sorted(PRESETS), default="default", help="grid, links and check (see the README)")
    a.add_argument("--grid", type=int, nargs=3, metavar=("NL", "NT", "NC"), help="grid points along Lbar, Tbar, c")
    a.add_argument("--Lbar", type=float, nargs=2, metavar=("MIN", "MAX"), help="range of Lbar")
    a.add_argument("--Tbar", type=float, nargs=2, metavar=("MIN", "MAX"), help="range of Tbar")
    a.add_argument("--c", type=float, nargs=2, metavar=("MIN", "MAX"), help="range of c, inside (0, 1)")
    a.add_argument("--links", type=int, help="links of the lumped model")
    a.add_argument("--stiffness", type=float, default=PAPER_STIFFNESS, help="link stiffness (N/m)")
    a.add_argument("--no-air", action="store_true", help="leave out the aerodynamic forces")
    a.add_argument("--air-equilibrium", action="store_true", help="linearise about the exact equilibrium with air (Newton) instead of the drag-free one")
    a.add_argument("--convergence", type=int, help="grid points recomputed with twice the links (0: no check)")
    a.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    a.add_argument("--quiet", action="store_true", help="no progress bar")
    a.add_argument("-o", "--output", required=True, help="atlas file: .h5 (netCDF-4 layout) or .npz")
    a.add_argument("--figures", metavar="DIR", help="directory for the PNG figures")
    a.set_defaults(run=_atlas)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, ConvergenceError) as e:
        print(f"rotchain {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rotchain {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
