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
from lyapest.systems.base import System, instantiate

# Parameters that change how a spectrum is computed, not which system it is.
_NUMERICAL_PARAMS = {"dt", "substeps"}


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
    """A registered name (normalised), or a ``package.module:name`` import path as given."""
    if ":" in text:
        return text.strip()
    key = text.strip().lower().replace("-", "_")
    if key not in systems.available():
        raise argparse.ArgumentTypeError(
            f"unknown system {text!r}; available: {', '.join(systems.available())}, or an "
            "import path package.module:name of your own system"
        )
    return key


def _resolve_import(spec: str):
    """The object an import path ``package.module:name`` names (a class, instance or factory)."""
    import importlib

    module_name, _, attr = spec.partition(":")
    if not module_name or not attr or ":" in attr:
        raise UsageError(
            f"--system {spec!r}: an import path is package.module:name, e.g. mysim.models:MyRobot"
        )
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        raise UsageError(
            f"--system {spec!r}: module {exc.name!r} not found; run from the folder that holds "
            "it, add that folder to PYTHONPATH, or install its package"
        ) from None
    except Exception as exc:  # the user's module raised while importing
        raise UsageError(
            f"--system {spec!r}: importing {module_name!r} failed: {type(exc).__name__}: {exc}"
        ) from None
    target = module
    for part in attr.split("."):
        if not hasattr(target, part):
            found = _candidates(module)
            raise UsageError(
                f"--system {spec!r}: module {module_name!r} has no attribute {attr!r} "
                f"(systems and factories it defines: {', '.join(found) or 'none'})"
            )
        target = getattr(target, part)
    return target


def _candidates(module) -> list[str]:
    """Names in a module that could be a system: System classes and instances, its functions."""
    out = []
    for name, value in vars(module).items():
        if name.startswith("_"):
            continue
        is_class = isinstance(value, type) and issubclass(value, System) and value is not System
        own_function = callable(value) and getattr(value, "__module__", None) == module.__name__
        if isinstance(value, System) or is_class and value.__module__ == module.__name__:
            out.append(name)
        elif own_function and not isinstance(value, type):
            out.append(name)
    return sorted(out)


def import_system(spec: str, params: dict | None = None) -> System:
    """The system an import path ``package.module:name`` names, built with ``params``.

    ``name`` may be a System class (built with ``params``), a System instance
    or a zero-argument factory that returns one (``params`` then replace
    fields of that system, :func:`dataclasses.replace`). The module is
    imported as Python would (``sys.path``: the current folder under ``python
    -m``, ``PYTHONPATH``, installed packages).

    Raises
    ------
    UsageError
        Naming the failure and its fix: a malformed path, a module that is not
        found or fails to import, a missing attribute, or one that is not a system.
    """
    params = dict(params or {})
    label = f"--system {spec!r}"
    target = _resolve_import(spec)
    attr = spec.partition(":")[2]
    if isinstance(target, type) and issubclass(target, System):
        try:
            return instantiate(target, params, label)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if not isinstance(target, (System, type)) and callable(target):
        try:
            target = target()
        except Exception as exc:
            raise UsageError(
                f"{label}: calling {attr}() failed: {type(exc).__name__}: {exc}; a factory "
                "must build the system with no arguments"
            ) from None
    if not isinstance(target, System):
        raise UsageError(
            f"{label}: {attr} is of type {type(target).__name__}, not a system; name a "
            "lyapest.systems.System subclass, an instance of one, or a zero-argument function "
            "that returns one"
        )
    if not params:
        return target
    valid = [f.name for f in dataclasses.fields(target) if f.init]
    unknown = sorted(set(params) - set(valid))
    if unknown:
        raise UsageError(
            f"--param: {label} has no parameter {', '.join(map(repr, unknown))}; its "
            f"parameters are {', '.join(valid)}"
        )
    try:
        return dataclasses.replace(target, **params)
    except (TypeError, ValueError) as exc:
        raise UsageError(f"--param: {label}: {exc}") from None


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
        metavar="NAME|MODULE:NAME",
        help=f"one of: {', '.join(names or systems.available())}; or your own system as an "
        "import path package.module:name (a System class, instance or zero-argument factory)",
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
    """``--system`` with its ``--param`` values over ``defaults`` (e.g. a dataset's ``dt``).

    ``defaults`` apply to a registered name, and to an imported System class
    where it has those fields; an imported instance or factory keeps its own.
    """
    given: dict[str, float | int] = {}
    for text in args.param:
        for name, value in _assignments(text, "--param").items():
            given[name] = int(value) if name == "substeps" and value.is_integer() else value
    if ":" in args.system:
        target = _resolve_import(args.system)
        # Defaults (a dataset's dt) fill a class's fields; an instance keeps its own.
        fields = {f.name for f in dataclasses.fields(target)} if isinstance(target, type) else ()
        base = {k: v for k, v in (defaults or {}).items() if k in fields}
        return import_system(args.system, {**base, **given})
    # Defaults only for the fields the class has (a map has no substeps).
    fields = {f.name for f in dataclasses.fields(systems.get(args.system))}
    base = {k: v for k, v in (defaults or {}).items() if k in fields}
    try:
        return systems.get(args.system, **{**base, **given})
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
