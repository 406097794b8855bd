"""What the ``lyapest`` and ``suple`` command lines share: one-line errors, exit codes."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

__all__ = ["UsageError", "OneLineParser", "run_command"]


class UsageError(Exception):
    """A bad command-line argument found after parsing (exit status 2)."""


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line: ``PROG: error: ...``."""

    def error(self, message: str):
        """Print ``PROG: error: ...`` and exit with status 2."""
        root = self.prog.split()[0]
        self.exit(2, f"{root}: error: {message} (see '{self.prog} --help')\n")


def _print_error(name: str, exc: BaseException) -> None:
    message = " ".join(str(exc).split())  # one line, whatever the message held
    print(f"{name}: error: {message}", file=sys.stderr)


def run_command(
    parser: argparse.ArgumentParser,
    argv: Sequence[str] | None,
    *,
    expected: tuple[type[BaseException], ...] = (ValueError, OSError),
) -> int:
    """Parse ``argv`` and run the chosen subcommand's ``run(args)``.

    Parameters
    ----------
    parser : ArgumentParser
        Its subcommands set ``run`` (a callable taking the parsed arguments
        and returning an exit status or ``None``).
    argv : sequence of str or None
        Arguments without the program name; ``None`` reads ``sys.argv[1:]``.
    expected : tuple of exception types
        Errors whose messages are for the user: printed as one line with no
        traceback (exit 1). Anything else is a bug and keeps its traceback.

    Returns
    -------
    int
        0 on success, 2 for a bad command line, 1 for an expected error,
        130 when interrupted.
    """
    name = parser.prog.split()[0]
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a usage error already printed
        return exc.code if isinstance(exc.code, int) else 0 if exc.code is None else 2
    try:
        return int(args.run(args) or 0)
    except UsageError as exc:
        _print_error(name, exc)
        return 2
    except BrokenPipeError:
        # The reader went away (``... | head``): stop quietly, as other tools do;
        # pointing stdout at devnull silences the flush at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except expected as exc:
        _print_error(name, exc)
        return 1
    except KeyboardInterrupt:
        print(f"{name}: interrupted", file=sys.stderr)
        return 130
