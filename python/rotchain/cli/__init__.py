"""The command line: ``rotchain shapes``, ``atlas``, ``plan``, ``modes``, ``simulate``,
``arm``, ``control``, ``show`` (also ``python -m rotchain``). Each subcommand is a module of this package with its
``NAME``, ``HELP``, ``options`` (its arguments) and ``run`` (parse, call the library,
print; the exit code); :mod:`.arguments` has the argument types and the options several
share, :mod:`.presets` what the names of presets and robots stand for."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .._core import ConvergenceError, __version__
from . import arm, atlas, control, modes, plan, shapes, show, simulate
from .arguments import out_of_range

#: The subcommands, in the order the help lists them.
SUBCOMMANDS = (shapes, atlas, plan, modes, simulate, arm, control, show)


def parser() -> argparse.ArgumentParser:
    """The command line's parser: a subcommand each for shapes, atlases, plans and runs."""
    p = argparse.ArgumentParser(prog="rotchain", description="Rotating chain with bottom end fixed: shapes, stability, planning.")
    p.add_argument("--version", action="version", version=f"rotchain {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for command in SUBCOMMANDS:
        s = sub.add_parser(command.NAME, help=command.HELP)
        command.options(s)
        s.set_defaults(run=command.run)
    return p


def subcommands(p: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The parsers of the subcommands of ``p``, by name."""
    action = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line on ``argv`` (by default the program's arguments); returns the
    exit code: 0, 1 where the subcommand found no answer, 2 on an error, 130 when
    interrupted."""
    p = parser()
    args = p.parse_args(argv)
    problem = out_of_range(subcommands(p)[args.command], args)
    if problem is not None:
        print(f"rotchain {args.command}: error: {problem}", file=sys.stderr)
        return 2
    try:
        return args.run(args)
    except (ValueError, ConvergenceError, ImportError) as e:
        print(f"rotchain {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rotchain {args.command}: interrupted", file=sys.stderr)
        return 130
