"""What the ``lyapest`` subcommands share: argument types, the system, the dataset."""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from lyapest import systems
from lyapest.cli_support import UsageError
from lyapest.dataset import TrajectoryDataset
from lyapest.grid import parse_number
from lyapest.systems.base import System

# Parameters that change how a spectrum is computed, not which system it is.
_NUMERICAL_PARAMS = {"dt", "substeps", "integrator"}


# -- argument types ---------------------------------------------------------------
def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive whole number, got {value}")
    return value


def _nonnegative_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be zero or a positive whole number, got {value}")
    return value


def _log_base(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0 and value != 1):
        raise argparse.ArgumentTypeError(f"must be a positive number other than 1, got {text}")
    return value


def _system_name(text: str) -> str:
    key = text.strip().lower().replace("-", "_")
    if key not in systems.available():
        raise argparse.ArgumentTypeError(
            f"unknown system {text!r}; available: {', '.join(systems.available())}"
        )
    return key


def _assignments(text: str | None, what: str) -> dict[str, float]:
    """``"a=1,b=-pi/2"`` to ``{"a": 1.0, "b": -1.5708}``."""
    out: dict[str, float] = {}
    if not text:
        return out
    for item in text.split(","):
        name, sep, value = (s.strip() for s in item.partition("="))
        if not sep or not name:
            raise UsageError(f"{what} part {item.strip()!r} is not NAME=VALUE")
        try:
            out[name] = parse_number(value)
        except ValueError as exc:
            raise UsageError(f"{what} part {item.strip()!r}: {exc}") from None
    return out


def _add_system_arguments(
    parser: argparse.ArgumentParser, names: Sequence[str] | None = None
) -> None:
    """``--system`` (one of ``names``, default every registered system) and ``--param``."""
    parser.add_argument(
        "--system",
        required=True,
        type=_system_name,
        metavar="NAME",
        help=f"one of: {', '.join(names or systems.available())}",
    )
    parser.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of the system, such as rho=28 or dt=0.005 (repeatable)",
    )


def _add_progress_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="show a progress bar on stderr (default: when stderr is a terminal)",
    )


def _progress(args: argparse.Namespace) -> bool:
    return sys.stderr.isatty() if args.progress is None else args.progress


def _existing_files(folder: Path) -> set[Path]:
    """Files already in an output folder, so that replacing one is said, not silent."""
    return set(folder.iterdir()) if folder.is_dir() else set()


def _make_system(args: argparse.Namespace, defaults: dict | None = None) -> System:
    """``--system`` with its ``--param`` values over ``defaults`` (e.g. a dataset's ``dt``)."""
    params: dict[str, float | int] = dict(defaults or {})
    for text in args.param:
        for name, value in _assignments(text, "--param").items():
            params[name] = int(value) if name == "substeps" and value.is_integer() else value
    try:
        return systems.get(args.system, **params)
    except ValueError as exc:
        raise UsageError(f"--param: {exc}") from None


def _with_defaults(system: System) -> bool:
    """Whether the system's physical parameters are the registered defaults."""
    default = type(system)()
    for f in dataclasses.fields(system):
        if f.name in _NUMERICAL_PARAMS:
            continue
        if not np.array_equal(
            np.asarray(getattr(system, f.name)), np.asarray(getattr(default, f.name))
        ):
            return False
    return True


def _format_state(names: Sequence[str], state: np.ndarray) -> str:
    return ", ".join(f"{n}={v:.4g}" for n, v in zip(names, state, strict=True))


def _pairs(names: Sequence[str]) -> list[tuple[str, str]]:
    return [(a, b) for i, a in enumerate(names) for b in names[i + 1 :]]


# -- datasets -------------------------------------------------------------------------
def _recorded_kind(path: Path) -> str | None:
    """``"rest"``/``"random"`` from a built-in-style file's provenance, else None."""
    import json

    if path.suffix.lower() != ".npz":
        return None
    try:
        with np.load(path, allow_pickle=False) as data:
            if "meta" not in data.files:
                return None
            return json.loads(str(data["meta"])).get("recipe", {}).get("start")
    except (OSError, ValueError, KeyError, AttributeError):
        return None


def _load_dataset(
    spec: str, option: str, system: str | None = None
) -> tuple[TrajectoryDataset, dict[str, Any], str | None]:
    """A dataset file or a built-in dataset's name, with its provenance.

    Parameters
    ----------
    spec : str
        A ``.npz``/``.csv`` path, or a built-in name such as ``pendulum-rest``.
    option : str
        The option or argument that gave it, for the error messages.
    system : str, optional
        Refuse a built-in recording of another system.

    Returns
    -------
    dataset : TrajectoryDataset
    info : dict
        ``name``, ``path``, ``sha256`` (and ``recipe`` for a built-in one).
    kind : str or None
        How the recording started (``"rest"``/``"random"``), where known.
    """
    from lyapest import datasets as builtin

    dataset = builtin.resolve_dataset(spec, name=option)  # a file wins over a built-in name
    path = Path(spec)
    if path.is_file():
        info = {"name": path.stem, "path": str(path), "sha256": builtin.file_digest(path)}
        return dataset, info, _recorded_kind(path)
    entry = builtin.find_builtin(spec)
    if system is not None and entry.recipe.system != system:
        raise UsageError(
            f"{option} {entry.name} is a recording of {entry.recipe.system}, not {system}"
        )
    info = {
        "name": entry.name,
        "path": f"datasets/{entry.filename}",
        "sha256": entry.sha256,
        "recipe": entry.recipe.describe(),
    }
    return dataset, info, entry.recipe.start
