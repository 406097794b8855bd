"""The ``lyapest`` command line.

Usage::

    lyapest spectrum --system lorenz --steps 100000 [--transient 1000] [--base 2]
    lyapest landscape --system pendulum --grid 101 --horizon 40 --out DIR [--workers 2]
    lyapest landscape --system pendulum --dataset pendulum-random --out DIR
    lyapest estimate pendulum-rest
    lyapest compare --system pendulum --dataset pendulum-random --out DIR
    lyapest compare --system mysim.models:MyRobot --dataset my_robot.npz --horizon 10 --out DIR

Errors in the input (an unknown system, a horizon that is not positive, a
grid spec that does not parse, ...) print one line, ``lyapest: error: ...``,
on stderr and exit with status 2 for a bad command line or 1 for anything
else the library refuses; no traceback. Output files appear whole or not at
all (each is written to a temporary file, then renamed into place).

The subcommands live in :mod:`lyapest.cli.model` (``spectrum``,
``landscape``) and :mod:`lyapest.cli.data` (``estimate``, ``compare``);
:mod:`lyapest.cli.arguments` holds what they share (argument types, the
system, the dataset: a file or a built-in dataset's name).

Adding a subcommand
-------------------
Write a pair of functions, ``_add_<name>(subparsers)``, which builds the
subcommand's parser and sets ``run=_run_<name>`` as its default, and
``_run_<name>(args) -> int``; then append ``_add_<name>`` to
:data:`SUBCOMMANDS`. Raise :class:`UsageError` for a bad argument found after
parsing, ``ValueError`` for anything the library refuses.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence

from lyapest.cli.data import _add_compare, _add_estimate
from lyapest.cli.model import LITERATURE_SPECTRA, WORKER_MALLOC_ENV, _add_landscape, _add_spectrum
from lyapest.cli_support import OneLineParser, UsageError, run_command

__all__ = [
    "main",
    "build_parser",
    "UsageError",
    "SUBCOMMANDS",
    "LITERATURE_SPECTRA",
    "WORKER_MALLOC_ENV",
]

#: Functions that add one subcommand each, in the order ``lyapest --help`` lists them.
SUBCOMMANDS: list[Callable] = [_add_spectrum, _add_landscape, _add_estimate, _add_compare]


def build_parser() -> argparse.ArgumentParser:
    """The ``lyapest`` parser with every subcommand in :data:`SUBCOMMANDS`."""
    parser = OneLineParser(
        prog="lyapest",
        description="Lyapunov spectra from models and data; SuPLE landscapes.",
    )
    from lyapest import __version__

    parser.add_argument("--version", action="version", version=f"lyapest {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in SUBCOMMANDS:
        add(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``lyapest`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        Exit status: 0 on success, 2 for a bad command line, 1 when the
        library refuses the input, 130 when interrupted.
    """
    return run_command(build_parser(), argv)
